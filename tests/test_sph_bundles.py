"""The solver's kick through its bundles of arrays (hvisph.sph.bundles): y = y_b + dt/2 f(y) written into
the state's own arrays, the save into the half-step base, the clamp of h and the reflection at a mirror
plane, each against the formula of hvisph.sph.solver._kick evaluated here in NumPy; and the fused kick,
EOS and plastic return against the three passes in turn."""

import numpy as np
import pytest

from hvisph.materials.library import pack_table
from hvisph.sph.bundles import Derivatives, Evolved, MaterialState
from hvisph.sph.constitutive import plastic_return_of, update_thermodynamics
from hvisph.sph.solver import _kick

N = 64
TABLE = pack_table(["al6061-t6"])


def _material(rng):
    """Past-yield particles, some near failure (damage up to 1.2), so the return and the damage act."""
    return MaterialState(np.zeros(N), np.zeros(N), np.zeros(N), rng.uniform(0.0, 1.2, N),
                         rng.uniform(0.0, 0.5, N), rng.uniform(0.0, 1e5, N), np.zeros(N, dtype=np.int64))


def _kick_only(x, y, y_b, f, half_dt, drift_dt, h_ref, h_ratio, variable_h, planes, rho_min, save):
    """The kernel's kick and drift without the EOS and plastic return (the material arrays untouched)."""
    _kick(x, y, y_b, f, half_dt, drift_dt, h_ref, h_ratio, variable_h, planes, rho_min, save, False,
          _material(np.random.default_rng(0)), TABLE, 0.0, False, np.zeros(N), False)


def _state(rng, d=2):
    y = Evolved(rng.normal(size=(N, d)), rng.uniform(2000, 3000, N), rng.uniform(0, 1e5, N),
                rng.normal(size=(N, 6)) * 1e8, rng.uniform(1e-4, 2e-4, N))
    f = Derivatives(rng.normal(size=(N, 3)) * 1e9, rng.normal(size=N) * 1e5, rng.normal(size=N) * 1e10,
                    rng.normal(size=(N, 6)) * 1e15, rng.normal(size=N) * 10.0)
    return y, f


def test_kick_writes_the_state_and_saves_the_base():
    rng = np.random.default_rng(1)
    y, f = _state(rng)
    x = rng.uniform(1e-3, 2e-3, (N, 2))
    before = Evolved(*(a.copy() for a in y))
    base = Evolved(*(np.empty_like(a) for a in y))
    h_ref = np.full(N, 1.5e-4)
    rho_min = np.full(N, 2500.0)
    half_dt = 1e-9
    _kick_only(x, y, base, f, half_dt, 0.0, h_ref, 1.2, True, np.array([1]), rho_min, True)
    for saved, old in zip(base, before):
        np.testing.assert_array_equal(saved, old)
    np.testing.assert_array_equal(y.v, before.v + half_dt * f.acc[:, :2])
    # the compiled exp and numpy's may round differently (by an ulp, depending on the CPU's maths library)
    np.testing.assert_allclose(y.rho, np.maximum(before.rho * np.exp(half_dt * f.dlnrho), rho_min),
                               rtol=4e-16, atol=0.0)
    np.testing.assert_array_equal(y.e, before.e + half_dt * f.dedt)
    np.testing.assert_array_equal(y.S, before.S + half_dt * f.dS)
    np.testing.assert_array_equal(y.h, np.clip(before.h + half_dt * f.dh, h_ref / 1.2, h_ref * 1.2))


def test_drift_reflects_at_the_axis():
    rng = np.random.default_rng(2)
    y, f = _state(rng)
    f.acc[:] = 0.0
    y.v[:, 1] = -1.0e3                                  # every particle moves towards r = 0
    x = np.column_stack([rng.uniform(0, 1e-3, N), rng.uniform(0, 2e-6, N)])
    crossing = x[:, 1] < 1e-6
    S_before, x_before, v_before = y.S.copy(), x.copy(), y.v.copy()
    _kick_only(x, y, y, f, 0.0, 1e-9, np.full(N, 1.5e-4), 1.2, False, np.array([1]), np.zeros(N), False)
    np.testing.assert_array_equal(x[:, 1], np.abs(x_before[:, 1] + 1e-9 * v_before[:, 1]))
    np.testing.assert_array_equal(y.v[crossing, 1], -v_before[crossing, 1])
    np.testing.assert_array_equal(y.v[~crossing, 1], v_before[~crossing, 1])
    # the axis is plane a = 1: S01 and S12 carry index 1 once and flip, S02 does not
    np.testing.assert_array_equal(y.S[crossing][:, [3, 5]], -S_before[crossing][:, [3, 5]])
    np.testing.assert_array_equal(y.S[crossing][:, [0, 1, 2, 4]], S_before[crossing][:, [0, 1, 2, 4]])


@pytest.mark.parametrize("accumulate", [False, True])
def test_fused_kick_and_update_is_the_three_passes(accumulate):
    """The fused loop of the step's second and last stages gives, bit for bit, the kick from the saved
    base, then p, c, T of every particle, then every particle's plastic return and damage update (states
    past yield, some near failure, so the return, the damage and the failed state all act)."""
    rng = np.random.default_rng(3)
    y, f = _state(rng)
    y.rho[:] = rng.uniform(2600, 2900, N)
    y.S[:] *= 10.0                                     # ~1 GPa deviators: past the 6061-T6 yield stress
    mat = np.zeros(N, dtype=np.int64)
    x = rng.uniform(1e-3, 2e-3, (N, 2))
    h_ref, rho_min, half_dt, dt = np.full(N, 1.5e-4), np.full(N, 270.0), 1e-9, 2e-9
    sigma1 = rng.normal(size=N) * 1e9
    runs = []
    for fused in (True, False):
        ms = _material(np.random.default_rng(4))
        yy = Evolved(*(a.copy() for a in y))
        base = Evolved(*(np.empty_like(a) for a in y))
        if fused:
            _kick(x, yy, base, f, half_dt, 0.0, h_ref, 1.2, True, np.array([1]), rho_min, True, True, ms, TABLE, dt,
                  accumulate, sigma1, True)
        else:
            _kick_only(x, yy, base, f, half_dt, 0.0, h_ref, 1.2, True, np.array([1]), rho_min, True)
            update_thermodynamics(yy.rho, yy.e, yy.S, ms.damage, mat, TABLE, ms.p, ms.cs, ms.T)
            for i in range(N):
                plastic_return_of(i, yy.S, ms.eps_p, ms.epsdot_p, ms.damage, ms.p, ms.T, mat, TABLE, dt,
                                  accumulate, sigma1, True)
        runs.append((yy, base, ms))
    (y1, b1, m1), (y2, b2, m2) = runs
    assert (m1.damage >= 1.0).any() and (m1.damage < 1.0).any()
    for a1, a2 in zip(tuple(y1) + tuple(b1) + tuple(m1), tuple(y2) + tuple(b2) + tuple(m2)):
        np.testing.assert_array_equal(a1, a2)
