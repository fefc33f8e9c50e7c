"""A cold kernel cache compiled on two cores: a helper process compiles the run's kernels from the far end.

Numba compiles a kernel in the process that first calls it, one kernel at a time under its global compiler
lock, so a fresh clone's first run compiles its 60-odd kernels on one core while the other idles
(docs/benchmarks.md, "The first run's compile time"). A compiled kernel is saved to the on-disk cache
(``cache=True``), and a process that needs a signature looks in that cache before it compiles
(``Dispatcher.compile``), so a second process can compile ahead for the first.

The shipped manifest (:data:`MANIFEST`) lists the kernels of the README run (``hvisph spc --resolution-mm
0.5``) with their type signatures, in the order their compilations finished (callees before callers),
recorded by ``python bench/compile_times.py --record``. When a run command starts on a cold cache
(:func:`hvisph.kernel_cache.is_cold`), :func:`start_if_cold` starts ``python -m hvisph.kernel_warmup``,
which compiles the manifest in reverse order, the kernels the run needs last first, while the run compiles
from the front; the two meet near the middle, and from there the run loads what the helper saved. The
helper runs at a lower priority, stops when the run that started it has ended, and skips any entry it
cannot resolve or compile (a manifest older than the sources costs only the helper's time: the run still
compiles what it needs itself). A manifest that cannot be read (another Numba's pickles) starts nothing.
"""

from __future__ import annotations

import argparse
import importlib
import os
import pickle
import subprocess
import sys
from pathlib import Path
from types import ModuleType

from hvisph import kernel_cache

#: the README run's kernels and signatures (see the module docstring)
MANIFEST = Path(__file__).resolve().parent / "data" / "kernel_signatures.pkl"
#: the helper's scheduling priority increment (POSIX nice): the run's own compilations and steps come first
HELPER_NICE = 10


def _dispatcher_type():
    from numba.core.registry import CPUDispatcher
    return CPUDispatcher


def dispatcher_key(dispatcher) -> tuple:
    """A dispatcher's name across processes: its function's module and qualified name, and the closure
    cells that are not kernels themselves (a module by its name), which tell apart the kernels a factory
    builds per dimension or element type."""
    fn = dispatcher.py_func
    cells = []
    for cell in fn.__closure__ or ():
        value = cell.cell_contents
        if isinstance(value, _dispatcher_type()):
            continue
        cells.append(value.__name__ if isinstance(value, ModuleType) else repr(value))
    return fn.__module__, fn.__qualname__, tuple(cells)


def module_dispatchers(module: ModuleType) -> dict:
    """The kernels a module holds: its attributes that are dispatchers, and those inside its dicts, tuples
    and lists (two levels: the per-dimension tables of kernel pairs), by :func:`dispatcher_key`."""
    found: dict = {}
    dispatcher = _dispatcher_type()

    def visit(value, depth):
        if isinstance(value, dispatcher):
            found[dispatcher_key(value)] = value
        elif depth < 2 and isinstance(value, (dict, tuple, list)):
            for item in value.values() if isinstance(value, dict) else value:
                visit(item, depth + 1)

    for value in list(vars(module).values()):
        visit(value, 0)
    return found


def package_modules() -> list[ModuleType]:
    """Every module of the package, imported."""
    import pkgutil

    import hvisph
    return [importlib.import_module(info.name) for info in pkgutil.walk_packages(hvisph.__path__, "hvisph.")]


def record(run) -> list[tuple]:
    """Call ``run()`` and return its compilations as (holding module, key, signature) in the order they
    finished; a kernel that no package module holds (a test's own) is left out."""
    from numba.core import event

    finished: list = []

    class Listener(event.Listener):
        def on_start(self, ev):
            pass

        def on_end(self, ev):
            finished.append((ev.data["dispatcher"], ev.data["args"]))

    listener = Listener()
    event.register("numba:compile", listener)
    try:
        run()
    finally:
        event.unregister("numba:compile", listener)
    holders = {}
    for module in package_modules():
        for key, dispatcher in module_dispatchers(module).items():
            holders.setdefault(id(dispatcher), (module.__name__, key))
    entries, seen = [], set()
    for dispatcher, signature in finished:
        held = holders.get(id(dispatcher))
        if held is None or (held, signature) in seen:
            continue
        seen.add((held, signature))
        entries.append((held[0], held[1], signature))
    return entries


def save(entries: list[tuple], path: Path = MANIFEST) -> None:
    """Write the manifest (pickled, with the Numba version that recorded it)."""
    import numba

    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(pickle.dumps({"numba": numba.__version__, "entries": entries}))


def load(path: Path = MANIFEST) -> list[tuple] | None:
    """The manifest's entries, or None when it is missing or cannot be read by this Numba."""
    try:
        return pickle.loads(path.read_bytes())["entries"]
    except Exception:  # noqa: BLE001 - any unreadable manifest means: no helper
        return None


def compile_entries(entries: list[tuple], parent_pid: int | None = None) -> int:
    """Compile ``entries`` in reverse order into the on-disk cache; stop when ``parent_pid`` is no longer
    this process's parent. Returns how many compiled (or were already cached)."""
    tables: dict = {}
    done = 0
    for module_name, key, signature in reversed(entries):
        if parent_pid is not None and os.getppid() != parent_pid:
            break
        if module_name not in tables:
            try:
                tables[module_name] = module_dispatchers(importlib.import_module(module_name))
            except Exception:  # noqa: BLE001 - a module gone from the sources: skip its entries
                tables[module_name] = {}
        dispatcher = tables[module_name].get(key)
        if dispatcher is None:
            continue
        try:
            dispatcher.compile(signature)
            done += 1
        except Exception:  # noqa: BLE001 - a stale signature: the run compiles its own
            continue
    return done


def start_if_cold(package: Path | None = None, manifest: Path = MANIFEST) -> subprocess.Popen | None:
    """Start the helper when the package's kernel cache is cold and the manifest is readable; returns the
    helper's process, or None when none was started. Set ``HVISPH_NO_WARMUP=1`` to never start one."""
    if os.environ.get("HVISPH_NO_WARMUP") or not kernel_cache.is_cold(package) or load(manifest) is None:
        return None
    command = [sys.executable, "-m", "hvisph.kernel_warmup", "--parent", str(os.getpid()),
               "--manifest", str(manifest)]
    return subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--parent", type=int, default=None, help="stop when this process has ended")
    parser.add_argument("--manifest", type=Path, default=MANIFEST)
    args = parser.parse_args(argv)
    if hasattr(os, "nice"):
        os.nice(HELPER_NICE)
    entries = load(args.manifest)
    if entries:
        compile_entries(entries, args.parent)


if __name__ == "__main__":
    main()
