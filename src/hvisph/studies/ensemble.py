"""Ensembles: the same SPC run on perturbed projectile lattices, and what its crater depth is worth.

A debris cloud is a fragmenting, partly chaotic flow: two runs that differ only in where exactly the
projectile's particles sit (:mod:`hvisph.geometry.fill`, ``lattice_jitter``; physically the same body) can
dig craters that differ by more than a resolution step or a change of shape would. An ensemble runs
``members`` such lattices (seeds 1..n, the same jitter) through the sweep engine and reports the sample
statistics of the crater depth d_k (k = 1..n):

    mean  = sum d_k / n,   s = sqrt(sum (d_k - mean)^2 / (n - 1)),   standard error = s / sqrt(n),

and the 95% confidence interval of the mean, mean +- t_{0.975, n-1} s / sqrt(n) (Student's t). Two ensembles
(e.g. a cylinder and the sphere of equal mass) are compared by Welch's unequal-variance t-test
(:func:`compare_ensembles`): the difference of the means, its standard error sqrt(s_a^2/n_a + s_b^2/n_b),
the Welch-Satterthwaite degrees of freedom and the two-sided p-value.

Two ensembles whose members share their projectile lattices seed by seed -- the same projectile in a larger
or smaller model, as in a sizing study -- are compared pairwise (:func:`paired_difference`): with
D_k = a_k - b_k over the seeds both have, mean(D) = mean(a) - mean(b) when no member is missing, and its
standard error s_D / sqrt(n) drops the scatter the two share (the lattice's), leaving what the change
itself adds: a change of model size is resolved by a few paired members long before two independent
ensembles' means could tell it.

The convergence, calibration, sizing and equivalence studies take an ``[ensemble]`` table too (members,
jitter): each of their runs becomes an ensemble (:func:`ensemble_members`). The calibration fits the line
through every member's point (the fit's scatter and covariance then carry the ensemble spread); the
convergence series, the sizes and the cylinders use each ensemble's mean depth (:func:`ensemble_row`),
and the equivalence adds its standard error to the cylinder's depth uncertainty.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from scipy import stats

from hvisph.config import SPCConfig
from hvisph.io.catalog import FINISHED
from hvisph.studies import runners
from hvisph.studies.study_config import EnsembleStudyConfig, SweepSettings
from hvisph.studies.study_folder import (RUN_COLUMNS, StudyError, run_conditions, run_row, run_study_sweep,
                                         study_from, usable_depth_mm, write_json, write_table)
from hvisph.studies.sweep import Runner

ENSEMBLE_COLUMNS = (("seed", "seed"), *RUN_COLUMNS)
CONFIDENCE = 0.95


def sample_statistics(depths: Sequence[float]) -> dict[str, float]:
    """n, mean, sample standard deviation, standard error, 95% confidence half-width, min and max of
    ``depths`` (module docstring); at least two values."""
    d = np.asarray(depths, dtype=float)
    if d.size < 2 or not np.all(np.isfinite(d)):
        raise ValueError(f"sample statistics need at least two finite values, got {list(d)}")
    s = float(d.std(ddof=1))
    sem = s / math.sqrt(d.size)
    return {"n": int(d.size), "mean": float(d.mean()), "std": s, "standard_error": sem,
            "ci95_half_width": float(stats.t.ppf(0.5 + CONFIDENCE / 2, d.size - 1)) * sem,
            "min": float(d.min()), "max": float(d.max())}


def compare_ensembles(a: Sequence[float], b: Sequence[float]) -> dict[str, float]:
    """Welch's t-test of mean(a) - mean(b) (module docstring): difference, its standard error, t, degrees
    of freedom and the two-sided p-value."""
    sa, sb = sample_statistics(a), sample_statistics(b)
    va, vb = sa["standard_error"] ** 2, sb["standard_error"] ** 2
    diff = sa["mean"] - sb["mean"]
    se = math.sqrt(va + vb)
    dof = (va + vb) ** 2 / (va**2 / (sa["n"] - 1) + vb**2 / (sb["n"] - 1))
    t = diff / se if se > 0.0 else math.copysign(math.inf, diff)
    return {"difference": diff, "standard_error": se, "t": t, "dof": dof,
            "p_two_sided": float(2.0 * stats.t.sf(abs(t), dof))}


def paired_difference(a: Mapping[int, float], b: Mapping[int, float]) -> dict[str, float]:
    """Mean and standard error of the seed-by-seed differences ``a[k] - b[k]`` over the seeds both map
    (module docstring), and their count n; at least two common seeds."""
    common = sorted(set(a) & set(b))
    if len(common) < 2:
        raise ValueError(f"a paired difference needs two common seeds or more, got {common}")
    stat = sample_statistics([a[k] - b[k] for k in common])
    return {"n": stat["n"], "mean": stat["mean"], "standard_error": stat["standard_error"]}


def depths_by_seed(seeds: Sequence[int], rows: Sequence[Mapping[str, Any]]) -> dict[int, float]:
    """Crater depth (mm) by lattice seed of the members (run-table rows, in the order of ``seeds``) that
    gave one, for :func:`paired_difference`."""
    depths = {int(seed): usable_depth_mm(row) for seed, row in zip(seeds, rows)}
    return {seed: d for seed, d in depths.items() if d is not None}


def ensemble_members(configs: Sequence[SPCConfig], members: int, jitter: float) -> list[list[SPCConfig]]:
    """Each of ``configs`` as an ensemble: itself alone (``members = 1``, the regular lattice) or ``members``
    copies on perturbed lattices, seeds 1..members, ``jitter`` spacings (module docstring)."""
    if members == 1:
        return [[cfg] for cfg in configs]
    return [[cfg.with_overrides(**{"projectile.lattice_jitter": jitter, "projectile.lattice_seed": seed})
             for seed in range(1, members + 1)] for cfg in configs]


def run_ensemble_sweep(groups: Sequence[Sequence[SPCConfig]], runner: Runner, out_dir: str | os.PathLike,
                       sweep: SweepSettings, catalog: str | os.PathLike | None = None) -> list[list[dict]]:
    """Every member of every ensemble in one sweep (:func:`~hvisph.studies.study_folder.run_study_sweep`);
    the catalog records grouped as ``groups``."""
    records = run_study_sweep([cfg for group in groups for cfg in group], runner, out_dir, sweep, catalog)
    grouped, start = [], 0
    for group in groups:
        grouped.append(records[start:start + len(group)])
        start += len(group)
    return grouped


#: run-table columns averaged over an ensemble's members (the others: see :func:`ensemble_row`)
_MEAN_COLUMNS = ("crater_diameter_mm", "tip_velocity_km_s", "largest_fragment_fraction")


def ensemble_row(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """One run-table row (:data:`~hvisph.studies.study_folder.RUN_COLUMNS`) for an ensemble's catalog records.

    A single record is its :func:`~hvisph.studies.study_folder.run_row`. For several: ``crater_depth_mm`` is
    the mean over the members that gave a depth, with ``depth_spread_mm`` (sample standard deviation) and
    ``depth_sem_mm`` (standard error of the mean) and ``members`` (members with a depth / members); status
    finished when two members or more gave a depth; diameter, debris tip and largest fragment averaged over
    them, energy error their largest, unfragmented core when any member has one; the first error.
    """
    rows = [run_row(r) for r in records]
    if len(rows) == 1:
        return rows[0]
    ok = [row for row in rows if usable_depth_mm(row) is not None]
    out: dict[str, Any] = {key: None for key, _ in RUN_COLUMNS}
    out["members"] = f"{len(ok)}/{len(rows)}"
    out["error"] = next((row["error"] for row in rows if row.get("error")), None)
    dirs = [row.get("run_dir") for row in rows]
    out["run_dir"] = os.path.commonpath(dirs) if all(dirs) else None
    if len(ok) < 2:
        out["status"] = "failed"
        return out
    stat = sample_statistics([usable_depth_mm(row) for row in ok])
    out.update(status=FINISHED, crater_depth_mm=stat["mean"], depth_spread_mm=stat["std"],
               depth_sem_mm=stat["standard_error"], n_particles=ok[0]["n_particles"],
               energy_error=max(row["energy_error"] for row in ok), stop_reason=ok[0]["stop_reason"])
    for key in _MEAN_COLUMNS:
        values = [row[key] for row in ok if isinstance(row.get(key), (int, float))]
        out[key] = float(np.mean(values)) if values else None
    cores = [row["unfragmented_core"] for row in ok if row.get("unfragmented_core") is not None]
    out["unfragmented_core"] = any(cores) if cores else None
    return out


def depth_errors_m(rows: Sequence[Mapping[str, Any]]) -> list[float] | None:
    """The standard errors of the rows' mean depths (m, :func:`ensemble_row`'s ``depth_sem_mm``), for a
    study figure's error bars; None when any row is a single run."""
    errors = [row.get("depth_sem_mm") for row in rows]
    if not errors or not all(isinstance(e, (int, float)) and math.isfinite(e) for e in errors):
        return None
    return [e * 1e-3 for e in errors]


