"""FE far field: elastic plane waves (speed, amplitude) and the Lysmer-Kuhlemeyer dashpot boundary.

Material: Al 6061-T6 of the seed paper's Table 1 (rho0 = 2703 kg/m3, C1 = 5240 m/s, G = 26 GPa), so
K = rho0 C1^2 = 74.22 GPa and c_L = sqrt((K + 4G/3)/rho0) = 6347 m/s (docs/physics.md section 7.2).
Columns are laterally confined (every node's lateral velocity held at 0: uniaxial strain), driven by a
piston at z = 0 at 1 m/s, far below the Hugoniot elastic limit (u_HEL = 39.5 m/s): the response is
linear elastic, and a 1D wave of particle velocity u carries the stress sigma_zz = -rho0 c_L u.
The elements are stepped by fem.integrate.CentralDifference and, once, by coupling.FarField as production
runs step them.
"""

import math

import numpy as np
import pytest

from hvisph.coupling import FarField
from hvisph.fem.integrate import CentralDifference, initialise_state
from hvisph.fem.mesh import block_mesh_3d, block_mesh_rz
from hvisph.fem.nonreflecting import build_dashpots
from hvisph.materials.library import pack_table

RHO0, C1, G = 2703.0, 5240.0, 26e9
C_L = math.sqrt((RHO0 * C1 ** 2 + 4.0 * G / 3.0) / RHO0)
C_S = math.sqrt(G / RHO0)
DX = 0.5e-3
N_Z = 160
TABLE = pack_table(["al6061-t6"])


# These meshes are small (a few hundred elements): thread start-up would dominate, so run serial.
pytestmark = pytest.mark.usefixtures("one_thread")


def _column(geometry):
    z = np.arange(N_Z + 1) * DX
    if geometry == "rz":
        mesh = block_mesh_rz(z, np.arange(3) * DX)
    else:
        mesh = block_mesh_3d(np.arange(3) * DX, np.arange(3) * DX, z)
    ax = 0 if geometry == "rz" else 2
    fixed = np.ones((mesh.n_nodes, mesh.dim), dtype=bool)
    fixed[:, ax] = False
    fixed[mesh.node_sets["z_min"], ax] = True
    return mesh, ax, fixed


def _station_node(mesh, ax, z):
    on = np.abs(mesh.X[:, ax] - z) < 1e-9 * DX
    return np.flatnonzero(on)[0]


def _station_element(mesh, ax, z):
    centres = mesh.X[mesh.elements].mean(axis=1)[:, ax]
    return int(np.argmin(np.abs(centres - z)))


def _arrival(t, v):
    """First time the sampled ``v`` crosses half the piston velocity (linear interpolation)."""
    k = int(np.argmax(v >= 0.5))
    return t[k - 1] + (0.5 - v[k - 1]) / (v[k] - v[k - 1]) * (t[k] - t[k - 1])


