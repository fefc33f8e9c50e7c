"""Whipple shield ballistic-limit (performance) equations: critical sphere diameter dc.

Christiansen, IJIE 14 (1993); NASA/TM-2009-214785 eqs 4-21..4-26. Units cm, g/cm^3, km/s, ksi;
Vn = V cos(theta), sigma = rear-wall yield stress::

    ballistic     (Vn <= 3):  dc = [(tw (sigma/40)^(1/2) + tb)
                                    / (0.6 cos(theta)^(5/3) rho_p^(1/2) V^(2/3))]^(18/19)
    hypervelocity (Vn >= 7):  dc = 3.918 tw^(2/3) rho_p^(-1/3) rho_b^(-1/9) Vn^(-2/3) S^(1/3) (sigma/70)^(1/3)
    shatter   (3 < Vn < 7):   dc = dc_ballistic(Vn = 3) (1.75 - Vn/4) + dc_hyper(Vn = 7) (Vn/4 - 0.75)

The published shatter formula has the two end values written out with 1.248 = 0.6 3^(2/3) and
1.071 = 3.918 7^(-2/3); it is evaluated here as the linear interpolation it is, so the regimes join
exactly. For theta > 65 deg the limit at 65 deg is used.

Thin-bumper variant (Reimerdes, Noelke & Schaefer, IJIE 33 (2006) 645-654; Handbook 4-27..4-34):
the hypervelocity dc is multiplied by F2*^(-2/3), with x = (tb/d) / (tb/d)_crit,
(tb/d)_crit = 0.25 rho_p/rho_b (S/d < 30) or 0.20 rho_p/rho_b (S/d >= 30) and

    F2* = 1 for x >= 1,   F2* = rSD - 2 (rSD - 1) x + (rSD - 1) x^2   for x < 1,
    rSD = tw(tb = 0) / tw(tb at crit)   at Vn = 7 km/s,

where tw(tb = 0) is the single wall that just stops the sphere, 1.8 P_inf (Cour-Palais, rear-wall
alloy), and tw(tb at crit) the Whipple design rear wall. F2* depends on d, so dc is the root of
d = dc_hyper F2*(d)^(-2/3).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hvisph.shielding.crater import PERFORATION_FACTOR, crater_depth_cgs
from hvisph.shielding.design import bumper_coefficient, rear_wall_thickness_cgs
from hvisph.shielding.spacing import Spacing, equation_standoff_cm, require_spacing
from hvisph.shielding.targets import TargetMaterial, target_material
from hvisph.shielding.validity import (
    capped_obliquity_deg,
    require_obliquity,
    require_positive,
    standoff_ratio_warnings,
)

#: normal velocities (km/s) bounding the shatter regime
BALLISTIC_LIMIT_KM_S = 3.0
HYPERVELOCITY_LIMIT_KM_S = 7.0
#: stated validity: tb rho_b / (d rho_p) >= 0.18
MIN_BUMPER_RATIO = 0.18


@dataclass(frozen=True)
class BallisticLimit:
    """Critical sphere diameter of a Whipple shield at one impact condition (lengths mm)."""

    critical_diameter_mm: float
    regime: str
    normal_velocity_km_s: float
    obliquity_used_deg: float
    standoff_equation_mm: float
    equation_spacing: str
    rear_wall_yield_ksi: float
    thin_bumper: bool
    f2_star: float
    warnings: list[str] = field(default_factory=list)


@dataclass(frozen=True)
class _Shield:
    """Shield and projectile in the equations' units (cm, g/cm^3, ksi)."""

    tb: float
    tw: float
    s: float
    rho_p: float
    rho_b: float
    sigma: float
    rear_wall: TargetMaterial


def regime_name(vn_km_s: float) -> str:
    """'ballistic' (Vn <= 3), 'shatter' (3 < Vn < 7) or 'hypervelocity' (Vn >= 7 km/s)."""
    if vn_km_s <= BALLISTIC_LIMIT_KM_S:
        return "ballistic"
    if vn_km_s < HYPERVELOCITY_LIMIT_KM_S:
        return "shatter"
    return "hypervelocity"


def ballistic_limit(
    tb_mm: float,
    tw_mm: float,
    standoff_mm: float,
    v_km_s: float,
    *,
    obliquity_deg: float = 0.0,
    rho_p_g_cm3: float = 2.70,
    rho_b_g_cm3: float = 2.70,
    rear_wall: str | TargetMaterial = "6061-T6",
    yield_ksi: float | None = None,
    thin_bumper: bool = False,
    standoff_measured: Spacing = "overall",
    equation_spacing: Spacing = "overall",
) -> BallisticLimit:
    """Critical sphere diameter for bumper ``tb_mm``, rear wall ``tw_mm`` at ``standoff_mm``.

    ``yield_ksi`` overrides the yield stress of the ``rear_wall`` alloy; ``thin_bumper`` selects the
    Reimerdes et al. (2006) variant. See :mod:`hvisph.shielding.spacing` for the two spacing switches.
    """
    tb = require_positive("tb_mm", tb_mm) / 10.0
    tw = require_positive("tw_mm", tw_mm) / 10.0
    standoff_cm = require_positive("standoff_mm", standoff_mm) / 10.0
    v = require_positive("v_km_s", v_km_s)
    theta = require_obliquity("obliquity_deg", obliquity_deg)
    material = target_material(rear_wall)
    shield = _Shield(
        tb=tb,
        tw=tw,
        s=equation_standoff_cm(
            standoff_cm,
            tb,
            require_spacing("standoff_measured", standoff_measured),
            require_spacing("equation_spacing", equation_spacing),
        ),
        rho_p=require_positive("rho_p_g_cm3", rho_p_g_cm3),
        rho_b=require_positive("rho_b_g_cm3", rho_b_g_cm3),
        sigma=require_positive("yield_ksi", material.yield_ksi if yield_ksi is None else yield_ksi),
        rear_wall=material,
    )

    theta_used, warnings = capped_obliquity_deg(theta)
    cos_t = math.cos(math.radians(theta_used))
    vn = v * cos_t
    dc, f2 = _critical_diameter_cgs(shield, vn, cos_t, thin_bumper)

    warnings += standoff_ratio_warnings(shield.s, dc)
    bumper_ratio = shield.tb * shield.rho_b / (dc * shield.rho_p)
    if bumper_ratio < MIN_BUMPER_RATIO:
        remedy = "the thin-bumper F2* correction is applied" if thin_bumper else "consider thin_bumper=True"
        warnings.append(
            f"tb rho_b / (dc rho_p) = {bumper_ratio:.3g} < {MIN_BUMPER_RATIO:g}: thin bumper, outside the "
            f"stated validity of the Whipple equations ({remedy})"
        )
    return BallisticLimit(
        critical_diameter_mm=10.0 * dc,
        regime=regime_name(vn),
        normal_velocity_km_s=vn,
        obliquity_used_deg=theta_used,
        standoff_equation_mm=10.0 * shield.s,
        equation_spacing=equation_spacing,
        rear_wall_yield_ksi=shield.sigma,
        thin_bumper=thin_bumper,
        f2_star=f2,
        warnings=warnings,
    )


