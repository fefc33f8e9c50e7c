"""Shapes: volumes, equal-mass cylinder sizing, yaw/obliquity rotations, input validation."""

import math

import numpy as np
import pytest

from hvisph.geometry.shapes import (
    Cylinder, Plate, Sphere, cylinder_mass, cylinder_volume, equal_mass_cylinder_size, obliquity_matrix,
    projectile_orientation, rotate_points, rotate_vectors, rotation_matrix, sphere_mass, sphere_volume,
    yaw_matrix,
)

E_X, E_Y, E_Z = np.eye(3)
RHO_AL6061 = 2703.0          # kg/m^3, Al 6061-T6 (seed paper Table 1; docs/materials.md, "Constants")
PAPER_ASPECTS = (1 / 3, 2 / 3, 1.0, 5 / 3, 3.0)   # L/D of the seed paper's cylinders


def angle_deg(a, b):
    return math.degrees(math.acos(np.clip(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b)), -1, 1)))


def test_sphere_volume_and_mass_by_hand():
    # d = 6 mm: V = pi (6e-3)^3 / 6 = pi 36e-9 = 1.1309734e-7 m^3; m = 2703 V = 3.0570e-4 kg (0.3057 g).
    assert sphere_volume(6e-3) == pytest.approx(1.1309734e-7, rel=1e-7)
    assert sphere_mass(6e-3, RHO_AL6061) == pytest.approx(3.0570211e-4, rel=1e-7)
    assert Sphere(6e-3).mass(RHO_AL6061) == sphere_mass(6e-3, RHO_AL6061)


def test_cylinder_volume_by_hand():
    # D = 2, L = 3: V = pi 4 3 / 4 = 3 pi.
    assert cylinder_volume(2.0, 3.0) == pytest.approx(3 * math.pi, rel=1e-15)
    assert Cylinder(2.0, 3.0).volume == pytest.approx(3 * math.pi, rel=1e-15)


def test_equal_mass_cylinder_unit_aspect():
    # L/D = 1: pi D^3/4 = pi d^3/6  =>  D = (2/3)^(1/3) d = 0.873580 d  (0.87358^3 = 0.66667).
    D, L = equal_mass_cylinder_size(6e-3, 1.0)
    assert D / 6e-3 == pytest.approx(0.873580, abs=1e-6)
    assert L == pytest.approx(D, rel=1e-15)


@pytest.mark.parametrize("aspect", PAPER_ASPECTS)
def test_equal_mass_cylinder_matches_sphere_mass(aspect):
    # Mass equality is exact algebra, so only floating-point round-off (a few ulp) may remain.
    cyl = Cylinder.equal_mass_to_sphere(6e-3, aspect)
    assert cyl.aspect == pytest.approx(aspect, rel=1e-14)
    assert cylinder_mass(cyl.D, cyl.L, RHO_AL6061) == pytest.approx(sphere_mass(6e-3, RHO_AL6061), rel=1e-14)
    assert cyl.mass(RHO_AL6061) == pytest.approx(Sphere(6e-3).mass(RHO_AL6061), rel=1e-14)


def test_flake_is_wider_and_rod_is_longer_than_the_sphere():
    # D/d = (2/(3a))^(1/3): a = 1/3 -> 2^(1/3) = 1.2599; a = 3 -> (2/9)^(1/3) = 0.6057, L/d = 3 * 0.6057 = 1.8171.
    flake = Cylinder.equal_mass_to_sphere(1.0, 1 / 3)
    rod = Cylinder.equal_mass_to_sphere(1.0, 3.0)
    assert flake.D == pytest.approx(1.259921, abs=1e-6)
    assert rod.D == pytest.approx(0.605707, abs=1e-6)
    assert rod.L == pytest.approx(1.817121, abs=1e-6)


