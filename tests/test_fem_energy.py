"""FE stepper: energy conservation in elastic vibration, hourglass energy in a block impact.

Al 6061-T6 (Table 1): c_L = 6347 m/s, HEL 0.678 GPa (u_HEL = 39.5 m/s, docs/physics.md section 7.2).
"""

import math

import numpy as np
import pytest

from hvisph.fem.integrate import CentralDifference, FENumerics, initialise_state
from hvisph.fem.mesh import block_mesh_3d, block_mesh_rz
from hvisph.materials.library import load, pack_table
from hvisph.materials.model import NoFailure

TABLE = pack_table(["al6061-t6"])


def no_failure_table() -> np.ndarray:
    """6061-T6 of the library with its failure section replaced by none."""
    model = load("al6061-t6")
    return np.stack([model.model_copy(update={"failure": NoFailure()}).pack()])
C_L = 6347.0
DX = 0.5e-3


# Small meshes: thread start-up would dominate, so run serial.
pytestmark = pytest.mark.usefixtures("one_thread")


def _block(geometry, n_axial, n_lat):
    z = np.arange(n_axial + 1) * DX
    lat = np.arange(n_lat + 1) * DX
    if geometry == "rz":
        return block_mesh_rz(z, lat), 0
    return block_mesh_3d(lat, lat, z), 2


@pytest.mark.parametrize("geometry", ["rz", "3d"])
@pytest.mark.parametrize("inviscid", [True, False])
def test_energy_is_conserved_in_free_elastic_vibration(geometry, inviscid):
    # free block (axis / nothing else held), initial v_axial = u0 cos(pi z/L): zero momentum, the
    # first free-free longitudinal mode (period ~ 2L/c_L = 3.2 us); u0 = 1 m/s is elastic (the HEL
    # particle velocity is 39.5 m/s). Three periods.
    # Inviscid (no hourglass, no bulk viscosity): at constant dt the leapfrog conserves
    # 1/2 v^{n-1/2} M v^{n+1/2} + the potential energy of a linear system exactly; what is left is the
    # nonlinearity of the response (strain ~ u0/c_L ~ 2e-4) times the O(dt^2) step error: 1e-5.
    # Default numerics: the hourglass work (~1 % of E0 in r-z) and the viscous heat are booked, so the
    # balance still holds, to 5e-3: the viscosity's term in the element time step lowers dt by ~15 %
    # after the first step, and the leapfrog kinetic-energy measure misses one O((w dt)^2 ddt/dt) ~ 2e-3
    # (seen as a single jump), and the lagged hourglass booking drifts by ~1e-4 per period.
    mesh, ax = _block(geometry, 20, 4 if geometry == "rz" else 3)
    length = 20 * DX
    v0 = np.zeros((mesh.n_nodes, mesh.dim))
    v0[:, ax] = np.cos(math.pi * mesh.X[:, ax] / length)
    num = FENumerics(hourglass_kappa=0.0, viscosity_quadratic=0.0, viscosity_linear=0.0) if inviscid \
        else FENumerics()
    st = initialise_state(mesh, TABLE, v0=v0, numerics=num)
    e0 = st.kinetic_energy()
    hist = CentralDifference(mesh, st, TABLE, numerics=num).run(3 * 2 * length / C_L)
    drift = np.abs(hist["total"] - e0).max() / e0
    assert drift < (1e-5 if inviscid else 5e-3)
    # the energy really moved between kinetic and internal (an elastic vibration, not a frozen state)
    assert hist["internal"].max() > 0.5 * e0
    if not inviscid:
        assert np.all(np.diff(hist["hourglass"]) >= 0.0)    # viscous hourglass only dissipates


@pytest.mark.parametrize("geometry", ["rz", "3d"])
def test_block_impact_on_rigid_wall_keeps_hourglass_energy_small(geometry):
    # a block (r-z: cylinder R = 4 mm, L = 8 mm; 3D: quarter of an 8 x 8 x 8 mm block with symmetry
    # planes) hits a frictionless rigid wall at 200 m/s (wall-face nodes: v_axial = 0). The impact
    # stress rho c u ~ 3.4 GPa is far above the HEL (0.68 GPa): elastic-plastic flow with a free
    # lateral surface, where one-point elements hourglass if anything does. Run 1.3 us (the wave
    # reaches the free rear at ~1.26 us). Hourglass work < 1 % of the internal energy (brief, and the
    # usual acceptance, e.g. DYNA's "< 10 %" rule of thumb is far looser); energy balance within 1 %
    # (the wall does no work: its nodes do not move along the normal).
    # r-z: 8 x 16 elements (dx = 0.5 mm); 3D: 16 x 16 x 32 (dx = 0.25 mm). The hourglass work comes
    # from the free lateral edge at the wall, where the lateral velocity varies bilinearly (x z) over
    # the first element layer: the one-point element sees that physical field as an hourglass mode and
    # the viscous control damps it. Its share falls with the element size (3D: 2.1 % with 8 elements
    # across, 1.1 % with 12, 0.7 % with 16), so the 3D block is meshed finer than the r-z one.
    # The material is 6061-T6 without its Johnson-Cook failure: with it (D1 < 0) the free lateral edge
    # fails at the first plastic increment in tension and the failed elements (no shear stiffness) are
    # what hourglasses -- a property of failure, not of the element's hourglass control tested here.
    n = 8 if geometry == "rz" else 16
    dx = 4e-3 / n
    z, lat = np.arange(2 * n + 1) * dx, np.arange(n + 1) * dx
    mesh = block_mesh_rz(z, lat) if geometry == "rz" else block_mesh_3d(lat, lat, z)
    ax = 0 if geometry == "rz" else 2
    v0 = np.zeros((mesh.n_nodes, mesh.dim))
    v0[:, ax] = -200.0
    v0[mesh.node_sets["z_min"], ax] = 0.0            # the face in contact starts at rest on the wall
    table = no_failure_table()
    st = initialise_state(mesh, table, v0=v0)
    fixed = np.zeros_like(v0, dtype=bool)
    fixed[mesh.node_sets["z_min"], ax] = True
    if geometry == "3d":                              # symmetry planes x = 0, y = 0 of the quarter
        fixed[mesh.node_sets["x_min"], 0] = True
        fixed[mesh.node_sets["y_min"], 1] = True
    e0 = st.kinetic_energy()
    stepper = CentralDifference(mesh, st, table, fixed=fixed)
    hist = stepper.run(1.3e-6)
    e = stepper.energies_at_t
    assert e["internal"] > 0.1 * e0
    assert e["hourglass"] < 0.01 * e["internal"]
    assert abs(hist["total"][-1] - e0) < 0.01 * e0
    assert abs(e["boundary_work"]) < 1e-9 * e0
    assert st.eps_p.max() > 0.0                       # it did yield
