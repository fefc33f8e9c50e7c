"""A tension-free body in homologous expansion flies apart ballistically in r-z, as it does in 3D.

A failed (damage = 1) Al sphere, 20 spacings across, at rho0 with the velocity field v = a x
(a = 3.3e5 /s, 1 km/s at its surface): every pair separates (no viscosity), the density falls
(rho0 / (1 + a t)^3 in the exact flow), so the pressure of the failed material, cut at p >= 0, is zero
everywhere and nothing can change the velocities. In r-z the hoop correction once took the full
ring-weighted kernel-gradient sum G at the body's outer surface, where its r_i * (planar surface sum)
part made G_r ~ -4 instead of ~ 1/2: the strain rate (G_r - 1) v_r/r compressed the outer rings of the
expanding body (16 GPa in 0.25 us) and the radial velocity fell to 82% of its value by 0.25 us
(docs/validation.md). The correction now keeps only the first-moment part of G (rates.py).
"""

import numpy as np

from hvisph.geometry.fill import fill_body
from hvisph.geometry.shapes import Sphere
from sph_setups import RHO0, make_solver

DX = 0.3e-3
RATE = 3.3e5


def test_failed_sphere_expands_ballistically_in_rz():
    body, _ = fill_body(Sphere(20 * DX), "rz", DX, rho=RHO0, h_factor=1.3, body=0, center=0.0)
    body.T[:] = 293.0
    body.damage[:] = 1.0
    body.v[:] = RATE * body.x
    v0 = body.v.copy()
    solver = make_solver(body, "rz")
    while solver.time < 0.25e-6:          # the body grows by 8% in radius
        solver.step()
    s = solver.state
    assert s.p.max() == 0.0
    # any force would show here: 0.25 us of the old surface compression took 18% of the radial speed
    assert np.abs(s.v - v0).max() < 1e-6 * np.abs(v0).max()
