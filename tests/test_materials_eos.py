"""Equations of state: Mie-Grueneisen (linear Us-up) and Tillotson, against hand-derived and published
numbers."""

import math

import numpy as np
import pytest

from hvisph.materials import eos, library
from hvisph.materials.layout import N_PARAMS
from hvisph.materials.model import MaterialModel

AL6061 = library.load("al6061-t6").pack()
AL2024 = library.load("al2024-t4").pack()
TILL = library.load("al-tillotson").pack()

# Table 1 of the seed paper (6061-T6) and the Tillotson aluminium of H. J. Melosh, Impact Cratering: A Geologic
# Process, Oxford University Press (1989), E_iv = 3.0 and E_cv = 13.9 MJ/kg (docs/materials.md, "Constants")
RHO0, C1, S1, G0 = 2703.0, 5240.0, 1.4, 1.97
T_RHO0, T_A, T_B, T_a, T_b, T_E0, T_EIV, T_ECV = 2700.0, 75.2e9, 65.0e9, 0.5, 1.63, 5e6, 3e6, 13.9e6


def _with_eos(base: str, **eos_changes) -> np.ndarray:
    data = library.load(base).model_dump()
    data["eos"].update(eos_changes)
    return MaterialModel.model_validate(data).pack()


# --- Hugoniot of a symmetric impact (docs/physics.md section 7.1: up = v/2, Us = C1 + S1 up, p = rho0 Us up,
# rho = rho0 Us/(Us - up), de = up^2/2). The reference numbers are quoted to 4-5 digits, so the tolerance is
# half a unit of the last quoted digit.
@pytest.mark.parametrize("mp, v, us_km_s, p_gpa, rho, de_mj", [
    (AL6061, 7000.0, 10.140, 95.93, 4127.8, 6.125),
    (AL6061, 2000.0, 6.640, 17.95, 3182.3, 0.5),
    (AL2024, 7000.0, 10.011, 97.58, 4282.1, 6.125),
    (AL2024, 2000.0, 6.666, 18.56, None, 0.5),
])
def test_symmetric_impact_hugoniot(mp, v, us_km_s, p_gpa, rho, de_mj):
    us, p, rho_h, e_h = eos.hugoniot_state(mp, v / 2)
    assert us / 1e3 == pytest.approx(us_km_s, abs=5e-4)
    assert p / 1e9 == pytest.approx(p_gpa, abs=5e-3)
    if rho is not None:
        assert rho_h == pytest.approx(rho, abs=0.05)
    assert e_h / 1e6 == pytest.approx(de_mj, abs=5e-4)


@pytest.mark.parametrize("mp", [AL6061, AL2024])
@pytest.mark.parametrize("up", [50.0, 1000.0, 3500.0, 6000.0])
def test_eos_on_hugoniot_gives_rankine_hugoniot_pressure(mp, up):
    # On the shocked state (rho_H, e_H = up^2/2) the EOS must return rho0 Us up for any Gamma0: with
    # mu = up/(Us - up), 1 + mu = Us/(Us - up) and 1 - (S1-1) mu = C1/(Us - up), so
    # rho0 C1^2 mu (1+mu)/(1-(S1-1)mu)^2 = rho0 Us up, and e - e_H(mu) = 0. Only round-off remains.
    us, p_rh, rho_h, e_h = eos.hugoniot_state(mp, up)
    p, _ = eos.pressure_soundspeed(rho_h, e_h, mp)
    assert p == pytest.approx(p_rh, rel=1e-12)


def test_on_hugoniot_independent_of_gamma():
    us, p_rh, rho_h, e_h = eos.hugoniot_state(AL6061, 3500.0)
    for gamma in (0.5, 1.97, 3.0):
        p, _ = eos.mie_grueneisen(rho_h, e_h, RHO0, C1, S1, gamma, False)
        assert p == pytest.approx(p_rh, rel=1e-12)


