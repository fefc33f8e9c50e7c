"""Whipple ballistic-limit equations (E. L. Christiansen, Int. J. Impact Eng. 14 (1993) 145-156, and
E. L. Christiansen et al., Handbook for Designing MMOD Protection, NASA/TM-2009-214785 (2009), eqs 4-21 to
4-26; the thin-bumper variant of H.-G. Reimerdes, D. Noelke and F. Schaefer, Int. J. Impact Eng. 33 (2006)
645-654, Handbook eqs 4-27 to 4-34) against worked numbers computed independently from those equations and
hand derivations.

Tolerances: worked numbers to half a unit of their last quoted digit; the published constants
(1.248, 1.071, 3.918, 0.16) are rounded to 4 digits, so relations that cross between them hold to
~5e-4 relative; exact scalings of one formula are held to 1e-12.
"""

import math

import pytest

from hvisph.shielding import ballistic_limit, crater_depth, design_whipple

SHIELD = dict(tb_mm=1.5, tw_mm=3.0, standoff_mm=100.0)  # tb = 0.15, tw = 0.30, S = 10 cm


def dc_cm(v_km_s, **kwargs):
    return ballistic_limit(**(SHIELD | kwargs), v_km_s=v_km_s).critical_diameter_mm / 10.0


@pytest.mark.parametrize(
    ("v_km_s", "dc_expected_cm", "regime"),
    [(2.0, 0.307, "ballistic"), (3.0, 0.238, "ballistic"), (5.0, 0.395, "shatter"),
     (7.0, 0.552, "hypervelocity"), (10.0, 0.435, "hypervelocity")],
)
def test_worked_critical_diameters(v_km_s, dc_expected_cm, regime):
    result = ballistic_limit(**SHIELD, v_km_s=v_km_s)
    assert result.critical_diameter_mm / 10.0 == pytest.approx(dc_expected_cm, abs=0.0005)
    assert result.regime == regime
    assert result.warnings == []  # S/dc >= 18 and tb/dc >= 0.27: inside the stated validity


@pytest.mark.parametrize("standoff_mm", [15.0, 100.0])
def test_design_and_limit_equations_are_inverse(standoff_mm):
    # the design wall for d = 6 mm fed back into the Vn >= 7 limit gives d = 6 mm; the coefficients
    # 0.16 (pi/6)^(1/3) = 0.12896 and 3.918^(-3/2) = 0.12894 agree to 1.1e-4, so dc to ~1e-4
    design = design_whipple(6.0, 7.0, standoff_mm)
    back = ballistic_limit(design.bumper_thickness_mm, design.rear_wall_thickness_mm, standoff_mm, 7.0)
    assert back.critical_diameter_mm == pytest.approx(6.0, rel=5e-4)
    assert back.regime == "hypervelocity"


def test_published_transition_constants_are_the_joined_regime_values():
    # 1.248 = 0.6 3^(2/3) and 1.071 = 3.918 7^(-2/3), to half a unit of their 4th digit
    assert 0.6 * 3.0 ** (2.0 / 3.0) == pytest.approx(1.248, abs=0.0005)
    assert 3.918 * 7.0 ** (-2.0 / 3.0) == pytest.approx(1.071, abs=0.0005)


@pytest.mark.parametrize("obliquity_deg", [0.0, 30.0, 60.0])
@pytest.mark.parametrize("vn_boundary", [3.0, 7.0])
def test_regimes_join_continuously(obliquity_deg, vn_boundary):
    # dc has bounded slope (|d dc/dV| < 0.1 cm per km/s here), so 1e-9 km/s either side differ by < 1e-9
    cos_t = math.cos(math.radians(obliquity_deg))
    below = dc_cm((vn_boundary - 1e-9) / cos_t, obliquity_deg=obliquity_deg)
    above = dc_cm((vn_boundary + 1e-9) / cos_t, obliquity_deg=obliquity_deg)
    assert above == pytest.approx(below, rel=1e-7)


