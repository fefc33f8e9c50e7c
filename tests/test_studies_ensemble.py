"""Ensembles (hvisph.studies.ensemble): sample statistics and Welch's test on numbers with known answers,
and ``hvisph ensemble`` end to end through Dask with a synthetic runner."""

from __future__ import annotations

import json
import math

import pytest
from typer.testing import CliRunner

from hvisph.cli import app
from hvisph.config import SPCConfig
from hvisph.studies import runners
from hvisph.studies.ensemble import compare_ensembles, depth_errors_m, paired_difference, sample_statistics


def test_sample_statistics_of_known_numbers():
    # 9, 10, 11, 12: mean 10.5, squared deviations 2.25 + 0.25 + 0.25 + 2.25 = 5, s^2 = 5/3
    s = sample_statistics([9.0, 10.0, 11.0, 12.0])
    assert s["n"] == 4 and s["mean"] == pytest.approx(10.5)
    assert s["std"] == pytest.approx(math.sqrt(5.0 / 3.0))
    assert s["standard_error"] == pytest.approx(math.sqrt(5.0 / 3.0) / 2.0)
    # Student's t_{0.975, 3} = 3.1824 (tables)
    assert s["ci95_half_width"] == pytest.approx(3.1824 * math.sqrt(5.0 / 3.0) / 2.0, rel=1e-4)
    assert (s["min"], s["max"]) == (9.0, 12.0)
    with pytest.raises(ValueError, match="at least two"):
        sample_statistics([1.0])


def test_welch_test_of_two_known_samples():
    # a = 1, 2, 3 (mean 2, s^2 = 1), b = 4, 6, 8 (mean 6, s^2 = 4): SE^2 = 1/3 + 4/3 = 5/3,
    # t = -4 / sqrt(5/3) = -3.0984, dof = (5/3)^2 / ((1/3)^2/2 + (4/3)^2/2) = (25/9) / (17/18) = 2.9412
    c = compare_ensembles([1.0, 2.0, 3.0], [4.0, 6.0, 8.0])
    assert c["difference"] == pytest.approx(-4.0)
    assert c["standard_error"] == pytest.approx(math.sqrt(5.0 / 3.0))
    assert c["t"] == pytest.approx(-4.0 / math.sqrt(5.0 / 3.0))
    assert c["dof"] == pytest.approx(50.0 / 17.0)
    # two-sided p of |t| = 3.098 at 2.94 dof: between the 0.05 (t = 3.18 at 3 dof) and 0.10 (2.35) levels
    assert 0.05 < c["p_two_sided"] < 0.06


def test_paired_difference_drops_the_shared_scatter():
    # seeds 1-3 common; a - b = 1.0, 1.2, 0.8: mean 1.0, s^2 = (0.04 + 0.04) / 2 = 0.04, SE 0.2 / sqrt 3.
    # The members themselves scatter by 5 mm (Welch: SE about 4 mm): pairing removes it. Seed 4 is b's only.
    a = {1: 11.0, 2: 16.2, 3: 20.8}
    b = {1: 10.0, 2: 15.0, 3: 20.0, 4: 30.0}
    d = paired_difference(a, b)
    assert d["n"] == 3 and d["mean"] == pytest.approx(1.0)
    assert d["standard_error"] == pytest.approx(0.2 / math.sqrt(3.0))
    assert compare_ensembles(list(a.values()), list(b.values())[:3])["standard_error"] > 3.0
    with pytest.raises(ValueError, match="two common seeds"):
        paired_difference({1: 1.0}, {1: 2.0, 2: 3.0})


def test_depth_error_bars_only_for_ensembles():
    assert depth_errors_m([{"depth_sem_mm": 0.5}, {"depth_sem_mm": 0.25}]) == pytest.approx([5e-4, 2.5e-4])
    assert depth_errors_m([{"depth_sem_mm": 0.5}, {"depth_sem_mm": None}]) is None   # a single run among them


DEPTHS = {1: 10.0, 2: 11.0, 3: 12.0, 4: 13.0}


def fake_runner(cfg: SPCConfig) -> dict:
    """Depth by seed; every member carries the study's jitter."""
    assert cfg.projectile.lattice_jitter == 0.2
    depth = DEPTHS[cfg.projectile.lattice_seed]
    return {"status": "finished", "crater_depth_mm": depth, "crater_diameter_mm": 2.0 * depth,
            "n_particles": 1000, "energy_error": 1e-4, "stop_reason": "crater stopped growing"}


def test_ensemble_end_to_end(tmp_path, monkeypatch):
    monkeypatch.setattr(runners, "run_spc_config", fake_runner)
    out = tmp_path / "ens"
    res = CliRunner().invoke(app, ["ensemble", "--shape", "sphere", "--members", "4", "--jitter", "0.2",
                                   "--v-km-s", "5", "--out", str(out), "--workers", "2", "--json"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    assert s["projectile"]["shape"] == "sphere" and s["projectile"]["velocity_km_s"] == 5.0
    assert [r["seed"] for r in s["runs"]] == [1, 2, 3, 4]
    assert s["crater_depth_mm"]["mean"] == pytest.approx(11.5)
    assert s["crater_depth_mm"]["std"] == pytest.approx(math.sqrt(5.0 / 3.0))
    for name in ("ensemble.csv", "ensemble.md", "ensemble.json", "catalog.sqlite"):
        assert (out / name).is_file(), name


@pytest.mark.parametrize("args, field", [(["--members", "1"], "members"), (["--jitter", "0.5"], "jitter"),
                                         (["--jitter", "0"], "jitter"), (["--v-km-s", "-2"], "velocity_km_s")])
def test_bad_ensemble_input_is_refused_before_any_run(tmp_path, args, field):
    res = CliRunner().invoke(app, ["ensemble", *args, "--out", str(tmp_path / "x")])
    assert res.exit_code == 2 and field in res.output
    assert not (tmp_path / "x").exists()


def _record(depth, seed, status="finished", core=False, energy=1e-4):
    results = {"crater_depth_mm": depth, "crater_diameter_mm": 2.0 * depth, "n_particles": 1000,
               "energy_error": energy, "tip_velocity_km_s": 6.0 + seed, "largest_fragment_fraction": 0.5,
               "unfragmented_core": core, "stop_reason": "crater stopped growing"}
    return {"status": status, "results": results if status == "finished" else None,
            "run_dir": f"/s/run{seed}", "error": None if status == "finished" else "Traceback\nRunFailed: NaN"}


def test_ensemble_row_averages_the_members_that_gave_a_depth():
    from hvisph.studies.ensemble import ensemble_row

    row = ensemble_row([_record(10.0, 1), _record(12.0, 2, core=True, energy=3e-4), _record(0.0, 3, "failed")])
    assert row["status"] == "finished" and row["members"] == "2/3"
    assert row["crater_depth_mm"] == pytest.approx(11.0) and row["depth_spread_mm"] == pytest.approx(2 ** 0.5)
    assert row["depth_sem_mm"] == pytest.approx(1.0)
    assert row["tip_velocity_km_s"] == pytest.approx(7.5) and row["energy_error"] == 3e-4
    assert row["unfragmented_core"] is True and row["error"] == "RunFailed: NaN" and row["run_dir"] == "/s"
    # one member with a depth is no ensemble: failed; a single record is its own row
    assert ensemble_row([_record(10.0, 1), _record(0.0, 2, "failed")])["status"] == "failed"
    assert ensemble_row([_record(10.0, 1)])["crater_depth_mm"] == 10.0
