"""Energy and momentum budgets of elastic-plastic impacts with damage on (docs/physics.md sections 1-2),
and a 3D smoke test.

Pass criteria (set here; plasticity and Johnson-Cook failure on, no XSPH):
  * |E - E0| / KE0 < 1e-3 (the seed paper accepted 5%). The semi-discrete scheme conserves
    sum m (e + v^2/2) exactly (test_sph_identities.py), so what remains is the time-integration error
    of the second-order KDK step at CFL 0.3, ~1e-5 over a few hundred steps. The radial return and
    the failed-particle rule (S -> 0, p >= 0) change S but neither e nor v: the stress work is already
    in e (de/dt = sigma : epsdot / rho), so they move no energy out of the budget.
  * momentum: exact per pair in planar and 3D and the KDK kicks are linear in the rates, so
    P drifts by round-off only: < 1e-12 |P0| (~1e-16 per step times the momentum exchanged, ~ |P0|,
    over a few hundred steps gives ~1e-14).
  * r-z axial momentum: round-off again (docs/physics.md section 2): this solver's pair forces are exactly
    antisymmetric and its hoop terms radial.
"""

from __future__ import annotations

import numpy as np
import pytest

from hvisph.geometry.fill import fill_body
from hvisph.geometry.shapes import Plate, Sphere
from hvisph.sph.state import Particles
from sph_setups import RHO0, make_solver

DX = 1.0e-4
SPEED = 3000.0
MOMENTUM_TOL = 1e-12


def _impact(geometry: str, projectile, plate: Plate, halves: dict | None = None) -> Particles:
    """Al projectile (body 0) just touching an Al plate (body 1, impact face at axial 0) at SPEED."""
    halves = halves or {}
    v = np.zeros(3 if geometry == "3d" else 2)
    v[2 if geometry == "3d" else 0] = SPEED
    proj, _ = fill_body(projectile, geometry, DX, rho=RHO0, h_factor=1.3, body=0, front=0.0,
                        front_side=1, velocity=v, **halves)
    target, _ = fill_body(plate, geometry, DX, rho=RHO0, h_factor=1.3, body=1, front=0.0,
                          front_side=-1, **halves)
    return Particles.concatenate([proj, target])


def _run(geometry: str, particles: Particles, steps: int, planes=()):
    solver = make_solver(particles, geometry, symmetry_planes=planes)
    ke0 = solver.budget.kinetic
    e0 = solver.budget.total
    p0 = solver.budget.momentum.copy()
    for _ in range(steps):
        solver.step()
    de = (solver.budget.total - e0) / ke0
    dp = (solver.budget.momentum - p0) / np.abs(p0).max()
    return solver, de, dp


@pytest.fixture(scope="module")
def planar_run():
    """Full planar strip (no mirror plane, so every momentum component is conserved): a 1.6 mm disc
    into a 1.5 mm x 6 mm plate at 3 km/s, 400 steps (0.85 us: through the plate, fragmenting)."""
    return _run("planar", _impact("planar", Sphere(1.6e-3), Plate(1.5e-3, 3.0e-3)), 400)


@pytest.fixture(scope="module")
def rz_run():
    """r-z: the 1.6 mm sphere into a 1.5 mm plate of radius 3 mm at 3 km/s, 400 steps."""
    return _run("rz", _impact("rz", Sphere(1.6e-3), Plate(1.5e-3, 3.0e-3)), 400)


def _assert_damage_on(solver):
    s = solver.state
    assert s.eps_p.max() > 0.5                 # large plastic strains ...
    assert np.count_nonzero(s.damage >= 1.0) > 10   # ... and failed particles: the criteria apply to them


def test_planar_energy(planar_run):
    solver, de, _ = planar_run
    print(f"planar: (E - E0)/KE0 = {de:.2e} after {solver.step_count} steps")
    _assert_damage_on(solver)
    assert abs(de) < 1e-3
    assert solver.energy_error == pytest.approx(abs(de), rel=1e-9)   # e0 = 0: the solver's guard agrees


def test_planar_momentum(planar_run):
    solver, _, dp = planar_run
    print(f"planar: dP/|P0| = {dp}")
    assert np.all(np.abs(dp) < MOMENTUM_TOL)


def test_rz_energy(rz_run):
    solver, de, _ = rz_run
    print(f"rz: (E - E0)/KE0 = {de:.2e} after {solver.step_count} steps")
    _assert_damage_on(solver)
    assert abs(de) < 1e-3


def test_rz_axial_momentum(rz_run):
    """Axial momentum in r-z: round-off (docs/physics.md section 2: this solver's symmetric
    ring-weighted pair forces with radial-only hoop terms make it exact, test_sph_identities).
    """
    solver, _, dp = rz_run
    print(f"rz: dP_z/|P0| = {dp[0]:.3e}")
    assert abs(dp[0]) < MOMENTUM_TOL


def test_3d_quarter_model_smoke():
    """3D quarter model (mirror planes x = 0, y = 0): a 1 mm sphere into a 0.8 mm plate at 3 km/s, 50 steps.

    * energy error < 1e-3 of KE0 (as above);
    * the z-momentum is untouched by planes normal to x and y: round-off (< 1e-12);
    * the quarter lattice is symmetric under x <-> y and so is the problem: positions, velocities
      (with components swapped) and pressures of mirror-partner particles agree to round-off, which
      checks that the two planes and their corner ghosts are treated alike. 1e-12 allows the different
      summation order of the partners' neighbour loops over 50 steps (measured ~5e-16).
    """
    halves = {"half_x": True, "half_y": True}
    particles = _impact("3d", Sphere(1.0e-3), Plate(0.8e-3, 1.5e-3), halves)
    solver, de, dp = _run("3d", particles, 50, planes=(0, 1))
    s = solver.state
    print(f"3d: (E - E0)/KE0 = {de:.2e}, dP_z/P0 = {dp[2]:.2e}")
    assert abs(de) < 1e-3
    assert abs(dp[2]) < MOMENTUM_TOL
    assert s.eps_p.max() > 0.1
    # x <-> y partner of each particle, found from the initial lattice (same body, swapped x0)
    cells = np.round(particles.x0 / (0.5 * DX)).astype(np.int64)
    index = {(*c, b): i for i, (c, b) in enumerate(zip(map(tuple, cells), particles.body))}
    partner = np.array([index[(c[1], c[0], c[2], b)] for c, b in zip(cells, particles.body)])
    swap = [1, 0, 2]
    assert np.abs(s.x[partner][:, swap] - s.x).max() < 1e-12 * SPEED * solver.time
    assert np.abs(s.v[partner][:, swap] - s.v).max() < 1e-12 * SPEED
    assert np.abs(s.p[partner] - s.p).max() < 1e-12 * np.abs(s.p).max()
