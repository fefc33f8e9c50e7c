"""Strength: Johnson-Cook flow stress, von Mises equivalent stress and the radial-return plasticity step.

Johnson & Cook (1983), physics.md section 3:

    Y = (A + B eps_p^n) (1 + C ln epsdot*) (1 - T*^m),
    epsdot* = max(epsdot_p / epsdot0, 1),   T* = clip((T - T_ref)/(T_melt - T_ref), 0, 1)

so the rate term never softens below the reference rate and the strength is zero at and above melt.
Material kinds: STRENGTH_NONE (hydrodynamic: Y = 0 and G = 0, the deviator stays zero),
STRENGTH_ELASTIC (Y = inf: never yields), STRENGTH_JOHNSON_COOK.

Deviatoric stress is stored as six components (S00, S11, S22, S01, S02, S12) (see ``hvisph.sph.state``),
so S:S = S00^2 + S11^2 + S22^2 + 2 (S01^2 + S02^2 + S12^2) in every geometry.
"""

from __future__ import annotations

import math

from numba import njit

from hvisph.materials.layout import (
    JC_A, JC_B, JC_C, JC_EPSDOT0, JC_M, JC_N, STRENGTH_ELASTIC, STRENGTH_JOHNSON_COOK, STRENGTH_KIND,
    T_MELT, T_REF,
)
from hvisph.materials.thermal import homologous_temperature


@njit(cache=True)
def johnson_cook_yield(eps_p, epsdot_p, T, a, b, n, c, m, epsdot0, T_ref, T_melt):
    """Johnson-Cook flow stress Y (Pa) (module doc). ``eps_p`` < 0 is read as 0."""
    rate = max(epsdot_p / epsdot0, 1.0)
    t_star = homologous_temperature(T, T_ref, T_melt)
    return (a + b * max(eps_p, 0.0) ** n) * (1.0 + c * math.log(rate)) * (1.0 - t_star ** m)


@njit(cache=True)
def yield_stress(eps_p, epsdot_p, T, mp):
    """Flow stress (Pa) for the packed material row ``mp``: 0 (none), inf (elastic) or Johnson-Cook."""
    kind = int(mp[STRENGTH_KIND])
    if kind == STRENGTH_JOHNSON_COOK:
        return johnson_cook_yield(eps_p, epsdot_p, T, mp[JC_A], mp[JC_B], mp[JC_N], mp[JC_C], mp[JC_M],
                                  mp[JC_EPSDOT0], mp[T_REF], mp[T_MELT])
    if kind == STRENGTH_ELASTIC:
        return math.inf
    return 0.0


@njit(cache=True)
def von_mises(s6):
    """Von Mises equivalent stress s_eq = sqrt(1.5 S:S) of a 6-component deviator row."""
    ss = (s6[0] * s6[0] + s6[1] * s6[1] + s6[2] * s6[2]
          + 2.0 * (s6[3] * s6[3] + s6[4] * s6[4] + s6[5] * s6[5]))
    return math.sqrt(1.5 * ss)


@njit(cache=True)
def radial_return(s6, Y, G):
    """Return the trial deviator ``s6`` (modified in place) to the yield surface; give d(eps_p).

    If s_eq > Y: S <- (Y/s_eq) S, all six components, and d(eps_p) = (s_eq - Y)/(3G) (Wilkins 1964;
    physics.md section 1). Otherwise S is unchanged and d(eps_p) = 0. With G = 0 (hydrodynamic material)
    the deviator is zeroed and d(eps_p) = 0: plastic strain has no meaning without an elastic modulus.
    """
    s_eq = von_mises(s6)
    if s_eq <= Y:
        return 0.0
    scale = Y / s_eq
    for k in range(6):
        s6[k] *= scale
    if G <= 0.0:
        return 0.0
    return (s_eq - Y) / (3.0 * G)


def hugoniot_elastic_limit(K: float, G: float, Y: float) -> float:
    """Longitudinal stress at the Hugoniot elastic limit under uniaxial strain (docs/physics.md section 7.2):

        sigma_HEL = Y (K + 4G/3) / (2G)

    (von Mises yield in uniaxial strain: sigma_x - sigma_y = Y with sigma_x = (K + 4G/3) eps and
    sigma_y = (K - 2G/3) eps gives eps = Y/(2G)).
    """
    return Y * (K + 4.0 * G / 3.0) / (2.0 * G)
