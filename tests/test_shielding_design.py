"""Whipple design equations (E. L. Christiansen, Design and performance equations for advanced meteoroid and
debris shields, Int. J. Impact Eng. 14 (1993) 145-156, eqs 7-12) against worked numbers computed
independently from those equations (the 6 mm Al sphere at 7 km/s gives the seed paper's 1.5 mm bumper).

Tolerances: the reference quotes its numbers to 3-4 significant figures, so each check allows half a
unit of the last quoted digit; relations derived exactly by hand (scalings, conversions) are held
to 1e-12 relative.
"""

import math

import pytest

from hvisph.shielding import TARGET_MATERIALS, design_whipple, target_material


def test_bumper_for_the_papers_6mm_sphere_is_1_5_mm():
    # tb = cb d rho_p/rho_b = 0.25 * 0.6 cm * 1 = 0.150 cm (S/d = 2.5 and 16.7, both < 30)
    for standoff_mm in (15.0, 100.0):
        design = design_whipple(6.0, 7.0, standoff_mm)
        assert design.bumper_coefficient == 0.25
        assert design.bumper_thickness_mm == pytest.approx(1.50, abs=0.005)


def test_projectile_mass_of_6mm_aluminium_sphere():
    # M = pi/6 (0.6 cm)^3 2.70 g/cm^3 = 0.3054 g (reference)
    assert design_whipple(6.0, 7.0, 100.0).projectile_mass_g == pytest.approx(0.3054, abs=0.00005)


@pytest.mark.parametrize(("standoff_mm", "tw_mm"), [(15.0, 8.79), (100.0, 3.40)])
def test_rear_wall_worked_numbers(standoff_mm, tw_mm):
    # reference: tw = 0.879 cm at S = 1.5 cm, 0.340 cm at S = 10 cm (6061-T6, 40 ksi, 7 km/s)
    assert design_whipple(6.0, 7.0, standoff_mm).rear_wall_thickness_mm == pytest.approx(tw_mm, abs=0.005)


def test_bumper_coefficient_switches_at_standoff_30_diameters():
    # S/d >= 30 -> cb = 0.20: tb = 0.20 * 6 mm = 1.2 mm; just below, 0.25 -> 1.5 mm
    assert design_whipple(6.0, 7.0, 180.0).bumper_thickness_mm == pytest.approx(1.2, rel=1e-12)
    assert design_whipple(6.0, 7.0, 179.9).bumper_thickness_mm == pytest.approx(1.5, rel=1e-12)


def test_bumper_scales_with_density_ratio():
    # tb = cb d rho_p / rho_b: a steel sphere (7.8) on an Al bumper needs 7.8/2.7 times the bumper
    design = design_whipple(6.0, 7.0, 100.0, rho_p_g_cm3=7.8)
    assert design.bumper_thickness_mm == pytest.approx(0.25 * 6.0 * 7.8 / 2.70, rel=1e-12)


def test_obliquity_enters_through_normal_velocity():
    # tw ~ Vn: V = 7/cos(45 deg) at 45 deg gives the normal 7 km/s wall
    normal = design_whipple(6.0, 7.0, 100.0)
    oblique = design_whipple(6.0, 7.0 / math.cos(math.radians(45.0)), 100.0, obliquity_deg=45.0)
    assert oblique.rear_wall_thickness_mm == pytest.approx(normal.rear_wall_thickness_mm, rel=1e-12)
    assert oblique.bumper_thickness_mm == normal.bumper_thickness_mm


def test_obliquity_above_65_deg_is_capped_with_a_warning():
    capped = design_whipple(6.0, 10.0, 100.0, obliquity_deg=80.0)
    at_cap = design_whipple(6.0, 10.0, 100.0, obliquity_deg=65.0)
    assert capped.obliquity_used_deg == 65.0
    assert capped.rear_wall_thickness_mm == pytest.approx(at_cap.rear_wall_thickness_mm, rel=1e-12)
    assert any("65" in w and "80" in w for w in capped.warnings)


