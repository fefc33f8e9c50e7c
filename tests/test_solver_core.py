"""Core SPH solver checks against numbers that are not the code's own (docs/physics.md section 7)."""

import numpy as np
import pytest

from hvisph.materials.library import pack_table
from hvisph.sph.solver import SPHNumerics, SPHSolver
from hvisph.sph.state import Particles

RHO0 = 2703.0
TABLE = pack_table(["al6061-t6"])


def lattice(z0, z1, n_lat, dx, geometry, rho=RHO0):
    """A block z in [z0, z1), lateral (k + 1/2) dx for k < n_lat (only the + side: mirrored or axis)."""
    za = np.arange(z0 + dx / 2, z1, dx)
    la = (np.arange(n_lat) + 0.5) * dx
    Z, R = np.meshgrid(za, la, indexing="ij")
    p = Particles.allocate(Z.size, 2)
    p.x[:, 0], p.x[:, 1] = Z.ravel(), R.ravel()
    p.x0[:] = p.x
    p.rho[:] = rho
    p.m[:] = rho * dx * dx * (2 * np.pi * p.x[:, 1] if geometry == "rz" else 1.0)
    p.h[:] = 1.3 * dx
    p.T[:] = 293.0
    return p


@pytest.mark.parametrize("geometry", ["planar", "rz"])
def test_flyer_plate_hugoniot_at_2_km_s(geometry):
    """6061-T6 on 6061-T6 at 2 km/s: u_p = 1.0 km/s, p = 17.95 GPa, Us = 6.640 km/s (docs/physics.md
    section 7.1).

    Sampled near the axis / mirror plane 0.5-1.5 mm into the target at t = 0.5 us, before the lateral
    release from r = 6 mm arrives (it travels at most c_L ~ 6.3 km/s x 0.5 us = 3.2 mm). Tolerances: the
    artificial viscosity smears the shock over ~3 h but leaves the plateau state (jump conditions are
    conserved by the scheme) - 3% on p; the front position is read to one spacing (0.1 mm over 3.3 mm,
    3%) on Us.
    """
    dx = 1e-4
    flyer = lattice(-2e-3, 0.0, 60, dx, geometry)
    flyer.v[:, 0] = 2000.0
    target = lattice(0.0, 6e-3, 60, dx, geometry)
    target.body[:] = 1
    p = Particles.concatenate([flyer, target])
    solver = SPHSolver(p, geometry, TABLE, SPHNumerics(), symmetry_planes=(1,) if geometry == "planar" else ())
    while solver.time < 0.5e-6:
        solver.step()
    s = solver.state
    sel = (s.x[:, 1] < 1e-3) & (s.x0[:, 0] > 0.5e-3) & (s.x0[:, 0] < 1.5e-3)
    assert s.p[sel].mean() == pytest.approx(17.95e9, rel=0.03)
    assert s.v[sel, 0].mean() == pytest.approx(1000.0, rel=0.02)
    axis = (s.x[:, 1] < 1e-3) & (s.body == 1)
    front = s.x0[axis & (s.v[:, 0] > 500.0), 0].max()
    assert front / solver.time == pytest.approx(6640.0, rel=0.03)
    assert solver.energy_error < 1e-3


def random_state(geometry, seed=1):
    rng = np.random.default_rng(seed)
    dim = 3 if geometry == "3d" else 2
    n1, dx = (6 if dim == 3 else 12), 1e-3
    axes = [(np.arange(n1) + 0.5) * dx] * dim
    g = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, dim)
    p = Particles.allocate(len(g), dim)
    p.x[:] = np.abs(g + rng.normal(0, 0.1 * dx, g.shape))
    p.v[:] = rng.normal(0, 100, g.shape)
    p.rho[:] = RHO0 * (1 + rng.normal(0, 0.02, len(g)))
    p.e[:] = rng.uniform(0, 1e5, len(g))
    p.S[:] = rng.normal(0, 1e8, (len(g), 6))
    p.S[:, 2] = -p.S[:, 0] - p.S[:, 1]
    if dim == 2:
        p.S[:, 4:] = 0.0
    p.m[:] = RHO0 * dx**dim * (2 * np.pi * p.x[:, 1] / dx if geometry == "rz" else 1.0)
    p.h[:] = 1.3 * dx
    return p


