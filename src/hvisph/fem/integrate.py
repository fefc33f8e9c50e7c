"""Explicit central-difference (leapfrog) stepper for an FE-only body, with energy bookkeeping.

Belytschko, Liu & Moran (2000), box 6.1, with velocities at half steps:

    a^n       = (F_int^n + F_dash(v^{n-1/2})) / M                     (lumped mass)
    v^{n+1/2} = v^{n-1/2} + (dt^{n-1/2} + dt^{n+1/2})/2 a^n            (first step: v^0 + dt/2 a^0)
    v^{n+1/2} = prescribed value on constrained components
    x^{n+1}   = x^n + dt^{n+1/2} v^{n+1/2}
    element update over [t_n, t_{n+1}] from v^{n+1/2} (rates on the mid configuration,
    :func:`element_update`), then F_int^{n+1} assembled from the elements' nodal forces.

dt^{n+1/2} = cfl * min_e dt_e with the element time steps of the last update (the rest-state l_e/c_L
for the first step), cfl = 0.9 [R: the usual explicit safety factor, physics.md section 4].

Energies at t_n (J): kinetic 1/2 sum M v^{n-1/2} . v^{n+1/2} (the kinetic energy that the leapfrog
conserves exactly with the potential energy of a linear system; it differs from 1/2 M |v_bar|^2,
v_bar^n = (v^{n-1/2} + v^{n+1/2})/2, by -1/8 M |dt_kick a^n|^2), internal sum m_e e, hourglass (work
dissipated by the hourglass viscosity, sum of the elements' e_hourglass), dashpot (absorbed: sum over
kicks of dt_kick v_bar . C v), boundary work (work of the reactions at constrained components: the
impulse needed to hold the prescribed value, times v_bar). The work terms are exact for the kinetic
energy at half steps, 1/2 M (|v^{n+1/2}|^2 - |v^{n-1/2}|^2) = dt_kick F^n . v_bar^n, so
kinetic + internal + hourglass + dashpot - boundary is constant up to the O(dt^2) error of the element
energy update.

Natural constraints are always applied: v_r = 0 on the axis nodes (r = 0) in r-z, v_x = 0 on
``sym_x`` and v_y = 0 on ``sym_y`` in 3D (when the mesh has those node sets).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import hvisph.threads as threads
from hvisph.fem import elements_hex, elements_rz
from hvisph.fem.element_loops import UpdateTerms, element_fields, element_loops
from hvisph.fem.mesh_state import FEMesh, FEState, gather_nodal
from hvisph.fem.nonreflecting import Dashpots, add_dashpot_forces
from hvisph.materials.eos import update_pressure_soundspeed
from hvisph.materials.layout import RHO0, T_REF


class FEError(RuntimeError):
    """The FE state became unusable (inverted element, non-finite value)."""


@dataclass(frozen=True)
class FENumerics:
    """Numerical parameters of the FE scheme.

    hourglass_kappa: viscous hourglass coefficient (0.05-0.15; 0.1 the DYNA/Autodyn default [R]).
    viscosity_quadratic, viscosity_linear: C_Q, C_L of the bulk viscosity (Autodyn defaults 1.0 and
    0.2 [R]; LS-DYNA uses 1.5 and 0.06). cfl: safety factor on the element time step.
    subcycle_levels: the highest level of element subcycling in a far field joined to SPH (an element
    of level k steps 2^k times the SPH step, :mod:`hvisph.fem.subcycling`); 0: every element every step.
    """

    hourglass_kappa: float = 0.1
    viscosity_quadratic: float = 1.0
    viscosity_linear: float = 0.2
    cfl: float = 0.9
    subcycle_levels: int = 0

    def __post_init__(self) -> None:
        for name in ("hourglass_kappa", "viscosity_quadratic", "viscosity_linear"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"FENumerics.{name} must be finite and >= 0, got {value!r}")
        if not (0.0 < self.cfl <= 1.0):
            raise ValueError(f"FENumerics.cfl must be in (0, 1], got {self.cfl!r}")
        if not (isinstance(self.subcycle_levels, int) and 0 <= self.subcycle_levels <= 16):
            raise ValueError(f"FENumerics.subcycle_levels must be an integer in [0, 16], "
                             f"got {self.subcycle_levels!r}")


#: the element loops of each mesh geometry (:mod:`hvisph.fem.element_loops`)
_KERNELS = {"rz": element_loops(elements_rz), "3d": element_loops(elements_hex)}


def initialise_state(mesh: FEMesh, table: np.ndarray, v0: np.ndarray | None = None,
                     numerics: FENumerics = FENumerics()) -> FEState:
    """State at rest in the reference state (rho = rho0, e = 0, S = 0) with node velocity ``v0``.

    Element masses m_e = rho0 V0, node masses sum m_e / (nodes per element); p, c from the EOS; the
    initial forces (hourglass only, from v0) and the rest-state element time steps are filled.
    """
    loops = _KERNELS[mesh.geometry]
    st = FEState.allocate(mesh)
    loops.volumes(st.x, mesh.elements, st.vol)
    if np.any(st.vol <= 0.0):
        bad = int(np.argmin(st.vol))
        raise FEError(f"element {bad} has non-positive volume {st.vol[bad]!r}: check its node order")
    mat = mesh.elem_mat
    if mat.min() < 0 or mat.max() >= table.shape[0]:
        raise ValueError(f"FEMesh.elem_mat must index the {table.shape[0]} material rows, "
                         f"got range [{mat.min()}, {mat.max()}]")
    st.rho[:] = table[mat, RHO0]
    st.mass_e[:] = st.rho * st.vol
    nen = mesh.nodes_per_element
    share = np.repeat((st.mass_e / nen)[:, None, None], nen, axis=1)
    mass = np.zeros((mesh.n_nodes, 1))
    gather_nodal(np.ascontiguousarray(share), mesh.node_ptr, mesh.node_elem, mesh.node_local, mass)
    st.mass[:] = mass[:, 0]
    update_pressure_soundspeed(st.rho, st.e, mat, table, st.p, st.cs)
    st.T[:] = table[mat, T_REF]                                # e = 0: the reference temperature
    if v0 is not None:
        st.v[:] = v0
    loops.time_steps(st.x, mesh.elements, mat, table, st.rho, st.cs, st.dt_e)
    assemble_forces(mesh, st, table, numerics)
    return st


def assemble_forces(mesh: FEMesh, state: FEState, table: np.ndarray, numerics: FENumerics) -> None:
    """Element nodal forces of the current stress and velocity, gathered into ``state.force``."""
    forces = _KERNELS[mesh.geometry].forces
    forces(state.x, state.v, mesh.elements, mesh.elem_mat, table, state.rho, state.p, state.q, state.cs,
           state.S, numerics.hourglass_kappa, state.fe)
    gather_nodal(state.fe, mesh.node_ptr, mesh.node_elem, mesh.node_local, state.force)


def element_update(mesh: FEMesh, state: FEState, table: np.ndarray, x_old: np.ndarray, dt: float,
                   numerics: FENumerics) -> None:
    """Advance every element from ``x_old`` to ``state.x`` over ``dt`` with the half-step velocity
    ``state.v``, then gather the new nodal forces into ``state.force`` (raises FEError on inversion)."""
    update_elements(mesh, state, table, x_old, state.x, state.v, dt, numerics, mesh.all_elements)
    gather_nodal(state.fe, mesh.node_ptr, mesh.node_elem, mesh.node_local, state.force)


def update_elements(mesh: FEMesh, state: FEState, table: np.ndarray, x_old: np.ndarray, x_new: np.ndarray,
                    v: np.ndarray, dt: float, numerics: FENumerics, which: np.ndarray) -> None:
    """Advance the elements ``which`` from the node positions ``x_old`` to ``x_new`` over ``dt`` with the
    node velocity ``v`` over that interval, and their nodal forces ``state.fe`` (no gather; raises FEError
    on inversion)."""
    update = _KERNELS[mesh.geometry].update
    st = state
    threads.call(update, which.shape[0], threads.ELEMENT_SERIAL_BELOW,
                 x_old, x_new, v, mesh.elements, which, mesh.elem_mat, table, element_fields(st), dt,
                 UpdateTerms(numerics.hourglass_kappa, numerics.viscosity_quadratic, numerics.viscosity_linear))
    vol, e = st.vol[which], st.e[which]
    if not np.all(vol > 0.0) or not np.all(np.isfinite(e)):
        bad = int(which[np.argmin(np.where(np.isfinite(vol), vol, -np.inf))])
        raise FEError(f"element {bad} inverted or non-finite (volume {st.vol[bad]!r})")


def natural_constraints(mesh: FEMesh) -> np.ndarray:
    """(nn, dim) bool mask of the always-constrained components (axis v_r, symmetry planes)."""
    mask = np.zeros((mesh.n_nodes, mesh.dim), dtype=bool)
    if mesh.geometry == "rz":
        mask[mesh.X[:, 1] == 0.0, 1] = True
    else:
        for name, comp in (("sym_x", 0), ("sym_y", 1)):
            if name in mesh.node_sets:
                mask[mesh.node_sets[name], comp] = True
    return mask


class CentralDifference:
    """Leapfrog stepper of one FE body (module doc).

    ``fixed`` (nn, dim) bool and ``v_fixed`` (nn, dim) are the prescribed-velocity components and
    values (public: a caller may change ``v_fixed`` between steps to drive a boundary); the natural
    constraints are added to ``fixed`` with value 0. ``dashpots`` adds the far-field boundary.
    After construction ``state.v`` holds v^0; after every :meth:`step` it holds v^{n+1/2}.
    """

    def __init__(self, mesh: FEMesh, state: FEState, table: np.ndarray,
                 numerics: FENumerics = FENumerics(), fixed: np.ndarray | None = None,
                 v_fixed: np.ndarray | None = None, dashpots: Dashpots | None = None,
                 dt_max: float = math.inf) -> None:
        self.mesh, self.state, self.table, self.numerics = mesh, state, table, numerics
        natural = natural_constraints(mesh)
        self.fixed = natural if fixed is None else (np.asarray(fixed, dtype=bool) | natural)
        self.v_fixed = np.zeros_like(state.v) if v_fixed is None else np.array(v_fixed, dtype=np.float64)
        self.v_fixed[natural] = 0.0
        self.dashpots = dashpots
        self.dt_max = dt_max
        self.t = 0.0
        self.n_steps = 0
        self._dt_prev = 0.0
        self.e_dashpot = 0.0
        self.w_boundary = 0.0
        self.energies_at_t: dict[str, float] = {}

    def next_dt(self) -> float:
        """dt^{n+1/2} = min(cfl min_e dt_e, dt_max)."""
        return min(self.numerics.cfl * float(self.state.dt_e.min()), self.dt_max)

    def step(self) -> float:
        """One central-difference step; returns the dt taken. ``energies_at_t`` then holds the energies at
        the start time of the step (module doc)."""
        st = self.state
        dt = self.next_dt()
        dt_kick = 0.5 * dt if self.n_steps == 0 else 0.5 * (self._dt_prev + dt)
        v_old = st.v.copy()
        total = st.force.copy()
        f_dash = np.zeros_like(total)
        if self.dashpots is not None:
            add_dashpot_forces(self.dashpots, v_old, f_dash)
            total += f_dash
        v_new = v_old + dt_kick * total / st.mass[:, None]
        fx = self.fixed
        reaction = np.zeros_like(total)
        v_new[fx] = self.v_fixed[fx]
        reaction[fx] = (st.mass[:, None] * (v_new - v_old) - dt_kick * total)[fx]
        v_bar = 0.5 * (v_old + v_new)
        self.e_dashpot -= dt_kick * float(np.sum(f_dash * v_bar))
        self.w_boundary += float(np.sum(reaction * v_bar))
        self.energies_at_t = self._energies(v_old, v_new)
        x_old = st.x.copy()
        st.v[:] = v_new
        st.x += dt * v_new
        element_update(self.mesh, st, self.table, x_old, dt, self.numerics)
        self.t += dt
        self._dt_prev = dt
        self.n_steps += 1
        return dt

    def _energies(self, v_old: np.ndarray, v_new: np.ndarray) -> dict[str, float]:
        st = self.state
        kin = float(0.5 * np.sum(st.mass[:, None] * v_old * v_new))
        inner = st.internal_energy()
        hg = float(st.e_hourglass.sum())
        return {"t": self.t, "kinetic": kin, "internal": inner, "hourglass": hg,
                "dashpot": self.e_dashpot, "boundary_work": self.w_boundary,
                "total": kin + inner + hg + self.e_dashpot - self.w_boundary}

    def run(self, t_end: float, max_steps: int = 10_000_000) -> dict[str, np.ndarray]:
        """Step until t >= t_end; return the energy history (arrays keyed as ``energies_at_t``)."""
        rows = []
        while self.t < t_end:
            if self.n_steps >= max_steps:
                raise FEError(f"max_steps = {max_steps} reached at t = {self.t!r} s "
                              f"before t_end = {t_end!r} s")
            self.step()
            rows.append(self.energies_at_t)
        keys = ("t", "kinetic", "internal", "hourglass", "dashpot", "boundary_work", "total")
        return {k: np.array([r[k] for r in rows]) for k in keys}
