"""Faults: an output folder that cannot be written, and a disk that fills up in the middle of a run.

Either way the command exits with code 1 and one line on stderr that names the path and the cause (no
traceback), and what was written before is left as it was: the checkpoint a run had saved stays the one to
resume from, and the resumed run ends with the summary of a run that never failed.
"""

from __future__ import annotations

import errno
import json
import os
from contextlib import contextmanager
from pathlib import Path

import pytest
from typer.testing import CliRunner

import hvisph.io.checkpoint
from fault_setups import coarse_direct_toml
from hvisph.cli import app
from hvisph.io.runfolder import LOCK_FILE
from hvisph.io.snapshots import list_snapshots

COARSE_DIRECT = coarse_direct_toml(1.0, checkpoint_every_steps=10)

#: summary fields that measure the computer, not the run; ``resumed`` says which of the two runs resumed
NOT_COMPARED = ("wall_s", "particle_steps_per_s", "resumed")


def run_cli(tmp_path: Path, out: Path):
    config = tmp_path / "coarse.toml"
    config.write_text(COARSE_DIRECT)
    return CliRunner().invoke(app, ["direct", "--config", str(config), "--out", str(out), "--json"])


def assert_one_clear_line(res, *parts: str) -> str:
    """Exit code 1 through typer.Exit (not an exception escaping), exactly one stderr line, which names
    every one of ``parts``."""
    assert res.exit_code == 1 and isinstance(res.exception, SystemExit), (res.output, res.exception)
    assert "Traceback" not in res.output
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1, res.stderr
    for part in parts:
        assert part in lines[0], (part, lines[0])
    return lines[0]


def folder_bytes(path: Path) -> dict[str, bytes]:
    """The run files of a folder and their content; the lock file, which names the last process to open
    the folder, is no result."""
    return {p.name: p.read_bytes() for p in sorted(path.iterdir()) if p.is_file() and p.name != LOCK_FILE}


def test_output_folder_under_a_regular_file_is_refused(tmp_path):
    """``--out`` through a regular file (works as root too, where chmod cannot make a folder unwritable):
    refused naming the folder and ENOTDIR; the file is untouched."""
    blocker = tmp_path / "results"
    blocker.write_text("not a folder")
    out = blocker / "run"
    assert_one_clear_line(run_cli(tmp_path, out), str(out), "Not a directory (ENOTDIR)")
    assert blocker.read_text() == "not a folder"


def chmod_refuses_writes(folder: Path) -> bool:
    """Whether a folder chmod'ed 555 refuses a new file here (not for root, whose CAP_DAC_OVERRIDE writes
    anyway: os.geteuid() == 0 alone would also skip a root without that capability)."""
    probe = folder / "chmod-probe"
    probe.mkdir()
    probe.chmod(0o555)
    try:
        (probe / "x").touch()
    except PermissionError:
        return True
    finally:
        probe.chmod(0o755)
    return False


def test_read_only_run_folder_is_refused_and_kept(tmp_path):
    """A run folder holding an unfinished run (its summary removed, its checkpoint there to resume from),
    made read-only (chmod 555): the command is refused naming the folder and EACCES, and every file of
    the earlier run is unchanged."""
    if not chmod_refuses_writes(tmp_path):
        pytest.skip(f"chmod 555 does not stop this user (euid {os.geteuid()}) from writing")
    out = tmp_path / "run"
    assert run_cli(tmp_path, out).exit_code == 0
    (out / "summary.json").unlink()
    before = folder_bytes(out)
    out.chmod(0o555)
    try:
        assert_one_clear_line(run_cli(tmp_path, out), str(out), "Permission denied (EACCES)")
    finally:
        out.chmod(0o755)
    assert folder_bytes(out) == before


def comparable(summary: dict) -> str:
    """The summary without :data:`NOT_COMPARED`, as JSON text (NaN compares equal to NaN there)."""
    return json.dumps({k: v for k, v in summary.items() if k not in NOT_COMPARED}, sort_keys=True)


ATOMIC_REPLACE = hvisph.io.checkpoint.atomic_replace


