"""Study settings: pydantic models of the convergence, calibration and equivalence studies and their TOML file.

Same conventions as the run configs (:mod:`hvisph.config.base`): unknown keys refused, strict types, keys carry
their unit (``resolutions_mm``, ``diameters_mm``, ``reference_d_mm``), and every problem is reported at once as
a :class:`~hvisph.config.ConfigError` line ``field.path = value: rule``. A study holds a base SPC run config
(table ``[spc]``, any key of ``hvisph spc``'s TOML); the study sets the projectile of each run from it.

The equivalence study file (``hvisph equivalence STUDY.toml``) is documented by :data:`EQUIVALENCE_TEMPLATE`
(printed by ``hvisph equivalence --template``). Relative paths in it are relative to the current directory.
"""

from __future__ import annotations

import os
import re
from typing import Annotated, Any, Literal, Self

from pydantic import AfterValidator, BeforeValidator, Field, model_validator
from pydantic_core import PydanticCustomError

from hvisph.config import ConfigModel, SPCConfig
from hvisph.config.base import LengthOverDiameter, PathString
from hvisph.config.errors import Problem, rule_error
from hvisph.geometry.fill import MAX_JITTER

#: the paper's convergence criterion (seed paper section 3.4; docs/physics.md, Sources): crater depth within
#: 5 % between resolutions
PAPER_CONVERGENCE_TOLERANCE = 0.05
#: the paper's sphere diameters are not listed; 4-9 mm brackets the equivalent spheres of its Fig 11
DEFAULT_DIAMETERS_MM = (4.0, 5.0, 6.0, 7.0, 8.0, 9.0)
#: L/D of the paper's cylinders (Figs 9, 11), plus the rods 2 and 3 that may keep an unfragmented core (Fig 7)
DEFAULT_LD = (1 / 3, 2 / 3, 1.0, 4 / 3, 5 / 3, 2.0, 3.0)
DEFAULT_RESOLUTIONS_MM = (0.5, 0.4, 0.3)
#: ensemble size and lattice jitter (spacings): 8 members give the standard error to within ~25%
#: (the relative standard error of a sample standard deviation, 1/sqrt(2(n - 1))); a tenth of a spacing
#: moves no particle past a neighbour's kernel support yet breaks the lattice's symmetries
DEFAULT_ENSEMBLE_MEMBERS = 8
DEFAULT_ENSEMBLE_JITTER = 0.1

_ADDRESS = re.compile(r"^[a-z][a-z0-9+.-]*://\S+$")


def _list_to_tuple(value):
    return tuple(value) if isinstance(value, list) else value


PositiveFloat = Annotated[float, Field(gt=0.0)]
PositiveList = Annotated[tuple[PositiveFloat, ...], BeforeValidator(_list_to_tuple)]
LDList = Annotated[tuple[LengthOverDiameter, ...], BeforeValidator(_list_to_tuple)]


def _scheduler_address(value: str) -> str:
    if not _ADDRESS.match(value):
        raise PydanticCustomError("scheduler_address", "must be a scheduler address such as tcp://HOST:8786")
    return value


SchedulerAddress = Annotated[str, AfterValidator(_scheduler_address)]


#: why a sphere calibration needs three diameters
LINE_FIT_NEEDS = "a line fit with an error estimate needs three points"


def _require_distinct(name: str, values: tuple[float, ...], fewest: int, why: str) -> None:
    """Refuse (a rule error naming ``name``) fewer than ``fewest`` values or a repeated value."""
    problems: list[Problem] = []
    if len(values) < fewest:
        problems.append((name, list(values), f"needs at least {fewest} values: {why}"))
    repeated = sorted({v for v in values if values.count(v) > 1})
    if repeated:
        problems.append((name, list(values), f"values must be distinct; repeated: {repeated}"))
    if problems:
        raise rule_error(problems)


