"""Cour-Palais semi-infinite crater depth and single-wall limits (E. L. Christiansen et al., Handbook for
Designing MMOD Protection, NASA/TM-2009-214785 (2009), eqs 4-1, 4-2; target properties from S. Ryan and
E. L. Christiansen, NASA/TM-2009-214789 (2010)) against worked numbers computed independently from them.

Tolerances: quoted numbers to half a unit of their last digit; exact power-law scalings of the one
formula to 1e-12 relative.
"""

import math

import pytest

from hvisph.shielding import crater_depth


@pytest.mark.parametrize(("v_km_s", "depth_cm"), [(7.0, 1.217), (6.7, 1.182)])
def test_worked_crater_depths(v_km_s, depth_cm):
    # 6 mm Al sphere into 6061-T6 (BHN 95, Ct 5.05 km/s, rho 2.70)
    result = crater_depth(6.0, v_km_s)
    assert result.depth_mm / 10.0 == pytest.approx(depth_cm, abs=0.0005)
    assert result.density_ratio_exponent == 0.5
    assert result.warnings == []


def test_depth_over_diameter_at_7_km_s():
    assert crater_depth(6.0, 7.0).depth_over_diameter == pytest.approx(2.03, abs=0.005)


def test_obliquity_enters_as_normal_velocity():
    # V cos(theta) = 6.7 km/s at 40 deg gives the normal 6.7 km/s crater
    v = 6.7 / math.cos(math.radians(40.0))
    assert crater_depth(6.0, v, obliquity_deg=40.0).depth_mm == pytest.approx(crater_depth(6.0, 6.7).depth_mm, rel=1e-12)


def test_single_wall_limits_are_1_8_2_2_3_0_times_the_crater():
    result = crater_depth(6.0, 7.0)
    assert result.perforation_thickness_mm == pytest.approx(1.8 * result.depth_mm, rel=1e-12)
    assert result.detached_spall_thickness_mm == pytest.approx(2.2 * result.depth_mm, rel=1e-12)
    assert result.incipient_spall_thickness_mm == pytest.approx(3.0 * result.depth_mm, rel=1e-12)


def test_depth_is_near_linear_in_diameter():
    # P ~ d^(19/18): doubling d multiplies P by 2^(19/18) = 2.0792
    ratio = crater_depth(12.0, 7.0).depth_mm / crater_depth(6.0, 7.0).depth_mm
    assert ratio == pytest.approx(2.0 ** (19.0 / 18.0), rel=1e-12)


def test_density_exponent_switches_at_ratio_1_5():
    # rho_p/rho_t < 1.5 -> (ratio)^(1/2); >= 1.5 -> (ratio)^(2/3), relative to the Al-on-Al crater
    base = crater_depth(6.0, 7.0).depth_mm
    below = crater_depth(6.0, 7.0, rho_p_g_cm3=1.49 * 2.70)
    at = crater_depth(6.0, 7.0, rho_p_g_cm3=1.5 * 2.70)
    steel = crater_depth(6.0, 7.0, rho_p_g_cm3=7.8)
    assert below.density_ratio_exponent == 0.5 and at.density_ratio_exponent == pytest.approx(2 / 3)
    assert below.depth_mm == pytest.approx(base * 1.49**0.5, rel=1e-12)
    assert at.depth_mm == pytest.approx(base * 1.5 ** (2 / 3), rel=1e-12)
    assert steel.depth_mm == pytest.approx(base * (7.8 / 2.70) ** (2 / 3), rel=1e-12)


def test_target_alloy_by_name():
    # P ~ BHN^(-1/4) rho_t^(-1/2) Ct^(-2/3) for an Al sphere (rho 2.70; ratio < 1.5 for every alloy)
    base = crater_depth(6.0, 7.0).depth_mm
    hard = crater_depth(6.0, 7.0, target="7075-T6")
    expected = base * (150 / 95) ** -0.25 * (2.80 / 2.70) ** -0.5 * (5.04 / 5.05) ** (-2 / 3)
    assert hard.target == "7075-T6"
    assert hard.depth_mm == pytest.approx(expected, rel=1e-12)


def test_velocity_above_8_km_s_warns():
    assert any("8 km/s" in w for w in crater_depth(6.0, 8.5).warnings)
    assert crater_depth(6.0, 8.0).warnings == []


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        (dict(d_mm=0.0), "d_mm"),
        (dict(v_km_s=-1.0), "v_km_s"),
        (dict(v_km_s=float("inf")), "v_km_s"),
        (dict(obliquity_deg=90.0), "obliquity_deg"),
        (dict(rho_p_g_cm3=-1.0), "rho_p_g_cm3"),
        (dict(target="copper"), "copper"),
    ],
)
def test_non_physical_input_is_refused_naming_the_argument(kwargs, name):
    with pytest.raises(ValueError, match=name):
        crater_depth(**(dict(d_mm=6.0, v_km_s=7.0) | kwargs))