def test_disk_full_mid_run_keeps_the_last_checkpoint_and_resumes(tmp_path, monkeypatch):
    """The 4th checkpoint write hits a full disk after its content is written, before the rename
    (the atomic writer raises ENOSPC there). The command exits with one line naming checkpoint.h5 and
    ENOSPC; the folder keeps the 3rd checkpoint byte for byte, the snapshots and history rows written
    until then, and no temporary file. Once space is back the same command resumes from that checkpoint
    and ends with the summary (and history) of a run that never failed."""
    straight = tmp_path / "straight"
    assert run_cli(tmp_path, straight).exit_code == 0

    out = tmp_path / "run"
    seen = {"writes": 0}

    @contextmanager
    def full_disk(path):
        with ATOMIC_REPLACE(path) as tmp:
            yield tmp
            seen["writes"] += 1
            if seen["writes"] == 4:
                seen["kept"] = folder_bytes(out)   # the folder as the failure finds it
                seen["snapshots"] = list_snapshots(out / "snapshots.h5")
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(tmp))

    monkeypatch.setattr(hvisph.io.checkpoint, "atomic_replace", full_disk)
    res = run_cli(tmp_path, out)
    assert_one_clear_line(res, str(out / "checkpoint.h5"), "No space left on device (ENOSPC)")
    assert seen["writes"] == 4

    after = folder_bytes(out)
    assert after["checkpoint.h5"] == seen["kept"]["checkpoint.h5"]  # the 3rd checkpoint, intact
    assert not [name for name in after if name.endswith(".tmp")]  # the unfinished 4th is removed
    assert "summary.json" not in after  # no summary claims a result
    assert after["history.csv"].startswith(seen["kept"]["history.csv"])
    assert list_snapshots(out / "snapshots.h5") == seen["snapshots"]

    monkeypatch.setattr(hvisph.io.checkpoint, "atomic_replace", ATOMIC_REPLACE)
    assert run_cli(tmp_path, out).exit_code == 0
    resumed = json.loads((out / "summary.json").read_text())
    expected = json.loads((straight / "summary.json").read_text())
    assert resumed["resumed"] and not expected["resumed"]
    assert comparable(resumed) == comparable(expected)
    assert (out / "history.csv").read_bytes() == (straight / "history.csv").read_bytes()


def test_hdf5_writes_are_refused_before_they_meet_a_full_disk(tmp_path, monkeypatch):
    """HDF5 does not recover from a full disk in the middle of a write (the library crashes the process at
    exit), so a snapshot or checkpoint its filesystem has no room for is refused before HDF5 opens the
    file: the error names the file, ENOSPC, what it needs and what is free, and the file is unchanged."""
    import shutil

    from hvisph.config import DirectConfig
    from hvisph.io.checkpoint import save_checkpoint
    from hvisph.io.runfolder import RunFolderWriteError
    from hvisph.io.snapshots import SnapshotWriter
    from hvisph.scenarios.direct import build_direct

    (tmp_path / "coarse.toml").write_text(COARSE_DIRECT)
    state = build_direct(DirectConfig.from_toml(tmp_path / "coarse.toml")).particles
    snapshots = SnapshotWriter(tmp_path / "snapshots.h5", "rz")
    snapshots.write(state, 0.0, 0)
    save_checkpoint(tmp_path / "checkpoint.h5", state, {"step": 0})
    before = folder_bytes(tmp_path)

    real = shutil.disk_usage
    monkeypatch.setattr(shutil, "disk_usage", lambda path: real(path)._replace(free=4096))
    for write, name in ((lambda: snapshots.write(state, 1e-7, 10), "snapshots.h5"),
                        (lambda: save_checkpoint(tmp_path / "checkpoint.h5", state, {"step": 10}), "checkpoint.h5")):
        with pytest.raises(RunFolderWriteError) as refused:
            write()
        assert refused.value.errno == errno.ENOSPC and refused.value.path == tmp_path / name
        assert str(tmp_path / name) in str(refused.value) and "4 KiB are free" in str(refused.value)
    assert folder_bytes(tmp_path) == before
