"""Discrete conservation identities of the SPH rates for random particle states (docs/physics.md sections 1-2).

For any state the semi-discrete scheme must satisfy, to round-off,
    energy:    sum_i m_i (v_i . a_i + de_i/dt) = 0     (planar, r-z, 3D; with mirror ghosts)
    momentum:  sum_i m_i a_i = 0                      (planar and 3D; with mirror planes the
               components along them excepted; the z (axial) component in r-z)
because every pair term is antisymmetric (momentum) and the energy equation is built from the same
pair tensor (energy); mirror ghosts pair up as (i, ghost of j) with (j, ghost of i) and cancel the same
way, and the r-z hoop terms enter the energy as -H . v. The states are random: jittered lattice
positions, random v, S, rho, e, h, two bodies (cross-body compression-only pairs), a few failed particles,
tensile states (artificial stress on) and approaching pairs (artificial viscosity on).

Round-off scale: each sum is compared with the sum of the absolute values of its terms; float64 sums of
~1e3 particles x ~30 neighbours (fastmath reassociation) leave ~1e-15 of it, asserted below 1e-12.
"""

from __future__ import annotations

import numpy as np
import pytest

from hvisph.geometry.fill import fill_body
from hvisph.geometry.shapes import Plate
from sph_setups import RHO0, make_solver

DX = 1.0e-4
TOL = 1e-12
CASES = {
    # name: (geometry, symmetry planes, half_y (planar) / half_x,half_y (3d))
    "planar": ("planar", ()),
    "planar-mirror": ("planar", (1,)),
    "rz": ("rz", ()),
    "3d": ("3d", ()),
    "3d-mirror": ("3d", (0, 1)),
}


def _random_state(geometry: str, planes: tuple[int, ...], seed: int):
    rng = np.random.default_rng(seed)
    halves = {"half_y": 1 in planes} if geometry == "planar" else (
        {"half_x": 0 in planes, "half_y": 1 in planes} if geometry == "3d" else {})
    if geometry == "3d":
        shape = Plate(0.8e-3, 0.5e-3)
    else:
        shape = Plate(2.0e-3, 1.0e-3)
    p, _ = fill_body(shape, geometry, DX, rho=RHO0, h_factor=1.3, **halves)
    n, d = p.n, p.dim
    # jitter below dx/2 keeps every particle on its side of the mirror planes / axis
    p.x += rng.uniform(-0.3 * DX, 0.3 * DX, (n, d))
    p.v[:] = rng.normal(0.0, 300.0, (n, d))
    p.rho[:] = RHO0 * rng.uniform(0.9, 1.15, n)          # tension and compression
    p.e[:] = rng.uniform(0.0, 2.0e5, n)
    p.h[:] = 1.3 * DX * rng.uniform(0.9, 1.1, n)
    S = rng.normal(0.0, 2.0e8, (n, 6))
    S[:, 2] = -S[:, 0] - S[:, 1]                         # traceless
    if geometry != "3d":
        S[:, 4:] = 0.0                                   # no out-of-plane shear in planar / r-z
    p.S[:] = S
    p.body[:] = (p.x[:, 0] > 0.0).astype(np.int32)       # two bodies in contact along the axial mid-plane
    p.damage[rng.random(n) < 0.05] = 1.0                 # failed particles: p >= 0, S = 0
    return p


def _residuals(name: str, seed: int = 7):
    geometry, planes = CASES[name]
    solver = make_solver(_random_state(geometry, planes, seed), geometry, symmetry_planes=planes)
    solver.evaluate_rates()
    s = solver.state
    d = s.dim
    va = np.einsum("ij,ij->i", s.v, solver.acc[:, :d])
    power = s.m * (va + solver.dedt)
    energy = abs(power.sum()) / (np.abs(s.m * va).sum() + np.abs(s.m * solver.dedt).sum())
    force = s.m[:, None] * solver.acc[:, :d]
    momentum = np.abs(force.sum(axis=0)) / np.abs(force).sum(axis=0)
    # the rates are not trivially small: artificial stress and viscosity are active in these states
    assert np.count_nonzero(solver.mumax) > s.n // 2
    return energy, momentum


@pytest.mark.parametrize("name", list(CASES))
def test_energy_identity(name):
    energy, _ = _residuals(name)
    print(f"{name}: |sum m (v.a + de/dt)| / sum|.| = {energy:.2e}")
    assert energy < TOL


@pytest.mark.parametrize("name, components", [
    ("planar", [0, 1]), ("3d", [0, 1, 2]),
    # a mirror plane x_a = 0 exerts a force along a only: the other components stay exact
    ("planar-mirror", [0]), ("3d-mirror", [2]),
])
def test_momentum_identity(name, components):
    _, momentum = _residuals(name)
    print(f"{name}: |sum m a| / sum|m a| = {momentum}")
    assert np.all(momentum[components] < TOL)


def test_rz_axial_momentum_identity():
    """Axial (z) momentum in r-z: sum m a_z = 0.

    The ring-weighted pair forces are symmetric (m_i m_j (T_i + T_j) . gW_ij) and the axis ghosts pair up
    as above; the r-z hoop terms may only act radially (an axial body force per particle, like the
    former S_zr - sigma . G correction, broke this by ~3% of sum|m a_z| for these states).
    """
    _, momentum = _residuals("rz")
    print(f"rz: |sum m a_z| / sum|m a_z| = {momentum[0]:.2e}")
    assert momentum[0] < TOL
