"""Uniform states in r-z (docs/physics.md section 2.1), the axis included.

1. A block at rest at uniform compression stays at rest: in the interior (beyond the reach of the
   release waves from its free surfaces) the scheme balances a uniform stress exactly, also in the
   rings next to the axis, so only round-off remains.
2. The linear velocity field v_z = b z, v_r = a r has the strain rates eps_zz = b, eps_rr = a,
   eps_tt = v_r/r = a and no shear; with it dln(rho)/dt = -(2a + b) and the Jaumann rate of a zero
   deviator is 2G (eps - tr(eps)/3).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest

from hvisph.geometry.fill import fill_body
from hvisph.geometry.shapes import Plate
from hvisph.sph.kernels import KERNEL_IDS, kernel_circumference
from sph_setups import G, RHO0, make_solver

DX = 1.0e-4
EPS = np.finfo(float).eps


def _block(half_length: float, radius: float):
    particles, _ = fill_body(Plate(2.0 * half_length, radius), "rz", DX, rho=RHO0, h_factor=1.3)
    return particles


def test_uniform_compression_at_rest_stays_at_rest():
    """rho = 1.05 rho0, e = 0, v = 0; after 100 steps the interior velocity is at round-off level.

    Bound: the uniform stress is balanced exactly, so each step's acceleration is round-off of the
    stress sum, ~ eps * a_scale with a_scale = p/(rho dx) (one neighbour's pressure force); over the run
    time t this gives v ~ eps a_scale t ~ 1e-12 m/s. The test allows 100 times that (accumulation over
    ~30 neighbours and 100 steps), ~1e-10 m/s, against the ~250 m/s (p/(rho c)) of a real release wave
    and the ~10 m/s an O(1%) stress imbalance (a kernel-deficient axis) would give in these 100 steps.

    Reach of the free surfaces: the release front travels c_L t = 2.0 mm in 100 steps and its SPH foot
    decays by ~10x per 2.5 dx ahead of it, reaching round-off at ~5 mm (measured); the 14 mm x 7 mm
    block is sampled at |z| <= 1.5 mm, r <= 1.5 mm, 5.5 mm from every free surface.
    The energy guard is switched off: the initial state has zero kinetic and internal energy (the
    compression energy is not part of e), so the solver's reference KE0 + |IE0| is its 1e-300 floor and
    the relative energy error of round-off is astronomically large.
    """
    particles = _block(7.0e-3, 7.0e-3)
    particles.rho[:] = 1.05 * RHO0
    particles.m *= 1.05
    solver = make_solver(particles, "rz", max_energy_error=math.inf)
    p0 = float(solver.state.p[0])
    assert p0 > 3.0e9                                        # ~3.9 GPa: a real load
    for _ in range(100):
        solver.step()
    x0 = particles.x0
    interior = (np.abs(x0[:, 0]) <= 1.5e-3) & (x0[:, 1] <= 1.5e-3)
    axis_rows = interior & (x0[:, 1] < 2.0 * DX)
    a_scale = p0 / (1.05 * RHO0 * DX)
    bound = 100.0 * EPS * a_scale * solver.time
    vmax = np.abs(solver.state.v[interior]).max()
    print(f"interior |v|max = {vmax:.3g} m/s, axis rows {np.abs(solver.state.v[axis_rows]).max():.3g}, "
          f"bound {bound:.3g} m/s")
    assert axis_rows.sum() > 10
    assert vmax < bound
    # the free surfaces did move: the test is not vacuous
    assert np.abs(solver.state.v).max() > 100.0


def _lattice_moment(h_over_dx: float) -> float:
    """M_zz = -sum_j A_j z_ij dW/dz_i over an infinite square lattice of area A = dx^2 (cubic spline, 2D).

    The SPH velocity gradient of a linear field v = A x is L = A M; M = 1 for the exact integral, and
    the lattice sum differs by the kernel's quadrature error (1.0105 at h = 1.3 dx). Computed here from
    the kernel formula, independently of the code.
    """
    h = h_over_dx
    k = np.arange(-4, 5)
    zz, rr = np.meshgrid(k, k, indexing="ij")
    z, r = zz.ravel().astype(float), rr.ravel().astype(float)
    q = np.hypot(z, r) / h
    keep = (q > 0.0) & (q < 2.0)
    z, q = z[keep], q[keep]
    dfdq = np.where(q < 1.0, -3.0 * q + 2.25 * q * q, -0.75 * (2.0 - q) ** 2)
    dwdr = 10.0 / (7.0 * math.pi) * dfdq / h**3
    # neighbour at offset (z, r): x_ij = -(z, r), grad_i W = dW/dr x_ij/|x_ij|, |x_ij| = q h, so
    # M_zz = -sum (x_ij)_z (grad_i W)_z = -sum z^2 dW/dr / (q h)
    return float(-np.sum(z * z * dwdr / (q * h)))


@functools.lru_cache(maxsize=None)
def _kernel_mean_radius(r_i: float, h: float, kernel: str = "cubic") -> float:
    """<|r'|> = int |r'| W1(r' - r_i) dr' of the 2D kernel projected on the r line (lengths in dx).

    The radius a ring's kernel sums see when they reach across the axis (images at |r'|): the r-z
    weights divide by 2 pi <|r'|> (hvisph.sph.kernels.kernel_circumference). Computed here by direct
    2D quadrature of the kernel formula (midpoint rule, 1600 x 1600 cells over the support, ~1e-7 h).
    """
    n = 1600
    c = (np.arange(n) + 0.5) / n * 4.0 - 2.0                  # cell centres over [-2, 2] (units of h)
    s, t = np.meshgrid(c, c, indexing="ij")
    q = np.hypot(s, t)
    if kernel == "cubic":
        f = np.where(q < 1.0, 1.0 - 1.5 * q**2 + 0.75 * q**3, np.where(q < 2.0, 0.25 * (2.0 - q) ** 3, 0.0))
    else:                                                     # Wendland C2, support 2h
        f = np.where(q < 2.0, (1.0 - 0.5 * q) ** 4 * (2.0 * q + 1.0), 0.0)
    return float(np.sum(np.abs(r_i + h * s) * f) / np.sum(f))


@pytest.mark.parametrize("kernel", ["cubic", "wendland"])
def test_kernel_circumference_is_the_kernel_mean_of_the_ring_radius(kernel):
    """2 pi <|r'|> from the code's table against direct quadrature, from the axis to beyond the support.

    On the axis <|r'|> is the kernel's mean distance from its centre line (0.45 h for the cubic spline),
    at r >= 2h it is r itself (the kernel no longer reaches the images). Tolerance 1e-6 relative: the
    table and this quadrature are each good to ~3e-7 of h (midpoint rules; checked against adaptive
    quadrature when written).
    """
    for zeta in (0.0, 0.1, 0.385, 0.7, 1.0, 1.5, 1.9, 2.0, 2.5, 7.0):
        got = kernel_circumference(KERNEL_IDS[kernel], zeta * 1.3e-4, 1.3e-4) / (2.0 * math.pi * 1.3e-4)
        assert got == pytest.approx(_kernel_mean_radius(zeta, 1.0, kernel), rel=1e-6, abs=1e-7), zeta
        if zeta >= 2.0:
            assert got == pytest.approx(zeta, rel=1e-15)


def _ring_moments(r_i: float, h_over_dx: float = 1.3) -> tuple[float, float, float]:
    """(K_zz, K_rr, G_r) of a particle at radius ``r_i`` (in dx) on the r-z lattice with its axis images.

    The r-z weights of hvisph.sph.pairs: a neighbour (real, or the image of a ring at |r_j| across the
    axis) counts with w = (|r_j| / rt_i) A, A = dx^2, rt = <|r|> the kernel mean radius, in the velocity
    gradient L = -sum w v_ij (x) gW; so for v_z = b z, v_r = a r (continued oddly through the axis, as
    the images carry it) L_zz = K_zz b and L_rr = K_rr a with K_aa = -sum w (x_ij)_a (gW)_a. G_r is the
    radial part of the hoop correction's sum, r_i/rt_i sum_j (|r_j| + rt_i (|r_j|/rt_j - 2)) dW/dr_i
    (-> 1 in the bulk, up to the lattice moment; hvisph.sph.rates). Computed from the kernel formula,
    independently of the code.
    """
    h = h_over_dx
    k = np.arange(-6, 7, dtype=float)
    z_j, rr_j = np.meshgrid(k, np.arange(0.5, r_i + 3.0 * h), indexing="ij")
    z_j, rr_j = z_j.ravel(), rr_j.ravel()
    pos_r = np.concatenate([rr_j, -rr_j])            # real rings and their images
    z_all, ring = np.concatenate([z_j, z_j]), np.concatenate([rr_j, rr_j])
    xz, xr = -z_all, r_i - pos_r                     # x_ij = x_i - x_j, particle i at (0, r_i)
    q = np.hypot(xz, xr) / h
    keep = (q > 0.0) & (q < 2.0)
    xz, xr, q, ring = xz[keep], xr[keep], q[keep], ring[keep]
    dfdq = np.where(q < 1.0, -3.0 * q + 2.25 * q * q, -0.75 * (2.0 - q) ** 2)
    fw = 10.0 / (7.0 * math.pi) * dfdq / h**3 / (q * h)     # grad_i W = fw x_ij
    mean_r = {rj: _kernel_mean_radius(rj, h) for rj in np.unique(np.append(ring, r_i))}
    rt_i = mean_r[r_i]
    rt_j = np.array([mean_r[rj] for rj in ring])
    w = ring / rt_i
    g_r = r_i / rt_i * np.sum((ring + rt_i * (ring / rt_j - 2.0)) * fw * xr)
    return float(-np.sum(w * xz * fw * xz)), float(-np.sum(w * xr * fw * xr)), float(g_r)


def test_ring_moments_reach_the_lattice_moment_off_the_axis():
    """Far from the axis the ring weights are the area weights: K_zz = K_rr = G_r = M (1.0105)."""
    m = _lattice_moment(1.3)
    for value in _ring_moments(20.5):
        assert value == pytest.approx(m, rel=2e-3)      # (r_j/r_i) varies by +-2h/r over the support


@pytest.fixture(scope="module")
def linear_field():
    a, b = 1.0e3, -3.0e3                                     # 1/s
    particles = _block(4.0e-3, 4.0e-3)
    particles.v[:, 0] = b * particles.x[:, 0]
    particles.v[:, 1] = a * particles.x[:, 1]
    x0 = particles.x0
    interior = (np.abs(x0[:, 0]) <= 1.5e-3) & (x0[:, 1] <= 1.5e-3)   # >= 2.5 mm (25 dx) from free surfaces
    return a, b, particles, interior


def _expected_rates(a, b, r_i, normalised):
    """(eps_zz, eps_rr, eps_tt) of the scheme at ring radius r_i (in dx): un-normalised, L of the ring
    weights plus the hoop rate a and the hoop correction's rate (G_r - 1) a on rr; normalised, the
    continuum rates (b, a, a) on every ring (L M^-1 and the hoop rate, hvisph.sph.rates)."""
    if normalised:
        return np.array([b, a, a])
    k_zz, k_rr, g_r = _ring_moments(r_i)
    return np.array([k_zz * b, k_rr * a + (g_r - 1.0) * a, a])


#: rings (in dx) that the axis images reach: r < 2h = 2.6 dx
AXIS_REACH_DX = 2.0 * 1.3


def _deviator(eps: np.ndarray) -> np.ndarray:
    return 2.0 * G * (eps - eps.sum() / 3.0)


@pytest.mark.parametrize("normalised", [True, False])
def test_linear_velocity_field_strain_rates(linear_field, normalised):
    """Deviatoric rates 2G(eps - tr/3), ring by ring.

    The hoop rate eps_tt = v_r/r is exact on every ring. With the normalised gradient the whole rate is
    the continuum one, b, a, a, on every ring, the axis included: checked to 1e-6 of 2G|b| (the code
    interpolates the kernel mean radius from a table good to ~1e-7 of h). Un-normalised, the in-plane
    gradient carries the weights of the energy equation (hvisph.sph.pairs: consistency of density, deviator
    and stress power): off the axis they give the lattice moment M = 1.0105, checked against the independent
    sums of :func:`_expected_rates` to 1e-6. On the rings the axis images reach they carry a known error
    (L_zz, L_rr 1.06 and 1.71 times the exact value on the first ring, 1.01 and 1.08 on the second; with the
    plain circumference 2 pi r 1.53 and 2.46): there the test is a bound, the error against the continuum
    rate no larger than the scheme's (independent sums), so that an axis treatment that reduces it passes.
    """
    a, b, particles, interior = linear_field
    solver = make_solver(particles.copy(), "rz", normalized_gradient=normalised)
    solver.evaluate_rates()
    ring = particles.x0[:, 1] / DX
    scale = 2.0 * G * abs(b)
    near_axis = interior & (ring < 2.0)
    assert near_axis.sum() > 10
    exact = _deviator(np.array([b, a, a]))
    for r_i in np.unique(np.round(ring[interior], 6)):
        sel = interior & (np.abs(ring - r_i) < 1e-6)
        scheme = _deviator(_expected_rates(a, b, r_i, normalised))
        got = solver.dS[sel, :3]
        assert np.allclose(solver.dS[sel, 3:], 0.0, atol=1e-12 * scale)
        if normalised or r_i > AXIS_REACH_DX:
            assert np.abs(got - scheme).max() < 1e-6 * scale, r_i
        else:
            known = np.abs(scheme - exact).max()
            assert np.abs(got - exact).max() <= known + 1e-6 * scale, (r_i, known / scale)


def test_linear_velocity_field_continuity(linear_field):
    """dln(rho)/dt = -(eps_zz + eps_rr + eps_tt) with the un-normalised rates, ring by ring, axis included.

    The continuity equation uses the un-normalised divergence in every mode (hvisph.sph.rates), so away
    from the axis it carries the lattice moment: -(M (a + b) + a + (M - 1) a) (the last term the hoop
    correction's rate), 1032/s against the continuum 1000/s, a 3% lattice error, checked against the
    independent sums to 1e-6 (the kernel mean radius table). On the rings the axis images reach (the axis
    factors of :func:`_ring_moments`) a bound: no further from the continuum than the scheme's sums.
    """
    a, b, particles, interior = linear_field
    ring = particles.x0[:, 1] / DX
    exact = -(b + 2.0 * a)
    for normalised in (False, True):
        solver = make_solver(particles.copy(), "rz", normalized_gradient=normalised)
        solver.evaluate_rates()
        for r_i in np.unique(np.round(ring[interior], 6)):
            sel = interior & (np.abs(ring - r_i) < 1e-6)
            scheme = -_expected_rates(a, b, r_i, normalised=False).sum()
            got = solver.dlnrho[sel]
            if r_i > AXIS_REACH_DX:
                assert np.allclose(got, scheme, rtol=1e-6), (normalised, r_i)
            else:
                known = abs(scheme - exact)
                assert np.abs(got - exact).max() <= known + 1e-6 * abs(exact), (normalised, r_i)
