"""Fragments, leading edge, velocities and unfragmented core on synthetic debris with known answers."""

import numpy as np
import pytest

from hvisph.diagnostics.axes import ImpactFrame
from hvisph.diagnostics.debris import (debris_cloud, find_fragments, friends_of_friends, mass_velocity_histogram,
                                       tip_position, tip_velocity)
from hvisph.sph.state import Particles
from test_diagnostics_lattice import DX, RHO, box, particles

LINK = 1.5 * DX
FRAME_3D = ImpactFrame("3d", surface=0.0, into=1, dx=DX)


def cube(n, corner, velocity, spin=0.0):
    """n^3 lattice cube; v = velocity + spin * (x - centre)/dx, whose mass-weighted mean is ``velocity``
    (the lattice is symmetric about its centre)."""
    p = box(corner, tuple(c + n * DX for c in corner))
    centre = np.asarray(corner) + 0.5 * n * DX
    p.v[:] = np.asarray(velocity) + spin * (p.x - centre) / DX
    return p, centre


def test_separated_blobs_give_their_masses_velocities_and_centres():
    specs = [(3, (0.0, 0.0, 0.0), (100.0, 0.0, 0.0)),
             (4, (10 * DX, 0.0, 0.0), (0.0, 200.0, -50.0)),
             (2, (0.0, 10 * DX, 0.0), (0.0, 0.0, 7000.0))]
    blobs = [cube(n, c, v, spin=30.0) for n, c, v in specs]
    p = Particles.concatenate([b[0] for b in blobs])
    f = find_fragments(p.x, p.v, p.m, LINK)
    m1 = RHO * DX ** 3
    assert f.n == 3
    assert f.mass == pytest.approx([64 * m1, 27 * m1, 8 * m1], rel=1e-12)   # ordered by mass
    assert f.count.tolist() == [64, 27, 8]
    order = [1, 0, 2]   # spec index of fragments 0, 1, 2
    for k, s in enumerate(order):
        assert f.velocity[k] == pytest.approx(specs[s][2], abs=1e-9)
        assert f.centre[k] == pytest.approx(blobs[s][1], abs=1e-12)
    assert np.all(np.isnan(f.intact_fraction))


def test_chain_links_and_gap_beyond_the_link_length_does_not():
    chain = np.zeros((20, 3))
    chain[:, 0] = np.arange(20) * 1.4 * DX
    assert np.unique(friends_of_friends(chain, LINK)).size == 1
    a = box((0.0, 0.0, 0.0), (3 * DX, 3 * DX, 3 * DX)).x
    # nearest particles of the two cubes 1.6 dx apart (beyond 1.5 dx): two clusters; 1.4 dx: one
    for gap, n_expected in ((1.6 * DX, 2), (1.4 * DX, 1)):
        b = a + np.array([3 * DX - DX + gap, 0.0, 0.0])
        assert np.unique(friends_of_friends(np.concatenate([a, b]), LINK)).size == n_expected
    with pytest.raises(ValueError, match="link_length"):
        friends_of_friends(a, 0.0)


def test_tip_velocity_of_a_cloud_moving_at_known_speed():
    # rz cloud moving along -z (into = -1) at 6.5 km/s: the tip moves with it; the fit is exact to round-off
    rng = np.random.default_rng(1)
    frame = ImpactFrame("rz", surface=-0.02, into=-1, dx=DX)
    x = np.stack([rng.uniform(-3e-3, 0.0, 500), rng.uniform(0.0, 3e-3, 500)], axis=1)
    m = rng.uniform(1.0, 2.0, 500)
    times = np.arange(6) * 1e-6
    tips = [tip_position(x + np.array([-6500.0 * t, 0.0]), m, frame) for t in times]
    near = x[:, 1] < 2 * DX
    assert tips[0] == pytest.approx(x[near, 0].min(), abs=0.0)
    assert tip_velocity(times, np.array(tips)) == pytest.approx(-6500.0, rel=1e-9)


