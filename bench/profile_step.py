"""Time per phase of one SPH step (wall and CPU), for the throughput set-up of bench/throughput.py.

Every Numba kernel and every stepping method the solver module uses is wrapped with a timer, so the
table shows where a step goes (nested phases are included in their callers: ``evaluate_rates`` holds
the pair pass and ``finish_rates``; ``PairPass`` holds the cell sort, the gather and the pair loop).
CPU time is summed over threads; with other processes on the machine it is the steadier number.

    python bench/profile_step.py [--geometry rz] [--particles 100000] [--steps 10] [--threads 1]
"""

from __future__ import annotations

import argparse
import collections
import inspect
import time

import numba
from throughput import impact_state  # sets OMP_WAIT_POLICY=PASSIVE unless set (see there)

import hvisph.sph.neighbors as neighbors
import hvisph.sph.pairs as pairs
import hvisph.sph.solver as solver
from hvisph.materials.library import pack_table

TIMES: dict[str, list[float]] = collections.defaultdict(lambda: [0.0, 0.0])


def _timed(fn, name):
    def run(*args, **kwargs):
        w, c = time.perf_counter(), time.process_time()
        out = fn(*args, **kwargs)
        TIMES[name][0] += time.perf_counter() - w
        TIMES[name][1] += time.process_time() - c
        return out
    return run


def instrument() -> None:
    """Wrap the solver's kernels and methods with timers."""
    for module, names in ((solver, ("update_thermodynamics", "plastic_return", "finish_rates",
                                    "reorder_permutation")),
                          (pairs, ("gather_sources", "pair_sums_sorted")),
                          (neighbors, ("_image_keys", "_counting_sort", "_sparse_sort"))):
        for name in names:
            if hasattr(module, name):
                setattr(module, name, _timed(getattr(module, name), name))
    for cls, names in ((solver.SPHSolver, ("step", "evaluate_rates", "_kick", "_sources",
                                           "_pair_pass", "update_budget", "check_guards", "_take")),
                       (getattr(pairs, "PairPass", None), ("__call__",)),
                       (getattr(neighbors, "CellGrid", None), ("build",))):
        for name in names:
            if cls is not None and hasattr(cls, name):
                wrapped = _timed(getattr(cls, name), f"{cls.__name__}.{name}")
                static = isinstance(inspect.getattr_static(cls, name), staticmethod)
                setattr(cls, name, staticmethod(wrapped) if static else wrapped)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--geometry", default="rz", choices=["rz", "3d"])
    ap.add_argument("--particles", type=int, default=100_000)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    numba.set_num_threads(args.threads)
    particles, planes = impact_state(args.geometry, args.particles)
    instrument()
    sph = solver.SPHSolver(particles, args.geometry, pack_table(["al6061-t6"]), solver.SPHNumerics(),
                           symmetry_planes=planes)
    sph.step()                                         # compile + first evaluation
    TIMES.clear()
    for _ in range(args.steps):
        sph.step()
    wall, cpu = TIMES["SPHSolver.step"]
    print(f"{args.geometry} threads={args.threads} n={particles.n}: {1e3 * wall / args.steps:.1f} ms/step wall "
          f"({particles.n * args.steps / wall / 1e6:.3f} M particle-steps/s), {1e3 * cpu / args.steps:.1f} ms CPU")
    print(f"  {'phase':32s} {'wall ms':>8s} {'cpu ms':>8s}")
    for name, (w, c) in sorted(TIMES.items(), key=lambda kv: -kv[1][0]):
        print(f"  {name:32s} {1e3 * w / args.steps:8.2f} {1e3 * c / args.steps:8.2f}")


if __name__ == "__main__":
    main()
