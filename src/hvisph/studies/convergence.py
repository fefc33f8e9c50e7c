"""Convergence of the crater depth with particle spacing: the paper's criterion and Richardson extrapolation.

Paper (seed paper section 3.4, Fig 5; docs/physics.md, Sources): a resolution is converged when the crater
depth changes by less than 5 % on refining. :func:`relative_change` and :func:`meets_criterion` apply that
to the two finest runs.

Richardson extrapolation with the grid convergence index (GCI) of Roache, in the three-grid form of Celik et
al., "Procedure for estimation and reporting of uncertainty due to discretization in CFD applications",
J. Fluids Eng. 130 (2008) 078001, which allows unequal refinement ratios. With spacings h1 < h2 < h3 and
depths f1, f2, f3, ratios r21 = h2/h1, r32 = h3/h2 and differences e21 = f2 - f1, e32 = f3 - f2, the model
f(h) = f0 + C h^p gives

    e32 / e21 = r21^p (r32^p - 1) / (r21^p - 1)                  (solved for the observed order p)
    f_ext = f1 + (f1 - f2) / (r21^p - 1)                          (extrapolated depth, h -> 0)
    GCI_fine = Fs |(f1 - f2) / f1| / (r21^p - 1),   Fs = 1.25     (relative uncertainty of f1)

The right-hand side of the first line rises monotonically from 0 (p -> -inf) through ln r32 / ln r21 (p = 0)
to infinity, so a positive ratio gives exactly one p, found by bracketing. The series is classified by
e32 / e21 as in Stern et al., "Comprehensive approach to verification and validation of CFD simulations -
Part 1", J. Fluids Eng. 123 (2001) 793:

* ``"monotone"``: positive ratio and p > 0; uncertainty GCI_fine |f1|;
* ``"diverging"``: positive ratio and p <= 0 (the depth moves more on each refinement); no estimate (NaN);
* ``"oscillatory"``: negative ratio; no extrapolation, uncertainty half the range of the three depths
  (Stern et al.'s U = (S_U - S_L) / 2);
* ``"constant"``: f1 = f2; extrapolated depth f1, uncertainty 0.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import brentq

from hvisph.config import SPCConfig
from hvisph.plots import convergence_figure, save_figure
from hvisph.studies import runners
from hvisph.studies.ensemble import (ENSEMBLE_ROW_COLUMNS, depth_errors_m, ensemble_members, ensemble_row,
                                     run_ensemble_sweep)
from hvisph.studies.study_config import (ConvergenceStudyConfig, EnsembleSettings, PAPER_CONVERGENCE_TOLERANCE,
                                         SweepSettings)
from hvisph.studies.study_folder import (RUN_COLUMNS, StudyError, build_runs, run_conditions, study_from,
                                         usable_depth_mm, write_json, write_table)
from hvisph.studies.sweep import Runner

#: GCI safety factor for a study of three or more grids (Roache; Celik et al. 2008)
GCI_SAFETY_FACTOR = 1.25
#: observed orders searched for; beyond it the order is reported as +-inf (the finest two agree to rounding)
ORDER_LIMIT = 50.0

MONOTONE, OSCILLATORY, DIVERGING, CONSTANT = "monotone", "oscillatory", "diverging", "constant"


@dataclass(frozen=True)
class RichardsonEstimate:
    """Richardson extrapolation of the three finest runs (module docstring); spacings and values fine first."""

    spacings: tuple[float, float, float]
    values: tuple[float, float, float]
    behaviour: str
    order: float
    extrapolated: float
    uncertainty: float
    relative_uncertainty: float

    @property
    def converging(self) -> bool:
        """True when the series converges (monotone or constant), so that the uncertainty is an estimate."""
        return self.behaviour in (MONOTONE, CONSTANT)


def _series(spacings: Sequence[float], values: Sequence[float], fewest: int) -> tuple[np.ndarray, np.ndarray]:
    """Spacings and values as arrays sorted fine first, after checking them."""
    h = np.asarray(spacings, dtype=float).ravel()
    f = np.asarray(values, dtype=float).ravel()
    if h.size != f.size:
        raise ValueError(f"spacings ({h.size} values) and values ({f.size} values) must have the same length")
    if h.size < fewest:
        raise ValueError(f"spacings = {h.tolist()}: needs at least {fewest} resolutions")
    if not np.all(np.isfinite(h)) or not np.all(h > 0):
        raise ValueError(f"spacings = {h.tolist()}: must be finite and > 0")
    if np.unique(h).size != h.size:
        raise ValueError(f"spacings = {h.tolist()}: must be distinct")
    if not np.all(np.isfinite(f)):
        raise ValueError(f"values = {f.tolist()}: must be finite")
    order = np.argsort(h)
    return h[order], f[order]


def _log_difference_ratio(p: float, log_r21: float, log_r32: float) -> float:
    """ln(e32 / e21) of f = f0 + C h^p: p ln r21 + ln(expm1(p ln r32) / expm1(p ln r21)); its p -> 0 limit
    is ln(ln r32 / ln r21)."""
    if p == 0.0:
        return math.log(log_r32 / log_r21)
    return p * log_r21 + math.log(math.expm1(p * log_r32) / math.expm1(p * log_r21))


def observed_order(r21: float, r32: float, ratio: float) -> float:
    """The order p for which f = f0 + C h^p gives ``e32 / e21 = ratio`` (> 0) at refinement ratios r21, r32
    (> 1); +-inf beyond +-ORDER_LIMIT."""
    if not (r21 > 1.0 and r32 > 1.0):
        raise ValueError(f"refinement ratios must be > 1, got r21 = {r21!r}, r32 = {r32!r}")
    if not ratio > 0.0:
        raise ValueError(f"ratio = {ratio!r}: the observed order needs e32 / e21 > 0 (monotone series)")
    a, b, target = math.log(r21), math.log(r32), math.log(ratio)
    residual = lambda p: _log_difference_ratio(p, a, b) - target  # noqa: E731
    if residual(ORDER_LIMIT) < 0.0:
        return math.inf
    if residual(-ORDER_LIMIT) > 0.0:
        return -math.inf
    return brentq(residual, -ORDER_LIMIT, ORDER_LIMIT, xtol=1e-14, rtol=1e-14)


def richardson(spacings: Sequence[float], values: Sequence[float], *,
               safety_factor: float = GCI_SAFETY_FACTOR) -> RichardsonEstimate:
    """Observed order, extrapolated value and uncertainty of the three finest of ``(spacings, values)`` (any
    order; module docstring). ``uncertainty`` is absolute (units of ``values``; GCI_fine |f1| for a monotone
    series), ``relative_uncertainty`` is it over |f1|: what an equivalence study takes as the relative
    uncertainty of a crater depth at the finest spacing (NaN for a diverging series: no estimate)."""
    h, f = _series(spacings, values, 3)
    (h1, h2, h3), (f1, f2, f3) = (float(v) for v in h[:3]), (float(v) for v in f[:3])
    e21, e32 = f2 - f1, f3 - f2
    spacings3, values3 = (h1, h2, h3), (f1, f2, f3)
    order = extrapolated = math.nan
    if e21 == 0.0:
        behaviour, extrapolated, uncertainty = CONSTANT, f1, 0.0
    elif e32 / e21 < 0.0:
        behaviour, uncertainty = OSCILLATORY, 0.5 * (max(values3) - min(values3))
    else:
        r21 = h2 / h1
        order = observed_order(r21, h3 / h2, e32 / e21) if e32 != 0.0 else -math.inf
        if order > 0.0:
            behaviour = MONOTONE
            growth = math.inf if math.isinf(order) else math.expm1(order * math.log(r21))  # r21^p - 1
            extrapolated = f1 + (f1 - f2) / growth
            uncertainty = safety_factor * abs(e21) / growth
        else:
            behaviour, uncertainty = DIVERGING, math.nan
    relative = uncertainty / abs(f1) if f1 != 0.0 else math.nan
    return RichardsonEstimate(spacings3, values3, behaviour, order, extrapolated, uncertainty, relative)


def relative_change(spacings: Sequence[float], values: Sequence[float]) -> float:
    """|f1 - f2| / |f1| of the two finest runs (the paper's measure of convergence, section 3.4)."""
    _, f = _series(spacings, values, 2)
    return float(abs(f[0] - f[1]) / abs(f[0])) if f[0] != 0.0 else math.inf


def meets_criterion(spacings: Sequence[float], values: Sequence[float],
                    tolerance: float = PAPER_CONVERGENCE_TOLERANCE) -> bool:
    """The paper's criterion: the two finest runs differ by less than ``tolerance`` (5 %) of the finest."""
    if not 0.0 < tolerance < 1.0:
        raise ValueError(f"tolerance = {tolerance!r}: must be a fraction in (0, 1)")
    return relative_change(spacings, values) < tolerance


# ---------------------------------------------------------------------------------------------------- study
CONVERGENCE_COLUMNS = (("resolution_mm", "spacing (mm)"), *RUN_COLUMNS[:2], *ENSEMBLE_ROW_COLUMNS,
                       ("change_from_coarser", "change from next coarser"), *RUN_COLUMNS[2:])


def convergence_study(base_cfg: SPCConfig, resolutions_mm: Sequence[float] | None = None,
                      out_dir: str | os.PathLike | None = None, *, tolerance: float | None = None,
                      sweep: SweepSettings | Mapping[str, Any] | None = None, catalog: str | os.PathLike | None = None,
                      runner: Runner | None = None,
                      ensemble: EnsembleSettings | Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Run ``base_cfg`` at each of ``resolutions_mm`` (default 0.5, 0.4, 0.3) and write the study folder
    ``out_dir`` (default studies/convergence): ``convergence.csv``/``.md`` (one row per run),
    ``convergence.json`` (the returned summary) and ``convergence.png`` (the paper's Fig 5).

    Arguments left None take the defaults of :class:`ConvergenceStudyConfig`, which validates them all before
    any run starts (a :class:`~hvisph.config.ConfigError` naming the field). ``runner`` defaults to
    :func:`hvisph.studies.runners.run_spc_config`. Raises :class:`StudyError` (after writing the run table)
    when fewer than three runs give a crater depth. With ``ensemble.members > 1`` every resolution is an
    ensemble and its row the members' mean depth (:func:`~hvisph.studies.ensemble.ensemble_row`).
    """
    study = study_from(ConvergenceStudyConfig, spc=base_cfg, resolutions_mm=resolutions_mm, out_dir=out_dir,
                       tolerance=tolerance, sweep=sweep, ensemble=ensemble)
    configs = build_runs(study.spc, "resolutions_mm", study.resolutions_mm, lambda h: {"resolution_mm": h})
    groups = ensemble_members(configs, study.ensemble.members, study.ensemble.jitter)
    records = run_ensemble_sweep(groups, runner or runners.run_spc_config, study.out_dir, study.sweep, catalog)
    out = Path(study.out_dir)
    rows = sorted(({"resolution_mm": h, **ensemble_row(r)} for h, r in zip(study.resolutions_mm, records)),
                  key=lambda row: -row["resolution_mm"])
    previous = None
    for row in rows:  # coarse to fine
        depth = usable_depth_mm(row)
        if depth is not None and previous is not None and depth != 0.0:
            row["change_from_coarser"] = abs(depth - previous) / abs(depth)
        previous = depth if depth is not None else previous
    write_table(out / "convergence", rows, CONVERGENCE_COLUMNS)
    usable = [row for row in rows if usable_depth_mm(row) is not None]
    if len(usable) < 3:
        raise StudyError(f"convergence study: {len(usable)} of {len(rows)} runs gave a crater depth, three are "
                         f"needed; see {out / 'convergence.md'}")
    h = [row["resolution_mm"] for row in usable]
    depths = [usable_depth_mm(row) for row in usable]
    estimate = richardson(h, depths)
    finest = min(usable, key=lambda row: row["resolution_mm"])
    summary = {
        "study": "convergence",
        "conditions": run_conditions(configs[study.resolutions_mm.index(finest["resolution_mm"])]),
        "projectile": study.spc.projectile.model_dump(mode="json"),
        "tolerance": study.tolerance,
        "ensemble": study.ensemble.model_dump(mode="json"),
        "finest_resolution_mm": finest["resolution_mm"],
        "finest_crater_depth_mm": usable_depth_mm(finest),
        "relative_change_finest": relative_change(h, depths),
        "meets_paper_criterion": meets_criterion(h, depths, study.tolerance),
        "richardson": {"spacings_mm": estimate.spacings, "crater_depths_mm": estimate.values,
                       "behaviour": estimate.behaviour, "order": estimate.order,
                       "extrapolated_depth_mm": estimate.extrapolated, "uncertainty_mm": estimate.uncertainty,
                       "safety_factor": GCI_SAFETY_FACTOR},
        "depth_uncertainty_fraction": estimate.relative_uncertainty,
        "runs": rows,
    }
    write_json(out / "convergence.json", summary)
    _figure(usable, estimate, study.tolerance, out / "convergence.png")
    return summary


def _figure(usable: list[dict], estimate: RichardsonEstimate, tolerance: float, path: Path) -> None:
    """The paper's Fig 5 (depth against particle count, finest +- tolerance), with the extrapolated depth."""
    fig = convergence_figure([row["n_particles"] for row in usable], [usable_depth_mm(r) * 1e-3 for r in usable],
                             tolerance=tolerance, errors_m=depth_errors_m(usable))
    if math.isfinite(estimate.extrapolated):
        ax = fig.axes[0]
        order = f" (p = {estimate.order:.2g})" if math.isfinite(estimate.order) else ""
        ax.axhline(estimate.extrapolated, color="tab:red", linestyle=":", label=f"Richardson extrapolation{order}")
        ax.legend(loc="best", fontsize="small")
    save_figure(fig, path)