def paper_sphere_base() -> SPCConfig:
    """The SPC model of the paper's Fig 5 convergence study: a 6 mm sphere (otherwise the SPC defaults)."""
    return SPCConfig().with_overrides(**{"projectile.shape": "sphere"})


class SweepSettings(ConfigModel):
    """Where and how the runs of a study go (:func:`hvisph.studies.sweep.run_sweep`).

    ``scheduler``: left out, a LocalCluster of ``workers`` processes on this machine; else the address of a
    running Dask scheduler (``tcp://HEAD:8786``, docs/cluster.md). ``threads_per_run``: Numba threads of each
    run (``numerics.threads``, not part of the run's hash); about cores / runs at once per machine.
    ``journal_mode``: ``"delete"`` when workers on several hosts share the catalog (docs/cluster.md).
    """

    scheduler: SchedulerAddress | None = Field(None, description="scheduler address such as tcp://HEAD:8786")
    workers: int = Field(2, ge=1, description="LocalCluster worker processes (runs at once)")
    threads_per_run: int = Field(1, ge=1, description="Numba threads of each run")
    journal_mode: Literal["wal", "delete"] = "wal"
    retry_failed: bool = False
    progress: bool = True


class EnsembleSettings(ConfigModel):
    """Each run of a study as an ensemble of ``members`` perturbed projectile lattices (1: the single run on
    the regular lattice; :mod:`hvisph.studies.ensemble`)."""

    members: int = Field(1, ge=1, description="runs per study point (1: the regular lattice alone)")
    jitter: float = Field(DEFAULT_ENSEMBLE_JITTER, gt=0.0, le=MAX_JITTER,
                          description="lattice jitter of every member, in particle spacings")


class ConvergenceStudyConfig(ConfigModel):
    """Crater depth against particle spacing (the paper's Fig 5, section 3.4).

    ``resolutions_mm``: at least three distinct spacings (three give the observed order of convergence and a
    Richardson extrapolation, :func:`hvisph.studies.convergence.richardson`). ``tolerance``: the paper's
    criterion, relative change of the crater depth between the two finest runs.
    """

    out_dir: PathString = "studies/convergence"
    spc: SPCConfig = Field(default_factory=paper_sphere_base)
    resolutions_mm: PositiveList = DEFAULT_RESOLUTIONS_MM
    tolerance: float = Field(PAPER_CONVERGENCE_TOLERANCE, gt=0.0, lt=1.0)
    ensemble: EnsembleSettings = Field(default_factory=EnsembleSettings)
    sweep: SweepSettings = Field(default_factory=SweepSettings)

    @model_validator(mode="after")
    def _three_spacings(self) -> Self:
        _require_distinct("resolutions_mm", self.resolutions_mm, 3,
                          "the observed order of convergence needs three resolutions")
        return self


#: the model sizes a sizing study can grow (seed paper 3.2-3.3, Fig 3): parameter -> SPC config field (mm)
SIZING_PARAMETERS = {
    "opening": "blocker.opening_radius_mm",
    "core-radius": "rear_wall.sph_core_radius_mm",
    "core-depth": "rear_wall.sph_core_depth_mm",
    "fe-radius": "rear_wall.fe_radius_mm",
    "fe-depth": "rear_wall.fe_depth_mm",
}
#: relative change of the crater depth under which a size counts as large enough (the paper's 5 % criterion)
DEFAULT_SIZING_TOLERANCE = PAPER_CONVERGENCE_TOLERANCE