#: extra columns of a study table whose rows are ensembles
ENSEMBLE_ROW_COLUMNS = (("members", "members"), ("depth_spread_mm", "depth spread (mm)"),
                        ("depth_sem_mm", "depth standard error (mm)"))


def ensemble_study(base_cfg: SPCConfig, members: int | None = None, jitter: float | None = None,
                   out_dir: str | os.PathLike | None = None, *,
                   sweep: SweepSettings | Mapping[str, Any] | None = None,
                   catalog: str | os.PathLike | None = None, runner: Runner | None = None) -> dict[str, Any]:
    """Run ``base_cfg`` on ``members`` perturbed projectile lattices and write the study folder ``out_dir``
    (default studies/ensemble): ``ensemble.csv``/``.md`` (one row per member) and ``ensemble.json`` (the
    returned summary: ``crater_depth_mm`` statistics of :func:`sample_statistics`, the runs).

    Arguments left None take the defaults of :class:`~hvisph.studies.study_config.EnsembleStudyConfig`.
    Raises :class:`StudyError` (after writing the run table) when fewer than two members give a depth.
    """
    study = study_from(EnsembleStudyConfig, spc=base_cfg, members=members, jitter=jitter, out_dir=out_dir,
                       sweep=sweep)
    configs = ensemble_members([study.spc], study.members, study.jitter)[0]
    records = run_study_sweep(configs, runner or runners.run_spc_config, study.out_dir, study.sweep, catalog)
    rows = [{"seed": c.projectile.lattice_seed, **run_row(r)} for c, r in zip(configs, records)]
    out = Path(study.out_dir)
    write_table(out / "ensemble", rows, ENSEMBLE_COLUMNS)
    depths = [d for d in (usable_depth_mm(row) for row in rows) if d is not None]
    if len(depths) < 2:
        raise StudyError(f"ensemble: {len(depths)} of {len(rows)} members gave a crater depth, two are needed; "
                         f"see {out / 'ensemble.md'}")
    summary = {
        "study": "ensemble",
        "conditions": run_conditions(configs[0]),
        "projectile": study.spc.projectile.model_dump(mode="json"),
        "jitter": study.jitter,
        "members": study.members,
        "crater_depth_mm": sample_statistics(depths),
        "runs": rows,
    }
    write_json(out / "ensemble.json", summary)
    return summary