def test_rear_wall_scales_with_yield_stress():
    # tw ~ (70/sigma)^(1/2): at 70 ksi the 40-ksi wall times (40/70)^(1/2)
    base = design_whipple(6.0, 7.0, 100.0).rear_wall_thickness_mm
    stronger = design_whipple(6.0, 7.0, 100.0, yield_ksi=70.0).rear_wall_thickness_mm
    assert stronger == pytest.approx(base * math.sqrt(40.0 / 70.0), rel=1e-12)
    # choosing the alloy by name takes its yield: 7075-T6, 73 ksi
    by_name = design_whipple(6.0, 7.0, 100.0, rear_wall="7075-T6")
    assert by_name.rear_wall_yield_ksi == 73.0
    assert by_name.rear_wall_thickness_mm == pytest.approx(base * math.sqrt(40.0 / 73.0), rel=1e-12)


def test_standoff_below_15_diameters_warns_and_above_does_not():
    # S/d = 15/6 = 2.5 (the paper's SPC standoff) is outside the stated validity S/d >= 15
    assert any("S/d = 2.5" in w for w in design_whipple(6.0, 7.0, 15.0).warnings)
    assert design_whipple(6.0, 7.0, 100.0).warnings == []


def test_normal_velocity_below_7_warns():
    assert any("Vn" in w for w in design_whipple(6.0, 5.0, 100.0).warnings)


def test_spacing_conventions_convert_by_the_bumper_thickness():
    # overall = clear + tb. A 15 mm clear gap read with the overall-S equation is S = 16.5 mm; an
    # overall 15 mm read with the clear-S equation is 13.5 mm. tw ~ S^(-1/2).
    base = design_whipple(6.0, 7.0, 15.0).rear_wall_thickness_mm
    clear_in = design_whipple(6.0, 7.0, 15.0, standoff_measured="clear", equation_spacing="overall")
    assert clear_in.standoff_equation_mm == pytest.approx(16.5, rel=1e-12)
    assert clear_in.rear_wall_thickness_mm == pytest.approx(base * math.sqrt(15.0 / 16.5), rel=1e-12)
    overall_in = design_whipple(6.0, 7.0, 15.0, standoff_measured="overall", equation_spacing="clear")
    assert overall_in.standoff_equation_mm == pytest.approx(13.5, rel=1e-12)
    same = design_whipple(6.0, 7.0, 15.0, standoff_measured="clear", equation_spacing="clear")
    assert same.standoff_equation_mm == 15.0
    assert same.rear_wall_thickness_mm == base


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        (dict(d_mm=0.0), "d_mm"),
        (dict(d_mm=-6.0), "d_mm"),
        (dict(d_mm=float("nan")), "d_mm"),
        (dict(v_km_s=0.0), "v_km_s"),
        (dict(standoff_mm=-1.0), "standoff_mm"),
        (dict(obliquity_deg=90.0), "obliquity_deg"),
        (dict(obliquity_deg=-1.0), "obliquity_deg"),
        (dict(rho_p_g_cm3=0.0), "rho_p_g_cm3"),
        (dict(rho_b_g_cm3=-2.7), "rho_b_g_cm3"),
        (dict(yield_ksi=0.0), "yield_ksi"),
        (dict(standoff_measured="middle"), "standoff_measured"),
        (dict(rear_wall="unobtainium"), "unobtainium"),
    ],
)
def test_non_physical_input_is_refused_naming_the_argument(kwargs, name):
    args = dict(d_mm=6.0, v_km_s=7.0, standoff_mm=100.0) | kwargs
    with pytest.raises(ValueError, match=name):
        design_whipple(**args)


def test_target_material_table():
    # values of the reference (NASA/TM-2009-214789): rho, BHN, Ct, yield
    expected = {
        "6061-T6": (2.70, 95, 5.05, 40),
        "2024-T3": (2.77, 120, 5.11, 50),
        "7075-T6": (2.80, 150, 5.04, 73),
        "2219-T87": (2.84, 130, 5.10, 57),
    }
    assert set(TARGET_MATERIALS) == set(expected)
    for name, (rho, bhn, ct, ksi) in expected.items():
        m = target_material(name)
        assert (m.density_g_cm3, m.brinell_hardness, m.sound_speed_km_s, m.yield_ksi) == (rho, bhn, ct, ksi)
    assert target_material("al 6061-t6") is TARGET_MATERIALS["6061-T6"]