def _critical_diameter_cgs(
    shield: _Shield, vn: float, cos_t: float, thin_bumper: bool
) -> tuple[float, float]:
    """(dc in cm, F2* used; 1 below the hypervelocity regime's influence or without the variant)."""
    if vn <= BALLISTIC_LIMIT_KM_S:
        return _dc_ballistic(shield, vn, cos_t), 1.0
    vn_hyper = max(vn, HYPERVELOCITY_LIMIT_KM_S)
    dc_hyper, f2 = _dc_hypervelocity(shield, vn_hyper, thin_bumper)
    if vn >= HYPERVELOCITY_LIMIT_KM_S:
        return dc_hyper, f2
    dc_low = _dc_ballistic(shield, BALLISTIC_LIMIT_KM_S, cos_t)
    return dc_low * (1.75 - vn / 4.0) + dc_hyper * (vn / 4.0 - 0.75), f2


def _dc_ballistic(shield: _Shield, vn: float, cos_t: float) -> float:
    """Ballistic-regime dc (cm), written with V = Vn / cos(theta) as in the Handbook."""
    v = vn / cos_t
    resistance = shield.tw * (shield.sigma / 40.0) ** 0.5 + shield.tb
    denominator = 0.6 * cos_t ** (5.0 / 3.0) * shield.rho_p**0.5 * v ** (2.0 / 3.0)
    return (resistance / denominator) ** (18.0 / 19.0)


def _dc_hypervelocity_standard(shield: _Shield, vn: float) -> float:
    """Hypervelocity-regime dc (cm) of the unmodified equation."""
    return (
        3.918
        * shield.tw ** (2.0 / 3.0)
        * shield.rho_p ** (-1.0 / 3.0)
        * shield.rho_b ** (-1.0 / 9.0)
        * vn ** (-2.0 / 3.0)
        * shield.s ** (1.0 / 3.0)
        * (shield.sigma / 70.0) ** (1.0 / 3.0)
    )


def _dc_hypervelocity(shield: _Shield, vn: float, thin_bumper: bool) -> tuple[float, float]:
    """Hypervelocity dc (cm) and F2*; with the thin-bumper variant, the root of d = dc0 F2*(d)^(-2/3)."""
    dc0 = _dc_hypervelocity_standard(shield, vn)
    if not thin_bumper:
        return dc0, 1.0

    def residual(d: float) -> float:
        return d - dc0 * _f2_star(shield, d) ** (-2.0 / 3.0)

    # d -> 0: F2* = 1, residual = d - dc0 < 0; d large: F2* -> rSD ~ d^(-4/9), residual > 0.
    grid = dc0 * np.geomspace(1e-3, 1e3, 121)
    signs = np.sign([residual(d) for d in grid])
    first = int(np.argmax(signs >= 0))
    if signs[first] < 0 or first == 0:
        raise RuntimeError(
            f"thin-bumper dc: no root of d = dc0 F2*(d)^(-2/3) bracketed near dc0 = {dc0:g} cm"
        )
    # imported here: scipy.optimize takes ~0.5 s to import, and the CLI starts without it
    from scipy.optimize import brentq

    dc = brentq(residual, grid[first - 1], grid[first], xtol=1e-12, rtol=1e-12)
    return dc, _f2_star(shield, dc)


def _f2_star(shield: _Shield, d_cm: float) -> float:
    """Reimerdes et al. (2006) de-rating factor F2* for a sphere of diameter ``d_cm``."""
    critical_ratio = bumper_coefficient(shield.s / d_cm) * shield.rho_p / shield.rho_b  # (tb/d)crit
    x = (shield.tb / d_cm) / critical_ratio
    if x >= 1.0:
        return 1.0
    single_wall = PERFORATION_FACTOR * crater_depth_cgs(
        d_cm, HYPERVELOCITY_LIMIT_KM_S, shield.rho_p, shield.rear_wall
    )
    whipple_wall = rear_wall_thickness_cgs(
        d_cm, HYPERVELOCITY_LIMIT_KM_S, shield.s, shield.rho_p, shield.rho_b, shield.sigma
    )
    r_sd = single_wall / whipple_wall
    return r_sd - 2.0 * (r_sd - 1.0) * x + (r_sd - 1.0) * x**2