def test_reference_state_pressure_zero_and_sound_speed_c1():
    # mu = 0, e = 0: p = 0 and c^2 = dp/drho|_e = C1^2 exactly.
    for mp in (AL6061, _with_eos("al6061-t6", tension="linear")):
        p, c = eos.pressure_soundspeed(RHO0, 0.0, mp)
        assert p == 0.0
        assert c == pytest.approx(C1, rel=1e-14)


def test_tension_branches_hand_values():
    mu, e = -0.05, 2.0e4
    rho = RHO0 * (1 + mu)
    k = RHO0 * C1**2  # 74.22 GPa
    # in expansion the library form holds Gamma = Gamma0, so the thermal term is Gamma0 rho e
    # linear branch: p = rho0 C1^2 mu + Gamma0 rho e
    p_lin = k * mu + G0 * rho * e
    # Hugoniot branch: physics.md section 3 formulas at mu < 0
    d = 1 - (S1 - 1) * mu
    p_h = k * mu * (1 + mu) / d**2
    e_h = p_h * mu / (2 * RHO0 * (1 + mu))
    p_hug = p_h + G0 * rho * (e - e_h)
    assert eos.pressure_soundspeed(rho, e, _with_eos("al6061-t6", tension="linear"))[0] == pytest.approx(
        p_lin, rel=1e-13)
    assert eos.pressure_soundspeed(rho, e, AL6061)[0] == pytest.approx(p_hug, rel=1e-13)
    # the two branches differ in tension (by about 0.15 GPa here) and agree in compression
    assert abs(p_lin - p_hug) > 1e8
    rho_c = RHO0 * 1.2
    assert eos.pressure_soundspeed(rho_c, e, _with_eos("al6061-t6", tension="linear"))[0] == \
        eos.pressure_soundspeed(rho_c, e, AL6061)[0]


def test_minimum_pressure_cutoff():
    mp = _with_eos("al6061-t6", min_pressure_gpa=-1.0)
    p, _ = eos.pressure_soundspeed(0.95 * RHO0, 0.0, mp)  # uncut: about -3.56 GPa
    assert p == -1.0e9
    p_free, _ = eos.pressure_soundspeed(0.95 * RHO0, 0.0, AL6061)
    assert p_free < -3e9
    # compression is untouched
    p_cut = eos.pressure_soundspeed(1.1 * RHO0, 1e5, mp)[0]
    assert p_cut == eos.pressure_soundspeed(1.1 * RHO0, 1e5, AL6061)[0]


def _fd_sound_speed_squared(mp, rho, e):
    """c^2 = dp/drho|_e + dp/de|_rho p/rho^2 by central differences of p (relative steps 1e-6).

    Truncation error ~ step^2 = 1e-12 relative; round-off ~ 1e-16 |p| / (1e-6 |p|) ~ 1e-10 relative."""
    hr, he = 1e-6 * rho, 1e-6 * max(abs(e), 1e5)
    p = eos.pressure_array
    dp_drho = (p(rho + hr, e, mp) - p(rho - hr, e, mp)) / (2 * hr)
    dp_de = (p(rho, e + he, mp) - p(rho, e - he, mp)) / (2 * he)
    return dp_drho + dp_de * p(rho, e, mp) / rho**2


def _fd_isentrope(mp, rho, e):
    """c^2 = dp/drho along the isentrope de = p drho/rho^2, central difference (second order)."""
    h = 1e-6 * rho
    p0 = float(eos.pressure_array(rho, e, mp))
    de = p0 * h / rho**2
    return (eos.pressure_array(rho + h, e + de, mp) - eos.pressure_array(rho - h, e - de, mp)) / (2 * h)


# (rho/rho0 = 1 with e != 0 sits on the kink of Gamma rho at mu = 0, where p is continuous but dp/drho
# jumps by Gamma0 e: the one-sided states 1.001 and 0.999 test either side)
MG_STATES = [(1.0, 0.0), (1.2, 5e5), (1.5, 6e6), (1.001, 2e6), (0.999, 2e6), (0.97, 0.0), (0.9, 1e6),
             (2.0, 3e7)]