def test_plate_measures_by_geometry():
    p = Plate(thickness=2.0, half_width=3.0, half_width_y=5.0)
    assert p.measure("rz") == pytest.approx(math.pi * 9 * 2)        # disc pi R^2 t
    assert p.measure("planar") == pytest.approx(2 * 3 * 2)          # 2 W t per unit depth
    assert p.measure("3d") == pytest.approx(4 * 3 * 5 * 2)          # 4 W W_y t
    assert Sphere(2.0).measure("planar") == pytest.approx(math.pi)  # disc pi d^2/4


@pytest.mark.parametrize("make", [yaw_matrix, obliquity_matrix])
@pytest.mark.parametrize("angle", [0.0, 10.0, 25.0, 45.0, 60.0, 90.0])
def test_tilt_matrices_are_rotations_by_the_angle_about_y(make, angle):
    R = make(angle)
    assert np.allclose(R @ R.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
    assert angle_deg(R @ E_Z, E_Z) == pytest.approx(angle, abs=1e-6)
    assert np.allclose(R @ E_Y, E_Y, atol=1e-15)             # keeps the y = 0 symmetry plane
    # R_y(phi) e_z = (sin phi, 0, cos phi): tilts toward +x
    assert np.allclose(R @ E_Z, [math.sin(math.radians(angle)), 0, math.cos(math.radians(angle))], atol=1e-15)


def test_rotation_matrix_is_right_handed():
    # 90 degrees about z takes x to y; about x takes y to z.
    assert np.allclose(rotation_matrix(E_Z, 90.0) @ E_X, E_Y, atol=1e-15)
    assert np.allclose(rotation_matrix((2.0, 0, 0), 90.0) @ E_Y, E_Z, atol=1e-15)   # axis need not be unit


def test_projectile_orientation_combines_yaw_and_obliquity():
    yaw, obl = 25.0, 30.0
    axis = projectile_orientation(yaw, obl) @ E_Z
    velocity_dir = obliquity_matrix(obl) @ E_Z
    assert angle_deg(axis, velocity_dir) == pytest.approx(yaw, abs=1e-6)
    assert angle_deg(velocity_dir, E_Z) == pytest.approx(obl, abs=1e-6)
    assert angle_deg(axis, E_Z) == pytest.approx(yaw + obl, abs=1e-6)   # both tilts in the x-z plane


def test_rotate_points_about_a_centre_and_vectors():
    rng = np.random.default_rng(1)
    pts = rng.normal(size=(50, 3))
    c = np.array([0.3, -0.2, 1.5])
    R = rotation_matrix((1.0, 2.0, 3.0), 37.0)
    out = rotate_points(pts, R, c)
    assert np.allclose(np.linalg.norm(out - c, axis=1), np.linalg.norm(pts - c, axis=1), rtol=1e-13)
    assert np.allclose(rotate_points(c[None, :], R, c), c)
    assert np.allclose(rotate_vectors(E_Z, yaw_matrix(90.0)), E_X, atol=1e-15)


@pytest.mark.parametrize("call, name", [
    (lambda: Sphere(0.0), "d"),
    (lambda: Sphere(float("nan")), "d"),
    (lambda: sphere_volume(-1.0), "d"),
    (lambda: Cylinder(-1.0, 1.0), "D"),
    (lambda: Cylinder(1.0, 0.0), "L"),
    (lambda: equal_mass_cylinder_size(1.0, 0.0), "aspect"),
    (lambda: Cylinder.equal_mass_to_sphere(-6e-3, 1.0), "d"),
    (lambda: sphere_mass(1.0, 0.0), "rho"),
    (lambda: Plate(0.0, 1.0), "thickness"),
    (lambda: Plate(1.0, -1.0), "half_width"),
    (lambda: Plate(1.0, 1.0, 0.0), "half_width_y"),
    (lambda: yaw_matrix(91.0), "yaw_deg"),
    (lambda: obliquity_matrix(-1.0), "obliquity_deg"),
    (lambda: projectile_orientation(10.0, 120.0), "obliquity_deg"),
    (lambda: rotation_matrix((0, 0, 0), 10.0), "axis"),
])
def test_bad_input_names_the_argument(call, name):
    with pytest.raises(ValueError, match=rf"^{name} must"):
        call()