class SizingStudyConfig(ConfigModel):
    """Grow one size of the SPC model until the crater depth stops changing: the paper's trial and error for the
    blocker opening (its Fig 3), the rear wall's SPH core and its FE far field (seed paper 3.2-3.3).

    ``parameter`` names the size (:data:`SIZING_PARAMETERS`), ``values_mm`` the sizes tried (at least three,
    distinct); ``tolerance`` the relative change of the crater depth between successive sizes under which the
    smaller one is large enough. Growing the opening also grows the SPH core radius to the opening where it
    is smaller (the core must hold what comes through, a rule of the SPC config).
    """

    out_dir: PathString = "studies/sizing"
    spc: SPCConfig = Field(default_factory=SPCConfig)
    parameter: Literal["opening", "core-radius", "core-depth", "fe-radius", "fe-depth"] = "opening"
    values_mm: PositiveList = (3.0, 4.0, 5.0, 6.0, 8.0)
    tolerance: float = Field(DEFAULT_SIZING_TOLERANCE, gt=0.0, lt=1.0)
    ensemble: EnsembleSettings = Field(default_factory=EnsembleSettings)
    sweep: SweepSettings = Field(default_factory=SweepSettings)

    @model_validator(mode="after")
    def _three_sizes(self) -> Self:
        _require_distinct("values_mm", self.values_mm, 3, "a size is chosen when two larger ones agree with it")
        return self


class EnsembleStudyConfig(ConfigModel):
    """One SPC run on ``members`` perturbed projectile lattices (:mod:`hvisph.studies.ensemble`): seeds 1..n,
    each particle moved by up to ``jitter`` particle spacings per coordinate (``projectile.lattice_jitter``).
    """

    out_dir: PathString = "studies/ensemble"
    spc: SPCConfig = Field(default_factory=SPCConfig)
    members: int = Field(DEFAULT_ENSEMBLE_MEMBERS, ge=2, description="runs (a spread needs two)")
    jitter: float = Field(DEFAULT_ENSEMBLE_JITTER, gt=0.0, le=MAX_JITTER,
                          description="lattice jitter of every member, in particle spacings")
    sweep: SweepSettings = Field(default_factory=SweepSettings)


class CalibrationStudyConfig(ConfigModel):
    """Crater depth of spheres against their diameter, fitted by a line (the paper's Fig 10, R^2 = 0.99).

    ``diameters_mm``: at least three distinct diameters (a line and its scatter need three points).
    ``confidence_level``: of the confidence band of the fitted mean drawn in the figure.
    """

    out_dir: PathString = "studies/calibration"
    spc: SPCConfig = Field(default_factory=paper_sphere_base)
    diameters_mm: PositiveList = DEFAULT_DIAMETERS_MM
    confidence_level: float = Field(0.95, gt=0.0, lt=1.0)
    ensemble: EnsembleSettings = Field(default_factory=EnsembleSettings)
    sweep: SweepSettings = Field(default_factory=SweepSettings)

    @model_validator(mode="after")
    def _three_diameters(self) -> Self:
        _require_distinct("diameters_mm", self.diameters_mm, 3, LINE_FIT_NEEDS)
        return self


class CalibrationSource(ConfigModel):
    """The sphere calibration of an equivalence study: a calibration file written by ``hvisph calibrate``
    (``file``), or sphere diameters run within the study (``diameters_mm``); exactly one of the two."""

    file: PathString | None = None
    diameters_mm: PositiveList | None = None

    @model_validator(mode="after")
    def _one_source(self) -> Self:
        if (self.file is None) == (self.diameters_mm is None):
            raise rule_error([("file", self.file, "give either file or diameters_mm (exactly one)")])
        if self.diameters_mm is not None:
            _require_distinct("diameters_mm", self.diameters_mm, 3, LINE_FIT_NEEDS)
        return self


class UncertaintySettings(ConfigModel):
    """Uncertainty of each cylinder's crater depth, independent of the calibration fit, propagated into the
    equivalent sphere: ``depth_fraction`` (a fraction of the depth, e.g. 0.05, the paper's convergence
    criterion) or ``convergence_file`` (the ``convergence.json`` of ``hvisph convergence`` at the study's
    conditions, whose ``depth_uncertainty_fraction`` is used); neither: only the fit's uncertainty."""

    depth_fraction: float | None = Field(None, ge=0.0, lt=1.0)
    convergence_file: PathString | None = None

    @model_validator(mode="after")
    def _at_most_one(self) -> Self:
        if self.depth_fraction is not None and self.convergence_file is not None:
            raise rule_error([("depth_fraction", self.depth_fraction,
                               "give depth_fraction or convergence_file, not both")])
        return self


