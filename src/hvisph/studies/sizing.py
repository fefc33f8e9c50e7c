"""Sizing studies: grow one size of the SPC model until the crater depth stops changing (seed paper 3.2-3.3).

The paper chose the blocker opening, the SPH part of the rear wall and its FE part "by trial and error ...
until consistency in the crater depth was reached" (its Fig 3 for the opening). A sizing study runs the
same SPC model at several values v_1 < ... < v_n of one size (:data:`~hvisph.studies.study_config.
SIZING_PARAMETERS`), all at once through the sweep engine, and chooses

    v* = the smallest v_k (k < n) with |d_j - d_n| <= tol |d_n| for every j >= k,

the size from which on every larger model digs the same crater as the largest one, within the tolerance
(default 5 %, the paper's convergence criterion). When only the largest size passes, nothing is chosen: the
crater still changes at the top of the range, and the study says so (extend ``values_mm``).

On ensembles (``[ensemble] members > 1``) d_j is the members' mean, and the change from the largest size
carries its standard error from the seed-by-seed differences (the members of every size share their
projectile lattices; :func:`~hvisph.studies.ensemble.paired_difference`), over |d_n|: a change well above it
is the model size's, one within it is not resolved by the members run.

Growing the opening also grows the SPH core radius to the opening where it is smaller (the SPC config
requires the core to hold the debris that comes through).
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hvisph.config import SPCConfig
from hvisph.plots import save_figure, sizing_figure
from hvisph.studies import runners
from hvisph.studies.ensemble import (ENSEMBLE_ROW_COLUMNS, depth_errors_m, depths_by_seed, ensemble_members,
                                     ensemble_row, paired_difference, run_ensemble_sweep)
from hvisph.studies.study_config import SIZING_PARAMETERS, EnsembleSettings, SizingStudyConfig, SweepSettings
from hvisph.studies.study_folder import (RUN_COLUMNS, StudyError, build_runs, run_conditions, run_row, study_from,
                                         usable_depth_mm, write_json, write_table)
from hvisph.studies.sweep import Runner

SIZING_COLUMNS = (("value_mm", "size (mm)"), *RUN_COLUMNS[:2], *ENSEMBLE_ROW_COLUMNS,
                  ("change_from_largest", "change from the largest"),
                  ("change_sem", "its standard error (paired by seed)"), *RUN_COLUMNS[2:])


def chosen_size(values: Sequence[float], depths: Sequence[float], tolerance: float) -> float | None:
    """v* of the module docstring for sizes ``values`` (any order) and their crater depths; None when only
    the largest size is within ``tolerance`` of itself."""
    if not 0.0 < tolerance < 1.0:
        raise ValueError(f"tolerance = {tolerance!r}: must be a fraction in (0, 1)")
    v = np.asarray(values, dtype=float)
    d = np.asarray(depths, dtype=float)
    if v.size != d.size or v.size < 2:
        raise ValueError(f"values ({v.size}) and depths ({d.size}) must pair up, at least two of them")
    order = np.argsort(v)
    v, d = v[order], d[order]
    within = np.abs(d - d[-1]) <= tolerance * abs(d[-1])
    k = v.size - 1
    while k > 0 and within[k - 1]:
        k -= 1
    return None if k == v.size - 1 else float(v[k])


def _overrides(parameter: str, base: SPCConfig):
    field = SIZING_PARAMETERS[parameter]

    def of(value: float) -> dict[str, Any]:
        out = {field: value}
        if parameter == "opening" and base.rear_wall.sph_core_radius_mm < value:
            out["rear_wall.sph_core_radius_mm"] = value
        return out

    return of


def _paired_change_sem(members: Mapping[int, float], largest_members: Mapping[int, float],
                       largest: float) -> float | None:
    """Standard error of the change from the largest size, paired by seed, over |d_n| (module docstring);
    None for single runs or fewer than two common seeds."""
    if not largest or len(set(members) & set(largest_members)) < 2:
        return None
    return paired_difference(members, largest_members)["standard_error"] / abs(largest)


def sizing_study(base_cfg: SPCConfig, parameter: str | None = None, values_mm: Sequence[float] | None = None,
                 out_dir: str | os.PathLike | None = None, *, tolerance: float | None = None,
                 sweep: SweepSettings | Mapping[str, Any] | None = None, catalog: str | os.PathLike | None = None,
                 runner: Runner | None = None,
                 ensemble: EnsembleSettings | Mapping[str, Any] | None = None) -> dict[str, Any]:
    """Run ``base_cfg`` at each size of ``parameter`` and write the study folder ``out_dir`` (default
    studies/sizing): ``sizing.csv``/``.md``, ``sizing.json`` (the returned summary, with ``chosen_mm``) and
    ``sizing.png`` (crater depth against the size, like the paper's Fig 3).

    Arguments left None take the defaults of :class:`~hvisph.studies.study_config.SizingStudyConfig`, which
    validates them all, and every run config, before any run starts. ``runner`` defaults to
    :func:`hvisph.studies.runners.run_spc_config`. Raises :class:`StudyError` (after writing the run table)
    when fewer than three runs give a crater depth. With ``ensemble.members > 1`` each size is an ensemble
    and its depth the members' mean (:func:`~hvisph.studies.ensemble.ensemble_row`).
    """
    study = study_from(SizingStudyConfig, spc=base_cfg, parameter=parameter, values_mm=values_mm, out_dir=out_dir,
                       tolerance=tolerance, sweep=sweep, ensemble=ensemble)
    configs = build_runs(study.spc, "values_mm", study.values_mm, _overrides(study.parameter, study.spc))
    groups = ensemble_members(configs, study.ensemble.members, study.ensemble.jitter)
    records = run_ensemble_sweep(groups, runner or runners.run_spc_config, study.out_dir, study.sweep, catalog)
    out = Path(study.out_dir)
    order = np.argsort(study.values_mm)
    rows = [{"value_mm": study.values_mm[k], **ensemble_row(records[k])} for k in order]
    members = [depths_by_seed([c.projectile.lattice_seed for c in groups[k]], [run_row(r) for r in records[k]])
               for k in order]
    usable = [k for k, row in enumerate(rows) if usable_depth_mm(row) is not None]
    if usable:
        top = usable[-1]
        largest = usable_depth_mm(rows[top])
        for k in usable:
            rows[k]["change_from_largest"] = abs(usable_depth_mm(rows[k]) - largest) / abs(largest) if largest else None
            rows[k]["change_sem"] = None if k == top else _paired_change_sem(members[k], members[top], largest)
    usable = [rows[k] for k in usable]
    write_table(out / "sizing", rows, SIZING_COLUMNS)
    if len(usable) < 3:
        raise StudyError(f"sizing study: {len(usable)} of {len(rows)} runs gave a crater depth, three are needed; "
                         f"see {out / 'sizing.md'}")
    values = [row["value_mm"] for row in usable]
    depths = [usable_depth_mm(row) for row in usable]
    chosen = chosen_size(values, depths, study.tolerance)
    summary = {
        "study": "sizing",
        "parameter": study.parameter,
        "config_field": SIZING_PARAMETERS[study.parameter],
        "conditions": run_conditions(configs[0]),
        "projectile": study.spc.projectile.model_dump(mode="json"),
        "tolerance": study.tolerance,
        "ensemble": study.ensemble.model_dump(mode="json"),
        "chosen_mm": chosen,
        "converged": chosen is not None,
        "largest_mm": values[-1],
        "largest_crater_depth_mm": depths[-1],
        "runs": rows,
    }
    write_json(out / "sizing.json", summary)
    fig = sizing_figure(values, [d * 1e-3 for d in depths], tolerance=study.tolerance, chosen=chosen,
                        xlabel=f"{study.parameter} (mm)", errors_m=depth_errors_m(usable))
    save_figure(fig, out / "sizing.png")
    return summary
