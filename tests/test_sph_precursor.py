"""Elastic precursor (Wilkins-type, docs/physics.md sections 7.2-7.3): 6061-T6 flyer at 200 m/s onto a target
at rest, planar.

Reference numbers (Table 1 of the seed paper; K = rho0 C1^2 = 74.22 GPa, G = 26 GPa, Y0 = A = 324 MPa):
    c_L      = sqrt((K + 4G/3)/rho0)       = 6347 m/s
    sigma_HEL = Y0 (K + 4G/3)/(2G)          = 0.678 GPa  (uniaxial strain reaches s_eq = Y0)
    u_HEL    = sigma_HEL/(rho0 c_L)         = 39.5 m/s   (momentum jump across the elastic wave)
The plastic wave runs from the HEL state to the final state u2 = 100 m/s (symmetric impact), with
sigma(eps) = p_H(mu) + 2Y0/3 along the plastic branch (uniaxial strain eps = 1 - rho0/rho, the energy
term of the EOS is ~0.1% here) and the Lagrangian jump conditions
    sigma2 - sigma_HEL = rho0 U (u2 - u_HEL),   eps2 - eps_HEL = (u2 - u_HEL)/U,
solved below (brentq): sigma2 = 1.568 GPa, U = 5442 m/s.

Why the geometry (dx, lengths) is what it is: the two fronts separate at (1/U - 1/c_L) = 0.026 us/mm, so
the plastic wave trails the precursor by only 0.26 us (1.4 mm) at 10 mm depth; the precursor amplitude is
therefore read where it is defined, at the onset of yield of each particle (the first step with
eps_p > 0: the longitudinal stress the elastic wave carries when plastic flow begins), not from a
plateau, which SPH's ~4 h wide fronts would hide until ~30 mm. The strip is 8 mm wide (mirrored at
y = 0) so that the edge release, from the impact corner (0, 8 mm) at c_L, reaches (X <= 10 mm, y < 1 mm)
at least (sqrt(X^2 + 8^2) - X)/c_L = 0.44 us after the precursor; the flyer (2 mm) release reaches depth X
at (4 mm + X)/c_L, after the plastic plateau is sampled; the 12 mm target puts the rear reflection past
the 10 mm samples until 2.2 us.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from sph_setups import C1, C_L, G, K, RHO0, S1, Y0, arrival_times, flyer_target, make_solver

FLYER_SPEED = 200.0
U2 = FLYER_SPEED / 2.0
SIGMA_HEL = Y0 * (K + 4.0 * G / 3.0) / (2.0 * G)
U_HEL = SIGMA_HEL / (RHO0 * C_L)
EPS_HEL = SIGMA_HEL / (RHO0 * C_L**2)


def _plastic_branch(eps: float) -> float:
    mu = eps / (1.0 - eps)
    return RHO0 * C1**2 * mu * (1.0 + mu) / (1.0 - (S1 - 1.0) * mu) ** 2 + 2.0 * Y0 / 3.0


def _plastic_jump() -> tuple[float, float]:
    """(sigma2, U) of the plastic wave from the HEL state to u2 (module docstring)."""
    eps2 = brentq(lambda e: (_plastic_branch(e) - SIGMA_HEL) * (e - EPS_HEL) - RHO0 * (U2 - U_HEL) ** 2,
                  EPS_HEL * 1.0001, 0.2)
    return _plastic_branch(eps2), (U2 - U_HEL) / (eps2 - EPS_HEL)


SIGMA2, U_PLASTIC = _plastic_jump()


def test_reference_numbers():
    """The derived numbers match docs/physics.md sections 7.2-7.3 (guards the formulas above against typos)."""
    assert C_L == pytest.approx(6347.0, abs=1.0)
    assert SIGMA_HEL == pytest.approx(0.678e9, rel=2e-3)
    assert U_HEL == pytest.approx(39.5, abs=0.1)
    assert math.isfinite(SIGMA2) and 1.5e9 < SIGMA2 < 1.65e9
    assert C1 < U_PLASTIC < C_L


def _run(dx: float):
    particles, n_flyer = flyer_target("planar", dx, 2.0e-3, 12.0e-3, 8.0e-3, FLYER_SPEED)
    solver = make_solver(particles, "planar", symmetry_planes=(1,))
    x0 = particles.x0
    sample = np.nonzero((np.arange(particles.n) >= n_flyer) & (x0[:, 1] < 1.0e-3))[0]
    t, sig, vel, eps_p = [], [], [], []
    while solver.time < 1.8e-6:
        solver.step()
        s = solver.state
        t.append(solver.time)
        sig.append(s.p[sample] - s.S[sample, 0])      # longitudinal stress, compression positive
        vel.append(s.v[sample, 0].copy())
        eps_p.append(s.eps_p[sample].copy())
    return x0[sample, 0], np.array(t), np.array(sig), np.array(vel), np.array(eps_p)


def _check_precursor(run, dx: float) -> dict[str, float]:
    depth, t, sig, vel, eps_p = run
    # precursor amplitude: per particle, the longitudinal stress and velocity at the onset of yield
    onset = np.argmax(eps_p > 0.0, axis=0)
    yielded = (eps_p > 0.0).any(axis=0)
    cols = np.arange(depth.size)
    deep = yielded & (depth >= 5.0e-3) & (depth < 10.0e-3)
    assert deep.sum() > 20
    sigma_on = sig[onset, cols][deep].mean()
    u_on = vel[onset, cols][deep].mean()
    # precursor speed: slope of the arrival of sigma_HEL/2 against depth, 4-10 mm
    front = (depth >= 4.0e-3 - 0.6 * dx) & (depth <= 10.0e-3 + 0.6 * dx)
    ta = arrival_times(t, sig[:, front], 0.5 * SIGMA_HEL)
    c_pre = 1.0 / np.polyfit(depth[front], ta, 1)[0]
    # plastic wave: arrival of (sigma_HEL + sigma2)/2, 2-8 mm; final state averaged 0.1-0.3 us behind it
    level = 0.5 * (SIGMA_HEL + SIGMA2)
    back = (depth >= 2.0e-3 - 0.6 * dx) & (depth <= 8.0e-3 + 0.6 * dx)
    tp = arrival_times(t, sig[:, back], level)
    c_pl = 1.0 / np.polyfit(depth[back], tp, 1)[0]
    plateau = []
    for k in np.nonzero(back & (depth <= 4.0e-3 + 0.6 * dx))[0]:
        tk = arrival_times(t, sig[:, [k]], level)[0]
        w = (t > tk + 0.1e-6) & (t < tk + 0.3e-6)
        plateau.append(sig[w, k].mean())
    out = {"sigma_onset": sigma_on, "u_onset": u_on, "c_precursor": c_pre, "c_plastic": c_pl,
           "sigma2": float(np.mean(plateau))}
    print(f"dx = {dx * 1e3:.2f} mm: " + ", ".join(f"{k} = {v:.5g}" for k, v in out.items())
          + f"  (reference sigma_HEL {SIGMA_HEL:.4g}, u_HEL {U_HEL:.3g}, c_L {C_L:.4g}, U {U_PLASTIC:.4g}, "
          f"sigma2 {SIGMA2:.4g})")
    return out


def _assert_precursor(out: dict[str, float]) -> None:
    """Tolerances (the same at both resolutions; the measured values barely move with dx):

    * sigma_HEL 5%: the MG law is stiffer than K mu by (1 + 1.8 mu) at mu = 0.006 (+1.1%), and the
      step that first yields overshoots the surface by one step's stress increment (~1-2%).
    * u_HEL 5%: follows sigma through the jump condition, with the SPH wave speed below.
    * c_L 5%: the lattice moment of the cubic spline at h = 1.3 dx is M_xx = 1.0105 (both the velocity
      gradient and the stress divergence scale by it, so the long-wave speed is 1.0105 c_L), and the
      half-amplitude point of the spreading, yield-clipped front drifts ahead (~1-3%).
    * plastic wave speed and final stress 3%: a weak shock, its jump conditions hold to the ringing.
    """
    assert out["sigma_onset"] == pytest.approx(SIGMA_HEL, rel=0.05)
    assert out["u_onset"] == pytest.approx(U_HEL, rel=0.05)
    assert out["c_precursor"] == pytest.approx(C_L, rel=0.05)
    assert out["c_plastic"] == pytest.approx(U_PLASTIC, rel=0.03)
    assert out["sigma2"] == pytest.approx(SIGMA2, rel=0.03)
    # two waves: the precursor outruns the plastic wave
    assert out["c_precursor"] > 1.1 * out["c_plastic"]


def test_elastic_precursor_coarse():
    """dx = 0.2 mm (2800 particles): the checks of :func:`_assert_precursor`."""
    _assert_precursor(_check_precursor(_run(2.0e-4), 2.0e-4))


@pytest.mark.slow
def test_elastic_precursor_fine():
    """dx = 0.1 mm (11200 particles, ~40 s): the same checks at twice the resolution."""
    _assert_precursor(_check_precursor(_run(1.0e-4), 1.0e-4))
