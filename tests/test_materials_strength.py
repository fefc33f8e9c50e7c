"""Johnson-Cook strength, von Mises stress, radial return and the Hugoniot elastic limit."""

import math

import numpy as np
import pytest
from numba import njit

from hvisph.materials import library, strength
from hvisph.materials.layout import STRENGTH_ELASTIC, STRENGTH_KIND, STRENGTH_NONE

AL6061 = library.load("al6061-t6").pack()
AL2024 = library.load("al2024-t4").pack()
# Table 1 of the seed paper (docs/materials.md, "Constants", al6061-t6; docs/physics.md section 3.1)
A, B, N, C, M, TR, TM = 324e6, 114e6, 0.42, 0.002, 1.34, 293.0, 925.0
G, RHO0, C1 = 26e9, 2703.0, 5240.0


def test_hugoniot_elastic_limit_6061():
    # docs/physics.md section 7.2: K = rho0 C1^2 = 74.22 GPa, sigma_HEL = Y (K + 4G/3)/(2G) = 0.678 GPa
    # (quoted to 3 digits: tolerance half a unit of the last digit).
    # Measured: 0.64 +/- 0.07 GPa (Lundergan & Herrmann 1963).
    k = RHO0 * C1**2
    assert k / 1e9 == pytest.approx(74.22, abs=5e-3)
    hel = strength.hugoniot_elastic_limit(k, G, A)
    assert hel / 1e9 == pytest.approx(0.678, abs=5e-4)
    assert abs(hel / 1e9 - 0.64) < 0.07


def test_jc_yield_reference_state_is_a():
    # eps_p = 0, rate at or below the reference rate (1/s), room temperature: Y = A exactly
    for rate in (0.0, 1e-3, 1.0):
        assert strength.yield_stress(0.0, rate, TR, AL6061) == pytest.approx(A, rel=1e-15)
    # below room temperature T* clips to 0: no extra strength
    assert strength.yield_stress(0.0, 1.0, 200.0, AL6061) == pytest.approx(A, rel=1e-15)


def test_jc_yield_hand_values_6061():
    # eps_p = 0.1, rate 1e4 /s, 293 K:
    #   0.1^0.42 = 10^-0.42 = 0.380189; 324 + 114 * 0.380189 = 367.3415 MPa
    #   1 + 0.002 ln(1e4) = 1 + 0.002 * 9.210340 = 1.0184207  ->  Y = 374.108 MPa
    assert strength.yield_stress(0.1, 1e4, TR, AL6061) / 1e6 == pytest.approx(374.108, rel=2e-6)
    # eps_p = 0, rate 1 /s, T = 609 K: T* = 316/632 = 0.5; 1 - 0.5^1.34 = 1 - 0.395021 = 0.604979
    #   Y = 324 * 0.604979 = 196.013 MPa
    assert strength.yield_stress(0.0, 1.0, 609.0, AL6061) / 1e6 == pytest.approx(196.013, rel=2e-6)
    # melted: zero strength at and above T_melt
    assert strength.yield_stress(0.5, 1e5, TM, AL6061) == 0.0
    assert strength.yield_stress(0.5, 1e5, 2000.0, AL6061) == 0.0


def test_jc_yield_hand_value_2024():
    # 2024-T351 (A 265, B 426 MPa, n 0.34, C 0.015, m 1, Tm 775 K): eps_p = 0.2, rate 1e3 /s, T = 534 K
    #   0.2^0.34 = exp(0.34 ln 0.2) = exp(-0.547208) = 0.578562; 265 + 426 * 0.578562 = 511.4676
    #   1 + 0.015 ln(1e3) = 1 + 0.015 * 6.907755 = 1.1036163
    #   T* = (534 - 293)/(775 - 293) = 0.5; 1 - 0.5 = 0.5  ->  Y = 511.4676 * 1.1036163 * 0.5 = 282.232 MPa
    assert strength.yield_stress(0.2, 1e3, 534.0, AL2024) / 1e6 == pytest.approx(282.232, rel=2e-6)


