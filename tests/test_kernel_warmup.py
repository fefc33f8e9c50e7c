"""The compile helper of a cold cache (hvisph.kernel_warmup): its manifest names kernels that exist with the
argument lists they have now, it compiles a manifest into the on-disk cache from the far end, skips what
it cannot resolve, stops when its parent has gone, and starts only on a cold, writable cache."""

from __future__ import annotations

import importlib
import inspect
import os
import sys
import textwrap
from pathlib import Path

from numba.core import types

from hvisph import kernel_cache, kernel_warmup
from hvisph.sph import pairs

KERNEL_SOURCE = textwrap.dedent('''
    from numba import njit

    @njit(cache=True)
    def twice(x):
        return 2.0 * x

    def _factory(k):
        @njit(cache=True)
        def scaled(x):
            return k * x
        return scaled

    TABLE = {k: (_factory(k),) for k in (2, 3)}
''')


def _kernel_module(tmp_path: Path, name: str):
    (tmp_path / f"{name}.py").write_text(KERNEL_SOURCE)
    sys.path.insert(0, str(tmp_path))
    try:
        return importlib.import_module(name)
    finally:
        sys.path.remove(str(tmp_path))


def test_keys_tell_factory_kernels_apart_and_carry_no_path():
    table = kernel_warmup.module_dispatchers(pairs)
    gathers = [key for key in table if key[1] == "_compiled_for.<locals>.gather"]
    assert sorted(key[2] for key in gathers) == [("2",), ("3",)]
    assert not any(os.sep in cell for key in table for cell in key[2])


def test_the_shipped_manifest_names_kernels_as_they_are_now():
    """A kernel renamed or moved, or an argument added, makes the manifest stale: rerun
    ``python bench/compile_times.py --record``."""
    entries = kernel_warmup.load()
    assert entries, "the manifest is missing or unreadable by this Numba"
    stale = []
    tables: dict = {}
    for module_name, key, signature in entries:
        if module_name not in tables:
            tables[module_name] = kernel_warmup.module_dispatchers(importlib.import_module(module_name))
        dispatcher = tables[module_name].get(key)
        if dispatcher is None:
            stale.append(f"{key}: no such kernel in {module_name}")
            continue
        parameters = inspect.signature(dispatcher.py_func).parameters
        if len(parameters) != len(signature):
            stale.append(f"{key}: {len(signature)} arguments recorded, {len(parameters)} now")
        for arg in signature:
            if isinstance(arg, types.BaseNamedTuple) and len(arg.types) != len(arg.instance_class._fields):
                stale.append(f"{key}: bundle {arg.instance_class.__name__} has other fields now")
    assert not stale, "\n".join(stale)


def test_entries_compile_into_the_cache_from_the_far_end_and_stale_ones_are_skipped(tmp_path):
    module = _kernel_module(tmp_path, "warmup_probe_a")
    name = module.__name__
    double = (types.float64,)
    entries = [
        (name, kernel_warmup.dispatcher_key(module.twice), double),
        (name, kernel_warmup.dispatcher_key(module.TABLE[3][0]), double),
        (name, ("gone", "gone", ()), double),                                  # renamed since recorded
        (name, kernel_warmup.dispatcher_key(module.twice), (types.float64, types.float64)),   # wrong arity
        ("no_such_module_anywhere", ("x", "x", ()), double),
    ]
    assert kernel_warmup.compile_entries(entries) == 2
    assert module.twice.signatures == [double]
    assert module.TABLE[3][0].signatures == [double] and module.TABLE[2][0].signatures == []
    assert list((tmp_path / "__pycache__").glob("warmup_probe_a.twice-*.nbi"))


def test_the_helper_stops_when_its_parent_has_gone(tmp_path):
    module = _kernel_module(tmp_path, "warmup_probe_b")
    entries = [(module.__name__, kernel_warmup.dispatcher_key(module.twice), (types.float64,))]
    assert kernel_warmup.compile_entries(entries, parent_pid=os.getppid() + 1) == 0
    assert module.twice.signatures == []


def test_it_starts_only_on_a_cold_writable_cache_with_a_readable_manifest(tmp_path, monkeypatch):
    package = tmp_path / "package"
    (package / "__pycache__").mkdir(parents=True)
    unreadable = tmp_path / "manifest.pkl"
    unreadable.write_bytes(b"not a pickle")
    assert kernel_cache.is_cold(package)
    assert kernel_warmup.start_if_cold(package, manifest=unreadable) is None
    monkeypatch.setenv("HVISPH_NO_WARMUP", "1")
    assert kernel_warmup.start_if_cold(package) is None
    monkeypatch.delenv("HVISPH_NO_WARMUP")
    (package / "__pycache__" / "kernel.py311.nbi").write_bytes(b"")
    assert not kernel_cache.is_cold(package)
    assert kernel_warmup.start_if_cold(package) is None


def test_a_started_helper_compiles_the_manifest_into_the_cache(tmp_path, monkeypatch):
    module = _kernel_module(tmp_path, "warmup_probe_c")
    manifest = tmp_path / "manifest.pkl"
    kernel_warmup.save([(module.__name__, kernel_warmup.dispatcher_key(module.twice), (types.float64,))], manifest)
    package = tmp_path / "package"
    package.mkdir()
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(tmp_path), *sys.path]))
    helper = kernel_warmup.start_if_cold(package, manifest=manifest)
    assert helper is not None and helper.wait(timeout=120) == 0
    assert list((tmp_path / "__pycache__").glob("warmup_probe_c.twice-*.nbi"))
