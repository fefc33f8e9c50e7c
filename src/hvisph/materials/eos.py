"""Equations of state p(rho, e) with their bulk sound speed: Mie-Grueneisen (linear Us-up) and Tillotson.

Every law returns the pair (p, c) where c is the bulk sound speed of the law itself,

    c_B^2 = dp/drho|_e + (dp/de|_rho) p / rho^2,

i.e. the slope of p along the isentrope (de = p drho / rho^2), from analytic derivatives. Where the law
has no real sound speed (c_B^2 <= 0: expanded states inside the spinodal, or the zero-pressure region of
Tillotson) the returned c is the floor ``SOUND_SPEED_FLOOR * c_ref`` (c_ref = C1 for Mie-Grueneisen,
sqrt(A/rho0) for Tillotson). The solver needs a positive signal speed there for the time step and the
artificial viscosity; 10 % of the reference speed is far below any physical sound speed of a condensed
state (so it never changes a real one: at mu = -0.1 the 6061-T6 law still gives c ~ 0.8 C1) and keeps
the viscosity switched on in spalling or vaporising material without limiting the time step.

Hot loops call :func:`pressure_soundspeed` with one packed material row (``hvisph.materials.layout``),
which also applies the minimum-pressure (spall) cut-off p >= P_MIN. The cut-off acts on p only; c is the
law's value at the un-clipped state.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from hvisph.materials.layout import (
    EOS_KIND, EOS_MIE_GRUNEISEN, EOS_TILLOTSON, MG_C0, MG_EXPANSION, MG_EXPANSION_GAMMA, MG_GAMMA0, MG_S1,
    MG_TENSION, MG_TENSION_LINEAR,
    P_MIN, RHO0, TIL_A, TIL_ALPHA, TIL_B, TIL_BETA, TIL_E0, TIL_ECV, TIL_EIV, TIL_SMALL_A, TIL_SMALL_B,
)

#: floor of the returned sound speed, as a fraction of the law's reference sound speed (see module doc)
SOUND_SPEED_FLOOR = 0.1
#: the linear Us-up Hugoniot is singular at mu = 1/(S1-1); beyond this fraction of that compression it is
#: continued along its tangent, so p and c stay finite and increasing (3.25 rho0 for S1 = 1.4: never
#: reached in a physical state, only a guard against a numerically crushed particle)
HUGONIOT_CAP = 0.9
#: densities below this fraction of rho0 are raised to it before dividing by rho (guards rho = 0)
DENSITY_FLOOR = 1e-12
#: Tillotson: below this eta = rho/rho0, and unless e >= E_cv, the material carries no pressure
#: (fractured / cavitated; docs/physics.md section 3.3, as in the Melosh-type implementations)
TILLOTSON_ETA_LIMIT = 0.9
#: Tillotson: w = 1 + e/(E0 eta^2) is kept above this value; only reached for e < -0.9 E0 eta^2, an
#: unphysical negative energy (e >= 0 on every isentrope from the reference state)
TILLOTSON_W_MIN = 0.1


@njit(cache=True)
def _floored_soundspeed(c2, c_ref):
    floor = SOUND_SPEED_FLOOR * c_ref
    return math.sqrt(max(c2, floor * floor))


@njit(cache=True)
def linear_hugoniot(mu, rho0, c0, s1):
    """Hugoniot of the linear Us = c0 + s1 up law as a function of mu = rho/rho0 - 1.

    Returns (p_H, e_H, dp_H/dmu, de_H/dmu) with (docs/physics.md section 3.3; derivatives [D])

        p_H = rho0 c0^2 mu (1 + mu) / [1 - (s1-1) mu]^2
        e_H = p_H mu / (2 rho0 (1 + mu)) = c0^2 mu^2 / (2 [1 - (s1-1) mu]^2)
        dp_H/dmu = rho0 c0^2 [1 + (s1+1) mu] / [1 - (s1-1) mu]^3
        de_H/dmu = c0^2 mu / [1 - (s1-1) mu]^3

    Beyond mu_cap = HUGONIOT_CAP/(s1-1) (s1 > 1 only) both curves continue along their tangent.
    """
    a = s1 - 1.0
    extra = 0.0
    if a > 0.0:
        mu_cap = HUGONIOT_CAP / a
        if mu > mu_cap:
            extra = mu - mu_cap
            mu = mu_cap
    d = 1.0 - a * mu
    k = rho0 * c0 * c0
    p_h = k * mu * (1.0 + mu) / (d * d)
    e_h = c0 * c0 * mu * mu / (2.0 * d * d)
    dp_h = k * (1.0 + (s1 + 1.0) * mu) / (d * d * d)
    de_h = c0 * c0 * mu / (d * d * d)
    return p_h + dp_h * extra, e_h + de_h * extra, dp_h, de_h


@njit(cache=True)
def mie_grueneisen(rho, e, rho0, c0, s1, gamma0, tension_linear, expansion_gamma=False):
    """Mie-Grueneisen pressure and sound speed, Autodyn "Shock" form (physics.md section 3).

        mu = rho/rho0 - 1,   p = p_H(mu) + Gamma0 rho0 (e - e_H(mu))      (Gamma rho = Gamma0 rho0)

    with the Hugoniot of :func:`linear_hugoniot`. In tension (mu < 0) and with ``tension_linear`` true the
    LS-DYNA/Spheral branch p = rho0 c0^2 mu + Gamma0 rho0 e is used instead. With ``expansion_gamma``
    the Grueneisen coefficient is held at Gamma0 in expansion (Gamma rho = Gamma0 rho for mu < 0), so the
    thermal pressure of hot expanded material falls with its density as in a gas, instead of staying at
    Gamma0 rho0 e (which gives a debris vapour at rho ~ 0.1 rho0, e ~ 20 MJ/kg a sound speed of ~100 km/s);
    then dp/drho|_e gains + Gamma0 (e - e_ref) and dp/de = Gamma0 rho. Sound speed [D]:

        dp/drho|_e = c0^2 [1 + (s1 + 1 - Gamma0) mu] / [1 - (s1-1) mu]^3   (Hugoniot branch)
        dp/drho|_e = c0^2                                                  (linear tension branch)
        dp/de|_rho = Gamma0 rho0,   c^2 = dp/drho|_e + Gamma0 rho0 p / rho^2

    Returns (p, c); c is floored (module doc), no pressure cut-off is applied here.
    """
    mu = rho / rho0 - 1.0
    g_rho = gamma0 * rho if expansion_gamma and mu < 0.0 else gamma0 * rho0
    if tension_linear and mu < 0.0:
        p_ref, e_ref, dp_ref, de_ref = rho0 * c0 * c0 * mu, 0.0, rho0 * c0 * c0, 0.0
    else:
        p_ref, e_ref, dp_ref, de_ref = linear_hugoniot(mu, rho0, c0, s1)
    p = p_ref + g_rho * (e - e_ref)
    dp_drho = (dp_ref - g_rho * de_ref) / rho0
    if expansion_gamma and mu < 0.0:
        dp_drho += gamma0 * (e - e_ref)
    r = max(rho, DENSITY_FLOOR * rho0)
    return p, _floored_soundspeed(dp_drho + g_rho * p / (r * r), c0)


@njit(cache=True)
def _tillotson_compressed(rho, e, rho0, big_a, big_b, a, b, w):
    """Compressed / cold branch p_c = (a + b/w) rho e + A mu + B mu^2 and its partial derivatives."""
    mu = rho / rho0 - 1.0
    p = (a + b / w) * rho * e + big_a * mu + big_b * mu * mu
    # dw/drho = -2 (w-1)/rho and dw/de = (w-1)/e  =>
    dp_drho = (a + b / w) * e + 2.0 * b * e * (w - 1.0) / (w * w) + (big_a + 2.0 * big_b * mu) / rho0
    dp_de = (a + b / w) * rho - b * rho * (w - 1.0) / (w * w)
    return p, dp_drho, dp_de


@njit(cache=True)
def _tillotson_expanded(rho, e, rho0, big_a, a, b, w, alpha, beta):
    """Hot expanded branch and its partial derivatives, with x = rho0/rho - 1:

    p_e = a rho e + [b rho e / w + A mu exp(-beta x)] exp(-alpha x^2)
    """
    mu = rho / rho0 - 1.0
    x = rho0 / rho - 1.0
    dx_drho = -rho0 / (rho * rho)
    f = b * rho * e / w
    df_drho = b * e / w + 2.0 * b * e * (w - 1.0) / (w * w)
    df_de = b * rho / w - b * rho * (w - 1.0) / (w * w)
    eb = math.exp(-beta * x)
    h = big_a * mu * eb
    dh_drho = big_a * eb * (1.0 / rho0 - beta * mu * dx_drho)
    q = math.exp(-alpha * x * x)
    dq_drho = -2.0 * alpha * x * dx_drho * q
    p = a * rho * e + (f + h) * q
    dp_drho = a * e + (df_drho + dh_drho) * q + (f + h) * dq_drho
    dp_de = a * rho + df_de * q
    return p, dp_drho, dp_de


@njit(cache=True)
def tillotson(rho, e, rho0, big_a, big_b, a, b, e0, e_iv, e_cv, alpha, beta):
    """Tillotson pressure and sound speed (Tillotson 1962; Melosh 1989; physics.md section 3).

    eta = rho/rho0, mu = eta - 1, w = e/(E0 eta^2) + 1:

    * eta >= 1 or e <= E_iv (compressed or cold): p_c = (a + b/w) rho e + A mu + B mu^2
    * eta < 1 and e >= E_cv (hot expanded):
      p_e = a rho e + [b rho e/w + A mu exp(-beta(1/eta - 1))] exp(-alpha (1/eta - 1)^2)
    * eta < 1 and E_iv < e < E_cv: p = [(e - E_iv) p_e + (E_cv - e) p_c] / (E_cv - E_iv)
    * eta < TILLOTSON_ETA_LIMIT and e < E_cv: p = 0 (and c = floor).

    The sound speed is c^2 = dp/drho|_e + dp/de|_rho p/rho^2 from the analytic derivatives of the branch
    in use (the blend differentiates its weights too), floored at SOUND_SPEED_FLOOR sqrt(A/rho0).
    Returns (p, c).
    """
    c_ref = math.sqrt(big_a / rho0)
    r = max(rho, DENSITY_FLOOR * rho0)
    eta = r / rho0
    if eta < TILLOTSON_ETA_LIMIT and e < e_cv:
        return 0.0, _floored_soundspeed(0.0, c_ref)
    w = max(e / (e0 * eta * eta) + 1.0, TILLOTSON_W_MIN)
    if eta >= 1.0 or e <= e_iv:
        p, dp_drho, dp_de = _tillotson_compressed(r, e, rho0, big_a, big_b, a, b, w)
    elif e >= e_cv:
        p, dp_drho, dp_de = _tillotson_expanded(r, e, rho0, big_a, a, b, w, alpha, beta)
    else:
        pc, dpc_drho, dpc_de = _tillotson_compressed(r, e, rho0, big_a, big_b, a, b, w)
        pe, dpe_drho, dpe_de = _tillotson_expanded(r, e, rho0, big_a, a, b, w, alpha, beta)
        span = e_cv - e_iv
        we = (e - e_iv) / span
        wc = (e_cv - e) / span
        p = we * pe + wc * pc
        dp_drho = we * dpe_drho + wc * dpc_drho
        dp_de = we * dpe_de + wc * dpc_de + (pe - pc) / span
    return p, _floored_soundspeed(dp_drho + dp_de * p / (r * r), c_ref)


@njit(cache=True)
def pressure_soundspeed(rho, e, mp):
    """(p, c) of density ``rho`` and specific internal energy ``e`` for the packed material row ``mp``.

    Dispatches on ``mp[EOS_KIND]`` and applies the minimum-pressure cut-off p = max(p, mp[P_MIN]).
    """
    kind = int(mp[EOS_KIND])
    if kind == EOS_MIE_GRUNEISEN:
        p, c = mie_grueneisen(rho, e, mp[RHO0], mp[MG_C0], mp[MG_S1], mp[MG_GAMMA0],
                              int(mp[MG_TENSION]) == MG_TENSION_LINEAR,
                              int(mp[MG_EXPANSION]) == MG_EXPANSION_GAMMA)
    elif kind == EOS_TILLOTSON:
        p, c = tillotson(rho, e, mp[RHO0], mp[TIL_A], mp[TIL_B], mp[TIL_SMALL_A], mp[TIL_SMALL_B],
                         mp[TIL_E0], mp[TIL_EIV], mp[TIL_ECV], mp[TIL_ALPHA], mp[TIL_BETA])
    else:
        p, c = math.nan, math.nan  # unreachable for rows made by MaterialModel.pack
    return max(p, mp[P_MIN]), c


@njit(cache=True, parallel=True)
def update_pressure_soundspeed(rho, e, mat, table, p_out, c_out):
    """Fill ``p_out[i], c_out[i]`` for every particle from its material row ``table[mat[i]]`` (in place)."""
    for i in prange(rho.shape[0]):
        p_out[i], c_out[i] = pressure_soundspeed(rho[i], e[i], table[mat[i]])


@njit(cache=True, parallel=True)
def _pressure_soundspeed_arrays(rho, e, mp, p_out, c_out):
    for i in prange(rho.shape[0]):
        p_out[i], c_out[i] = pressure_soundspeed(rho[i], e[i], mp)


def pressure_soundspeed_array(rho, e, mp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised (p, c) over arrays ``rho``, ``e`` (broadcast together) of one material row ``mp``."""
    r, en = np.broadcast_arrays(np.asarray(rho, dtype=np.float64), np.asarray(e, dtype=np.float64))
    shape = r.shape
    r, en = np.ascontiguousarray(r).ravel(), np.ascontiguousarray(en).ravel()
    p, c = np.empty_like(r), np.empty_like(r)
    _pressure_soundspeed_arrays(r, en, np.asarray(mp, dtype=np.float64), p, c)
    return p.reshape(shape), c.reshape(shape)