def test_strength_kinds():
    none, elastic = AL6061.copy(), AL6061.copy()
    none[STRENGTH_KIND] = STRENGTH_NONE
    elastic[STRENGTH_KIND] = STRENGTH_ELASTIC
    assert strength.yield_stress(0.1, 1.0, TR, none) == 0.0
    assert strength.yield_stress(0.1, 1.0, TR, elastic) == math.inf


def _deviator(sigma):
    return sigma - np.trace(sigma) / 3 * np.eye(3)


def _pack6(s):
    return np.array([s[0, 0], s[1, 1], s[2, 2], s[0, 1], s[0, 2], s[1, 2]])


def test_von_mises_uniaxial_shear_and_rotation():
    sig = 300e6
    uni = _pack6(_deviator(np.diag([sig, 0.0, 0.0])))
    assert strength.von_mises(uni) == pytest.approx(sig, rel=1e-15)
    # pure shear tau: s_eq = sqrt(3) tau, whichever off-diagonal slot it sits in
    for k in (3, 4, 5):
        s = np.zeros(6)
        s[k] = 100e6
        assert strength.von_mises(s) == pytest.approx(math.sqrt(3) * 100e6, rel=1e-15)
    # invariance: the same uniaxial stress along a rotated axis has the same s_eq
    q, _ = np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))
    rotated = _pack6(_deviator(q @ np.diag([sig, 0.0, 0.0]) @ q.T))
    assert strength.von_mises(rotated) == pytest.approx(sig, rel=1e-13)


def test_radial_return_to_yield_surface():
    y = 324e6
    s_trial = _pack6(_deviator(np.diag([2 * y, 0.0, 0.0]))) + np.array([0, 0, 0, 20e6, -30e6, 5e6])
    seq_trial = strength.von_mises(s_trial)
    assert seq_trial > y
    s = s_trial.copy()
    d_eps = strength.radial_return(s, y, G)
    assert strength.von_mises(s) == pytest.approx(y, rel=1e-14)
    np.testing.assert_allclose(s, s_trial * (y / seq_trial), rtol=1e-15)  # direction kept, all 6 scaled
    # the plastic increment is (s_eq - Y)/(3G); equivalently the removed deviator Delta S = 2G d(eps_p) n
    # has von Mises measure sqrt(1.5 Delta S:Delta S) = 3G d(eps_p)
    assert d_eps == pytest.approx((seq_trial - y) / (3 * G), rel=1e-14)
    assert strength.von_mises(s_trial - s) == pytest.approx(3 * G * d_eps, rel=1e-12)


def test_radial_return_below_yield_and_special_moduli():
    s = np.array([10e6, -5e6, -5e6, 1e6, 0.0, 0.0])
    s0 = s.copy()
    assert strength.radial_return(s, 324e6, G) == 0.0
    np.testing.assert_array_equal(s, s0)
    # elastic material (Y = inf) never returns
    assert strength.radial_return(s, math.inf, G) == 0.0
    np.testing.assert_array_equal(s, s0)
    # hydrodynamic material (Y = 0, G = 0): deviator zeroed, no plastic strain, no NaN
    assert strength.radial_return(s, 0.0, 0.0) == 0.0
    np.testing.assert_array_equal(s, np.zeros(6))


@njit
def _return_rows(S, Y, G, out):
    for i in range(S.shape[0]):
        out[i] = strength.radial_return(S[i], Y, G)


def test_radial_return_in_place_on_rows():
    rng = np.random.default_rng(3)
    S = rng.normal(scale=400e6, size=(50, 6))
    S[::5] *= 1e-3  # some rows stay elastic
    d = np.empty(50)
    _return_rows(S, 324e6, G, d)
    seq = np.array([strength.von_mises(row) for row in S])
    assert np.all(seq <= 324e6 * (1 + 1e-14))
    assert np.all(d[::5] == 0.0) and np.all(d[1::5] > 0)
    np.testing.assert_allclose(seq[d > 0], 324e6, rtol=1e-14)
