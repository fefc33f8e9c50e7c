"""Sphere calibration: crater depth against sphere diameter, a least-squares line, and its inversion.

The paper (seed paper section 4.2, Fig 10; docs/physics.md, Sources) finds the SPC crater depth of spheres
linear in their diameter (R^2 = 0.99) and reads the equivalent sphere of a cylinder off that line. Here, for
points (x_i, y_i),
i = 1..n (x the diameter, y the depth), ordinary least squares (e.g. Montgomery & Runger, "Applied Statistics
and Probability for Engineers", ch. 11) gives

    a = S_xy / S_xx,   b = ybar - a xbar,   S_xx = sum (x_i - xbar)^2,   S_xy = sum (x_i - xbar)(y_i - ybar)
    s^2 = SSR / (n - 2),   SSR = sum (y_i - a x_i - b)^2,   R^2 = 1 - SSR / S_yy
    Cov(a, b) = s^2 [[1 / S_xx, -xbar / S_xx], [-xbar / S_xx, 1 / n + xbar^2 / S_xx]]

The fitted mean at x has variance g^T Cov g with g = (x, 1), and its confidence band at level L is
+- t_{(1+L)/2, n-2} sqrt(g^T Cov g) (Student t with n - 2 degrees of freedom). The inversion
x_eq = (y - b) / a of a depth y with an independent standard uncertainty u_y has, by the delta method
(first-order propagation through the partial derivatives -x_eq/a, -1/a and 1/a),

    u_x^2 = (g_eq^T Cov g_eq + u_y^2) / a^2,   g_eq = (x_eq, 1).

A calibration is stored as a small JSON file (:func:`save_calibration`, :func:`load_calibration`) with the
conditions it holds for (velocity, standoff, bumper, blocker, materials, resolution; see
:data:`~hvisph.studies.study_folder.CONDITION_FIELDS`), so that a study run under other conditions refuses it.
Calibrations shipped with the package (:data:`SHIPPED_DIR`, made by ``hvisph calibrate``, provenance in
docs/results.md) let ``hvisph spc`` report the equivalent sphere of a run whose conditions one of them
holds for (:func:`equivalent_sphere_fields`).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Self

import numpy as np
from pydantic import Field, model_validator
from scipy import stats

from hvisph.config import ConfigError, ConfigModel, SPCConfig
from hvisph.config.errors import rule_error
from hvisph.plots import calibration_figure, save_figure
from hvisph.studies import runners
from hvisph.studies.ensemble import ensemble_members
from hvisph.studies.study_config import CalibrationStudyConfig, EnsembleSettings, SweepSettings
from hvisph.studies.study_folder import (RUN_COLUMNS, StudyError, build_runs, run_conditions, run_row,
                                         run_study_sweep, study_from, usable_depth_mm, write_json, write_table)
from hvisph.studies.sweep import Runner

CALIBRATION_KIND = "hvisph sphere calibration"
CALIBRATION_RELATION = "crater_depth_mm = slope * d_mm + intercept_mm"
CALIBRATION_FILE = "calibration.json"
#: sphere calibrations shipped with the package, one JSON file each
SHIPPED_DIR = Path(__file__).parent / "calibrations"


# ---------------------------------------------------------------------------------------------------- line fit
@dataclass(frozen=True, eq=False)
class LinearFit:
    """``y = slope x + intercept`` by least squares (module docstring); ``covariance`` of (slope, intercept)."""

    slope: float
    intercept: float
    covariance: np.ndarray
    r_squared: float
    residual_std: float
    n: int
    x_min: float
    x_max: float

    @property
    def dof(self) -> int:
        """Degrees of freedom of the residuals, n - 2."""
        return self.n - 2

    def predict(self, x):
        """The fitted mean ``slope x + intercept``."""
        return self.slope * np.asarray(x, dtype=float) + self.intercept

    def mean_std(self, x):
        """Standard error of the fitted mean at ``x``: sqrt(g^T Cov g), g = (x, 1)."""
        x = np.asarray(x, dtype=float)
        c = self.covariance
        return np.sqrt(np.maximum(x * x * c[0, 0] + 2.0 * x * c[0, 1] + c[1, 1], 0.0))

    def confidence_band(self, x, level: float = 0.95):
        """Half-width of the confidence band of the fitted mean at ``x``: t_{(1+level)/2, n-2} * mean_std."""
        if not 0.0 < level < 1.0:
            raise ValueError(f"level = {level!r}: must be a probability in (0, 1)")
        return stats.t.ppf(0.5 * (1.0 + level), self.dof) * self.mean_std(x)

    def invert(self, y: float, y_std: float = 0.0) -> tuple[float, float]:
        """``x = (y - intercept) / slope`` and its standard uncertainty from the fit's covariance and an
        independent standard uncertainty ``y_std`` of ``y`` (delta method, module docstring)."""
        if self.slope == 0.0:
            raise ValueError("the fit has slope 0: a depth does not determine a diameter")
        if not (math.isfinite(y) and math.isfinite(y_std) and y_std >= 0.0):
            raise ValueError(f"y = {y!r}, y_std = {y_std!r}: must be finite, y_std >= 0")
        x = (y - self.intercept) / self.slope
        return float(x), float(math.sqrt(float(self.mean_std(x)) ** 2 + y_std * y_std) / abs(self.slope))


def fit_line(x: Sequence[float], y: Sequence[float]) -> LinearFit:
    """Ordinary least-squares line through ``(x, y)`` with its covariance and R^2 (module docstring); needs
    three points or more (two leave no residual to estimate the scatter from) and two distinct x at least.
    R^2 is NaN when every y is the same (no variation to explain)."""
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if x.size != y.size:
        raise ValueError(f"x ({x.size} values) and y ({y.size} values) must have the same length")
    if x.size < 3:
        raise ValueError(f"x = {x.tolist()}: a line fit with an error estimate needs at least 3 points")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ValueError(f"x = {x.tolist()}, y = {y.tolist()}: must be finite")
    n = x.size
    x_mean, y_mean = x.mean(), y.mean()
    sxx = float(np.sum((x - x_mean) ** 2))
    if sxx == 0.0:
        raise ValueError(f"x = {x.tolist()}: needs at least two distinct values")
    slope = float(np.sum((x - x_mean) * (y - y_mean)) / sxx)
    intercept = float(y_mean - slope * x_mean)
    ssr = float(np.sum((y - slope * x - intercept) ** 2))
    syy = float(np.sum((y - y_mean) ** 2))
    s2 = ssr / (n - 2)
    covariance = s2 * np.array([[1.0 / sxx, -x_mean / sxx], [-x_mean / sxx, 1.0 / n + x_mean ** 2 / sxx]])
    r_squared = 1.0 - ssr / syy if syy > 0.0 else math.nan
    return LinearFit(slope, intercept, covariance, r_squared, math.sqrt(s2), n, float(x.min()), float(x.max()))


# ---------------------------------------------------------------------------------------------------- calibration
@dataclass(frozen=True, eq=False)
class SphereCalibration:
    """``crater_depth_mm = slope * d_mm + intercept_mm`` of spheres under ``conditions`` (run_conditions)."""

    fit: LinearFit
    conditions: dict[str, Any]
    diameters_mm: tuple[float, ...]
    crater_depths_mm: tuple[float, ...]
    source: str = field(default="this study")

    def equivalent_diameter(self, depth_mm: float, depth_std_mm: float = 0.0) -> tuple[float, float]:
        """Diameter (mm) of the sphere that digs ``depth_mm``, and its standard uncertainty (mm) from the fit
        and the independent ``depth_std_mm`` (:meth:`LinearFit.invert`)."""
        return self.fit.invert(depth_mm, depth_std_mm)

    def extrapolates(self, d_mm: float) -> bool:
        """True when ``d_mm`` lies outside the calibrated diameters."""
        return not (self.fit.x_min <= d_mm <= self.fit.x_max)

    def to_json_dict(self) -> dict[str, Any]:
        c = self.fit.covariance
        return {
            "kind": CALIBRATION_KIND, "format_version": 1, "relation": CALIBRATION_RELATION,
            "conditions": dict(self.conditions),
            "fit": {"slope": self.fit.slope, "intercept_mm": self.fit.intercept, "var_slope": float(c[0, 0]),
                    "cov_slope_intercept_mm": float(c[0, 1]), "var_intercept_mm2": float(c[1, 1]),
                    "r_squared": self.fit.r_squared, "residual_std_mm": self.fit.residual_std,
                    "n_points": self.fit.n},
            "points": [{"d_mm": d, "crater_depth_mm": y} for d, y in zip(self.diameters_mm, self.crater_depths_mm)],
        }


class _FitRecord(ConfigModel):
    slope: float
    intercept_mm: float
    var_slope: float = Field(ge=0.0)
    cov_slope_intercept_mm: float
    var_intercept_mm2: float = Field(ge=0.0)
    r_squared: float | None = Field(le=1.0)
    residual_std_mm: float = Field(ge=0.0)
    n_points: int = Field(ge=3)

    @model_validator(mode="after")
    def _covariance(self) -> Self:
        bound = math.sqrt(self.var_slope * self.var_intercept_mm2)
        if abs(self.cov_slope_intercept_mm) > bound * (1.0 + 1e-9) + 1e-300:
            raise rule_error([("cov_slope_intercept_mm", self.cov_slope_intercept_mm,
                               f"|covariance| must be <= sqrt(var_slope * var_intercept_mm2) = {bound!r}")])
        return self


class _PointRecord(ConfigModel):
    d_mm: float = Field(gt=0.0)
    crater_depth_mm: float


class _CalibrationFile(ConfigModel):
    """The JSON calibration file, checked field by field on load."""

    kind: Literal["hvisph sphere calibration"]
    format_version: Literal[1]
    relation: Literal["crater_depth_mm = slope * d_mm + intercept_mm"]
    conditions: dict[str, str | float | int | bool]
    fit: _FitRecord
    points: list[_PointRecord] = Field(min_length=3)

    @model_validator(mode="after")
    def _points_match_fit(self) -> Self:
        if len(self.points) != self.fit.n_points:
            raise rule_error([("fit.n_points", self.fit.n_points, f"must equal the {len(self.points)} points")])
        return self


def save_calibration(calibration: SphereCalibration, path: str | os.PathLike) -> Path:
    """Write the calibration's JSON file (strict JSON; a NaN R^2 is null)."""
    return write_json(path, calibration.to_json_dict())