def test_shatter_regime_matches_the_published_formula():
    # the Handbook's shatter formula written out with its rounded constants 1.248 and 1.071,
    # tb = 0.15, tw = 0.30, S = 10, rho = 2.70, sigma = 40, normal impact at 5 km/s and 4 km/s;
    # the code interpolates exactly, the constants carry 4e-4 rounding -> rel 5e-4
    tb, tw, s, rho, sigma = 0.15, 0.30, 10.0, 2.70, 40.0
    for vn in (4.0, 5.0, 6.5):
        published = ((tw * (sigma / 40) ** 0.5 + tb) / (1.248 * rho**0.5)) ** (18 / 19) * (1.75 - vn / 4) + (
            1.071 * tw ** (2 / 3) * rho ** (-1 / 3) * rho ** (-1 / 9) * s ** (1 / 3) * (sigma / 70) ** (1 / 3)
        ) * (vn / 4 - 0.75)
        assert dc_cm(vn) == pytest.approx(published, rel=5e-4)


def test_obliquity_in_each_regime():
    # hypervelocity depends on V cos(theta) only: V = 14 at 60 deg is Vn = 7, the normal 7 km/s value
    assert dc_cm(14.0, obliquity_deg=60.0) == pytest.approx(dc_cm(7.0), rel=1e-12)
    # ballistic: dc ~ (cos^(5/3) V^(2/3))^(-18/19); same V = 2 at 60 deg -> factor (0.5^(-5/3))^(18/19)
    assert dc_cm(2.0, obliquity_deg=60.0) == pytest.approx(dc_cm(2.0) * 2.0 ** (30.0 / 19.0), rel=1e-12)


def test_obliquity_above_65_deg_uses_65_deg():
    for v in (2.0, 10.0, 20.0):
        capped = ballistic_limit(**SHIELD, v_km_s=v, obliquity_deg=75.0)
        assert capped.critical_diameter_mm == ballistic_limit(**SHIELD, v_km_s=v, obliquity_deg=65.0).critical_diameter_mm
        assert capped.obliquity_used_deg == 65.0
        assert any("65" in w for w in capped.warnings)
    assert not any("65" in w for w in ballistic_limit(**SHIELD, v_km_s=10.0, obliquity_deg=65.0).warnings)


def test_yield_stress_scaling():
    # hypervelocity dc ~ (sigma/70)^(1/3); ballistic dc ~ (tw (sigma/40)^(1/2) + tb)^(18/19)
    assert dc_cm(10.0, yield_ksi=70.0) == pytest.approx(dc_cm(10.0) * (70.0 / 40.0) ** (1 / 3), rel=1e-12)
    ratio = ((0.30 * (70.0 / 40.0) ** 0.5 + 0.15) / (0.30 + 0.15)) ** (18 / 19)
    assert dc_cm(2.0, yield_ksi=70.0) == pytest.approx(dc_cm(2.0) * ratio, rel=1e-12)


def test_small_standoff_warns():
    # the paper's S = 15 mm shield: S/dc = 15/6 = 2.5 < 15
    design = design_whipple(6.0, 7.0, 15.0)
    result = ballistic_limit(design.bumper_thickness_mm, design.rear_wall_thickness_mm, 15.0, 7.0)
    assert any("S/d" in w and "< 15" in w for w in result.warnings)


def test_spacing_convention_changes_dc_by_about_3_percent_at_15_mm():
    # S = 15 mm overall vs the Handbook's clear gap 15 - 1.5 = 13.5 mm: dc ~ S^(1/3), ratio 0.9655
    overall = ballistic_limit(1.5, 8.79, 15.0, 7.0)
    clear = ballistic_limit(1.5, 8.79, 15.0, 7.0, standoff_measured="overall", equation_spacing="clear")
    assert clear.critical_diameter_mm / overall.critical_diameter_mm == pytest.approx((13.5 / 15.0) ** (1 / 3), rel=1e-12)


def test_thin_bumper_warning():
    # tb rho_b / (dc rho_p) = 0.03 / 0.552 = 0.054 < 0.18
    result = ballistic_limit(0.3, 3.0, 100.0, 7.0)
    assert any("thin bumper" in w for w in result.warnings)


def test_thin_bumper_variant_equals_standard_for_a_thick_bumper():
    # tb/dc = 0.15/0.552 = 0.27 >= (tb/d)crit = 0.25 (S/d = 18 < 30): F2* = 1
    for v in (5.0, 7.0, 10.0):
        thin = ballistic_limit(**SHIELD, v_km_s=v, thin_bumper=True)
        assert thin.f2_star == 1.0
        assert thin.critical_diameter_mm == pytest.approx(dc_cm(v) * 10.0, rel=1e-12)


