"""Axisymmetric 4-node quadrilateral with one-point integration and viscous hourglass control.

Nodes a = 0..3 run counter-clockwise in the (r, z) half-plane; stored coordinates are (z, r)
(:mod:`hvisph.fem.mesh_state`). Geometry (docs/physics.md section 4.1):

    2A  = (r2 - r0)(z3 - z1) + (r1 - r3)(z2 - z0)
    b_r = [z1 - z3, z2 - z0, z3 - z1, z0 - z2] / (2A)       (mean dN_a/dr over the element)
    b_z = [r3 - r1, r0 - r2, r1 - r3, r2 - r0] / (2A)       (mean dN_a/dz)
    rbar = mean(r_a),   V = 2 pi rbar A

b_r, b_z are exact for linear fields on any quadrilateral (Flanagan & Belytschko 1981), and with this
V the volume rate is exactly the trace of the rates below: dA/dt = A (b_r.v_r + b_z.v_z) and
d rbar/dt = mean(v_r), so dV/dt = V (eps_rr + eps_zz + eps_tt) and the pressure force is p dV/dx.

Rates (one point):   eps_rr = b_r.v_r, eps_zz = b_z.v_z, 2 eps_rz = b_z.v_r + b_r.v_z,
                     eps_tt = mean(v_r)/rbar,  spin W_zr = (b_r.v_z - b_z.v_r)/2.

Nodal force (the force on the node, = minus the internal force of Belytschko-Liu-Moran) [R, checked by
the power identity sum_a f_a . v_a = -V sigma : D in the tests]:

    f_a,r = -V (sigma_rr b_r,a + sigma_rz b_z,a + sigma_tt / (4 rbar))
    f_a,z = -V (sigma_rz b_r,a + sigma_zz b_z,a)

Viscous hourglass control (Flanagan & Belytschko 1981; docs/physics.md section 4):

    Gamma = (1, -1, 1, -1),   gamma = Gamma - (Gamma.r) b_r - (Gamma.z) b_z
    q_k = gamma . v_k (k = r, z),   f_a,k -= kappa rho c_L sqrt(A) (2 pi rbar) q_k gamma_a / 4

gamma is orthogonal to every linear velocity field (gamma.1 = gamma.r = gamma.z = 0), so the hourglass
force does no work on the uniform-strain modes; it dissipates P_hg = kappa rho c_L sqrt(A) 2 pi rbar
(q_r^2 + q_z^2)/4 >= 0. On a parallelogram gamma = Gamma, and the coefficient kappa rho c_L sqrt(A) t/4
with thickness t = 2 pi rbar is the 2D form of the viscous coefficient a_h = Q_hg rho c V^(2/3)/4 of
DYNA (whose type 3 is the FB81 orthogonalised gamma) [R: the FB81 paper itself was not opened here;
kappa = 0.1 is the DYNA and Autodyn default]. c_L = sqrt(c^2 + 4G/(3 rho)).

Critical length for the time step [D from the element bound omega_max^2 <= 4 c_L^2 sum_a |B_a|^2 of a
one-point element with lumped mass V/4, FB81-type]: l_e = 1 / sqrt(sum_a (b_r,a^2 + b_z,a^2 +
(1/(4 rbar))^2)), the last term the hoop row of B; a square of side h far from the axis gives h/sqrt(2) =
A / diagonal (docs/physics.md section 4.1). The viscosity length is sqrt(A).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from hvisph.fem.constitutive import is_eroded, update_element_material
from hvisph.materials.layout import RHO0, SHEAR_MODULUS

TWO_PI = 2.0 * math.pi


@njit(cache=True)
def quad_geometry(z, r, br, bz):
    """Fill ``br``, ``bz`` (4,) for the node coordinates ``z``, ``r`` (4,); return (A, rbar, V)."""
    two_a = (r[2] - r[0]) * (z[3] - z[1]) + (r[1] - r[3]) * (z[2] - z[0])
    inv = 1.0 / two_a
    br[0] = (z[1] - z[3]) * inv
    br[1] = (z[2] - z[0]) * inv
    br[2] = (z[3] - z[1]) * inv
    br[3] = (z[0] - z[2]) * inv
    bz[0] = (r[3] - r[1]) * inv
    bz[1] = (r[0] - r[2]) * inv
    bz[2] = (r[1] - r[3]) * inv
    bz[3] = (r[2] - r[0]) * inv
    area = 0.5 * two_a
    rbar = 0.25 * (r[0] + r[1] + r[2] + r[3])
    return area, rbar, TWO_PI * rbar * area


@njit(cache=True)
def quad_velocity_gradient(br, bz, rbar, vz, vr, L):
    """Fill the 3x3 row-major velocity gradient ``L`` in (z, r, theta) of the element (module doc)."""
    for k in range(9):
        L[k] = 0.0
    for a in range(4):
        L[0] += bz[a] * vz[a]      # dv_z/dz
        L[1] += br[a] * vz[a]      # dv_z/dr
        L[3] += bz[a] * vr[a]      # dv_r/dz
        L[4] += br[a] * vr[a]      # dv_r/dr
    L[8] = 0.25 * (vr[0] + vr[1] + vr[2] + vr[3]) / rbar


@njit(cache=True)
def quad_critical_length(br, bz, rbar):
    """l_e = 1/sqrt(sum_a (b_r,a^2 + b_z,a^2 + (1/(4 rbar))^2)) (module doc)."""
    h = 0.25 / rbar
    s = 4.0 * h * h
    for a in range(4):
        s += br[a] * br[a] + bz[a] * bz[a]
    return 1.0 / math.sqrt(s)


@njit(cache=True)
def quad_nodal_forces(z, r, vz, vr, br, bz, area, rbar, vol, pq, S, rho, c_long, kappa, f):
    """Stress + hourglass nodal forces of one element into ``f`` (4, 2) as (f_z, f_r); return P_hg.

    ``pq`` = p + q, ``S`` the 6-component deviator (S00 = zz, S11 = rr, S22 = tt, S01 = zr).
    """
    s_zz = S[0] - pq
    s_rr = S[1] - pq
    s_tt = S[2] - pq
    s_zr = S[3]
    hoop = s_tt / (4.0 * rbar)
    g_r = r[0] - r[1] + r[2] - r[3]
    g_z = z[0] - z[1] + z[2] - z[3]
    gam = np.empty(4)
    q_z = 0.0
    q_r = 0.0
    for a in range(4):
        sign = 1.0 if a % 2 == 0 else -1.0
        gam[a] = sign - g_r * br[a] - g_z * bz[a]
        q_z += gam[a] * vz[a]
        q_r += gam[a] * vr[a]
    c_hg = kappa * rho * c_long * math.sqrt(area) * TWO_PI * rbar * 0.25
    for a in range(4):
        f[a, 0] = -vol * (s_zr * br[a] + s_zz * bz[a]) - c_hg * q_z * gam[a]
        f[a, 1] = -vol * (s_rr * br[a] + s_zr * bz[a] + hoop) - c_hg * q_r * gam[a]
    return c_hg * (q_z * q_z + q_r * q_r)


@njit(cache=True)
def _load(x, v, conn, i, z, r, vz, vr):
    for a in range(4):
        n = conn[i, a]
        z[a] = x[n, 0]
        r[a] = x[n, 1]
        vz[a] = v[n, 0]
        vr[a] = v[n, 1]


@njit(cache=True, parallel=True)
def quad_volumes(x, conn, out):
    """``out[e]`` = V = 2 pi rbar A of every element at positions ``x`` (V <= 0: tangled or clockwise)."""
    for i in prange(conn.shape[0]):
        z = np.empty(4)
        r = np.empty(4)
        br = np.empty(4)
        bz = np.empty(4)
        for a in range(4):
            z[a] = x[conn[i, a], 0]
            r[a] = x[conn[i, a], 1]
        out[i] = quad_geometry(z, r, br, bz)[2]


@njit(cache=True, parallel=True)
def quad_forces(x, v, conn, mat, table, rho, p, q, cs, S, kappa, fe):
    """Nodal forces ``fe[e, a, :]`` of the current stress and velocity (no state change)."""
    for i in prange(conn.shape[0]):
        z = np.empty(4)
        r = np.empty(4)
        vz = np.empty(4)
        vr = np.empty(4)
        br = np.empty(4)
        bz = np.empty(4)
        _load(x, v, conn, i, z, r, vz, vr)
        area, rbar, vol_i = quad_geometry(z, r, br, bz)
        g = table[mat[i], SHEAR_MODULUS]
        c_long = math.sqrt(cs[i] * cs[i] + 4.0 * g / (3.0 * rho[i]))
        quad_nodal_forces(z, r, vz, vr, br, bz, area, rbar, vol_i, p[i] + q[i], S[i], rho[i], c_long,
                          kappa, fe[i])


@njit(cache=True, parallel=True)
def quad_update(x_old, x_new, v, conn, mat, table, mass_e, vol, rho, e, p, q, cs, S, eps_p, epsdot_p, damage,
                T, e_hg, dt_e, fe, dt, kappa, c_quad, c_lin):
    """Advance every element over dt from the half-step velocity ``v`` (in place), then its forces.

    Rates on the mid-step configuration (x_old + x_new)/2; volume, density and forces at x_new; the
    hourglass dissipation dt P_hg is added to ``e_hg``.
    """
    for i in prange(conn.shape[0]):
        if is_eroded(damage[i], rho[i], table[mat[i], RHO0]):
            fe[i] = 0.0
            dt_e[i] = np.inf
            continue
        z = np.empty(4)
        r = np.empty(4)
        vz = np.empty(4)
        vr = np.empty(4)
        br = np.empty(4)
        bz = np.empty(4)
        L = np.empty(9)
        for a in range(4):
            n = conn[i, a]
            z[a] = 0.5 * (x_old[n, 0] + x_new[n, 0])
            r[a] = 0.5 * (x_old[n, 1] + x_new[n, 1])
            vz[a] = v[n, 0]
            vr[a] = v[n, 1]
        area, rbar, vol_mid = quad_geometry(z, r, br, bz)
        quad_velocity_gradient(br, bz, rbar, vz, vr, L)
        _load(x_new, v, conn, i, z, r, vz, vr)
        area, rbar, vol_new = quad_geometry(z, r, br, bz)
        mp = table[mat[i]]
        (rho[i], e[i], p[i], q[i], cs[i], eps_p[i], epsdot_p[i], T[i], damage[i],
         dt_e[i]) = update_element_material(
            L, vol[i], vol_mid, vol_new, dt, mass_e[i], mp, S[i], e[i], p[i], q[i], cs[i], eps_p[i],
            epsdot_p[i], T[i], damage[i], math.sqrt(area), quad_critical_length(br, bz, rbar), c_quad,
            c_lin)
        vol[i] = vol_new
        c_long = math.sqrt(cs[i] * cs[i] + 4.0 * mp[SHEAR_MODULUS] / (3.0 * rho[i]))
        e_hg[i] += dt * quad_nodal_forces(z, r, vz, vr, br, bz, area, rbar, vol_new, p[i] + q[i], S[i],
                                          rho[i], c_long, kappa, fe[i])


@njit(cache=True, parallel=True)
def quad_time_steps(x, conn, mat, table, rho, cs, out):
    """Stable time step l_e / c_L of every element at rest (no viscosity), for the first step."""
    for i in prange(conn.shape[0]):
        z = np.empty(4)
        r = np.empty(4)
        br = np.empty(4)
        bz = np.empty(4)
        for a in range(4):
            z[a] = x[conn[i, a], 0]
            r[a] = x[conn[i, a], 1]
        quad_geometry(z, r, br, bz)
        rbar = 0.25 * (r[0] + r[1] + r[2] + r[3])
        g = table[mat[i], SHEAR_MODULUS]
        c_long = math.sqrt(cs[i] * cs[i] + 4.0 * g / (3.0 * rho[i]))
        out[i] = quad_critical_length(br, bz, rbar) / c_long
