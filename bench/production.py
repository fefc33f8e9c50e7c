"""Production-size runs as users make them, with where a step goes, beside the asymptotic rate of the build.

Cases (``--cases``, default all):

* ``readme``: the README's first command, ``hvisph spc --resolution-mm 0.5`` (SPC defaults, r-z);
* ``spc025``: the SPC model at the converged 0.25 mm, 6 mm sphere (r-z);
* ``whipple``: one 3.18 mm Whipple shot (2024-T4 sphere at 7.0 km/s, 0.84 mm 6061-T6 bumper, 50.8 mm
  standoff, 2.8 mm wall, 0.14 mm; the shot of docs/validation.md "Experiment");
* ``spc3d``: a 3D half-model SPC run at 0.5 mm (6 mm sphere at 45 deg obliquity);
* ``shot48``: a scoreboard shot at the spacing that resolves the debris cloud's centre, 48 particles
  across the projectile (AFML shot 2174, ``examples/shots/afml-2174-core12-rz.toml`` at 0.0658 mm), up to
  14 us: the debris has landed and loads the wall (not in the default set: about 3 minutes).

Each case runs in this process through :mod:`hvisph.simulation` (its run folder in a temporary directory,
figures off) after one short warm-up run of the same kind (so compiling is not timed), with the solver's
kernels and the run driver's methods wrapped in timers. Phases (wall seconds, nested time counted once,
in the innermost phase named):

    pair loop        the pair sums (pairs.pair_sums_sorted) and the source gather
    neighbour grid   cell keys and sort (CellGrid.build)
    finish/update    finish_rates, kicks, EOS and plastic return
    FE far field     the far field's kicks, element update, accelerations, joint sources and forces
    blocker          the rigid blocker
    monitors         crater / rear-wall / debris measurements at output times
    output           snapshots, history rows, checkpoints
    glue             the rest of the step (Python between the kernels)

Then the asymptotic rate of the same build: bench/throughput.py's 100k-particle r-z (and, for the 3D
case, 3D) impact at the same thread count.

    python bench/production.py [--cases readme whipple] [--threads 2] [--t-end-us T] [--set KEY=VALUE] [--json]

``--t-end-us`` ends every case at T (a shorter look at the same runs); ``--set`` overrides one config value of
every case, as on ``hvisph spc`` (e.g. ``--set numerics.fe_subcycle_levels=0``, the far field stepped whole).
``--profile N`` runs the timed run under cProfile and prints (to stderr) the N calls of hvisph with the
largest cumulative time, the far field's package calls among them (the profiler's overhead makes that
run's wall time no benchmark figure).
"""

from __future__ import annotations

import argparse
import collections
import cProfile
import json
import os
import platform
import pstats
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from throughput import measure  # sets OMP_WAIT_POLICY=PASSIVE unless set (see there)

import numba  # noqa: E402

import hvisph.coupling as coupling  # noqa: E402
import hvisph.rigid as rigid  # noqa: E402
import hvisph.simulation as simulation  # noqa: E402
import hvisph.sph.neighbors as neighbors  # noqa: E402
import hvisph.sph.pairs as pairs  # noqa: E402
import hvisph.sph.solver as solver  # noqa: E402
from hvisph.cli.progress import settings  # noqa: E402
from hvisph.config import SPCConfig, WhippleConfig  # noqa: E402

#: (phase, owner, attribute) of every timed callable; module functions are replaced where the solver
#: module looks them up
PHASES = (
    ("pair loop", pairs, "pair_sums_sorted"), ("pair loop", pairs, "gather_sources"),
    ("neighbour grid", neighbors.CellGrid, "build"),
    ("finish/update", solver, "finish_rates"), ("finish/update", solver, "update_thermodynamics"),
    ("finish/update", solver, "_kick"),
    ("finish/update", solver, "reorder_permutation"),
    ("FE far field", coupling.FarField, "kick"), ("FE far field", coupling.FarField, "drift"),
    ("FE far field", coupling.FarField, "evaluate"), ("FE far field", coupling.FarField, "pair_sources"),
    ("FE far field", coupling.FarField, "take_pair_rates"),
    ("blocker", rigid.RigidBlocker, "constrain"),
    ("monitors", simulation.CraterRun, "measure_crater"), ("monitors", simulation.CraterRun, "_track_debris"),
    ("monitors", simulation.WhippleRun, "measure_wall"),
    ("output", simulation.CraterRun, "save"), ("output", simulation.CraterRun, "_history_row"),
    ("output", simulation.SnapshotWriter, "write"),
)
TIMES: dict[str, float] = collections.defaultdict(float)
_DEPTH = [0]


def _timed(fn, phase):
    def run(*args, **kwargs):
        if _DEPTH[0]:                     # nested inside another timed phase: counted there
            return fn(*args, **kwargs)
        _DEPTH[0] += 1
        start = time.perf_counter()
        try:
            return fn(*args, **kwargs)
        finally:
            TIMES[phase] += time.perf_counter() - start
            _DEPTH[0] -= 1
    return run


def instrument() -> None:
    """Wrap every callable of PHASES with its phase timer (once)."""
    for phase, owner, name in PHASES:
        setattr(owner, name, _timed(getattr(owner, name), phase))


def case_config(name: str, out_dir: Path, threads: int, overrides: dict | None = None):
    """The config of case ``name`` (module docstring), run folder ``out_dir``, with ``overrides``."""
    return _case_config(name, out_dir, threads).with_overrides(**(overrides or {}))


