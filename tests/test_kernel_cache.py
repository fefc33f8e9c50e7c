"""The compiled-kernel cache cannot go stale (hvisph.kernel_cache): in a temporary copy of the package, a
cached kernel that calls a law of another module follows an edit of that law on the next import."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import hvisph
from hvisph.kernel_cache import STAMP_NAME, ensure_fresh, source_hash

# Johnson-Cook flow stress of materials/strength.py at T halfway to melt, with m = 1: (1 - T*) A = 0.5 A;
# its homologous temperature T* comes from materials/thermal.py, another module.
PROBE = ("from hvisph.materials.strength import johnson_cook_yield; "
         "print(johnson_cook_yield(0.0, 1.0, 650.0, 1.0, 0.0, 1.0, 0.0, 1.0, 1.0, 300.0, 1000.0))")


def _copy_package(tmp_path: Path) -> Path:
    source = Path(hvisph.__file__).resolve().parent
    target = tmp_path / "hvisph"
    shutil.copytree(source, target, ignore=shutil.ignore_patterns("__pycache__", STAMP_NAME))
    return target


def _probe(root: Path) -> float:
    env = {key: value for key, value in os.environ.items() if key != "NUMBA_CACHE_DIR"}   # cache beside sources
    env["PYTHONPATH"] = str(root)
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, cwd=root, capture_output=True, text=True,
                         check=True)
    return float(out.stdout.strip().splitlines()[-1])


def test_an_edited_law_reaches_the_cached_kernel_that_calls_it(tmp_path):
    package = _copy_package(tmp_path)
    assert _probe(tmp_path) == 0.5                       # compiled and cached beside the copy
    assert list(package.rglob("strength.*.nbi"))
    thermal = package / "materials" / "thermal.py"
    text = thermal.read_text()
    edited = text.replace("t = (T - T_ref) / (T_melt - T_ref)", "t = 0.5 * (T - T_ref) / (T_melt - T_ref)")
    assert edited != text
    thermal.write_text(edited)
    # strength.py itself is unchanged, so Numba's own cache would load the old body (0.5); the stamp sees the
    # edit, clears the cache, and the kernel compiles against the new law: T* = 0.25, Y = 0.75 A
    assert _probe(tmp_path) == 0.75


def test_stamp_clears_only_when_the_sources_change(tmp_path):
    package = _copy_package(tmp_path)
    assert ensure_fresh(package) is True                 # no stamp yet
    assert (package / STAMP_NAME).read_text() == source_hash(package)
    cached = package / "sph" / "__pycache__" / "kernels.fake.nbi"
    cached.parent.mkdir(exist_ok=True)
    cached.write_bytes(b"x")
    assert ensure_fresh(package) is False and cached.exists()
    (package / "materials" / "thermal.py").write_text((package / "materials" / "thermal.py").read_text() + "\n")
    assert ensure_fresh(package) is True and not cached.exists()
