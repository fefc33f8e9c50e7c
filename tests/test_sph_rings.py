"""Gray's colliding rubber rings (Gray, Monaghan & Swift 2001, docs/physics.md Sources), planar 2D:
a stability test (set-up after that paper; the checks below are this test's own).

Two elastic rings, E = 1e7 Pa, nu = 0.3975, rho = 1 kg/m3, inner/outer radii 0.03/0.04 m, centres at
x = -/+0.041 m, moving at +/-0.059 c0 with c0 = sqrt(K/rho), K = E/(3(1 - 2 nu)) = 1.626e7 Pa: c0 = 4032 m/s,
u = 238 m/s; h = 1.5 dx; artificial stress on (eps = 0.3, n = 4, the solver's default). The rings are
different bodies in contact mode (numerics contact_between_bodies: compression only; by default bodies
would weld into one continuum). Pass (Gray et al.): they rebound without clumping or fracture.

Run: the full rings (no mirror plane; test_half_model_keeps_particles_above_the_mirror checks the half model), dx =
1 mm (10 particles across the wall; 4400 particles, ~5500 steps), to t = 2.4e-4 s, past the instant
(~1.8e-4 s) the centre-of-mass velocities reverse.
Checks:
  * rebound: each ring's centre-of-mass velocity has reversed and regained > 20% of u (a fully
    elastic rebound would regain u; the rings still vibrate strongly at separation and part of the
    energy stays in those modes, so only the sign and a clear magnitude are asserted);
  * no separation: every particle keeps >= 3 same-ring neighbours within 2h,
    and each ring stays one connected piece when particles closer than 1.5 dx are linked (a crack
    or an ejected particle opens a gap > 1.5 dx in a lattice of spacing dx);
  * energy error < 1%: elastic waves are weakly damped by the artificial viscosity, which books the
    loss as heat, so the total is kept to the time-integration error.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from hvisph.geometry.fill import fill_body
from hvisph.geometry.shapes import Sphere
from hvisph.sph.state import Particles
from sph_setups import elastic_table, make_solver

E, NU, RHO = 1.0e7, 0.3975, 1.0
C0 = math.sqrt(E / (3.0 * (1.0 - 2.0 * NU)) / RHO)
U = 0.059 * C0
R_IN, R_OUT, CENTRE = 0.03, 0.04, 0.041
DX = 1.0e-3
T_END = 2.4e-4


def _ring(centre: float, vx: float, body: int, half: bool = False) -> Particles:
    disc, _ = fill_body(Sphere(2.0 * R_OUT), "planar", DX, rho=RHO, h_factor=1.5, body=body, center=centre,
                        half_y=half, velocity=np.array([vx, 0.0]))
    keep = np.hypot(disc.x[:, 0] - centre, disc.x[:, 1]) >= R_IN
    ring = Particles(**{k: a[keep] for k, a in disc.arrays().items()})
    ring.m[:] = RHO * DX * DX                    # lattice cell mass (no rescaling to the disc area)
    return ring


def _neighbour_checks(x: np.ndarray, h: np.ndarray) -> tuple[int, int]:
    """(min same-ring neighbours within 2h, connected pieces at link length 1.5 dx)."""
    counts = np.array([len(c) for c in cKDTree(x).query_ball_point(x, 2.0 * h)]) - 1
    pairs = cKDTree(x).query_pairs(1.5 * DX, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(len(x), len(x)))
    n_pieces, _ = connected_components(graph, directed=False)
    return int(counts.min()), int(n_pieces)


@pytest.mark.slow
def test_rubber_rings_rebound_without_fracture():
    particles = Particles.concatenate([_ring(-CENTRE, U, 0), _ring(CENTRE, -U, 1)])
    solver = make_solver(particles, "planar", table=elastic_table(E, NU, RHO), h_factor=1.5,
                         contact_between_bodies=True)
    rings = [particles.body == 0, particles.body == 1]
    worst_neighbours, worst_pieces = 10**9, 1
    while solver.time < T_END:
        solver.step()
        if solver.step_count % 200 == 0:
            s = solver.state
            for r in rings:
                nb, pieces = _neighbour_checks(s.x[r], s.h[r])
                worst_neighbours = min(worst_neighbours, nb)
                worst_pieces = max(worst_pieces, pieces)
    s = solver.state
    vcm = [float((s.m[r] * s.v[r, 0]).sum() / s.m[r].sum()) for r in rings]
    print(f"rings: v_cm = {vcm[0]:.1f}, {vcm[1]:.1f} m/s (initial +/-{U:.1f}), min neighbours "
          f"{worst_neighbours}, max pieces {worst_pieces}, energy error {solver.energy_error:.2e}")
    assert vcm[0] < -0.2 * U and vcm[1] > 0.2 * U
    assert worst_neighbours >= 3
    assert worst_pieces == 1
    assert solver.energy_error < 1e-2


@pytest.mark.slow
def test_half_model_keeps_particles_above_the_mirror():
    """The half model (y > 0, mirrored at y = 0) of the same collision: no particle may cross y = 0.

    A symmetry plane is a frictionless rigid wall for the half model; a particle crossing it is
    outside the modelled half-space. Run to 3e-5 s (the contact flattens at the line of centres).
    """
    particles = Particles.concatenate([_ring(-CENTRE, U, 0, half=True), _ring(CENTRE, -U, 1, half=True)])
    solver = make_solver(particles, "planar", table=elastic_table(E, NU, RHO), symmetry_planes=(1,),
                         h_factor=1.5, contact_between_bodies=True)
    y_min = np.inf
    while solver.time < 3.0e-5:
        solver.step()
        y_min = min(y_min, float(solver.state.x[:, 1].min()))
    print(f"half rings: min y = {y_min / DX:.2f} dx")
    assert y_min >= 0.0
