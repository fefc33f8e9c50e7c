"""SPH-FE join: an elastic pulse crosses the joint without reflecting; momentum is exact across it."""

import numpy as np
import pytest

from hvisph.coupling import FarField
from hvisph.fem.integrate import FENumerics
from hvisph.fem.mesh import far_field_mesh_rz
from hvisph.geometry.fill import fill_body
from hvisph.geometry.shapes import Plate
from hvisph.materials.library import pack_table
from hvisph.sph.solver import SPHNumerics, SPHSolver

TABLE = pack_table(["al6061-t6"])
DX = 0.5e-3
C_L = 6347.0          # longitudinal wave speed of 6061-T6 (docs/physics.md section 7.2)


def column(length: int, joined: bool, z_p: float = 0.0, width: float = 4.0, radius: int = 40,
           fe_radius: int = 40, subcycle_levels: int = 0):
    """SPH column ``length`` x ``radius`` dx (z from 0 down, r from the axis), joined when ``joined`` to an
    FE region of radius ``fe_radius`` dx down to 2 ``length`` dx (uniform mesh, dashpots on its outer
    faces; its elements subcycled up to ``subcycle_levels``, hvisph.fem.subcycling), with a Gaussian
    velocity pulse of ``width`` dx at z_p (1 m/s: 17 MPa, elastic)."""
    core = fill_body(Plate(thickness=length * DX, half_width=radius * DX), "rz", DX, rho=2703.0, h_factor=1.3,
                     body=1, front=0.0, front_side=-1).particles
    core.T[:] = 293.0
    core.v[:, 0] = 1.0 * np.exp(-(((core.x[:, 0] - z_p) / (width * DX)) ** 2))
    far = ()
    if joined:
        mesh = far_field_mesh_rz(DX, radius * DX, length * DX, fe_radius * DX, 0.0, 2 * length * DX, growth=1.0)
        far = (FarField(mesh, TABLE, body=1, h=1.3 * DX, nonreflecting=True,
                        numerics=FENumerics(subcycle_levels=subcycle_levels)),)
    return SPHSolver(core, "rz", TABLE, SPHNumerics(), packages=far)


def sensor_record(solver, z_s, t_end):
    sel = (np.abs(solver.state.x0[:, 0] - z_s) < 0.5 * DX) & (solver.state.x0[:, 1] < 5 * DX)
    times, v = [], []
    while solver.time < t_end:
        solver.step()
        times.append(solver.time)
        v.append(solver.state.v[sel, 0].mean())
    return np.array(times), np.array(v)


def reflection(end: str, width: float = 4.0, z_s_dx: float = 40.5, subcycle_levels: int = 0):
    """Incident amplitude and the largest reflected one at a sensor in front of the end of a 60 dx SPH column.

    The end (z_j = 60 dx) is an SPH-FE joint or a free surface (``end``). The reflection is read as the
    difference from the twin all-SPH column twice as long, sampled at the same sensor: what the two
    histories do not share is what the end sent back. Pulse at z_p = 30 dx, sensor at z_s = 40.5 dx: the
    +z half passes at t1 = 10.5 dx/c, the end's reflection returns at t2 = (2 z_j - z_p - z_s)/c =
    49.5 dx/c; window +-12 dx/c. Outside it: the reflection of the -z half from the front face
    ((z_p + z_s)/c = 70.5 dx/c) and the lateral release from the end's corner (> 90 dx/c). ``width`` (dx)
    and ``z_s_dx`` vary the pulse and the sensor for the study in ``__main__``."""
    z_p, z_s, z_j = 30 * DX, z_s_dx * DX, 60 * DX
    t1, t2, w = (z_s - z_p) / C_L, (2 * z_j - z_p - z_s) / C_L, 12 * DX / C_L
    t, v = sensor_record(column(60, end == "joint", z_p, width, subcycle_levels=subcycle_levels), z_s, t2 + w)
    t0, v0 = sensor_record(column(120, False, z_p, width), z_s, t2 + w)
    diff = v - np.interp(t, t0, v0)
    return np.abs(v[np.abs(t - t1) < w]).max(), np.abs(diff[np.abs(t - t2) < w]).max()


def test_free_end_reflects_the_pulse():
    """Control: a free end sends the pulse back (same-sign velocity, most of its amplitude): the
    difference measure sees a reflection when there is one."""
    inc, ref = reflection("free")
    assert ref > 0.6 * inc


