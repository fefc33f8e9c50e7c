"""Cylinder-sphere equivalence: the sphere that digs the SPC crater of a cylinder of given mass and L/D.

Paper (seed paper section 4.2, Figs 9-11; docs/physics.md, Sources): cylinders of the mass of a 6 mm sphere
at L/D = 1/3 ... 5/3 are run in the SPC model, each crater depth is put into the sphere calibration
(depth linear in diameter,
:mod:`hvisph.studies.calibration`) and the cylinder is "equivalent" to the sphere of that diameter d_eq.
Equal density, so the equivalent sphere's mass over the cylinder's is

    m_eq / m = (d_eq / d_ref)^3,   u(m_eq / m) = 3 (m_eq / m) u(d_eq) / d_eq   (delta method, d_ref exact),

the paper's L/D = 5/3 giving m_eq / m = 1.72 ("a 72 % more massive sphere"). Rods that keep an unfragmented
core after the bumper (the paper's L/D = 3, Fig 7) were left out of the equivalence; here every cylinder is
run and reported, and one whose run flags an unfragmented core is excluded from the equivalence.

u(d_eq) combines the calibration fit's covariance with an independent standard uncertainty of the cylinder's
crater depth (:class:`~hvisph.studies.study_config.UncertaintySettings`: a fraction of the depth, e.g. from
a convergence study; with ``[ensemble] members > 1`` also the standard error of the ensemble's mean); all
uncertainties are one standard uncertainty (1 sigma).
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from hvisph.config import ConfigError, SPCConfig
from hvisph.plots import equivalence_figure, ld_label, save_figure
from hvisph.studies import runners
from hvisph.studies.calibration import (CALIBRATION_RELATION, SphereCalibration, calibration_from_runs,
                                         load_calibration, sphere_ensembles)
from hvisph.studies.ensemble import ENSEMBLE_ROW_COLUMNS, ensemble_members, ensemble_row, run_ensemble_sweep
from hvisph.studies.study_config import EquivalenceStudyConfig
from hvisph.studies.study_folder import (RUN_COLUMNS, StudyError, build_runs, check_conditions, run_conditions,
                                         usable_depth_mm, write_json, write_table)
from hvisph.studies.sweep import Runner


def mass_ratio(d_eq: float, d_eq_std: float, d_ref: float) -> tuple[float, float]:
    """Mass of the equivalent sphere over the reference mass, ``(d_eq / d_ref)^3``, and its standard
    uncertainty ``3 ratio d_eq_std / d_eq`` (module docstring)."""
    if not (d_eq > 0.0 and d_ref > 0.0):
        raise ValueError(f"d_eq = {d_eq!r}, d_ref = {d_ref!r}: diameters must be > 0")
    if not (math.isfinite(d_eq_std) and d_eq_std >= 0.0):
        raise ValueError(f"d_eq_std = {d_eq_std!r}: must be finite and >= 0")
    ratio = (d_eq / d_ref) ** 3
    return ratio, 3.0 * ratio * d_eq_std / d_eq


def cylinder_configs(base: SPCConfig, ld: Sequence[float], reference_d_mm: float) -> list[SPCConfig]:
    """``base`` with a cylinder of the mass of a ``reference_d_mm`` sphere at each L/D as projectile."""
    return build_runs(base, "ld", ld, lambda x: {
        "projectile.shape": "cylinder", "projectile.d_mm": reference_d_mm, "projectile.ld": x})


def convergence_depth_fraction(path: str | os.PathLike, cfg: SPCConfig) -> float:
    """``depth_uncertainty_fraction`` of a ``convergence.json`` made under the conditions of ``cfg``; refused
    (:class:`ConfigError` naming ``uncertainty.convergence_file``) when unreadable, made under other
    conditions, or without an estimate (a diverging series)."""
    field = "uncertainty.convergence_file"
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
        conditions, fraction = data["conditions"], data["depth_uncertainty_fraction"]
    except (OSError, json.JSONDecodeError, KeyError, TypeError) as exc:
        raise ConfigError([f"{field} = {os.fspath(path)!r}: not a convergence.json of hvisph convergence "
                           f"({type(exc).__name__}: {exc})"]) from None
    check_conditions(conditions, cfg, field, os.fspath(path))
    if not isinstance(fraction, (int, float)) or not math.isfinite(fraction) or fraction < 0:
        raise ConfigError([f"{field} = {os.fspath(path)!r}: its depth_uncertainty_fraction is {fraction!r} (the "
                           "series does not converge): refine further or give uncertainty.depth_fraction"])
    return float(fraction)


def _depth_uncertainty(study: EquivalenceStudyConfig, cfg: SPCConfig) -> tuple[float, str]:
    u = study.uncertainty
    if u.convergence_file is not None:
        return convergence_depth_fraction(u.convergence_file, cfg), u.convergence_file
    if u.depth_fraction is not None:
        return u.depth_fraction, "uncertainty.depth_fraction"
    return 0.0, "none (fit only)"


def cylinder_row(ld: float, records: Sequence[dict], calibration: SphereCalibration, depth_fraction: float,
                 reference_d_mm: float) -> dict[str, Any]:
    """One cylinder's line of the equivalence table: its run (or ensemble, :func:`~hvisph.studies.ensemble.
    ensemble_row`), equivalent sphere and mass ratio, and whether (and why not) it counts in the equivalence.
    The depth's standard uncertainty is ``depth_fraction`` of the depth and, for an ensemble, the standard
    error of its mean, added in quadrature (independent)."""
    row: dict[str, Any] = {"ld": ld, "ld_label": ld_label(ld), **ensemble_row(records)}
    depth = usable_depth_mm(row)
    if depth is None:
        row.update(included=False, note="no crater depth (run failed or no floor on the axis)")
        return row
    row["depth_std_mm"] = math.hypot(depth_fraction * abs(depth), row.get("depth_sem_mm") or 0.0)
    d_eq, d_eq_std = calibration.equivalent_diameter(depth, row["depth_std_mm"])
    row.update(d_eq_mm=d_eq, d_eq_std_mm=d_eq_std)
    if row["unfragmented_core"]:
        row.update(included=False, note="unfragmented core after the bumper (paper section 4.1)")
        return row
    if d_eq <= 0.0:
        row.update(included=False, note="depth below the calibration's intercept: no equivalent sphere")
        return row
    row["mass_ratio"], row["mass_ratio_std"] = mass_ratio(d_eq, d_eq_std, reference_d_mm)
    notes = []
    if row["unfragmented_core"] is None:
        notes.append("fragmentation not assessed")
    if calibration.extrapolates(d_eq):
        notes.append("d_eq outside the calibrated diameters")
    row.update(included=True, note="; ".join(notes) or None)
    return row


EQUIVALENCE_COLUMNS = (
    ("ld", "L/D"), ("ld_label", "L/D (fraction)"), *RUN_COLUMNS[:2], *ENSEMBLE_ROW_COLUMNS,
    ("depth_std_mm", "depth u (mm)"),
    ("d_eq_mm", "equivalent sphere (mm)"), ("d_eq_std_mm", "u (mm)"), ("mass_ratio", "mass ratio"),
    ("mass_ratio_std", "u"), ("included", "in equivalence"), ("note", "note"), *RUN_COLUMNS[2:],
)


def equivalence_study(study: EquivalenceStudyConfig, *, catalog: str | os.PathLike | None = None,
                      runner: Runner | None = None) -> dict[str, Any]:
    """Run the cylinders of ``study`` (and its calibration spheres, unless it names a calibration file) in
    one sweep and write the study folder ``study.out_dir``: ``equivalence.csv``/``.md`` (one row per cylinder),
    ``equivalence.json`` (the returned summary), ``equivalence.png`` (the paper's Fig 9 above Fig 11) and, for
    a calibration run here, ``calibration/`` (:func:`~hvisph.studies.calibration.calibration_from_runs`).

    Everything is checked before any run starts: the runs' configs, the calibration file (and that it was made
    under this study's conditions), the convergence file. ``runner`` defaults to
    :func:`hvisph.studies.runners.run_spc_config`.
    """
    out = Path(study.out_dir)
    cylinders = cylinder_configs(study.spc, study.ld, study.reference_d_mm)
    cylinder_groups = ensemble_members(cylinders, study.ensemble.members, study.ensemble.jitter)
    calibration, sphere_groups = None, []
    if study.calibration.file is not None:
        try:
            calibration = load_calibration(study.calibration.file)
        except ConfigError as exc:
            raise ConfigError([f"calibration.file = {study.calibration.file!r}: {line}" for line in exc.problems],
                              exc.source) from None
        check_conditions(calibration.conditions, cylinders[0], "calibration.file", study.calibration.file)
    else:
        sphere_groups = sphere_ensembles(study.spc, study.calibration.diameters_mm, study.ensemble)
    depth_fraction, depth_source = _depth_uncertainty(study, cylinders[0])

    records = run_ensemble_sweep(sphere_groups + cylinder_groups, runner or runners.run_spc_config, out,
                                 study.sweep, catalog)
    n_spheres = len(sphere_groups)
    if sphere_groups:   # every member a point of the fit
        calibration = calibration_from_runs([c for g in sphere_groups for c in g],
                                            [r for g in records[:n_spheres] for r in g], out / "calibration")
    rows = [cylinder_row(ld, group, calibration, depth_fraction, study.reference_d_mm)
            for ld, group in zip(study.ld, records[n_spheres:])]
    write_table(out / "equivalence", rows, EQUIVALENCE_COLUMNS)
    included = [row for row in rows if row["included"]]
    fit = calibration.fit
    summary = {
        "study": "equivalence",
        "reference_d_mm": study.reference_d_mm,
        "conditions": run_conditions(cylinders[0]),
        "calibration": {"source": calibration.source, "relation": CALIBRATION_RELATION,
                        "slope": fit.slope, "intercept_mm": fit.intercept, "r_squared": fit.r_squared,
                        "d_min_mm": fit.x_min, "d_max_mm": fit.x_max},
        "depth_uncertainty": {"fraction": depth_fraction, "source": depth_source},
        "ensemble": study.ensemble.model_dump(mode="json"),
        "most_massive_equivalent": None if not included else {
            k: max(included, key=lambda row: row["mass_ratio"])[k]
            for k in ("ld", "ld_label", "d_eq_mm", "d_eq_std_mm", "mass_ratio", "mass_ratio_std")},
        "cylinders": rows,
    }
    write_json(out / "equivalence.json", summary)
    if not included:
        raise StudyError(f"equivalence study: no cylinder gave an equivalent sphere; see {out / 'equivalence.md'}")
    fig = equivalence_figure([r["ld"] for r in included], [r["d_eq_mm"] * 1e-3 for r in included],
                             [r["d_eq_std_mm"] * 1e-3 for r in included], d_reference_m=study.reference_d_mm * 1e-3,
                             crater_depths_m=[r["crater_depth_mm"] * 1e-3 for r in included])
    save_figure(fig, out / "equivalence.png")
    return summary