def test_tip_mass_quantile_and_near_axis_selection():
    # 1000 equal masses at s_i = i dx on the axis: the cumulative mass first reaches 99.5% at i = 994
    frame = ImpactFrame("3d", surface=0.0, into=1, dx=DX)
    x = np.zeros((1000, 3))
    x[:, 2] = np.arange(1000) * DX
    far = np.array([[3 * DX, 0.0, 5000 * DX]])     # ahead, but 3 dx off the axis: ignored
    xs = np.concatenate([x, far])
    m = np.ones(1001)
    assert tip_position(xs, m, frame) == pytest.approx(999 * DX)
    assert tip_position(xs, m, frame, quantile=0.995) == pytest.approx(994 * DX)
    flipped = ImpactFrame("3d", surface=0.0, into=-1, dx=DX)
    assert tip_position(-xs, m, flipped, quantile=0.995) == pytest.approx(-994 * DX)
    # an oblique cloud travels off the axis: near_axis = inf takes the whole cloud, the far particle included
    assert tip_position(xs, m, frame, near_axis=np.inf) == pytest.approx(5000 * DX)


def test_oblique_cloud_has_a_tip_off_the_axis():
    """A 3D cloud 15 mm off the axis moving at (5, 0, 5) km/s: no tip near the axis (nan), and with the
    whole cloud the axial leading edge advances at the axial 5 km/s."""
    b, _ = cube(3, (15e-3, 0.0, 0.0), (5000.0, 0.0, 5000.0))
    frame = ImpactFrame("3d", surface=0.1, into=1, dx=DX)
    sel = np.ones(b.n, bool)
    assert np.isnan(debris_cloud(b, sel, sel, frame).tip_position_m)
    times = np.arange(4) * 1e-7
    tips = []
    for t in times:
        moved = b.copy()
        moved.x += t * moved.v
        tips.append(debris_cloud(moved, sel, sel, frame, tip_near_axis=np.inf).tip_position_m)
    assert tip_velocity(times, np.array(tips)) == pytest.approx(5000.0, rel=1e-9)


def test_radial_and_centre_of_mass_velocity_rz():
    # rings expanding as v_r = a r, translating at v_z = U: max v_r = a r_max, centre-of-mass (U, 0)
    n = 20
    r = (np.arange(n) + 0.5) * DX
    x = np.stack([np.zeros(n), r], axis=1)
    p = particles(x, 2 * np.pi * r * RHO * DX * DX)
    a, u = 2.0e6, 5000.0
    p.v[:, 0] = u
    p.v[:, 1] = a * r
    cloud = debris_cloud(p, np.ones(n, bool), np.ones(n, bool), ImpactFrame("rz", 0.0, 1, DX))
    assert cloud.max_radial_velocity_m_s == pytest.approx(a * r[-1], rel=1e-12)
    assert cloud.com_velocity_m_s == pytest.approx([u, 0.0], abs=1e-9)


def test_radial_velocity_3d_and_com_of_two_blobs():
    b1, _ = cube(3, (-DX, -DX, 0.0), (0.0, 0.0, 1000.0))
    b2, _ = cube(2, (20 * DX, 0.0, 0.0), (300.0, 0.0, 4000.0))
    p = Particles.concatenate([b1, b2])
    m1, m2 = 27.0, 8.0
    com = (m1 * np.array([0.0, 0.0, 1000.0]) + m2 * np.array([300.0, 0.0, 4000.0])) / (m1 + m2)
    cloud = debris_cloud(p, np.ones(p.n, bool), np.ones(p.n, bool), FRAME_3D)
    assert cloud.com_velocity_m_s == pytest.approx(com, rel=1e-12)
    # b2 lies along +x from the axis (y in [0, 2dx] << x ~ 21 dx): v_r = 300 (x/r), largest at y = 0.5 dx
    x_b2 = b2.x[:, 0]
    y_b2 = b2.x[:, 1]
    assert cloud.max_radial_velocity_m_s == pytest.approx((300.0 * x_b2 / np.hypot(x_b2, y_b2)).max(), rel=1e-12)
    assert cloud.fragments.n == 2


def scattered(n_side, spacing, corner):
    """Isolated particles on a sparse lattice (spacing > link length): each its own fragment."""
    g = np.arange(n_side) * spacing
    xx, yy, zz = np.meshgrid(g, g, g, indexing="ij")
    x = np.stack([xx.ravel(), yy.ravel(), zz.ravel()], axis=1) + np.asarray(corner)
    return particles(x, np.full(x.shape[0], RHO * DX ** 3))


