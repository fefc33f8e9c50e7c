"""Faults: two commands writing one run folder. The run folder's lock (``run.lock``, an flock) refuses the
second one before it builds or writes anything, naming the folder and the holder's pid; a holder killed with
SIGKILL leaves no stale lock, so the folder can be run (or resumed) at once."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys

import pytest
from typer.testing import CliRunner

import hvisph.scenarios.direct
from fault_setups import coarse_direct_toml
from hvisph.cli import app
from hvisph.io.runfolder import RunFolder

COARSE_DIRECT = coarse_direct_toml(0.6)

#: a process that takes the run folder's lock (as a run command does), says so and waits to be killed
HOLDER = """
import sys, time
from hvisph.io.runfolder import RunFolder
folder = RunFolder(sys.argv[1])
folder.write_summary({"status": "finished", "crater_depth_mm": 1.25})
folder.history_csv.write_text("time_s,step\\n0.0,0\\n")
print("locked", flush=True)
time.sleep(120)
"""


@pytest.fixture
def holder(tmp_path):
    """A subprocess holding the lock of ``tmp_path / "run"``, which it filled with a finished run's summary
    and a history; killed (SIGKILL) at the end if the test did not kill it."""
    run_dir = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-c", HOLDER, str(run_dir)], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "locked", "the lock holder did not start"
        yield proc, run_dir
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait(10)
        proc.stdout.close()


def run_direct_cli(tmp_path, run_dir, *extra):
    config = tmp_path / "coarse.toml"
    config.write_text(COARSE_DIRECT)
    return CliRunner().invoke(app, ["direct", "--config", str(config), "--out", str(run_dir), "--json", *extra])


def test_second_command_is_refused_at_once_and_runs_once_the_holder_is_killed(tmp_path, holder, monkeypatch):
    """While another process holds the folder, ``hvisph direct --overwrite`` into it exits with code 1 before
    any model is built, naming the folder and the holder's pid, and neither deletes nor writes a file.
    After the holder is killed with SIGKILL (no chance to clean up) the same command runs."""
    proc, run_dir = holder
    before = {p.name: p.read_bytes() for p in run_dir.iterdir() if p.is_file()}

    build = hvisph.scenarios.direct.build_direct

    def no_model(cfg):
        raise AssertionError("a model was built for a refused run")

    monkeypatch.setattr(hvisph.scenarios.direct, "build_direct", no_model)
    res = run_direct_cli(tmp_path, run_dir, "--overwrite")
    monkeypatch.setattr(hvisph.scenarios.direct, "build_direct", build)

    assert res.exit_code == 1 and isinstance(res.exception, SystemExit), res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.output, res.output
    assert str(run_dir) in lines[0] and f"pid {proc.pid}" in lines[0] and "in use" in lines[0], lines[0]
    # --overwrite deleted nothing, and nothing was written: the holder's files are as it left them
    assert {p.name: p.read_bytes() for p in run_dir.iterdir() if p.is_file()} == before

    proc.send_signal(signal.SIGKILL)
    proc.wait(10)
    res = run_direct_cli(tmp_path, run_dir, "--overwrite")
    assert res.exit_code == 0, res.output
    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary["status"] == "finished" and summary["steps"] > 0


#: a second process trying to open the run folder; prints the lock's refusal (message and holder), or a null
#: message when it got the lock (a finished run in the folder is refused after the lock is taken)
OPENER = """
import json, sys
from hvisph.io.runfolder import RunFolder, RunFolderExistsError, RunFolderLockedError
try:
    RunFolder(sys.argv[1])
except RunFolderLockedError as exc:
    print(json.dumps({"message": str(exc), "holder": exc.holder}))
except RunFolderExistsError:
    print(json.dumps({"message": None}))
else:
    print(json.dumps({"message": None}))
"""


def other_process_opens(run_dir) -> dict:
    out = subprocess.run([sys.executable, "-c", OPENER, str(run_dir)], capture_output=True, text=True, timeout=60,
                         check=True)
    return json.loads(out.stdout)


def test_lock_is_per_process_and_released_when_the_run_ends(tmp_path):
    """In the process holding the lock the folder opens again (a resume inside one process shares the
    lock); another process is refused until the last RunFolder of the folder here is released, and a run
    releases its folder when it ends (a sweep worker goes on to other runs)."""
    run_dir = tmp_path / "run"
    first = RunFolder(run_dir)
    second = RunFolder(run_dir)  # same process: shares the lock
    refused = other_process_opens(run_dir)
    assert refused["holder"]["pid"] == os.getpid() and str(run_dir) in refused["message"]
    first.release()
    first.release()  # idempotent: releasing twice does not give up the share of ``second``
    assert other_process_opens(run_dir)["message"] is not None
    second.release()
    assert other_process_opens(run_dir)["message"] is None

    from hvisph.config import DirectConfig
    from hvisph.simulation import run_direct

    config = tmp_path / "coarse.toml"
    config.write_text(COARSE_DIRECT)
    cfg = DirectConfig.from_toml(config).with_overrides(**{"output.out_dir": str(tmp_path / "done")})
    assert run_direct(cfg)["status"] == "finished"
    assert other_process_opens(tmp_path / "done")["message"] is None