@pytest.mark.parametrize("geometry,planes", [("planar", ()), ("planar", (1,)), ("rz", ()), ("3d", (0, 1))])
def test_rates_conserve_energy_exactly(geometry, planes):
    """sum_i m_i (v_i . a_i + de_i/dt) = 0 for any state: the pair terms of momentum and energy are
    built from one symmetric tensor, mirror ghosts preserve it, and the r-z hoop force's work is booked
    in the energy equation (docs/validation.md). Round-off tolerance: 1e-12 of the kinetic power.
    Momentum: exact in planar without mirrors; in r-z the hoop correction has an axial part where the
    kernel is truncated (free surfaces), so axial momentum is not exact there."""
    solver = SPHSolver(random_state(geometry), geometry, TABLE, SPHNumerics(), symmetry_planes=planes)
    solver.evaluate_rates()
    s = solver.state
    d = s.dim
    power = np.sum(s.m * np.einsum("ij,ij->i", s.v, solver.acc[:, :d]))
    heating = np.sum(s.m * solver.dedt)
    assert abs(power + heating) < 1e-12 * abs(power)
    if geometry == "planar" and not planes:
        np.testing.assert_allclose((s.m[:, None] * solver.acc[:, :d]).sum(0), 0.0,
                                   atol=1e-12 * np.abs(s.m[:, None] * solver.acc[:, :d]).sum())


def test_rz_uniform_compression_at_rest_stays_at_rest():
    """A block at 1.05 rho0 (p ~ 3.9 GPa) at rest, the axis included: the hoop correction balances a
    uniform stress exactly, so the interior (away from the free faces) feels only round-off."""
    dx = 1e-4
    p = lattice(0.0, 30 * dx, 30, dx, "rz", rho=1.05 * RHO0)
    solver = SPHSolver(p, "rz", TABLE, SPHNumerics())
    solver.evaluate_rates()
    s = solver.state
    core = (s.x[:, 0] > 8 * dx) & (s.x[:, 0] < 22 * dx) & (s.x[:, 1] < 8 * dx)
    scale = s.p.max() / (s.rho.max() * dx)      # acceleration scale of one unbalanced pressure term
    assert np.abs(solver.acc[core, :2]).max() < 1e-12 * scale


def test_rz_linear_velocity_field_gives_exact_strain_rates():
    """v_r = a r, v_z = b z: div v = 2a + b including the hoop rate v_r/r = a (docs/physics.md section 2.1), and
    the deviatoric rates 2G(eps - tr/3) with eps = (b, a, a) in (zz, rr, tt). On the lattice interior beyond
    three spacings from the axis (the first three rings carry the axis factors, tests/test_sph_rz_uniform.py)
    the SPH gradient of a linear field is exact up to the lattice-sum error of the first kernel moment, < 1e-2
    at h = 1.3 dx (Poisson summation), and the hoop correction adds that error once more to eps_rr: 2e-2 on
    the divergence; the hoop term is exact."""
    dx, a, b = 1e-4, 1e3, 2e3
    p = lattice(0.0, 30 * dx, 30, dx, "rz")
    p.v[:, 0] = b * p.x[:, 0]
    p.v[:, 1] = a * p.x[:, 1]
    solver = SPHSolver(p, "rz", TABLE, SPHNumerics(artificial_stress=0.0))
    solver.evaluate_rates()
    s = solver.state
    core = (s.x[:, 0] > 8 * dx) & (s.x[:, 0] < 22 * dx) & (s.x[:, 1] > 3 * dx) & (s.x[:, 1] < 8 * dx)
    np.testing.assert_allclose(solver.dlnrho[core], -(2 * a + b), rtol=2e-2)
    G = TABLE[0, 7]
    tr = (2 * a + b) / 3
    # each in-plane L_aa carries up to 1e-2 of its value (2e-2 on rr); the hoop rate is exact
    atol = 2 * G * 2e-2 * (abs(a) + abs(b))
    np.testing.assert_allclose(solver.dS[core, 0], 2 * G * (b - tr), rtol=0, atol=atol)
    np.testing.assert_allclose(solver.dS[core, 2], 2 * G * (a - tr), rtol=0, atol=atol)