class EquivalenceStudyConfig(ConfigModel):
    """Cylinders of the mass of a ``reference_d_mm`` sphere at each L/D, their crater depths turned into the
    diameter of the sphere that digs the same crater (the paper's Figs 9 and 11; L/D = 5/3 came out as a 72 %
    more massive sphere). ``ld`` entries are numbers or fractions written as strings (``"5/3"``)."""

    out_dir: PathString = "studies/equivalence"
    spc: SPCConfig = Field(default_factory=SPCConfig)
    reference_d_mm: float = Field(6.0, gt=0.0, description="cylinders weigh as much as a sphere of this diameter")
    ld: LDList = DEFAULT_LD
    calibration: CalibrationSource = Field(default_factory=lambda: CalibrationSource(diameters_mm=DEFAULT_DIAMETERS_MM))
    uncertainty: UncertaintySettings = Field(default_factory=UncertaintySettings)
    ensemble: EnsembleSettings = Field(default_factory=EnsembleSettings)
    sweep: SweepSettings = Field(default_factory=SweepSettings)

    @model_validator(mode="after")
    def _cylinders(self) -> Self:
        _require_distinct("ld", self.ld, 1, "at least one cylinder")
        return self


def load_equivalence_study(path: str | os.PathLike, **overrides: Any) -> EquivalenceStudyConfig:
    """The study of the TOML file ``path`` with ``overrides`` (dotted keys, None skipped, as
    :meth:`~hvisph.config.ConfigModel.with_overrides`) applied; every problem is a :class:`ConfigError`."""
    study = EquivalenceStudyConfig.from_toml(path)
    return study.with_overrides(**overrides) if any(v is not None for v in overrides.values()) else study


EQUIVALENCE_TEMPLATE = """\
# hvisph equivalence study: cylinders of the mass of a sphere, and the sphere that digs the same crater.
# Every key is optional; the values shown are the defaults unless marked "example".
# Run:  hvisph equivalence study.toml      (sweep options on the command line override [sweep])

out_dir = "studies/equivalence"      # study folder: tables, summary, figures, catalog, run folders
reference_d_mm = 6.0                 # every cylinder weighs as much as a sphere of this diameter
ld = ["1/3", "2/3", 1, "4/3", "5/3", 2, 3]   # cylinder length over diameter (numbers or "p/q")

[spc]                # the base SPC run: any key of `hvisph spc --config`; shape, d_mm and ld are set per run
resolution_mm = 0.3  # example (default 0.2); the calibration must have been run at the same resolution
t_end_us = 40.0      # example (default 50)

[calibration]        # exactly one of:
diameters_mm = [4, 5, 6, 7, 8, 9]    # run these spheres in this study (same conditions as the cylinders)
# file = "studies/calibration/calibration.json"   # or use a calibration written by `hvisph calibrate`

[uncertainty]        # independent uncertainty of each cylinder's crater depth (at most one; none: fit only)
# depth_fraction = 0.05                            # e.g. the paper's 5 % convergence criterion
# convergence_file = "studies/convergence/convergence.json"

[ensemble]           # each run as an ensemble of perturbed projectile lattices (`hvisph ensemble`)
members = 1                          # 1: the single run on the regular lattice; e.g. 8
jitter = 0.1                         # lattice jitter of every member, in particle spacings

[sweep]
# scheduler = "tcp://head:8786"      # left out: a LocalCluster on this machine
workers = 2                          # LocalCluster worker processes (runs at once)
threads_per_run = 1                  # Numba threads of each run (about cores / workers)
journal_mode = "wal"                 # "delete" when workers on several hosts share the catalog
retry_failed = false                 # run failed runs of an earlier attempt again
"""

