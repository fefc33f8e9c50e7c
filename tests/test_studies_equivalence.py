"""Equivalent sphere and mass ratio of a cylinder, the exclusion rules and the uncertainty sources.

Anchor: the paper's L/D = 5/3 cylinder is "equivalent to a 72 % more massive sphere" (seed paper
section 4.2; docs/physics.md, Sources): for a 6 mm reference that is a sphere of 6 * 1.72^(1/3) = 7.189 mm.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from hvisph.config import ConfigError, SPCConfig
from hvisph.studies.calibration import SphereCalibration, fit_line
from hvisph.studies.equivalence import convergence_depth_fraction, cylinder_configs, cylinder_row, mass_ratio
from hvisph.studies.study_folder import run_conditions

PAPER_MASS_RATIO_LD_5_3 = 1.72
SLOPE, INTERCEPT = 1.5, 0.3   # a calibration depth = 1.5 d + 0.3 mm, exact


def test_paper_rod_is_a_72_percent_more_massive_sphere():
    d_eq = 6.0 * PAPER_MASS_RATIO_LD_5_3 ** (1 / 3)
    ratio, u = mass_ratio(d_eq, 0.0, 6.0)
    assert d_eq == pytest.approx(7.189, abs=5e-4) and ratio == pytest.approx(1.72, rel=1e-12) and u == 0.0
    # delta method by hand: d(ratio)/d(d_eq) = 3 d_eq^2 / d_ref^3, so u = 3 * 1.72 * 0.1 / 7.189
    assert mass_ratio(d_eq, 0.1, 6.0)[1] == pytest.approx(3 * 1.72 * 0.1 / d_eq, rel=1e-12)
    # ... which is the spread of (d / 6)^3 for d ~ N(d_eq, 0.1) to first order (rel. 0.1/7.19 = 1.4 %: the
    # second-order term is ~ u^2 / d^2 = 2e-4, so 3 % covers it and the 4000-sample error of 1.1 %)
    rng = np.random.default_rng(3)
    samples = (rng.normal(d_eq, 0.1, 4000) / 6.0) ** 3
    assert samples.std(ddof=1) == pytest.approx(mass_ratio(d_eq, 0.1, 6.0)[1], rel=0.03)
    with pytest.raises(ValueError, match="diameters must be > 0"):
        mass_ratio(-1.0, 0.1, 6.0)


def calibration() -> SphereCalibration:
    d = [4.0, 5.0, 6.0, 7.0, 8.0, 9.0]
    fit = fit_line(d, [SLOPE * x + INTERCEPT for x in d])
    cfg = SPCConfig().with_overrides(resolution_mm=0.5)
    return SphereCalibration(fit, run_conditions(cfg), tuple(d), tuple(SLOPE * x + INTERCEPT for x in d))


def record(depth_mm, core=False, status="finished"):
    results = {"crater_depth_mm": depth_mm, "unfragmented_core": core, "n_particles": 1000, "status": status}
    return {"status": status, "results": results if status == "finished" else None, "run_dir": "r",
            "error": None if status == "finished" else "Traceback...\nRunFailed: energy drift"}


def test_cylinder_row_inverts_with_the_depth_uncertainty():
    # depth of the 72 % sphere on the exact calibration; 5 % depth uncertainty, no fit uncertainty:
    # u_d = 0.05 depth / slope
    d_eq = 6.0 * 1.72 ** (1 / 3)
    depth = SLOPE * d_eq + INTERCEPT
    row = cylinder_row(5 / 3, [record(depth)], calibration(), 0.05, 6.0)
    assert row["included"] and row["note"] is None and row["ld_label"] == "5/3"
    assert row["d_eq_mm"] == pytest.approx(d_eq, rel=1e-12)
    assert row["d_eq_std_mm"] == pytest.approx(0.05 * depth / SLOPE, rel=1e-9)
    assert row["mass_ratio"] == pytest.approx(1.72, rel=1e-12)
    assert row["mass_ratio_std"] == pytest.approx(3 * 1.72 * row["d_eq_std_mm"] / d_eq, rel=1e-12)


def test_exclusion_rules():
    cal = calibration()
    core = cylinder_row(3.0, [record(14.0, core=True)], cal, 0.0, 6.0)
    assert not core["included"] and "unfragmented core" in core["note"] and core["d_eq_mm"] > 0  # still reported
    failed = cylinder_row(2.0, [record(None, status="failed")], cal, 0.0, 6.0)
    assert not failed["included"] and failed["error"] == "RunFailed: energy drift"
    perforated = cylinder_row(2.0, [record(math.inf)], cal, 0.0, 6.0)
    assert not perforated["included"]
    below = cylinder_row(1.0, [record(0.1)], cal, 0.0, 6.0)   # (0.1 - 0.3) / 1.5 < 0
    assert not below["included"] and "intercept" in below["note"]
    unknown = cylinder_row(1.0, [record(SLOPE * 12.0 + INTERCEPT, core=None)], cal, 0.0, 6.0)
    assert unknown["included"] and "not assessed" in unknown["note"] and "outside the calibrated" in unknown["note"]


def test_cylinders_have_the_reference_mass():
    configs = cylinder_configs(SPCConfig().with_overrides(resolution_mm=0.5), [1 / 3, 5 / 3], 6.0)
    assert [(c.projectile.shape, c.projectile.d_mm, c.projectile.ld) for c in configs] == \
           [("cylinder", 6.0, 1 / 3), ("cylinder", 6.0, 5 / 3)]
    # a 1 mm reference is too small for a 0.5 mm spacing (4 spacings across): refused naming the entry
    with pytest.raises(ConfigError, match=r"ld.0 = 1.0: its SPC run is invalid: resolution_mm = 0.5"):
        cylinder_configs(SPCConfig().with_overrides(resolution_mm=0.5), [1.0], 1.0)


def test_convergence_file_gives_the_depth_uncertainty(tmp_path):
    cfg = SPCConfig().with_overrides(resolution_mm=0.3)
    path = tmp_path / "convergence.json"
    path.write_text(json.dumps({"conditions": run_conditions(cfg), "depth_uncertainty_fraction": 0.031}))
    assert convergence_depth_fraction(path, cfg) == 0.031
    with pytest.raises(ConfigError, match="uncertainty.convergence_file.*standoff_mm"):
        convergence_depth_fraction(path, cfg.with_overrides(standoff_mm=20.0))
    path.write_text(json.dumps({"conditions": run_conditions(cfg), "depth_uncertainty_fraction": None}))
    with pytest.raises(ConfigError, match="does not converge"):
        convergence_depth_fraction(path, cfg)
    with pytest.raises(ConfigError, match="not a convergence.json"):
        convergence_depth_fraction(tmp_path / "missing.json", cfg)