@pytest.mark.parametrize("geometry", ["rz", "3d"])
def test_longitudinal_wave_speed_and_amplitude(geometry):
    mesh, ax, fixed = _column(geometry)
    st = initialise_state(mesh, TABLE)
    v_fixed = np.zeros_like(st.v)
    v_fixed[mesh.node_sets["z_min"], ax] = 1.0
    stepper = CentralDifference(mesh, st, TABLE, fixed=fixed, v_fixed=v_fixed)
    z1, z2 = 20e-3, 60e-3
    n1, n2 = _station_node(mesh, ax, z1), _station_node(mesh, ax, z2)
    el = _station_element(mesh, ax, 40e-3)
    t, v1, v2, sig = [], [], [], []
    t_end = 70e-3 / C_L            # the front has passed z2, not yet reflected from z = 80 mm
    while stepper.t < t_end:
        dt = stepper.step()
        t.append(stepper.t - 0.5 * dt)      # st.v is the half-step velocity
        v1.append(st.v[n1, ax])
        v2.append(st.v[n2, ax])
        sig.append(st.S[el, 0 if geometry == "rz" else 2] - st.p[el] - st.q[el])
    t, v1, v2 = map(np.asarray, (t, v1, v2))
    speed = (z2 - z1) / (_arrival(t, v2) - _arrival(t, v1))
    # 2 %: the brief's tolerance; the discrete front (one-point elements, lumped mass, cfl 0.9) is
    # dispersive, but its 50 % point moves at c_L up to the small linear-viscosity smearing
    assert speed == pytest.approx(C_L, rel=0.02)
    assert C_L == pytest.approx(6347.0, abs=1.0)
    # behind the front the stress is the acoustic -rho0 c_L u (plateau = the last 10 % of samples,
    # long after the front passed the station at 40 mm); 2 % as for the speed
    plateau = np.mean(sig[-len(sig) // 10:])
    assert plateau == pytest.approx(-RHO0 * C_L * 1.0, rel=0.02)


@pytest.mark.parametrize("geometry", ["rz", "3d"])
def test_far_field_on_the_production_path_carries_the_same_wave(geometry):
    """The column above stepped by coupling.FarField's own methods in the order SPHSolver.step calls them
    (kick, drift, evaluate, kick; full-step velocities), the path production runs take:
    the same front speed and acoustic stress, to the same 2%."""
    mesh, ax, fixed = _column(geometry)
    far = FarField(mesh, TABLE, body=2, h=1.3 * DX, nonreflecting=False)
    piston = mesh.node_sets["z_min"]
    far.fixed |= fixed                                 # the piston's velocity is set after every kick
    st = far.state

    def drive():
        st.v[piston, ax] = 1.0

    z1, z2 = 20e-3, 60e-3
    n1, n2 = _station_node(mesh, ax, z1), _station_node(mesh, ax, z2)
    el = _station_element(mesh, ax, 40e-3)
    drive()
    far.evaluate()
    t, v1, v2, sig = [0.0], [], [], []
    while t[-1] < 70e-3 / C_L:
        dt = far.time_step()
        far.kick(0.5 * dt)
        drive()
        far.drift(dt)
        far.evaluate()
        far.kick(0.5 * dt)
        drive()
        t.append(t[-1] + dt)
        v1.append(st.v[n1, ax])
        v2.append(st.v[n2, ax])
        sig.append(st.S[el, 0 if geometry == "rz" else 2] - st.p[el] - st.q[el])
    t, v1, v2 = np.asarray(t[1:]), np.asarray(v1), np.asarray(v2)
    assert (z2 - z1) / (_arrival(t, v2) - _arrival(t, v1)) == pytest.approx(C_L, rel=0.02)
    assert np.mean(sig[-len(sig) // 10:]) == pytest.approx(-RHO0 * C_L * 1.0, rel=0.02)


def _reflection_ratio(geometry, dashpot):
    """Signed peak stress of the reflected pulse over the incident peak magnitude, at the middle."""
    mesh, ax, fixed = _column(geometry)
    st = initialise_state(mesh, TABLE)
    dash = build_dashpots(mesh, TABLE, ("z_max",)) if dashpot else None
    stepper = CentralDifference(mesh, st, TABLE, fixed=fixed, dashpots=dash)
    length = N_Z * DX
    tau = 20 * DX / C_L                    # half-sine velocity pulse 20 elements long
    piston = mesh.node_sets["z_min"]
    el = _station_element(mesh, ax, 0.5 * length)
    comp = 0 if geometry == "rz" else 2
    t_mid, sig = [], []
    while stepper.t < 1.6 * length / C_L:   # incident at t = 0.5 L/c, reflected at 1.5 L/c
        dt = stepper.next_dt()
        th = stepper.t + 0.5 * dt
        stepper.v_fixed[piston, ax] = math.sin(math.pi * th / tau) if th < tau else 0.0
        stepper.step()
        t_mid.append(stepper.t)
        sig.append(st.S[el, comp] - st.p[el] - st.q[el])
    t_mid, sig = np.asarray(t_mid), np.asarray(sig)
    split = length / C_L
    incident = sig[t_mid < split]
    reflected = sig[t_mid >= split]
    assert incident.min() < 0.0 and abs(incident.min()) == np.max(np.abs(incident))   # compressive
    return reflected[np.argmax(np.abs(reflected))] / abs(incident.min()), stepper


@pytest.mark.parametrize("geometry", ["rz", "3d"])
def test_dashpot_absorbs_normal_longitudinal_pulse(geometry):
    # free end: the compressive pulse comes back inverted (tensile, ratio > 0) and whole up to the
    # numerics of a 20-element pulse on a 160-element round trip: the linear bulk viscosity (C_L = 0.2)
    # damps its compressive passage by ~12 %, dispersion adds a ~7 % overshoot without it (seen with
    # the viscosity off: 1.07), hence the band 0.8-1.2. Dashpot end: |ratio| < 10 % (set
    # here; docs/physics.md section 4.2: exact at normal incidence); a matched impedance gives ~1 % here.
    free, _ = _reflection_ratio(geometry, dashpot=False)
    absorbed, stepper = _reflection_ratio(geometry, dashpot=True)
    assert 0.8 < free < 1.2
    assert abs(absorbed) < 0.10
    # energy: the piston's work (boundary_work) = dashpot + internal (viscous heating, ~17 % here) +
    # kinetic, to the O(dt^2) error of the scheme (1e-3 allowed); once the pulse has left, nothing
    # moves any more: a reflection below 10 % in amplitude leaves < 1 % of the energy as motion
    e = stepper.energies_at_t
    assert abs(e["total"]) < 1e-3 * e["boundary_work"]
    assert e["kinetic"] < 0.01 * e["boundary_work"]
    assert e["dashpot"] > 0.5 * e["boundary_work"]


def test_dashpot_coefficients_match_impedance():
    # rz block 0 <= r <= 3 mm, 0 <= z <= 4 mm: back face z = 4 mm is the disc pi R^2; outer face r = R
    # the cylinder 2 pi R H. Normal impedance per area rho0 c_L, tangential rho0 c_S.
    R, H = 3e-3, 4e-3
    mesh = block_mesh_rz(np.linspace(0, H, 5), np.linspace(0, R, 4))
    d = build_dashpots(mesh, TABLE, ("z_max",))
    n_z = d.coeff[:, 0, 0].sum()
    t_r = d.coeff[:, 1, 1].sum()
    assert n_z == pytest.approx(RHO0 * C_L * math.pi * R ** 2, rel=1e-12)
    assert t_r == pytest.approx(RHO0 * C_S * math.pi * R ** 2, rel=1e-12)
    d = build_dashpots(mesh, TABLE, ("r_max",))
    assert d.coeff[:, 1, 1].sum() == pytest.approx(RHO0 * C_L * 2 * math.pi * R * H, rel=1e-12)
    assert d.coeff[:, 0, 0].sum() == pytest.approx(RHO0 * C_S * 2 * math.pi * R * H, rel=1e-12)
    assert np.allclose(d.coeff[:, 0, 1], 0.0)
    # 3D: the face x = Lx of a box (area Ly Lz), normal along x
    mesh3 = block_mesh_3d(np.linspace(0, 1e-3, 3), np.linspace(0, 2e-3, 3), np.linspace(0, 3e-3, 4))
    d3 = build_dashpots(mesh3, TABLE, ("x_max",))
    assert d3.coeff[:, 0, 0].sum() == pytest.approx(RHO0 * C_L * 6e-6, rel=1e-12)
    assert d3.coeff[:, 1, 1].sum() == pytest.approx(RHO0 * C_S * 6e-6, rel=1e-12)
    with pytest.raises(ValueError, match="not a face set"):
        build_dashpots(mesh3, TABLE, ("outer",))


@pytest.mark.parametrize("dim", [2, 3])
def test_implicit_dashpot_kick_solves_each_nodes_system(dim):
    """(m I + dt/2 C) v_new = m v at every dashpot node, against LAPACK (numpy.linalg.solve), with the
    absorbed work dt/2 v_new . C v_new; nodes without a dashpot keep their velocity."""
    from hvisph.fem.nonreflecting import Dashpots, implicit_dashpot_kick

    rng = np.random.default_rng(dim)
    nodes = np.array([1, 4, 5, 9])
    a = rng.normal(size=(nodes.size, dim, dim))
    coeff = a @ a.transpose(0, 2, 1) * 50.0           # symmetric positive definite, dt C ~ m
    mass = rng.uniform(0.5, 2.0, 12)
    v = rng.normal(size=(12, dim))
    half_dt = 0.01
    expected = v.copy()
    lhs = mass[nodes, None, None] * np.eye(dim) + half_dt * coeff
    expected[nodes] = np.linalg.solve(lhs, (mass[nodes, None] * v[nodes])[..., None])[..., 0]
    work = implicit_dashpot_kick(Dashpots(nodes=nodes, coeff=coeff), mass, v, half_dt)
    np.testing.assert_allclose(v, expected, rtol=1e-12, atol=1e-15)
    assert work == pytest.approx(half_dt * np.einsum("ni,nij,nj->", expected[nodes], coeff, expected[nodes]),
                                 rel=1e-12)