def _case_config(name: str, out_dir: Path, threads: int):
    common = {"output.out_dir": str(out_dir), "output.figures": False, "numerics.threads": threads}
    if name == "readme":
        return SPCConfig().with_overrides(**common, resolution_mm=0.5)
    if name == "spc025":
        return SPCConfig().with_overrides(**common, resolution_mm=0.25, **{"projectile.shape": "sphere"})
    if name == "whipple":
        return WhippleConfig.from_dict({
            "resolution_mm": 0.14, "standoff_mm": 50.8,
            "projectile": {"shape": "sphere", "d_mm": 3.18, "velocity_km_s": 7.0, "material": "al2024-t4"},
            "bumper": {"thickness_mm": 0.84}, "rear_wall": {"thickness_mm": 2.8},
            "numerics": {"threads": threads}, "output": {"out_dir": str(out_dir), "figures": False}})
    if name == "shot48":
        path = Path(__file__).parents[1] / "examples" / "shots" / "afml-2174-core12-rz.toml"
        return WhippleConfig.from_toml(path).with_overrides(**common, resolution_mm=0.0658, t_end_us=14.0)
    if name == "spc3d":
        return SPCConfig().with_overrides(**common, resolution_mm=0.5, **{"projectile.shape": "sphere",
                                                                        "projectile.obliquity_deg": 45.0})
    raise SystemExit(f"unknown case {name!r}")


def run_case(name: str, threads: int, workdir: Path, t_end_us: float | None = None,
             overrides: dict | None = None, profile: int = 0) -> dict:
    cfg = case_config(name, workdir / f"{name}-warm", threads, overrides)
    run = simulation.run_whipple if isinstance(cfg, WhippleConfig) else simulation.run_spc
    run(cfg.with_overrides(t_end_us=0.5, crater_window_us=0.2) if not isinstance(cfg, WhippleConfig)
        else cfg.with_overrides(t_end_us=0.5))                       # compile everything once
    TIMES.clear()
    cfg = case_config(name, workdir / name, threads, overrides)
    if t_end_us is not None:
        cfg = cfg.with_overrides(t_end_us=t_end_us)
    load = os.getloadavg()[0]
    profiler = cProfile.Profile() if profile else None
    start = time.perf_counter()
    if profiler:
        profiler.enable()
    summary = run(cfg)
    wall = time.perf_counter() - start
    if profiler:
        profiler.disable()
        print(f"--- {name}: the {profile} hvisph calls with the largest cumulative time", file=sys.stderr)
        pstats.Stats(profiler, stream=sys.stderr).sort_stats("cumulative").print_stats("hvisph", profile)
    phases = dict(TIMES)
    phases["glue"] = wall - sum(phases.values())
    return {"case": name, "threads": threads, "n_particles": summary["n_particles"], "steps": summary["steps"],
            "wall_s": wall, "particle_steps_per_s": summary["n_particles"] * summary["steps"] / wall,
            "ms_per_step": 1e3 * wall / summary["steps"], "load_1min": load,
            "crater_depth_mm": summary.get("crater_depth_mm"), "energy_error": summary.get("energy_error"),
            "phases_s": {k: round(v, 3) for k, v in sorted(phases.items(), key=lambda kv: -kv[1])}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", nargs="+", default=["readme", "spc025", "whipple", "spc3d"])
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--asymptotic-particles", type=int, default=100_000)
    ap.add_argument("--t-end-us", type=float, default=None, help="end every case at this time")
    ap.add_argument("--set", dest="overrides", action="append", metavar="KEY=VALUE",
                    help="one config value of every case (repeatable), as on hvisph spc")
    ap.add_argument("--profile", type=int, default=0, metavar="N",
                    help="profile the timed runs: their N hvisph calls of largest cumulative time (stderr)")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args()
    overrides = settings(args.overrides)
    numba.set_num_threads(args.threads)
    instrument()
    with tempfile.TemporaryDirectory(prefix="hvisph-production-") as tmp:
        rows = [run_case(name, args.threads, Path(tmp), args.t_end_us, overrides, args.profile)
                for name in args.cases]
    geometries = ["rz"] + (["3d"] if "spc3d" in args.cases else [])
    asymptotic = {g: measure(g, args.asymptotic_particles, 20, args.threads)["particle_steps_per_s"]
                  for g in geometries}
    for r in rows:
        r["asymptotic_particle_steps_per_s"] = asymptotic["3d" if r["case"] == "spc3d" else "rz"]
        r["fraction_of_asymptotic"] = r["particle_steps_per_s"] / r["asymptotic_particle_steps_per_s"]
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=Path(__file__).parent).stdout.strip()
    if args.json:
        print(json.dumps({"machine": platform.processor() or platform.machine(), "commit": commit, "results": rows}))
        return
    for r in rows:
        print(f"{r['case']:8s} threads={r['threads']} n={r['n_particles']:6d} steps={r['steps']:6d} "
              f"wall={r['wall_s']:7.1f} s  {r['particle_steps_per_s'] / 1e6:.3f} M particle-steps/s "
              f"({r['fraction_of_asymptotic']:.0%} of {r['asymptotic_particle_steps_per_s'] / 1e6:.2f} M), "
              f"{r['ms_per_step']:.2f} ms/step (load {r['load_1min']:.1f}), energy error {r['energy_error']:.1e}"
              + (f", crater {r['crater_depth_mm']:.2f} mm" if r["crater_depth_mm"] is not None else ""))
        print("          " + ", ".join(f"{k} {v:.1f} s" for k, v in r["phases_s"].items()))


if __name__ == "__main__":
    main()
