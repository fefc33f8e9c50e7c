"""Flyer-plate Hugoniot (docs/physics.md section 7.1): symmetric 6061-T6 impact at 2 km/s, planar and r-z.

Reference state (Rankine-Hugoniot, symmetric impact of identical plates, linear Us-up law):
    up = v/2 = 1.0 km/s,  Us = C1 + S1 up = 5.240 + 1.4 * 1.0 = 6.640 km/s,
    p  = rho0 Us up = 2703 * 6640 * 1000 = 17.95 GPa.
Setup: dx = 0.1 mm, flyer 2 mm, target 6 mm, half-width 6 mm (planar strip mirrored at y = 0, r-z disc).
Only target particles within 1 mm of the axis are sampled, and only before any release reaches them:
  * the flyer's rear release (flyer shock reaches its back at 2 mm / 6.64 km/s = 0.30 us, then runs
    forward at the shocked Lagrangian sound speed ~ 8.8 km/s) reaches target depth X at
    0.30 us + (2 mm + X) / 8.8 km/s, i.e. 0.75 us at X = 2 mm, while the shock arrives at X / Us = 0.30 us;
  * the edge release starts at the impact-face corner (0, 6 mm) and needs > 0.6 us to reach (X <= 3 mm, r < 1 mm).
The plateau is averaged over [t_arrival + 0.08 us, t_arrival + 0.25 us] at depths 1-3 mm, inside both limits.
"""

from __future__ import annotations

import numpy as np
import pytest

from sph_setups import C1, RHO0, S1, arrival_times, flyer_target, make_solver

SPEED = 2000.0
UP = SPEED / 2.0                       # symmetric impact: the interface moves at v/2
US = C1 + S1 * UP                      # 6640 m/s
P_H = RHO0 * US * UP                   # 17.95 GPa
DX = 1.0e-4


@pytest.fixture(scope="module", params=["planar", "rz"])
def flyer_run(request):
    geometry = request.param
    particles, n_flyer = flyer_target(geometry, DX, 2.0e-3, 6.0e-3, 6.0e-3, SPEED)
    solver = make_solver(particles, geometry, symmetry_planes=(1,) if geometry == "planar" else ())
    x0 = particles.x0
    sample = np.nonzero((np.arange(particles.n) >= n_flyer) & (x0[:, 1] < 1.0e-3))[0]
    times, vel, pres = [], [], []
    while solver.time < 0.8e-6:
        solver.step()
        times.append(solver.time)
        vel.append(solver.state.v[sample, 0].copy())
        pres.append(solver.state.p[sample].copy())
    return geometry, x0[sample, 0], x0[sample, 1], np.array(times), np.array(vel), np.array(pres)


def test_shock_speed_from_arrival_times(flyer_run):
    """Us from the slope of arrival time (v = up/2) against Lagrangian depth, 1-5 mm, within 3%.

    The half-amplitude point of a steady smeared shock moves at the shock speed, so the slope does not
    depend on the shock width (~4 h). 3% covers the elastic-plastic Hugoniot (the longitudinal stress
    carries 2Y/3 ~ 0.25 GPa on top of p, so Us = sigma/(rho0 up) is ~1.4% above the hydrodynamic value)
    and the post-shock ringing of SPH with artificial viscosity.
    """
    geometry, depth, _, t, vel, _ = flyer_run
    sel = (depth >= 1.0e-3) & (depth <= 5.0e-3)
    ta = arrival_times(t, vel[:, sel], 0.5 * UP)
    assert np.all(np.isfinite(ta))
    slope = np.polyfit(depth[sel], ta, 1)[0]
    us = 1.0 / slope
    print(f"{geometry}: Us = {us:.1f} m/s (reference {US:.1f})")
    assert us == pytest.approx(US, rel=0.03)


def _plateau(flyer_run):
    geometry, depth, _, t, vel, pres = flyer_run
    p_mean, v_mean = [], []
    for d in (1.0e-3, 2.0e-3, 3.0e-3):
        cols = np.nonzero(np.abs(depth - d) < 0.6 * DX)[0]
        for k in cols:
            ta = arrival_times(t, vel[:, [k]], 0.5 * UP)[0]
            window = (t > ta + 0.08e-6) & (t < ta + 0.25e-6)
            assert window.sum() > 20
            p_mean.append(pres[window, k].mean())
            v_mean.append(vel[window, k].mean())
    return geometry, np.array(p_mean), np.array(v_mean)


def test_plateau_pressure_and_particle_velocity(flyer_run):
    """Time-averaged plateau: p within 3% of 17.95 GPa, particle velocity within 2% of 1.0 km/s.

    up = v/2 is exact by symmetry of identical plates, so the velocity tolerance only covers the
    ringing behind the viscous shock that survives the 0.17 us average (2%). The pressure reference is
    the hydrodynamic Hugoniot; with strength the longitudinal stress carries 2Y/3 ~ 0.25 GPa of the
    jump, which moves p by ~1% at the same up, and the ringing adds ~1%: 3%. Each sampled particle's
    own average must be within 5% (no particle off the plateau), in r-z the first rings too, whose
    gradient weights are not exact at the axis (hvisph.sph.pairs; the first two rings read ~3% high,
    docs/validation.md).
    """
    geometry, p_mean, v_mean = _plateau(flyer_run)
    print(f"{geometry}: plateau p = {p_mean.mean() / 1e9:.3f} GPa (reference {P_H / 1e9:.3f}), "
          f"v = {v_mean.mean():.1f} m/s (reference {UP:.0f})")
    assert p_mean.mean() == pytest.approx(P_H, rel=0.03)
    assert v_mean.mean() == pytest.approx(UP, rel=0.02)
    assert np.all(np.abs(p_mean / P_H - 1.0) < 0.05)