def load_calibration(path: str | os.PathLike) -> SphereCalibration:
    """Read a calibration file written by :func:`save_calibration`; a missing, unreadable or invalid file
    raises :class:`~hvisph.config.ConfigError` naming the file and the bad field."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, json.JSONDecodeError) as exc:
        raise ConfigError([f"cannot read a calibration file: {exc}"], os.fspath(path)) from None
    record = _CalibrationFile.from_dict(data, source=os.fspath(path))
    f = record.fit
    d = tuple(p.d_mm for p in record.points)
    covariance = np.array([[f.var_slope, f.cov_slope_intercept_mm], [f.cov_slope_intercept_mm, f.var_intercept_mm2]])
    r_squared = math.nan if f.r_squared is None else f.r_squared
    fit = LinearFit(f.slope, f.intercept_mm, covariance, r_squared, f.residual_std_mm, f.n_points, min(d), max(d))
    return SphereCalibration(fit, dict(record.conditions), d, tuple(p.crater_depth_mm for p in record.points),
                             source=os.fspath(path))


# ---------------------------------------------------------------------------------------------------- study
CALIBRATION_COLUMNS = (("d_mm", "sphere diameter (mm)"), ("seed", "lattice seed"), *RUN_COLUMNS[:2],
                       ("fitted_depth_mm", "fitted depth (mm)"), ("residual_mm", "residual (mm)"), *RUN_COLUMNS[2:])


def sphere_configs(base: SPCConfig, diameters_mm: Sequence[float]) -> list[SPCConfig]:
    """``base`` with a sphere of each diameter as projectile (L/D and yaw reset: a sphere has neither)."""
    return build_runs(base, "diameters_mm", diameters_mm, lambda d: {
        "projectile.shape": "sphere", "projectile.d_mm": d, "projectile.ld": 1.0, "projectile.yaw_deg": 0.0})


def calibration_from_runs(configs: Sequence[SPCConfig], records: Sequence[Mapping[str, Any]],
                          out_dir: str | os.PathLike, confidence_level: float = 0.95) -> SphereCalibration:
    """Fit the sphere runs ``configs`` / ``records`` (catalog records) and write the calibration into
    ``out_dir``: ``calibration.csv``/``.md``, ``calibration.json`` (:func:`save_calibration`) and
    ``calibration.png`` (the paper's Fig 10 with the confidence band of the fitted mean). Members of an
    ensemble are points of their own (the same diameter, several depths). Raises :class:`StudyError`
    (after writing the run table) when fewer than three diameters give a crater depth."""
    out = Path(out_dir)
    rows = [{"d_mm": c.projectile.d_mm, "seed": c.projectile.lattice_seed, **run_row(r)}
            for c, r in zip(configs, records)]
    usable = [row for row in rows if usable_depth_mm(row) is not None]
    if len({row["d_mm"] for row in usable}) < 3:
        write_table(out / "calibration", rows, CALIBRATION_COLUMNS)
        raise StudyError(f"sphere calibration: {len(usable)} of {len(rows)} runs gave a crater depth, three "
                         f"diameters are needed; see {out / 'calibration.md'}")
    d = [row["d_mm"] for row in usable]
    depth = [usable_depth_mm(row) for row in usable]
    fit = fit_line(d, depth)
    for row in usable:
        row["fitted_depth_mm"] = float(fit.predict(row["d_mm"]))
        row["residual_mm"] = usable_depth_mm(row) - row["fitted_depth_mm"]
    calibration = SphereCalibration(fit, run_conditions(configs[0]), tuple(d), tuple(depth))
    write_table(out / "calibration", rows, CALIBRATION_COLUMNS)
    save_calibration(calibration, out / CALIBRATION_FILE)
    _figure(calibration, confidence_level, out / "calibration.png")
    return calibration


def _figure(calibration: SphereCalibration, level: float, path: Path) -> None:
    """The paper's Fig 10 with the ``level`` confidence band of the fitted mean."""
    fit = calibration.fit
    d_mm, depth_mm = np.asarray(calibration.diameters_mm), np.asarray(calibration.crater_depths_mm)
    fig = calibration_figure(d_mm * 1e-3, depth_mm * 1e-3, (fit.slope, fit.intercept * 1e-3),
                             r_squared=None if math.isnan(fit.r_squared) else fit.r_squared)
    ax = fig.axes[0]
    span = np.ptp(d_mm)
    x = np.linspace(d_mm.min() - 0.1 * span, d_mm.max() + 0.1 * span, 50)
    half = fit.confidence_band(x, level)
    ax.fill_between(x, fit.predict(x) - half, fit.predict(x) + half, color="tab:blue", alpha=0.15,
                    label=f"{level:.0%} confidence band of the mean")
    ax.legend(loc="best", fontsize="small")
    save_figure(fig, path)


def calibration_study(base_cfg: SPCConfig | None = None, diameters_mm: Sequence[float] | None = None,
                      out_dir: str | os.PathLike | None = None, *, confidence_level: float | None = None,
                      sweep: SweepSettings | Mapping[str, Any] | None = None, catalog: str | os.PathLike | None = None,
                      runner: Runner | None = None,
                      ensemble: EnsembleSettings | Mapping[str, Any] | None = None) -> SphereCalibration:
    """Run a sphere of each of ``diameters_mm`` (default 4-9 mm) under ``base_cfg`` (default: the SPC model
    of the paper) and write the calibration into ``out_dir`` (default studies/calibration), see
    :func:`calibration_from_runs`. Arguments left None take the defaults of :class:`CalibrationStudyConfig`,
    which validates them all before any run starts. ``runner`` defaults to
    :func:`hvisph.studies.runners.run_spc_config`. ``ensemble``: each sphere as an ensemble of perturbed
    lattices, every member a point of the fit."""
    study = study_from(CalibrationStudyConfig, spc=base_cfg, diameters_mm=diameters_mm, out_dir=out_dir,
                       confidence_level=confidence_level, sweep=sweep, ensemble=ensemble)
    configs = [m for group in sphere_ensembles(study.spc, study.diameters_mm, study.ensemble) for m in group]
    records = run_study_sweep(configs, runner or runners.run_spc_config, study.out_dir, study.sweep, catalog)
    return calibration_from_runs(configs, records, study.out_dir, study.confidence_level)


def sphere_ensembles(base: SPCConfig, diameters_mm: Sequence[float],
                     ensemble: EnsembleSettings) -> list[list[SPCConfig]]:
    """:func:`sphere_configs`, each sphere as its ensemble (:func:`~hvisph.studies.ensemble.ensemble_members`)."""
    return ensemble_members(sphere_configs(base, diameters_mm), ensemble.members, ensemble.jitter)


# ---------------------------------------------------------------------------------------------------- shipped
def shipped_calibration_for(cfg: SPCConfig) -> SphereCalibration | None:
    """The first shipped calibration (file name order) made under the conditions of ``cfg``, or None."""
    from hvisph.studies.study_folder import check_conditions

    for path in sorted(SHIPPED_DIR.glob("*.json")):
        calibration = load_calibration(path)
        try:
            check_conditions(calibration.conditions, cfg, "calibration", path.name)
        except ConfigError:
            continue
        return calibration
    return None


def equivalent_sphere_fields(cfg: SPCConfig, crater_depth_mm: float) -> dict[str, Any]:
    """Summary fields of a run's threat-equivalent sphere from a shipped calibration for its conditions:
    ``equivalent_sphere_mm`` (and its standard uncertainty from the fit), ``mass_ratio`` = (d_eq / d)^3 with d
    the diameter of the sphere of the projectile's mass, ``calibration`` (the file) and
    ``equivalent_sphere_extrapolated`` (d_eq outside the calibrated diameters). Empty when no shipped
    calibration holds for ``cfg`` or the depth is not finite."""
    calibration = shipped_calibration_for(cfg)
    if calibration is None or not math.isfinite(crater_depth_mm):
        return {}
    d_eq, d_std = calibration.equivalent_diameter(crater_depth_mm)
    return {"equivalent_sphere_mm": d_eq, "equivalent_sphere_std_mm": d_std,
            "mass_ratio": (d_eq / cfg.projectile.d_mm) ** 3, "calibration": Path(calibration.source).name,
            "equivalent_sphere_extrapolated": calibration.extrapolates(d_eq)}
