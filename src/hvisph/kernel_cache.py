"""Numba's on-disk kernel cache, kept fresh: keyed on every source file of the package.

Numba's ``cache=True`` keys a compiled function on its own source file's timestamp and size only. A kernel
that calls an ``@njit`` function of another module (the pair loop calling a material law) keeps the compiled
body of the callee it was built with: after that module is edited the cache would run the old law
(Numba documentation, "Cache invalidation": changes in other files are not detected).

:func:`ensure_fresh`, run when :mod:`hvisph` is imported, hashes the contents of every ``*.py`` file of the
package (SHA-256 over sorted relative paths and bytes, a few ms) and compares the hash with the stamp the last
import left in the package folder. When they differ it deletes the package's cached kernels
(``__pycache__/*.nbi`` and ``*.nbc``), so that every kernel compiles again from the current sources, and
writes the new stamp. The check holds an exclusive lock on the stamp file, so that processes starting
together (the workers of a sweep) clear once and never delete what another has just compiled under the
new stamp. A package folder that cannot be written (a read-only install) is left alone: Numba then caches
elsewhere or not at all, and nothing stale is read from here.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

#: the stamp file, in the package folder: the source hash of the kernels cached beside the sources
STAMP_NAME = ".kernel-cache-stamp"
#: the files Numba's cache writes beside each module (index and data)
CACHE_PATTERNS = ("*.nbi", "*.nbc")


def source_hash(package: Path) -> str:
    """SHA-256 (hex) of the package's Python sources: each file's relative path and bytes, in sorted order."""
    digest = hashlib.sha256()
    for path in sorted(package.rglob("*.py")):
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()


def clear(package: Path) -> int:
    """Delete the cached kernels of ``package``; returns how many files were removed."""
    removed = 0
    for cache_dir in package.rglob("__pycache__"):
        for pattern in CACHE_PATTERNS:
            for path in cache_dir.glob(pattern):
                try:
                    path.unlink()
                    removed += 1
                except FileNotFoundError:
                    pass
    return removed


def is_cold(package: Path | None = None) -> bool:
    """Whether the package folder can be written and holds no cached kernel index (a fresh clone, or
    the sources just changed): the next run compiles every kernel it calls."""
    package = Path(__file__).resolve().parent if package is None else package
    if not os.access(package, os.W_OK):
        return False
    return not any(any(cache_dir.glob("*.nbi")) for cache_dir in package.rglob("__pycache__"))


def ensure_fresh(package: Path | None = None) -> bool:
    """Clear the cached kernels when the package's sources changed since the stamp was written; returns
    whether it cleared. Does nothing where the package folder cannot be written."""
    package = Path(__file__).resolve().parent if package is None else package
    stamp = package / STAMP_NAME
    try:
        fd = os.open(stamp, os.O_RDWR | os.O_CREAT, 0o644)
    except OSError:
        return False
    try:
        _lock(fd)
        current = source_hash(package)
        previous = os.read(fd, 128).decode("ascii", "replace").strip()
        if previous == current:
            return False
        clear(package)
        os.lseek(fd, 0, os.SEEK_SET)
        os.ftruncate(fd, 0)
        os.write(fd, current.encode("ascii"))
        return True
    finally:
        os.close(fd)   # closing releases the lock


def _lock(fd: int) -> None:
    """Exclusive lock on ``fd`` (POSIX ``flock``; where there is none, no lock: a rare double clear only
    costs a recompile)."""
    try:
        import fcntl
    except ImportError:
        return
    fcntl.flock(fd, fcntl.LOCK_EX)
