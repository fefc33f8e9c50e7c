"""Per-particle parts of the SPH rates: everything before and after the pair loop.

Before the loop (per image, in :func:`hvisph.sph.pairs.gather_sources`):
sigma/rho^2 with sigma = -p I + S, and Monaghan's artificial
stress R (Monaghan 2000; Gray, Monaghan & Swift 2001; physics.md section 1): in the principal frame of
sigma, Rbar_k = -eps sigma_k / rho^2 for each tensile principal value sigma_k > 0, else 0; rotated back,
R = Q Rbar Q^T. In planar and r-z the in-plane 2x2 block is diagonalised (the out-of-plane/hoop
direction never enters a pair sum); in 3D the full tensor.

After the loop (:func:`finish_rates`), with L = -sum_j (m_j/(c_i rho_i)) v_ij (x) gW of the pair pass
(or the normalised L M^-1, Randles & Libersky 1996), epsdot = (L + L^T)/2, Omega = (L - L^T)/2 and, in
r-z (coordinates (z, r), hoop = component 2, physics.md section 2), the hoop rate L_tt = v_r/r:

  continuity   dln(rho)/dt = -tr(L) [- C_tt - C_rr in r-z] [- cross-body divergence in contact mode]
               (un-normalised L; integrated as rho *= exp(dt dln(rho)/dt), which keeps rho > 0 however
               strong the expansion)
  Jaumann      dS/dt   = 2G (epsdot - tr(epsdot) I/3) + Omega S - S Omega
  r-z hoop     a uniform stress sigma gives the ring-weighted pair sums of :mod:`hvisph.sph.pairs`
               (sigma/(c rho^2), c the kernel circumference) the force sigma . X / rho with
               X = sum_j (m_j/rho_j)(1/c_i + 1/c_j) grad W. Its planar free-surface part 2 sum_j dA_j
               grad W (dA_j = m_j/(rho_j 2 pi max(r_j, h/4)) the planar area) vanishes inside the body
               and at the axis (images complete the support) and is the free-surface term of planar
               SPH at a free surface: it stays. The rest, sigma . G / (rho r) with
               G = r_i sum_j (m_j/rho_j)(1/c_i + 1/c_j - 2/(2 pi max(r_j, h/4))) grad W (-> e_r in the
               bulk; the pair pass returns c_i G / r_i), stands for the geometric term sigma . e_r/(rho r)
               of the divergence in cylinder coordinates; its radial part is replaced by the exact one:
               a_r += H_r = [(S_rr - S_tt) - (sigma . G)_r] / (rho r),  de/dt -= H_r v_r,
               which balances a uniform stress inside the body and at the axis (exactly on a lattice;
               off it, to the zeroth-moment error of planar SPH), keeps energy and axial momentum exact,
               and does the work sigma : C / rho of the rate C_tt = v_r/r, C_rr = (G_r - 1) v_r/r,
               C_rz = C_zr = G_z v_r / (2r), added to L: so the density and the deviator see the strain
               rate whose stress power the energy equation books (its accuracy ring by ring, and why the
               free-surface part is kept out of G: docs/validation.md, "SPH solver";
               tests/test_sph_rz_uniform.py, tests/test_sph_rz_free_surface.py).
               With the normalised gradient the deviator and h see L M^-1 + C_tt only (exact for a
               linear field on every ring, the axis included); C_rr stays in the continuity equation,
               which is un-normalised in both modes. The normalised mode gives up, as it does in the
               plane, the match between the rate the deviator sees and the stress power the energy
               equation books; the total energy stays conserved.
  smoothing    dh/dt   = (h/d) (in-plane divergence of v)
  Balsara      f = |div v| / (|div v| + |curl v| + 1e-4 c/h)
  time step    dt_i = C h / (c_L + 1.2 (alpha c + beta mu_max)),  c_L^2 = c^2 + 4G/(3 rho),
               and dt_i <= 0.25 sqrt(h/|a|)  (Monaghan 1992); dt_i = inf for a particle with no
               neighbour within its support: it exchanges no signal and flies ballistically, whatever
               its sound speed (docs/validation.md, "Isolated particles and the time step")

with 1/r regularised to 1/max(r, 0.25 h) near the axis.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

import hvisph.threads as threads
from hvisph.materials.jaumann import jaumann_rate
from hvisph.materials.layout import SHEAR_MODULUS
from hvisph.sph.kernels import kernel_circumference


@njit(cache=True, inline="always")
def tensile_stress_2d(s00, s11, s01, eps_rho2):
    """Artificial stress (R00, R11, R01) of the in-plane block of sigma; ``eps_rho2`` = eps / rho^2.

    Closed-form eigen-decomposition of the symmetric 2x2 block: Rbar_k = -eps sigma_k / rho^2 for each
    tensile principal value, rotated back by the principal angle.
    """
    half = 0.5 * (s00 + s11)
    rad = math.sqrt(0.25 * (s00 - s11) ** 2 + s01 * s01)
    l1 = half + rad
    l2 = half - rad
    if l1 <= 0.0:
        return 0.0, 0.0, 0.0
    th = 0.5 * math.atan2(2.0 * s01, s00 - s11)
    c = math.cos(th)
    s = math.sin(th)
    r1 = -eps_rho2 * l1
    q2 = -eps_rho2 * l2 if l2 > 0.0 else 0.0
    return r1 * c * c + q2 * s * s, r1 * s * s + q2 * c * c, (r1 - q2) * c * s


@njit(cache=True)
def tensile_stress_3d(s00, s11, s22, s01, s02, s12, eps_rho2):
    """Artificial stress (six components) of the full sigma; ``eps_rho2`` = eps / rho^2."""
    # Gershgorin bound: no tensile principal stress possible -> R = 0
    if (s00 + abs(s01) + abs(s02) <= 0.0 and s11 + abs(s01) + abs(s12) <= 0.0
            and s22 + abs(s02) + abs(s12) <= 0.0):
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    m = np.empty((3, 3))
    m[0, 0] = s00
    m[1, 1] = s11
    m[2, 2] = s22
    m[0, 1] = m[1, 0] = s01
    m[0, 2] = m[2, 0] = s02
    m[1, 2] = m[2, 1] = s12
    lam, q = np.linalg.eigh(m)
    rb0 = -eps_rho2 * lam[0] if lam[0] > 0.0 else 0.0
    rb1 = -eps_rho2 * lam[1] if lam[1] > 0.0 else 0.0
    rb2 = -eps_rho2 * lam[2] if lam[2] > 0.0 else 0.0

    def rot(a, b):
        return rb0 * q[a, 0] * q[b, 0] + rb1 * q[a, 1] * q[b, 1] + rb2 * q[a, 2] * q[b, 2]

    return rot(0, 0), rot(1, 1), rot(2, 2), rot(0, 1), rot(0, 2), rot(1, 2)


@njit(cache=True, inline="always")
def _invert3(m, dim):
    """Inverse of the leading dim x dim block of the 3x3 row-major ``m`` (9,), identity elsewhere;
    returns the identity when the block is singular (no correction)."""
    out = np.zeros(9)
    out[0] = out[4] = out[8] = 1.0
    if dim == 2:
        det = m[0] * m[4] - m[1] * m[3]
        if abs(det) < 1e-12:
            return out
        out[0] = m[4] / det
        out[1] = -m[1] / det
        out[3] = -m[3] / det
        out[4] = m[0] / det
        return out
    a, b, c, d, e, f, g, h, k = m[0], m[1], m[2], m[3], m[4], m[5], m[6], m[7], m[8]
    det = a * (e * k - f * h) - b * (d * k - f * g) + c * (d * h - e * g)
    if abs(det) < 1e-12:
        return out
    out[0] = (e * k - f * h) / det
    out[1] = (c * h - b * k) / det
    out[2] = (b * f - c * e) / det
    out[3] = (f * g - d * k) / det
    out[4] = (a * k - c * g) / det
    out[5] = (c * d - a * f) / det
    out[6] = (d * h - e * g) / det
    out[7] = (b * g - a * h) / det
    out[8] = (a * e - b * d) / det
    return out


def _finish_for(dim):
    """:func:`finish_rates` compiled for ``dim`` (a closure constant: the other dimension's branches are
    pruned, as in :func:`hvisph.sph.pairs._compiled_for`)."""

    @njit(cache=True, parallel=True)
    def finish(state, table, sums, terms, out):
        """:func:`finish_rates` for this ``dim``."""
        # fields bound to names before the parallel loop (hvisph.sph.bundles)
        x = state.x
        v = state.v
        rho = state.rho
        p = state.p
        S = state.S
        h = state.h
        cs = state.cs
        damage = state.damage
        mat = state.mat
        acc = sums.acc
        lvol = sums.lvol
        mcorr = sums.mcorr
        gvol = sums.gvol
        dedt = sums.dedt
        mumax = sums.mumax
        xdiv = sums.xdiv
        neighbours = sums.neighbours
        axisymmetric = terms.axisymmetric
        kernel = terms.kernel
        normalise = terms.normalise
        variable_h = terms.variable_h
        alpha = terms.alpha
        beta = terms.beta
        cfl = terms.cfl
        dlnrho = out.dlnrho
        dS = out.dS
        dh = out.dh
        balsara = out.balsara
        dt_particle = out.dt_particle
        for i in prange(rho.shape[0]):
            L = np.zeros(9)
            if normalise:
                minv = _invert3(mcorr[i], dim)
                for a in range(3):
                    for b in range(3):
                        s = 0.0
                        for c in range(3):
                            s += lvol[i, 3 * a + c] * minv[3 * c + b]
                        L[3 * a + b] = s
            else:
                for c in range(9):
                    L[c] = lvol[i, c]
            # continuity from the un-normalised divergence, the one the energy equation works with (plus
            # the cross-body divergence of contact mode)
            dln = -(lvol[i, 0] + lvol[i, 4] + lvol[i, 8] + xdiv[i])
            if axisymmetric:
                r_eff = max(x[i, 1], 0.25 * h[i])
                hoop = v[i, 1] / r_eff
                # radial hoop force H_r (module docstring): the physical hoop term minus (sigma_i . G_i)_r,
                # the part of the ring-weighted pair sum that stands for (sigma . e_r)_r / (rho r). The axial
                # part, S_zr G_r/(rho r) for S_zr/(rho r), stays with the pair sum, so the axial momentum
                # stays exact.
                c_k = kernel_circumference(kernel, x[i, 1], h[i])
                gz = gvol[i, 0] * r_eff / c_k
                gr = gvol[i, 1] * r_eff / c_k
                h_r = (S[i, 1] - S[i, 2] - (S[i, 3] * gz + (S[i, 1] - p[i]) * gr)) / (rho[i] * r_eff)
                acc[i, 1] += h_r
                dedt[i] -= h_r * v[i, 1]
                # the strain rate that H_r works on: -H_r v_r = sigma : C / rho with C_tt = v_r/r,
                # C_rr = (G_r - 1) v_r/r, C_rz = C_zr = G_z v_r/(2r); with it, density, stress and energy
                # change together (de/dt = sigma : L / rho per particle)
                c_rr = (gr - 1.0) * hoop
                L[8] = hoop
                if not normalise:
                    c_rz = 0.5 * gz * hoop
                    L[4] += c_rr
                    L[1] += c_rz
                    L[3] += c_rz
                dln -= hoop + c_rr
            div_plane = L[0] + L[4] + (0.0 if axisymmetric else L[8])
            dlnrho[i] = dln
            # Jaumann stress rate (zero for failed particles: G = 0 and S = 0)
            g = table[mat[i], SHEAR_MODULUS]
            if damage[i] >= 1.0:
                g = 0.0
            jaumann_rate(L, S[i], g, dS[i])
            dh[i] = h[i] * div_plane / dim if variable_h else 0.0
            # Balsara switch from the divergence and curl of v
            div = L[0] + L[4] + L[8]
            curl = math.sqrt((L[7] - L[5]) ** 2 + (L[2] - L[6]) ** 2 + (L[3] - L[1]) ** 2)
            balsara[i] = abs(div) / (abs(div) + curl + 1e-4 * cs[i] / h[i])
            # time step
            c_l = math.sqrt(cs[i] * cs[i] + 4.0 * g / (3.0 * rho[i]))
            dt_i = cfl * h[i] / (c_l + 1.2 * (alpha * cs[i] + beta * mumax[i]))
            amag = math.sqrt(acc[i, 0] ** 2 + acc[i, 1] ** 2 + acc[i, 2] ** 2)
            if amag > 0.0:
                dt_i = min(dt_i, 0.25 * math.sqrt(h[i] / amag))
            dt_particle[i] = dt_i if neighbours[i] > 0.0 else math.inf

    return finish


#: dimension -> the compiled :func:`finish_rates`
_FINISH = {dim: _finish_for(dim) for dim in (2, 3)}


def finish_rates(state, table, sums, terms, out):
    """Complete the rates of every real particle from the pair sums (module docstring), in place.

    ``state``: :data:`hvisph.sph.bundles.RateState`; ``sums``: the pair sums
    (:data:`hvisph.sph.bundles.PairRates`), whose ``acc`` and ``dedt`` receive the r-z hoop force;
    ``terms``: :data:`hvisph.sph.bundles.RateTerms`; ``out``: :data:`hvisph.sph.bundles.ParticleRates`.
    """
    threads.call(_FINISH[terms.dim], state.rho.shape[0], threads.LIGHT_SERIAL_BELOW, state, table, sums, terms, out)