@pytest.mark.parametrize(("tb", "coefficient"), [(0.08, 0.25), (0.03, 0.20)])
def test_thin_bumper_variant_solves_its_implicit_equation(tb, coefficient):
    # tw = 0.30, S = 10 cm, Al/Al, 7 km/s, bumper tb (cm). Independently of the code:
    #   dc0 = 3.918 tw^(2/3) rho^(-4/9) 7^(-2/3) S^(1/3) (40/70)^(1/3)   (unmodified, = 0.552 cm)
    #   x = (tb/d)/c, c = 0.25 (S/d < 30) or 0.20 (S/d >= 30) times rho_p/rho_b = 1,
    #   rSD = 1.8 P_inf(d, 7 km/s) / tw_design(d, 7 km/s),
    #   F2* = rSD - 2 (rSD - 1) x + (rSD - 1) x^2;   dc solves d = dc0 F2*(d)^(-2/3).
    # The two bumpers land on either side of S/d = 30, so both (tb/d)crit branches are exercised.
    tw, s, rho, v = 0.30, 10.0, 2.70, 7.0
    result = ballistic_limit(10 * tb, 10 * tw, 10 * s, v, thin_bumper=True)
    d = result.critical_diameter_mm / 10.0
    assert (0.20 if s / d >= 30.0 else 0.25) == coefficient
    dc0 = 3.918 * tw ** (2 / 3) * rho ** (-4 / 9) * v ** (-2 / 3) * s ** (1 / 3) * (40 / 70) ** (1 / 3)
    p_inf = 5.24 * d ** (19 / 18) * 95 ** -0.25 * (7.0 / 5.05) ** (2 / 3)
    mass = math.pi / 6 * d**3 * rho
    tw_design = 0.16 * d**0.5 * rho ** (1 / 3) * mass ** (1 / 3) * 7.0 / s**0.5 * (70 / 40) ** 0.5
    r_sd = 1.8 * p_inf / tw_design
    x = (tb / d) / coefficient
    assert x < 1.0
    f2 = r_sd - 2 * (r_sd - 1) * x + (r_sd - 1) * x**2
    assert result.f2_star == pytest.approx(f2, rel=1e-9)
    assert d == pytest.approx(dc0 * f2 ** (-2 / 3), rel=1e-9)
    assert 1.0 < f2 < r_sd
    assert d < dc0  # a thin bumper lowers the limit


def test_thin_bumper_variant_is_continuous_at_vn_7():
    below = ballistic_limit(0.3, 3.0, 100.0, 7.0 - 1e-9, thin_bumper=True)
    above = ballistic_limit(0.3, 3.0, 100.0, 7.0 + 1e-9, thin_bumper=True)
    assert below.critical_diameter_mm == pytest.approx(above.critical_diameter_mm, rel=1e-7)


def test_crater_equation_is_what_the_variant_calls_single_wall():
    # rSD uses tw(tb = 0) = 1.8 P_inf, the no-perforation single wall of crater_depth
    single = crater_depth(6.0, 7.0)
    assert single.perforation_thickness_mm == pytest.approx(1.8 * single.depth_mm, rel=1e-12)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        (dict(tb_mm=0.0), "tb_mm"),
        (dict(tw_mm=-3.0), "tw_mm"),
        (dict(standoff_mm=0.0), "standoff_mm"),
        (dict(v_km_s=-7.0), "v_km_s"),
        (dict(obliquity_deg=95.0), "obliquity_deg"),
        (dict(rho_p_g_cm3=0.0), "rho_p_g_cm3"),
        (dict(yield_ksi=-40.0), "yield_ksi"),
        (dict(equation_spacing="centre"), "equation_spacing"),
        (dict(standoff_mm=1.0, equation_spacing="clear"), "standoff_mm = 1 measured .overall. must exceed"),
    ],
)
def test_non_physical_input_is_refused_naming_the_argument(kwargs, name):
    with pytest.raises(ValueError, match=name):
        ballistic_limit(**(SHIELD | dict(v_km_s=7.0) | kwargs))