#: bound on the joint's reflected amplitude over the incident one. Measured (``python tests/test_coupling.py``,
#: docs/validation.md "SPH-FE joint"): 0.75% for this pulse (4 dx), 0.62% at 8 dx, 0.82% at 2 dx (the
#: narrowest pulse the lattice carries), +-0.03% over sensor positions +-1 dx. The bound is the largest of
#: these rounded up to 1%: a change to the joint that reflects more than any pulse did fails, a fix can only
#: pass it more easily (the reflection is a known error, not a value to pin).
JOINT_REFLECTION_BOUND = 0.01


def test_pulse_crosses_the_joint_with_under_1_percent_reflection():
    """The joint reflects under JOINT_REFLECTION_BOUND of the incident amplitude, against 80% for a free end."""
    inc, ref = reflection("joint")
    assert ref < JOINT_REFLECTION_BOUND * inc


def test_subcycled_far_field_keeps_the_joint_transparent():
    """With element subcycling (docs/physics.md section 4.3) the same pulse crosses the joint under the same
    bound (measured 0.79% with the elements beyond the boundary particles at levels 1-2, 0.75% without): the
    boundary particles' elements stay at level 0, and the slow elements carry the wave on."""
    solver = column(60, True, subcycle_levels=4)
    solver.initialise()
    for _ in range(3):
        solver.step()
    assert solver.packages[0].levels.top >= 1
    inc, ref = reflection("joint", subcycle_levels=4)
    assert ref < JOINT_REFLECTION_BOUND * inc


def test_axial_momentum_is_exact_across_the_joint():
    """Before any wave reaches the dashpots, SPH + FE axial momentum is constant to round-off."""
    solver = column(40, True, 25 * DX, width=2.0, fe_radius=60)
    solver.initialise()
    p0 = solver.budget.momentum[0]
    for _ in range(40):
        solver.step()
    assert solver.budget.momentum[0] == pytest.approx(p0, rel=1e-9)
    # energy: the FE stepper alone keeps its budget to 5e-3 with bulk viscosity on (the element energy
    # update is first order where q switches on, tests/test_fem_energy.py); the joined run can do no better
    assert solver.energy_error < 5e-3


def test_the_pair_loop_leaves_out_the_boundary_particles_pairs_among_themselves():
    """The solver gives the far field's sources one group, and the pair loop skips the pairs within it:
    the rates on the boundary particles are then the full pair sums less those of a pass over the
    boundary particles alone (what the elements carry), to round-off, and the particles' are unchanged
    to the bit."""
    solver = column(40, True, 25 * DX, width=2.0, fe_radius=60)
    solver.initialise()
    for _ in range(5):
        solver.step()
    s, far = solver.state, solver.packages[0]
    boundary = far.pair_sources()
    particles = solver.sources(s.x, s.v, s.m, s.rho, s.p, s.e, s.S, s.h, s.cs, s.body, np.ones(s.n))
    both = {k: np.concatenate([particles[k], boundary[k]]) for k in particles}
    n, nb = s.n, boundary["m"].size
    pair_pass = solver._pairs

    def rates(src, n_eval):
        out = pair_pass(src, n_eval)
        return out["acc"].copy(), out["dedt"].copy()

    acc_all, dedt_all = rates(both, n + nb)
    acc_own, dedt_own = rates(boundary, nb)
    acc, dedt = rates(dict(both, group=np.concatenate([np.zeros(n), np.ones(nb)])), n + nb)
    assert np.array_equal(acc[:n], acc_all[:n]) and np.array_equal(dedt[:n], dedt_all[:n])
    assert np.abs(acc_own).max() > 0.1 * np.abs(acc_all[n:]).max()      # the own pairs are not negligible
    np.testing.assert_allclose(acc[n:], acc_all[n:] - acc_own, rtol=0, atol=1e-12 * np.abs(acc_all).max())
    np.testing.assert_allclose(dedt[n:], dedt_all[n:] - dedt_own, rtol=0, atol=1e-12 * np.abs(dedt_all).max())


if __name__ == "__main__":
    # the study behind JOINT_REFLECTION_BOUND: pulse widths 2-8 dx, sensor moved by +-1 dx
    for end, width, z_s_dx in (("free", 4.0, 40.5), ("joint", 4.0, 40.5), ("joint", 8.0, 40.5),
                               ("joint", 2.0, 40.5), ("joint", 4.0, 39.5), ("joint", 4.0, 41.5)):
        inc, ref = reflection(end, width, z_s_dx)
        print(f"{end:5s} pulse {width:g} dx, sensor {z_s_dx:g} dx: reflected / incident {ref / inc:.4f}")
