"""Faults: ``kill -9`` of a sweep's own process (the client that started its LocalCluster), then the same
sweep again. The sweep loses only the runs that were in flight: its workers die with it (nothing goes on
writing the catalog or a run folder), the runs the catalog recorded as finished are not run again, and
the run that was in flight resumes from its checkpoint, in a folder whose lock its dead worker no longer
holds. The runs are real direct impacts on a coarse lattice, run by a top-level runner of this module
(the workers import it: this folder is put on their ``PYTHONPATH``).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from hvisph.config import DirectConfig
from hvisph.io.catalog import FINISHED, RUNNING, Catalog

TESTS_DIR = str(Path(__file__).resolve().parent)
MARKER = "calls.log"
HUNG = "hung"
VELOCITIES = [3.0, 4.0, 5.0, 6.0]
#: the run that is in flight when the sweep is killed: its first attempt stops after its first checkpoint
IN_FLIGHT_KM_S = 4.0
CHECKPOINT_EVERY = 10


def sweep_configs() -> list[DirectConfig]:
    """Direct impacts on a coarse lattice (d/dx = 6, 0.6 us, about 45 steps): a second each."""
    base = DirectConfig().with_overrides(**{
        "projectile.shape": "sphere", "resolution_mm": 1.0, "t_end_us": 0.6, "crater_window_us": 0.5,
        "target_depth_mm": 8.0, "target_radius_mm": 8.0, "numerics.threads": 1,
        "numerics.checkpoint_every_steps": CHECKPOINT_EVERY, "output.figures": False})
    return [base.with_overrides(**{"projectile.velocity_km_s": v}) for v in VELOCITIES]


def marked_runner(config: DirectConfig) -> dict:
    """:func:`~hvisph.studies.runners.run_direct_config`, logging each call in the run folder. The first
    attempt at the in-flight run waits after its first checkpoint (marking the folder ``hung``) until the
    sweep is killed."""
    from hvisph.simulation import run_direct
    from hvisph.studies.runners import run_direct_config

    run_dir = Path(config.output.out_dir)
    run_dir.mkdir(parents=True, exist_ok=True)
    with open(run_dir / MARKER, "a", encoding="utf-8") as f:
        f.write("start\n")
    if config.projectile.velocity_km_s == IN_FLIGHT_KM_S and not (run_dir / HUNG).exists():
        def wait_after_first_checkpoint(run) -> None:
            if run.solver.step_count >= CHECKPOINT_EVERY and run.folder.has_checkpoint():
                (run_dir / HUNG).touch()
                time.sleep(600)

        return run_direct(config, progress=wait_after_first_checkpoint)
    return run_direct_config(config)


SWEEP = """
import sys
import test_faults_sweep as t
from hvisph.studies.sweep import run_sweep
if __name__ == "__main__":
    run_sweep(t.sweep_configs(), t.marked_runner, sys.argv[1], n_workers=2, progress=False)
"""


def start_sweep(catalog: Path, log: Path) -> subprocess.Popen:
    env = {**os.environ, "NUMBA_NUM_THREADS": "1",
           "PYTHONPATH": os.pathsep.join(p for p in (TESTS_DIR, os.environ.get("PYTHONPATH")) if p)}
    with open(log, "a") as out:
        return subprocess.Popen([sys.executable, "-c", SWEEP, str(catalog)], env=env, stdout=out,
                                stderr=subprocess.STDOUT, start_new_session=True)


def session_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return False
    return True


def as_json(results) -> str:
    """Results as JSON text, to compare them NaN included."""
    return json.dumps(results, sort_keys=True)


def snapshot(catalog: Path) -> dict:
    return {r.config_hash: (r.status, r.finished, as_json(r.results)) for r in Catalog(catalog).records()}


def starts(record) -> int:
    path = Path(record.run_dir) / MARKER
    return path.read_text().split().count("start") if path.exists() else 0


def test_killed_sweep_loses_only_the_runs_in_flight(tmp_path):
    catalog, log = tmp_path / "catalog.sqlite", tmp_path / "sweep.log"
    proc = start_sweep(catalog, log)
    pgid = proc.pid
    try:
        deadline = time.monotonic() + 120.0
        while True:
            assert proc.poll() is None, log.read_text()
            assert time.monotonic() < deadline, "the sweep did not get far enough in time\n" + log.read_text()
            records = Catalog(catalog).records() if catalog.exists() else []
            hung = [r for r in records if r.run_dir and (Path(r.run_dir) / HUNG).exists()]
            if hung and sum(r.status == FINISHED for r in records) >= 2:
                break
            time.sleep(0.05)
        proc.send_signal(signal.SIGKILL)  # the sweep's own process only: its workers are left to notice
        proc.wait(10)
        deadline = time.monotonic() + 15.0
        while session_alive(pgid):  # the workers exit once their parent is gone
            assert time.monotonic() < deadline, "worker processes outlived the killed sweep"
            time.sleep(0.1)
    finally:
        if session_alive(pgid):
            os.killpg(pgid, signal.SIGKILL)
        proc.wait(10)

    before = snapshot(catalog)
    time.sleep(0.5)
    assert snapshot(catalog) == before  # nothing goes on writing after the kill
    records = {r.config_hash: r for r in Catalog(catalog).records()}
    done = {h for h, r in records.items() if r.status == FINISHED}
    in_flight = hung[0].config_hash
    assert records[in_flight].status == RUNNING and len(done) >= 2
    calls_before = {h: starts(r) for h, r in records.items()}

    rerun = start_sweep(catalog, log)
    try:
        assert rerun.wait(120) == 0, log.read_text()
    finally:
        if session_alive(rerun.pid):
            os.killpg(rerun.pid, signal.SIGKILL)

    after = {r.config_hash: r for r in Catalog(catalog).records()}
    assert len(after) == len(VELOCITIES) and all(r.status == FINISHED for r in after.values()), \
        {h: (r.status, r.error) for h, r in after.items()}
    for h, r in after.items():
        if h in done:  # recorded before the kill: neither run again nor rewritten
            assert starts(r) == calls_before[h] and r.finished == records[h].finished
            assert as_json(r.results) == as_json(records[h].results)
        else:          # in flight or not started: run once more
            assert starts(r) == calls_before[h] + 1
    resumed = after[in_flight].results
    assert resumed["resumed"] is True and resumed["status"] == "finished"
    assert as_json(resumed) == as_json(json.loads((Path(after[in_flight].run_dir) / "summary.json").read_text()))