TILL_STATES = [(1.0, 1e5), (1.3, 2e6),       # compressed
               (0.95, 1e6),                   # cold expanded, e < E_iv
               (0.95, 8e6),                   # expanded, between E_iv and E_cv (blend)
               (0.5, 2e7), (0.95, 2e7),       # hot expanded, e > E_cv
               (1.1, 3e7)]                    # hot compressed


@pytest.mark.parametrize("mp, states", [(AL6061, MG_STATES),
                                        (_with_eos("al6061-t6", tension="linear"), MG_STATES),
                                        (AL2024, MG_STATES), (TILL, TILL_STATES)])
def test_sound_speed_matches_finite_differences(mp, states):
    rho0 = mp[3]
    for eta, e in states:
        rho = eta * rho0
        _, c = eos.pressure_soundspeed(rho, e, mp)
        c2_fd = _fd_sound_speed_squared(mp, rho, e)
        assert c2_fd > 0  # states chosen where the law has a real sound speed (no floor)
        assert c**2 == pytest.approx(c2_fd, rel=1e-6), (eta, e)
        assert c**2 == pytest.approx(_fd_isentrope(mp, rho, e), rel=1e-6), (eta, e)


def test_hugoniot_tangent_continuation_beyond_cap():
    # beyond 0.9 of the limiting compression mu = 1/(S1-1) = 2.5 the Hugoniot continues along its tangent:
    # p stays finite, continuous at the cap, and increasing
    mu_cap = eos.HUGONIOT_CAP / (S1 - 1)
    below, _ = eos.pressure_soundspeed(RHO0 * (1 + mu_cap - 1e-9), 0.0, AL6061)
    above, _ = eos.pressure_soundspeed(RHO0 * (1 + mu_cap + 1e-9), 0.0, AL6061)
    assert above == pytest.approx(below, rel=1e-7)
    far, c_far = eos.pressure_soundspeed(RHO0 * (1 + 2 / (S1 - 1)), 0.0, AL6061)
    assert math.isfinite(far) and far > above and math.isfinite(c_far)


@pytest.mark.parametrize("mp", [AL6061, _with_eos("al6061-t6", tension="linear"), AL2024, TILL])
def test_never_nan(mp):
    rho0 = mp[3]
    rho = rho0 * np.array([0.0, 1e-9, 1e-3, 0.1, 0.5, 0.89, 0.9, 0.99, 1.0, 1.5, 3.0, 3.5, 10.0, 100.0])
    e = np.array([-1e6, -1e3, 0.0, 1e3, 1e6, 3e6, 1e7, 1.39e7, 5e7, 1e9])
    p, c = eos.pressure_soundspeed_array(rho[:, None], e[None, :], mp)
    assert np.all(np.isfinite(p))
    assert np.all(np.isfinite(c))
    c_ref = C1 if mp is not TILL else math.sqrt(T_A / T_RHO0)
    assert np.all(c >= eos.SOUND_SPEED_FLOOR * c_ref * (1 - 1e-12))


def test_sound_speed_floor_in_unstable_tension():
    # deep tension on the Hugoniot branch, mu = -0.3, e = 0: c^2 = C1^2 (1 + (S1+1-G0) mu)/(1-(S1-1)mu)^3
    # + G0 rho0 p/rho^2 = C1^2 (0.871/1.405 - 1.97 * 0.238/0.49) = C1^2 (0.620 - 0.957) < 0
    # (p = -0.238 rho0 C1^2),
    # so the floor 0.1 C1 is returned
    _, c = eos.pressure_soundspeed(0.7 * RHO0, 0.0, AL6061)
    assert c == pytest.approx(0.1 * C1, rel=1e-14)


# --- Tillotson (Melosh aluminium)
def test_tillotson_reference_state():
    p, c = eos.pressure_soundspeed(T_RHO0, 0.0, TILL)
    assert p == 0.0
    # c^2 = dp/drho|_e = A/rho0 at mu = 0, e = 0: sqrt(75.2e9/2700) = 5277.5 m/s
    assert c == pytest.approx(5277.49, rel=1e-5)