def pressure_array(rho, e, mp: np.ndarray) -> np.ndarray:
    """Vectorised pressure (see :func:`pressure_soundspeed_array`)."""
    return pressure_soundspeed_array(rho, e, mp)[0]


def soundspeed_array(rho, e, mp: np.ndarray) -> np.ndarray:
    """Vectorised bulk sound speed (see :func:`pressure_soundspeed_array`)."""
    return pressure_soundspeed_array(rho, e, mp)[1]


def hugoniot_state(mp: np.ndarray, up):
    """Shocked state (Us, p, rho, e) reached from rest at the reference state for particle velocity ``up``.

    Rankine-Hugoniot jump conditions with the linear law of a Mie-Grueneisen row (docs/physics.md section 7.1):
    Us = C1 + S1 up, p = rho0 Us up, rho = rho0 Us/(Us - up), e = up^2/2. A symmetric impact at speed v
    has up = v/2. ``up`` may be a scalar or an array.
    """
    if int(mp[EOS_KIND]) != EOS_MIE_GRUNEISEN:
        raise ValueError("hugoniot_state needs a Mie-Grueneisen material row (eos kind 'mie-grueneisen')")
    up = np.asarray(up, dtype=np.float64)
    us = mp[MG_C0] + mp[MG_S1] * up
    rho0 = mp[RHO0]
    return us, rho0 * us * up, rho0 * us / (us - up), 0.5 * up * up
