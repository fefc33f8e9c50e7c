"""SPH smoothing kernels with compact support 2h.

Cubic B-spline (Monaghan & Lattanzio 1985), W = (k_d / h^d) f(q), q = r/h:
    f = 1 - 1.5 q^2 + 0.75 q^3      (0 <= q < 1)
    f = 0.25 (2 - q)^3              (1 <= q < 2),   k_2 = 10/(7 pi), k_3 = 1/pi.

Wendland C2 (Wendland 1995; Dehnen & Aly 2012), written with support 2h:
    f = (1 - q/2)^4 (2q + 1),       k_2 = 7/(4 pi), k_3 = 21/(16 pi).

Both are normalised so that the integral of W over the plane (d = 2) or space (d = 3) is 1; the tests
check this by quadrature. For r-z, :func:`kernel_circumference` gives the mean ring circumference that a
kernel sum sees near the axis (the weight of the r-z pair sums, hvisph.sph.pairs).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

CUBIC_SPLINE = 0
WENDLAND_C2 = 1
KERNEL_IDS = {"cubic": CUBIC_SPLINE, "wendland": WENDLAND_C2}

#: support radius in units of h, for every kernel here
SUPPORT = 2.0


@njit(cache=True, inline="always")
def kernel_norm(kind: int, dim: int) -> float:
    """The constant k_d of the kernel ``kind`` in ``dim`` dimensions."""
    if kind == CUBIC_SPLINE:
        return 10.0 / (7.0 * math.pi) if dim == 2 else 1.0 / math.pi
    return 7.0 / (4.0 * math.pi) if dim == 2 else 21.0 / (16.0 * math.pi)


@njit(cache=True, inline="always")
def kernel_f(kind: int, q: float) -> float:
    """Dimensionless kernel shape f(q)."""
    if q >= 2.0:
        return 0.0
    if kind == CUBIC_SPLINE:
        if q < 1.0:
            return 1.0 - 1.5 * q * q + 0.75 * q * q * q
        t = 2.0 - q
        return 0.25 * t * t * t
    t = 1.0 - 0.5 * q
    t2 = t * t
    return t2 * t2 * (2.0 * q + 1.0)


@njit(cache=True, inline="always")
def kernel_df(kind: int, q: float) -> float:
    """Derivative df/dq of the kernel shape."""
    if q >= 2.0:
        return 0.0
    if kind == CUBIC_SPLINE:
        if q < 1.0:
            return -3.0 * q + 2.25 * q * q
        t = 2.0 - q
        return -0.75 * t * t
    t = 1.0 - 0.5 * q
    return -5.0 * q * t * t * t


@njit(cache=True)
def _axis_excess_table(kind: int, n: int) -> np.ndarray:
    """Phi(zeta_k) = int_zeta^2 (s - zeta) W1(s) ds on zeta_k = 2 k/(n - 1), h = 1 (see kernel_circumference).

    W1(s) = int W(sqrt(s^2 + t^2)) dt is the 2D kernel projected on a line (midpoint rule, 2000 x 2000
    cells over the support: Phi to ~1e-7 of h; with n = 2001 points the linear interpolation of
    kernel_circumference adds at most |Phi''| dzeta^2 / 8 ~ 1e-7).
    """
    m = 2000
    ds = 2.0 / m
    w1 = np.zeros(m)
    knorm = kernel_norm(kind, 2)
    for a in range(m):
        s = (a + 0.5) * ds
        acc = 0.0
        for b in range(m):
            t = (b + 0.5) * ds
            acc += knorm * kernel_f(kind, math.sqrt(s * s + t * t))
        w1[a] = 2.0 * acc * ds
    out = np.zeros(n)
    for k in range(n):
        zeta = 2.0 * k / (n - 1)
        acc = 0.0
        for a in range(m):
            s = (a + 0.5) * ds
            if s > zeta:
                acc += (s - zeta) * w1[a] * ds
        out[k] = acc
    return out


AXIS_TABLE_POINTS = 2001
AXIS_EXCESS = np.stack([_axis_excess_table(CUBIC_SPLINE, AXIS_TABLE_POINTS),
                        _axis_excess_table(WENDLAND_C2, AXIS_TABLE_POINTS)])


@njit(cache=True, inline="always")
def kernel_circumference(kind: int, r: float, h: float) -> float:
    """2 pi <|r'|>: the circumference of a ring at radius r as the kernel of width h sees it (r-z).

    The kernel sums of a ring at r reach across the axis, where the images stand at |r'|; a sum weighted
    by the ring circumferences 2 pi |r'| (ring masses) then averages |r'| over the projected kernel:
    <|r'|> = int |r'| W1(r' - r) dr' = r + 2 h Phi(r/h), Phi(zeta) = int_zeta^2 (s - zeta) W1(s) ds,
    which is r for r >= 2h and stays positive on the axis. Tabulated (AXIS_EXCESS) and interpolated.
    """
    r = abs(r)
    zeta = r / h
    if zeta >= SUPPORT:
        return 2.0 * math.pi * r
    u = zeta / SUPPORT * (AXIS_TABLE_POINTS - 1)
    k = min(int(u), AXIS_TABLE_POINTS - 2)
    w = u - k
    phi = (1.0 - w) * AXIS_EXCESS[kind, k] + w * AXIS_EXCESS[kind, k + 1]
    return 2.0 * math.pi * (r + 2.0 * h * phi)