def test_tillotson_small_compression_is_linear():
    # cold (e = 0) compression: p = A mu + B mu^2, so p/(A mu) = 1 + (B/A) mu = 1 + 0.86 mu
    for mu in (1e-5, 1e-4, 1e-3):
        p, _ = eos.pressure_soundspeed(T_RHO0 * (1 + mu), 0.0, TILL)
        assert p / (T_A * mu) == pytest.approx(1 + (T_B / T_A) * mu, rel=1e-10)
        assert p / (T_A * mu) == pytest.approx(1.0, abs=1e-3)


def test_tillotson_compressed_hand_value():
    # eta = 1.2, e = 2 MJ/kg: w = 1 + 2/(5 * 1.44) = 1.277778; p = (a + b/w) rho e + A mu + B mu^2
    rho, e = 1.2 * T_RHO0, 2e6
    w = 1 + e / (T_E0 * 1.44)
    expected = (T_a + T_b / w) * rho * e + T_A * 0.2 + T_B * 0.04
    assert eos.pressure_soundspeed(rho, e, TILL)[0] == pytest.approx(expected, rel=1e-13)


@pytest.mark.parametrize("e_edge", [T_EIV, T_ECV])
def test_tillotson_continuous_across_vaporisation_energies(e_edge):
    # at eta = 0.95 the blend between the compressed and expanded forms must be continuous in e:
    # the jump over 2 J/kg may only be the slope dp/de ~ rho (a + b) ~ 6e3 Pa per J/kg times 2 J/kg
    rho = 0.95 * T_RHO0
    lo = eos.pressure_soundspeed(rho, e_edge - 1.0, TILL)[0]
    hi = eos.pressure_soundspeed(rho, e_edge + 1.0, TILL)[0]
    assert abs(hi - lo) < 2.0 * rho * (T_a + T_b) * 1.01


def test_tillotson_expanded_limits():
    # far expanded hot gas (eta = 0.01, x = 99): exp(-alpha x^2) underflows, p = a rho e
    # (an ideal gas with a = gamma - 1)
    rho, e = 0.01 * T_RHO0, 2e7
    assert eos.pressure_soundspeed(rho, e, TILL)[0] == pytest.approx(T_a * rho * e, rel=1e-12)
    # cold expanded below eta = 0.9: no pressure
    assert eos.pressure_soundspeed(0.85 * T_RHO0, 1e6, TILL)[0] == 0.0
    # between 0.9 and 1 the cold material carries tension p ~ A mu
    assert eos.pressure_soundspeed(0.95 * T_RHO0, 0.0, TILL)[0] == pytest.approx(T_A * -0.05 + T_B * 0.0025)


def test_vectorised_and_table_update_match_scalar():
    table = np.stack([AL6061, TILL])
    rng = np.random.default_rng(1)
    n = 200
    mat = rng.integers(0, 2, n).astype(np.int32)
    rho = table[mat, 3] * rng.uniform(0.8, 1.6, n)
    e = rng.uniform(0.0, 2e7, n)
    p, c = np.empty(n), np.empty(n)
    eos.update_pressure_soundspeed(rho, e, mat, table, p, c)
    for i in range(0, n, 17):
        ps, cs = eos.pressure_soundspeed(rho[i], e[i], table[mat[i]])
        assert (p[i], c[i]) == (ps, cs)
    pa = eos.pressure_array(rho[mat == 0], e[mat == 0], AL6061)
    np.testing.assert_array_equal(pa, p[mat == 0])
    np.testing.assert_array_equal(eos.soundspeed_array(rho[mat == 0], e[mat == 0], AL6061), c[mat == 0])


def test_hugoniot_state_needs_mie_grueneisen_row():
    assert TILL.shape == (N_PARAMS,)
    with pytest.raises(ValueError, match="Mie-Grueneisen"):
        eos.hugoniot_state(TILL, 1000.0)
