"""Per-particle material updates applied at every stage of the integrator.

* :func:`thermodynamics_of` -- p, c from the EOS of a particle's material, T = T_ref + e/c_v,
  and the failed-particle rule p = max(p, 0) with S = 0 (physics.md section 1);
  :func:`update_thermodynamics` applies it to every particle.
* :func:`plastic_return_of` -- radial return of the trial deviator to the Johnson-Cook yield surface,
  plastic strain and strain-rate update, Johnson-Cook damage accumulation and the spall test (physics.md
  sections 1, 3).

Both take one particle's index, so that the integrator runs them inside its own fused parallel loop
(:func:`hvisph.sph.solver._kick`; inlined there by Numba, since a compiled call per particle
would reference-count every array it passes), and call the scalar material laws of :mod:`hvisph.materials`,
so every geometry and every scheme shares them.
"""

from __future__ import annotations

import math

from numba import njit, prange

from hvisph.materials.eos import pressure_soundspeed
from hvisph.materials.failure import apply_failed_state, update_damage
from hvisph.materials.layout import SHEAR_MODULUS
from hvisph.materials.strength import radial_return, yield_stress
from hvisph.materials.thermal import temperature


@njit(cache=True, inline="always")
def thermodynamics_of(i, rho, e, S, damage, mat, table, p, cs, T):
    """Particle ``i``'s p, cs, T from its rho and e, with the failed state (S = 0, p >= 0) where D >= 1."""
    mp = table[mat[i]]
    pi, ci = pressure_soundspeed(rho[i], e[i], mp)
    p[i] = apply_failed_state(S[i], pi, damage[i])
    cs[i] = ci
    T[i] = temperature(e[i], mp)


@njit(cache=True, parallel=True)
def update_thermodynamics(rho, e, S, damage, mat, table, p, cs, T):
    """Fill p, cs, T (in place) from rho and e for every particle (:func:`thermodynamics_of`)."""
    for i in prange(rho.shape[0]):
        thermodynamics_of(i, rho, e, S, damage, mat, table, p, cs, T)


@njit(cache=True, inline="always")
def plastic_return_of(i, S, eps_p, epsdot_p, damage, p, T, mat, table, dt, accumulate, spall_sigma,
                      nonlocal_spall):
    """Return particle ``i``'s deviator to its yield surface (in place).

    Y = Y_JC(eps_p, epsdot_p, T), zero for failed particles. With ``accumulate`` (the end-of-step
    stage) the plastic increment d(eps_p) = (s_eq - Y)/(3G) is added to eps_p, epsdot_p = d(eps_p)/dt,
    the damage grows by d(eps_p)/eps_f(p, s_eq, epsdot_p, T) and the spall criterion is tested
    (:func:`hvisph.materials.failure.update_damage`; with ``nonlocal_spall`` on the kernel-averaged largest
    principal stress ``spall_sigma`` of the last rate evaluation, :mod:`hvisph.sph.pairs`); a particle
    reaching D = 1 loses its deviator.
    The triaxiality -p/s_eq uses the returned s_eq (= Y). For molten material Y = 0, s* reads 0
    and compressed melt accumulates damage; taking the trial s_eq instead keeps it intact, but then the
    melt carries the unlimited Mie-Grueneisen tension of Table 1 (no spall cut-off) and the SPC debris tip
    ran at 1.16 v instead of 0.94 v, so the returned value is kept (docs/validation.md). Without it (the predictor stage) only the return is applied, so the rates are evaluated on
    an admissible stress while the history variables advance once per step.
    """
    mp = table[mat[i]]
    y = 0.0 if damage[i] >= 1.0 else yield_stress(eps_p[i], epsdot_p[i], T[i], mp)
    d_eps = radial_return(S[i], y, mp[SHEAR_MODULUS])
    if not accumulate:
        return
    eps_p[i] += d_eps
    epsdot_p[i] = d_eps / dt
    if damage[i] < 1.0:
        sigma1 = spall_sigma[i] if nonlocal_spall else math.nan
        damage[i] = update_damage(damage[i], d_eps, p[i], S[i], epsdot_p[i], T[i], mp, sigma1)
        if damage[i] >= 1.0:
            p[i] = apply_failed_state(S[i], p[i], damage[i])