def core_in_dust(core_damage=0.0, core_temperature=293.0, melt_temperature=None):
    """Projectile: a 5^3 cube (125 particles) + 512 isolated particles (damage 1); its debris cloud.
    The largest fraction is 125/637 = 0.196 > 0.1, so the flag depends on the core being intact."""
    core, _ = cube(5, (0.0, 0.0, 0.0), (0.0, 0.0, 3000.0))
    core.damage[:] = core_damage
    core.T[:] = core_temperature
    dust = scattered(8, 3 * DX, (20 * DX, 0.0, 0.0))
    dust.damage[:] = 1.0
    p = Particles.concatenate([core, dust])
    everything = np.ones(p.n, bool)
    cloud = debris_cloud(p, everything, everything, FRAME_3D, melt_temperature=melt_temperature)
    assert cloud.largest_projectile_fraction == pytest.approx(125 / 637, rel=1e-12)
    assert cloud.projectile_fragments.n == 513
    return cloud


@pytest.mark.parametrize("core_damage, expected", [(0.0, True), (1.0, False)])
def test_unfragmented_core_flag(core_damage, expected):
    # the flag needs the core mostly undamaged
    assert core_in_dust(core_damage=core_damage).unfragmented_core is expected


@pytest.mark.parametrize("core_temperature, expected", [(900.0, True), (950.0, False)])
def test_molten_core_is_not_an_unfragmented_core(core_temperature, expected):
    # an undamaged core with a melt temperature of 925 K (6061-T6, docs/materials.md): solid at 900 K it is a
    # core; molten at 950 K (damage still 0: melt has no strength, so it accrues no plastic strain) it is
    # not, however contiguous
    cloud = core_in_dust(core_temperature=core_temperature, melt_temperature=np.array([925.0]))
    assert cloud.unfragmented_core is expected
    assert cloud.projectile_fragments.intact_fraction[0] == (1.0 if expected else 0.0)


def test_fully_fragmented_projectile_has_no_core():
    # 8 separated 2^3 cubes + dust: largest fraction 8/(64 + 512) < 0.1 even though undamaged
    cubes = [cube(2, (5 * DX * i, 0.0, -10 * DX), (0.0, 0.0, 1.0))[0] for i in range(8)]
    p = Particles.concatenate(cubes + [scattered(8, 3 * DX, (0.0, 20 * DX, 0.0))])
    proj = np.ones(p.n, bool)
    cloud = debris_cloud(p, proj, proj, FRAME_3D)
    assert cloud.largest_projectile_fraction == pytest.approx(8 / 576, rel=1e-12)
    assert not cloud.unfragmented_core
    # passing the initial projectile mass (e.g. after particles were removed) rescales the fraction
    cloud2 = debris_cloud(p, proj, proj, FRAME_3D, projectile_mass=2 * p.m.sum())
    assert cloud2.largest_projectile_fraction == pytest.approx(4 / 576, rel=1e-12)


def test_rz_mass_velocity_histogram():
    # two separate ring groups: 10 rings at v_z = 2 km/s near the axis, 5 rings at 6 km/s further out;
    # their masses land in the matching velocity bins
    r1 = (np.arange(10) + 0.5) * DX
    r2 = 30 * DX + (np.arange(5) + 0.5) * DX
    r = np.concatenate([r1, r2])
    x = np.stack([np.zeros(15), r], axis=1)
    p = particles(x, 2 * np.pi * r * RHO * DX * DX)
    p.v[:10, 0], p.v[10:, 0] = 2000.0, 6000.0
    cloud = debris_cloud(p, np.ones(15, bool), np.ones(15, bool), ImpactFrame("rz", 0.0, 1, DX))
    edges, mass = mass_velocity_histogram(cloud.fragments, 0, bins=[0.0, 4000.0, 8000.0])
    ring_mass = 2 * np.pi * RHO * DX * DX
    assert mass == pytest.approx([ring_mass * r1.sum(), ring_mass * r2.sum()], rel=1e-12)


def test_bad_input_is_named():
    p = box((0.0, 0.0, 0.0), (2 * DX, 2 * DX, 2 * DX))
    with pytest.raises(ValueError, match="core_fraction"):
        debris_cloud(p, np.ones(p.n, bool), np.ones(p.n, bool), FRAME_3D, core_fraction=2.0)
    with pytest.raises(ValueError, match="quantile"):
        tip_position(p.x, p.m, FRAME_3D, quantile=1.5)
    with pytest.raises(ValueError, match="tip_velocity"):
        tip_velocity(np.array([0.0]), np.array([1.0]))
    with pytest.raises(ValueError, match="selection mask"):
        debris_cloud(p, np.ones(3, bool), np.ones(p.n, bool), FRAME_3D)
