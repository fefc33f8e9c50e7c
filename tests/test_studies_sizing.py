"""Sizing studies (hvisph.studies.sizing): the choice of a size on depth curves with known answers, and
``hvisph sizing`` end to end through Dask with a synthetic runner.

Synthetic law: the crater depth approaches its large-model value as the size grows,
    d(v) = 10 mm - 4 mm exp(-(v - 2 mm) / 1 mm),
so d(3) = 8.528, d(4) = 9.459, d(5) = 9.801, d(6) = 9.927, d(8) = 9.990 mm. Against the largest (8 mm) at 5 %
(0.4995 mm): 3 mm is 1.46 mm off, 4 mm 0.531 (out), 5 mm 0.189 and 6 mm 0.063 (in): the choice is 5 mm. At
1 %: 5 mm is out (0.189 > 0.0999), 6 mm in: 6 mm.
"""

from __future__ import annotations

import json
import math

import pytest
from typer.testing import CliRunner

from hvisph.cli import app
from hvisph.config import ConfigError, SPCConfig
from hvisph.studies import runners
from hvisph.studies.sizing import chosen_size

VALUES = [3.0, 4.0, 5.0, 6.0, 8.0]


def law_mm(v: float) -> float:
    return 10.0 - 4.0 * math.exp(-(v - 2.0))


def test_choice_on_a_saturating_curve():
    depths = [law_mm(v) for v in VALUES]
    assert chosen_size(VALUES, depths, 0.05) == 5.0
    assert chosen_size(VALUES, depths, 0.01) == 6.0
    # order of the input does not matter
    assert chosen_size(VALUES[::-1], depths[::-1], 0.05) == 5.0


def test_no_choice_while_the_largest_still_differs():
    # depth still growing linearly: each size 10 % above the previous one
    assert chosen_size([1.0, 2.0, 3.0], [1.0, 1.1, 1.21], 0.05) is None


def test_a_size_that_drops_out_again_is_not_chosen():
    # 4 mm agrees with the largest, 5 mm does not: only 6 mm (and 8 mm) are consistent, so 6 mm
    assert chosen_size([4.0, 5.0, 6.0, 8.0], [10.0, 9.0, 10.02, 10.0], 0.05) == 6.0


@pytest.mark.parametrize("tol", [0.0, 1.0, -0.1])
def test_bad_tolerance_is_refused(tol):
    with pytest.raises(ValueError, match="tolerance"):
        chosen_size(VALUES, VALUES, tol)


def fake_runner(cfg: SPCConfig) -> dict:
    """Depth from the opening radius by :func:`law_mm`; the core must hold the opening (raised by the study)."""
    opening = cfg.blocker.opening_radius_mm
    assert cfg.rear_wall.sph_core_radius_mm >= opening
    depth = law_mm(opening)
    return {"status": "finished", "crater_depth_mm": depth, "crater_diameter_mm": 2.0 * depth,
            "n_particles": 1000, "energy_error": 1e-4, "stop_reason": "crater stopped growing"}


def test_sizing_end_to_end(tmp_path, monkeypatch):
    monkeypatch.setattr(runners, "run_spc_config", fake_runner)
    out = tmp_path / "opening"
    config = tmp_path / "base.toml"
    config.write_text("[rear_wall]\nsph_core_radius_mm = 4.0\n[blocker]\nopening_radius_mm = 3.0\n")
    res = CliRunner().invoke(app, ["sizing", "--parameter", "opening", "--values-mm", "3,4,5", "--values-mm", "6,8",
                                   "--config", str(config), "--out", str(out), "--workers", "2", "--json"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    assert s["chosen_mm"] == 5.0 and s["converged"] is True
    assert s["config_field"] == "blocker.opening_radius_mm"
    assert [r["value_mm"] for r in s["runs"]] == VALUES
    assert s["runs"][0]["change_from_largest"] == pytest.approx(abs(law_mm(3.0) - law_mm(8.0)) / law_mm(8.0))
    assert all(r["change_sem"] is None for r in s["runs"])          # single runs: no pairs
    for name in ("sizing.csv", "sizing.md", "sizing.json", "sizing.png", "catalog.sqlite"):
        assert (out / name).is_file(), name


def test_bad_sizing_input_is_refused_before_any_run(tmp_path):
    res = CliRunner().invoke(app, ["sizing", "--parameter", "bumper", "--out", str(tmp_path / "x")])
    assert res.exit_code == 2 and "parameter" in res.output
    res = CliRunner().invoke(app, ["sizing", "--values-mm", "3,3,4", "--out", str(tmp_path / "y")])
    assert res.exit_code == 2 and "values_mm" in res.output
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


def test_a_size_the_model_refuses_names_its_entry():
    from hvisph.studies.sizing import sizing_study

    # an FE far field inside the 10 mm SPH core: refused with the entry named, before any run
    with pytest.raises(ConfigError, match=r"values_mm\.2 = 5\.0: its SPC run is invalid: rear_wall\.fe_radius_mm"):
        sizing_study(SPCConfig(), "fe-radius", [30.0, 40.0, 5.0])


def noisy_runner(cfg: SPCConfig) -> dict:
    """:func:`fake_runner` with member k off by (k - 2) * 0.3 mm (seeds 1, 2, 3: mean exact)."""
    out = fake_runner(cfg)
    out["crater_depth_mm"] += (cfg.projectile.lattice_seed - 2) * 0.3
    return out


def test_sizing_of_ensembles_chooses_on_the_means(tmp_path, monkeypatch):
    monkeypatch.setattr(runners, "run_spc_config", noisy_runner)
    res = CliRunner().invoke(app, ["sizing", "--parameter", "opening", "--values-mm", "3,4,5,6,8", "--members", "3",
                                   "--out", str(tmp_path / "s"), "--workers", "2", "--json"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    # the members scatter by +-0.3 mm, their means follow the law: the noiseless choice, 5 mm
    assert s["chosen_mm"] == 5.0 and all(r["members"] == "3/3" for r in s["runs"])
    assert s["runs"][0]["depth_spread_mm"] == pytest.approx(0.3)
    # every size shifts seed k by the same (k - 2) * 0.3 mm: the paired differences are exact, their
    # standard error zero, while the means' own standard errors are 0.3 / sqrt(3) mm
    assert [r["change_sem"] for r in s["runs"][:-1]] == pytest.approx([0.0] * 4, abs=1e-12)
    assert s["runs"][-1]["change_sem"] is None
