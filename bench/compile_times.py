"""Where the first run's compile time goes: the README command with every Numba compilation timed.

Numba compiles a kernel on its first call and caches it beside its source (``__pycache__/*.nbi|nbc``);
a fresh clone has no cache, so its first run compiles every kernel the run calls. This script runs the
README's first command (``hvisph spc --resolution-mm 0.5``) in-process with a listener on Numba's
``numba:compile`` events and prints the run's wall time and the compile time of each kernel (a kernel
that calls another inlined or jitted one counts it again, so the column sums to more than the total).
Run it on a cold cache, which it makes by compiling into a temporary copy of ``src/``:

    python bench/compile_times.py [--top 25]            (the run compiles alone: no helper)
    python bench/compile_times.py --warmup              (as a user's first run: with the compile helper)
    python bench/compile_times.py --record              (writes the helper's manifest, src/hvisph/data/)

``--warmup`` times the first run as the console script makes it, with the helper of
:mod:`hvisph.kernel_warmup` compiling the manifest from its far end on the other core. ``--record``
rewrites that manifest from this run's compilations; rerun it when a kernel or its argument types change.
"""

from __future__ import annotations

import argparse
import collections
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def measure(top: int, record: bool) -> None:
    """The timed run (in a process whose hvisph is a cache-free copy of src/)."""
    from numba.core import event

    from hvisph import kernel_warmup

    class Recorder(event.Listener):
        def __init__(self):
            self.started: dict = {}
            self.seconds: collections.defaultdict = collections.defaultdict(float)

        @staticmethod
        def _key(ev):
            return id(ev.data["dispatcher"]), str(ev.data["args"])

        def on_start(self, ev):
            self.started[self._key(ev)] = time.perf_counter()

        def on_end(self, ev):
            fn = ev.data["dispatcher"].py_func
            self.seconds[f"{fn.__module__}.{fn.__qualname__}"] += time.perf_counter() - self.started.pop(self._key(ev))

    recorder = Recorder()
    event.register("numba:compile", recorder)
    start = time.perf_counter()
    from hvisph.cli import main

    def run():
        with tempfile.TemporaryDirectory() as out:
            sys.argv = ["hvisph", "spc", "--resolution-mm", "0.5", "--out", out, "--overwrite"]
            try:
                main()
            except SystemExit:
                pass

    if record:
        entries = kernel_warmup.record(run)
        kernel_warmup.save(entries, ROOT / "src" / "hvisph" / "data" / kernel_warmup.MANIFEST.name)
        print(f"manifest: {len(entries)} kernel signatures")
    else:
        run()
    print(f"wall {time.perf_counter() - start:.1f} s (import, build, compile and run)")
    for name, s in sorted(recorder.seconds.items(), key=lambda kv: -kv[1])[:top]:
        print(f"{s:7.2f} s  {name}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--top", type=int, default=25)
    ap.add_argument("--warmup", action="store_true", help="with the compile helper, as the console script")
    ap.add_argument("--record", action="store_true", help="rewrite the compile helper's manifest")
    ap.add_argument("--in-copy", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.in_copy:
        measure(args.top, args.record)
        return
    with tempfile.TemporaryDirectory(prefix="hvisph-compile-") as tmp:
        src = Path(tmp) / "src"
        shutil.copytree(ROOT / "src", src, ignore=shutil.ignore_patterns("__pycache__"))
        env = dict(os.environ, PYTHONPATH=str(src))
        if not args.warmup:
            env["HVISPH_NO_WARMUP"] = "1"
        command = [sys.executable, __file__, "--in-copy", "--top", str(args.top)] + ["--record"] * args.record
        subprocess.run(command, env=env, check=True)


if __name__ == "__main__":
    main()
