"""The package's floors (docs/architecture.md): every import of hvisph inside a room goes to a lower floor,
module-level and in-function imports alike, so the rooms form no cycle. Read statically from the sources."""

import ast
from pathlib import Path

import hvisph

#: room -> floor, as drawn in docs/architecture.md ("__init__" is the package root)
FLOORS = {
    "materials": 0, "shielding": 0, "kernel_cache": 0, "threads": 0, "__init__": 1,
    "sph": 1, "fem": 1,   # the root: the version, and the kernel-cache guard it runs on import
    "geometry": 2, "rigid": 2, "coupling": 2, "io": 2, "kernel_warmup": 2,
    "config": 3, "diagnostics": 3,
    "scenarios": 4, "plots": 5, "simulation": 6, "studies": 7, "cli": 8,
}
ROOT = Path(hvisph.__file__).parent


def _room(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def _imports(path: Path):
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0 and node.module.split(".")[0] == "hvisph":
            yield node.module, node.lineno
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "hvisph":
                    yield alias.name, node.lineno


def test_every_room_has_a_floor():
    rooms = {p.stem if p.is_file() else p.name for p in ROOT.iterdir()
             if (p.suffix == ".py" or (p.is_dir() and (p / "__init__.py").exists()))}
    assert rooms == set(FLOORS), f"rooms without a floor in docs/architecture.md: {sorted(rooms ^ set(FLOORS))}"


def test_no_import_goes_up_or_sideways():
    wrong = []
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT)
        room = rel.parts[0].removesuffix(".py") if len(rel.parts) > 1 or rel.name != "__init__.py" else "__init__"
        for module, line in _imports(path):
            target = _room(module)
            if target != room and FLOORS[target] >= FLOORS[room]:
                wrong.append(f"{rel}:{line} ({room}, floor {FLOORS[room]}) imports {module} (floor {FLOORS[target]})")
    assert not wrong, "\n".join(wrong)
