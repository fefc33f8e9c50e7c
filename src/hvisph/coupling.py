"""SPH-FE join: a Lagrangian finite-element far field attached to the SPH core of a body.

The FE mesh fills the body minus the SPH core (:func:`hvisph.fem.mesh.far_field_mesh_rz` / ``_3d`` with
``interface="faces"``: the interface nodes lie on the core's lattice faces, dx/2 outside the outermost
particle centres, so particles and elements never occupy the same volume).

Join (docs/physics.md section 4, "Join"): every FE element whose
centre lies within the largest SPH support of the core is also an SPH *boundary particle*, placed at the
element's centre (the mean of its nodes) and moving with the mean of its node velocities, with the
element's mass (the ring mass in r-z) and its own density, pressure, deviator and sound speed. Next to
the core the elements are dx wide on the core's lattice faces, so their centres continue the particle
lattice exactly: the SPH sums of a particle at the joint see the same neighbourhood as in the bulk.
Boundary particles are sources of the SPH sums and also get the pair forces of their SPH neighbours, by
the same symmetric pair formula; an element's force is shared equally by its nodes, and each share goes
to the interface node nearest to that node: the pair reactions are the traction the SPH side exerts
across the joint, and the FE model takes a traction on its boundary nodes (how much of an elastic pulse
the joint reflects, and what the alternatives reflected: docs/validation.md, "SPH-FE joint"). Momentum
is exact across the joint. Pairs of two boundary particles are left out
(the elements already carry that stress): the solver skips them in its pair loop (the far field's
sources are one group, :mod:`hvisph.sph.pairs`).

Energy: each pair splits its work into the halves that go to the internal energy of either partner;
the boundary particles' half (their de/dt times their mass, boundary-boundary pairs excluded) plus the
difference between the work the reactions would do at the boundary particles' velocities and the work
they do at the interface nodes' is booked as ``joint_energy`` (heat at the joint), so the run's budget
closes; it is zero on average when an elastic pulse has passed.

Time integration: the far field is a physics package of the solver (:mod:`hvisph.sph.package`): its nodes
follow the same kick-drift-kick step as the particles (the leapfrog of :mod:`hvisph.fem.integrate` with
full-step velocities), with the nodal force F = F_FE (internal, hourglass, bulk viscosity) + F_SPH (from
the pair sums), the dashpots taken implicitly in each kick, and the natural constraints (v_r = 0 on the
axis, symmetry planes) applied to every kick. The SPH sums at the predicted stage see the boundary
particles at the predicted node velocities v + dt/2 a, as the particles see each other at theirs.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from hvisph.fem.constitutive import is_eroded
from hvisph.fem.integrate import (
    FENumerics, element_update, initialise_state, natural_constraints,
)
from hvisph.fem.mesh_state import FEMesh, FEState
from hvisph.fem.nonreflecting import Dashpots, build_dashpots, implicit_dashpot_kick
from hvisph.fem.subcycling import ElementLevels
from hvisph.materials.layout import RHO0
from hvisph.sph.package import EnergyShare, Package

#: the far field's scalars in a checkpoint, in this order
_SCALARS = ("absorbed_energy", "joint_energy", "joint_power")


@njit(cache=True)
def _scatter_reactions(force, live, nodes, targets, v, sph_force):
    """The reactions of :meth:`FarField.take_sph_force`: ``sph_force`` (nn, dim) set to the shares
    force[b] / nen of the live boundary particles b = live[k] on the interface nodes targets[b, a]
    nearest to their nodes nodes[b, a]; returns the work rate of the shares at the boundary particles'
    nodes less that at the interface nodes, sum_(k, a) (force[k] / nen) . (v[nodes[b, a]] - v[targets[b, a]])
    (the first sum is the forces' work at the particles' velocity, the mean of their nodes')."""
    nen = nodes.shape[1]
    dim = sph_force.shape[1]
    sph_force[:] = 0.0
    power = 0.0
    for k in range(live.shape[0]):
        b = live[k]
        for a in range(nen):
            node = nodes[b, a]
            target = targets[b, a]
            for d in range(dim):
                share = force[k, d] / nen
                sph_force[target, d] += share
                power += share * (v[node, d] - v[target, d])
    return power


@dataclass
class FarField(Package):
    """An FE far field joined to the SPH particles of body ``body`` (see module docstring)."""

    kind = "fe"

    mesh: FEMesh
    table: np.ndarray
    body: int
    h: float                                   # smoothing length given to the boundary particles
    numerics: FENumerics = field(default_factory=FENumerics)
    nonreflecting: bool = True
    state: FEState = field(init=False)
    dashpots: Dashpots | None = field(init=False)
    boundary: np.ndarray = field(init=False)   # FE element indices whose centres act as SPH boundary particles
    fixed: np.ndarray = field(init=False)      # (nn, dim) constrained velocity components
    sph_force: np.ndarray = field(init=False)  # (nn, dim) pair forces of the last SPH evaluation
    absorbed_energy: float = 0.0               # work taken out by the dashpots (J)
    joint_power: float = 0.0                   # the boundary particles' share of the pair work (W)
    joint_energy: float = 0.0                  # its time integral (J), booked as heat at the joint

    def __post_init__(self) -> None:
        self.state = initialise_state(self.mesh, self.table, numerics=self.numerics)
        self.dashpots = build_dashpots(self.mesh, self.table) if self.nonreflecting else None
        self.fixed = natural_constraints(self.mesh)
        self.sph_force = np.zeros_like(self.state.force)
        self.boundary = np.zeros(0, dtype=np.int64)
        self.acc = np.zeros_like(self.state.v)     # nodal acceleration of the last evaluation
        self.v_sums = self.state.v                 # node velocities the SPH sums see (module docstring)
        levels = self.numerics.subcycle_levels
        self.levels = (ElementLevels(self.mesh, self.state, self.table, self.numerics, levels) if levels
                       else None)
        self._impulse = None                       # subcycled levels' impulse for the coming kick
        self._force_next = None                    # level 0's force after the kick, where levels changed

    # ------------------------------------------------------------------ the package calls of the solver
    def start(self, solver) -> None:
        """Boundary particles: the elements within the particles' largest support of the core."""
        st = solver.state
        self.select_boundary(st.x[st.body == self.body], solver.support)

    def pair_sources(self) -> dict[str, np.ndarray]:
        """The boundary particles that are not eroded (:func:`hvisph.fem.constitutive.is_eroded`; an eroded
        element takes no part in the join) as sources of the SPH sums, moving with the mean of their node
        velocities ``v_sums``."""
        st = self.state
        b = self.boundary
        self._live = np.flatnonzero(~is_eroded(st.damage[b], st.rho[b], self.table[self._boundary_mat, RHO0]))
        b, nodes = b[self._live], self._boundary_nodes[self._live]
        self._v_nodes = self.v_sums
        self._sources = {"x": st.x[nodes].mean(axis=1), "v": self._v_nodes[nodes].mean(axis=1), "m": st.mass_e[b],
                         "rho": st.rho[b], "p": st.p[b], "e": st.e[b], "S": st.S[b], "h": np.full(b.size, self.h),
                         "cs": st.cs[b], "body": np.full(b.size, self.body, np.int32), "balsara": np.ones(b.size)}
        return self._sources

    def take_pair_rates(self, acc: np.ndarray, dedt: np.ndarray) -> None:
        """The pair forces on the boundary particles (their pairs among themselves left out: the elements
        carry those) to the interface nodes (:meth:`take_sph_force`)."""
        f = self._sources
        self.take_sph_force((f["m"][:, None] * acc)[:, :self.mesh.dim], float(np.sum(f["m"] * dedt)))

    def select_boundary(self, core_x: np.ndarray, support: float) -> None:
        """Elements whose centre lies within ``support`` of any SPH particle of the core (``core_x``
        (n, dim))."""
        from scipy.spatial import cKDTree

        centres = self.state.x[self.mesh.elements].mean(axis=1)
        d, _ = cKDTree(core_x).query(centres, distance_upper_bound=support)
        self.use_boundary(np.flatnonzero(np.isfinite(d)))

    def use_boundary(self, elements: np.ndarray) -> None:
        """Make the listed elements the boundary particles (also on restart from a checkpoint); their
        reactions go to the interface node nearest to each of their nodes (module docstring)."""
        from scipy.spatial import cKDTree

        self.boundary = np.asarray(elements, dtype=np.int64)
        self._boundary_nodes = self.mesh.elements[self.boundary]
        self._boundary_mat = self.mesh.elem_mat[self.boundary].astype(np.int32)
        interface = self.mesh.node_sets["interface"]
        _, nearest = cKDTree(self.mesh.X[interface]).query(self.mesh.X[self._boundary_nodes.ravel()])
        self._reaction_nodes = interface[nearest].reshape(self._boundary_nodes.shape)

    def take_sph_force(self, force: np.ndarray, heating: float) -> None:
        """Nodal SPH forces from the pair forces ``force`` (n_boundary, dim) on the boundary particles of
        the last :meth:`pair_sources` call, and the joint's power: ``heating`` (their share of the
        pair work, sum m de/dt) plus the work the forces would do at the particles' velocities minus the
        work they do at the interface nodes' (module docstring)."""
        self.joint_power = heating + _scatter_reactions(np.ascontiguousarray(force), self._live,
                                                        self._boundary_nodes, self._reaction_nodes,
                                                        self._v_nodes, self.sph_force)

    def evaluate(self) -> None:
        """Nodal acceleration of the element and SPH forces (the dashpots act in :meth:`kick`)."""
        acc = (self.state.force + self.sph_force) / self.state.mass[:, None]
        acc[self.fixed] = 0.0
        self.acc = acc

    def kick(self, half_dt: float) -> None:
        """v += half_dt acc, with the dashpot force -C v taken at the new velocity (implicit):
        (M + half_dt C) v_new = M (v + half_dt acc) per dashpot node. An explicit dashpot is stable only
        for dt C / M < 2, which fails at mesh corners where three dashpot faces meet on elements of the
        time-step size (dt C/M ~ 3.6 measured); the implicit one is unconditionally stable. The SPH sums
        then see the new velocities. With subcycling (:mod:`hvisph.fem.subcycling`) the first kick of a
        run assigns the levels, and a kick after a drift that ended some level's block adds its
        impulses."""
        st = self.state
        if self.levels is not None and not self.levels.assigned:
            self._impulse = self.levels.begin(2.0 * half_dt, self.boundary)
            self.evaluate()
        st.v += half_dt * self.acc
        if self._impulse is not None:
            st.v += self._impulse / st.mass[:, None]
            self._impulse = None
        if self.dashpots is not None:
            self.absorbed_energy += implicit_dashpot_kick(self.dashpots, st.mass, st.v, half_dt)
        st.v[self.fixed] = 0.0
        self.joint_energy += half_dt * self.joint_power
        self.v_sums = st.v
        if self._force_next is not None:
            st.force[:] = self._force_next
            self._force_next = None
            self.evaluate()

    def drift(self, dt: float) -> None:
        """x += dt v, then the elements from the old to the new configuration (new internal forces; with
        subcycling, level 0's and those of the levels whose block ends); the SPH sums of the stage that
        follows see the predicted velocities v + dt/2 a."""
        st = self.state
        x_old = st.x.copy()
        st.x += dt * st.v
        if self.levels is None:
            element_update(self.mesh, st, self.table, x_old, dt, self.numerics)
        else:
            self._impulse, self._force_next = self.levels.advance(x_old, dt, ~self.fixed)
        self.v_sums = st.v + 0.5 * dt * self.acc

    def time_step(self) -> float:
        if self.levels is not None:
            return self.levels.time_step()
        return self.numerics.cfl * float(self.state.dt_e.min())

    def align_step(self, dt: float) -> float:
        """With subcycling, steps land on the slow levels' block boundaries
        (:meth:`hvisph.fem.subcycling.ElementLevels.align_step`)."""
        return dt if self.levels is None else self.levels.align_step(dt)

    def total_energy(self) -> float:
        """Kinetic + internal + hourglass energy of the FE body plus the heat booked at the joint (J); with
        subcycling, the kinetic energy of the synchronised velocities and the work the slow elements have
        not yet booked (:class:`hvisph.fem.subcycling.ElementLevels`)."""
        return sum(self.energy()[:2])

    def energy(self) -> EnergyShare:
        """The FE body's kinetic energy, the rest of :meth:`total_energy` as internal, and the work the
        dashpots absorbed as outside."""
        st = self.state
        v, pending = st.v, 0.0
        if self.levels is not None:
            v = self.levels.synchronised_velocity(v, st.mass, ~self.fixed)
            pending = self.levels.pending_work()
        kinetic = 0.5 * float(np.sum(st.mass[:, None] * v * v))
        internal = st.internal_energy() + float(st.e_hourglass.sum()) + self.joint_energy + pending
        return EnergyShare(kinetic, internal, self.absorbed_energy)

    def momentum(self) -> np.ndarray:
        return (self.state.mass[:, None] * self.state.v).sum(axis=0)

    def dump(self) -> dict[str, np.ndarray]:
        arrays = dict(self.state.arrays())
        arrays.update(acc=self.acc, sph_force=self.sph_force, boundary=self.boundary,
                      scalars=np.array([getattr(self, name) for name in _SCALARS]))
        if self.levels is not None:
            arrays.update({"levels_" + name: a for name, a in self.levels.dump().items()})
        return arrays

    def restore(self, arrays: dict[str, np.ndarray]) -> None:
        for name, a in self.state.arrays().items():
            a[...] = arrays[name]
        self.acc = arrays["acc"].copy()
        for name, value in zip(_SCALARS, arrays["scalars"]):
            setattr(self, name, float(value))
        self.sph_force[...] = arrays["sph_force"]
        self.use_boundary(arrays["boundary"])
        self.v_sums = self.state.v
        if self.levels is not None and "levels_level" in arrays:
            # a checkpoint written without subcycling leaves the levels to the next kick
            self.levels.restore({name[len("levels_"):]: a for name, a in arrays.items()
                                 if name.startswith("levels_")})
