"""Element subcycling of the FE far field: each element stepped over a power-of-two multiple of a base step.

The far field's elements grow away from the SPH core, and their stable steps l_e / c_L with them, yet the
join steps every node with the SPH particles' step dt. Here the elements are sorted into levels and a
level-k element (k >= 1) is advanced once every block of length T_k = 2^k tau, tau the base step fixed
when the levels are assigned (multiple time stepping in the impulse form of r-RESPA; Tuckerman, Berne &
Martyna 1992, J. Chem. Phys. 97, 1990; for element groups in explicit FE, Belytschko, Yen & Mullen 1979,
Comput. Methods Appl. Mech. Eng. 17/18, 259):

    level k_e = floor(log2(cfl dt_e / (H tau))), clipped to [0, max_level], tau the step the SPH
    particles last asked for;
    the elements that act as SPH boundary particles are level 0 (the particles read their stress every
    step); H = 1.25, the margin for the elements' steps to shrink before the levels are assigned again;
    level 0: updated every step from the half-step velocity, its nodal force applied in both half
    kicks (the leapfrog of :mod:`hvisph.fem.integrate`, unchanged), its elements' steps the far field's
    vote for dt;
    level k >= 1: at each of its block boundaries t_b = t_0 + m T_k the element is advanced from the
    nodes' positions x_b' at its last boundary over the block with the mean velocity (x_b - x_b') / T_k,
    and its nodal force F_b acts as the impulses of the r-RESPA outer step: T_k/2 F_b closing the block
    that ends at t_b and T_k/2 F_b opening the next one, both at t_b.

The blocks are fixed in time, not in steps, so every impulse is r-RESPA's whatever the SPH step does.
A step that passes a block boundary t_b (the SPH step is not shortened for it) ends a time l = t - t_b
after it: the blocks that end are advanced to the nodes' positions at t_b, x - l v (the drift is linear
within a step), their impulse J is applied, and the nodes are moved on by l J / M, where the kick at t_b
would have put them; level 0 is then advanced over the step with the nodes' mean velocity, so it sees the
whole motion. Only the assignment points, where all levels meet (every 2^L tau, L = max_level), are
landed on exactly (:meth:`ElementLevels.align_step`: the last step or two before one end on
it), and the levels are assigned again there; an element that changes level closes its old block with its
old level's impulse and opens the next with its new level's.

Books: momentum is exact (an element's nodal forces are self-equilibrated, and every impulse is a whole
element's force); energy is the leapfrog's, second order in each element's own step: the element's
internal energy is advanced over its block, the nodes' kinetic energy by the impulses. Between two of its
boundaries a slow element's energy lags its nodes' motion: :meth:`ElementLevels.pending_work` is that lag
to first order (-F_k . (x - x_b)), and the opening impulse is ahead of the nodes' time by (T_k/2 - s) F_k a
time s after the boundary (:meth:`ElementLevels.synchronised_velocity`); the far field books both, so that
the run's energy balance closes at every step and not only where the levels meet (docs/physics.md
section 4.3).
"""

from __future__ import annotations

import math

import numpy as np

import hvisph.threads as threads
from hvisph.fem.integrate import FENumerics, update_elements
from hvisph.fem.mesh_state import FEMesh, FEState, gather_nodal_level

#: H, the margin of the level assignment (module doc)
HEADROOM = 1.25
#: a step that ends within this fraction of a block of its boundary has reached it (round-off of the sums)
_LANDED = 1e-9


class ElementLevels:
    """Levels, block clocks and per-level forces of an FE far field (module doc); levels 0..``max_level``."""

    def __init__(self, mesh: FEMesh, state: FEState, table: np.ndarray, numerics: FENumerics,
                 max_level: int) -> None:
        if max_level < 1:
            raise ValueError(f"ElementLevels.max_level must be >= 1, got {max_level!r}")
        self.mesh, self.state, self.table, self.numerics = mesh, state, table, numerics
        self.max_level = max_level
        shape = (max_level + 1,) + state.x.shape
        self.level = np.zeros(mesh.n_elements, dtype=np.int64)
        self.x_mark = np.zeros(shape)           # node positions at each level's last boundary
        self.force = np.zeros(shape)            # each level's nodal force at its last boundary
        self.since = np.zeros(max_level + 1)    # time since each level's last boundary (s)
        self.tau = 0.0                          # the base step of the blocks, T_k = 2^k tau (s)
        self.ticks = 0                          # boundaries of the shortest slow level since the assignment
        self.clock = 0.0                        # time since the assignment (s)
        self.asked = 0.0                        # the step last asked for, before alignment (s)
        self.assigned = False
        self.pinned = np.zeros(0, dtype=np.int64)
        self._members()

    # ------------------------------------------------------------------ the far field's calls
    def begin(self, dt: float, pinned: np.ndarray) -> np.ndarray:
        """Assign the levels at the start of a run (every element's force current in ``state.fe``), with
        ``pinned`` elements at level 0 and the first step ``dt`` as the base step; ``state.force`` becomes
        level 0's force. Returns the opening impulses (nn, dim) of the slow levels, for the first kick."""
        self.pinned = np.asarray(pinned, dtype=np.int64)
        impulse = np.zeros_like(self.state.x)
        self._assign(dt, impulse)
        self.assigned = True
        return impulse

    def align_step(self, dt: float) -> float:
        """The step to take instead of ``dt``: ``dt`` while the next assignment point (all levels' common
        boundary) is more than two steps away, then the time left to it in one step or two equal ones
        (never a step below dt/2, so the SPH step keeps its own growth)."""
        self.asked = dt
        if not self.assigned or self.top == 0:
            return dt
        left = self._block(self.max_level) - self.clock
        if left <= 0.0 or left > 2.0 * dt:
            return dt
        return left if left <= dt * (1.0 + _LANDED) else 0.5 * left

    def advance(self, x_old: np.ndarray, dt: float, free: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
        """After the nodes' drift over ``dt`` from ``x_old`` (at the half-step velocity ``state.v``): end
        the slow blocks whose boundary the step passed (module doc; the nodes' ``free`` (nn, dim)
        components moved on by the impulse's drift), then update level 0 over the step; ``state.force``
        becomes level 0's force. Returns the impulse (nn, dim) to add in the coming kick (None: no block
        ended), and, where the levels were assigned again, the new level 0's force for the kicks after it
        (else None)."""
        st, mesh, num = self.state, self.mesh, self.numerics
        self.since += dt
        self.clock += dt
        impulse, new_force0 = None, None
        if self.top and self.clock >= self._block(self.low) * (self.ticks + 1) * (1.0 - _LANDED):
            lag = max(self.clock - self._block(self.low) * (self.ticks + 1), 0.0)
            x_b = st.x - lag * st.v if lag > 0.0 else st.x
            self.ticks += 1
            impulse = np.zeros_like(st.x)
            ends = [k for k in range(self.low, self.top + 1) if (self.ticks << self.low) % (1 << k) == 0]
            for k in ends:
                block = self._block(k)
                update_elements(mesh, st, self.table, self.x_mark[k], x_b, (x_b - self.x_mark[k]) / block, block,
                                num, self.members[k])
                self._gather(k, self.force[k])
                impulse += 0.5 * block * self.force[k]                 # closing the block that ends at t_b
                self.x_mark[k] = x_b
                self.since[k] = lag
            if (self.ticks << self.low) < (1 << self.max_level):
                for k in ends:
                    impulse += 0.5 * self._block(k) * self.force[k]    # opening the next one
                if lag > 0.0:
                    st.x += np.where(free, lag * impulse / st.mass[:, None], 0.0)
            else:                                                       # landed: assign the levels again
                update_elements(mesh, st, self.table, x_old, st.x, st.v, dt, num, self.members[0])
                self._gather(0, st.force)
                return impulse, self._reassign(dt, impulse)
        v = st.v if impulse is None else (st.x - x_old) / dt
        update_elements(mesh, st, self.table, x_old, st.x, v, dt, num, self.members[0])
        self._gather(0, st.force)
        if self.top == 0 and self.clock >= self._block(self.max_level) * (1.0 - _LANDED):
            impulse = np.zeros_like(st.x)           # no slow level: look again at the cycle's end
            new_force0 = self._reassign(dt, impulse)
        return impulse, new_force0

    def time_step(self) -> float:
        """The far field's vote: cfl min dt_e over the level-0 elements (a slow level's block length is
        fixed by its assignment), and no step longer than the shortest slow block (a step passes at most
        one of its boundaries)."""
        dt_e = self.state.dt_e[self.members[0]]
        vote = self.numerics.cfl * float(dt_e.min()) if dt_e.size else math.inf
        return min(vote, self._block(self.low)) if self.assigned and self.top else vote

    def pending_work(self) -> float:
        """Work the slow levels' elements have taken since their last boundary and not yet booked (J):
        -sum_k F_k . (x - x_k), the first-order change of their internal and hourglass energy along the
        nodes' motion (module doc)."""
        if not self.assigned or self.top == 0:
            return 0.0
        slow = slice(1, self.top + 1)
        return -float(np.einsum("knd,knd->", self.force[slow], self.state.x - self.x_mark[slow]))

    def synchronised_velocity(self, v: np.ndarray, mass: np.ndarray, free: np.ndarray) -> np.ndarray:
        """Node velocities at the present time as if every level's force acted at every step: ``v`` less
        the part of each opening impulse that is ahead of time, (T_k/2 - s_k) F_k / M, on the ``free``
        (nn, dim) components (the measure of the kinetic energy that closes the books, module doc)."""
        if not self.assigned or self.top == 0:
            return v
        k = np.arange(1, self.top + 1)
        ahead = np.einsum("k,knd->nd", 0.5 * self.tau * (1 << k) - self.since[k], self.force[k])
        return v - np.where(free, ahead / mass[:, None], 0.0)

    def work_fraction(self, dt: float) -> float:
        """W = mean over the elements of (updates per unit time) / (that of one update every step ``dt``):
        level 0 is updated every step, level k once every 2^k tau."""
        per_step = np.where(self.level == 0, 1.0, np.minimum(1.0, dt / (self.tau * (1 << self.level))))
        return float(np.mean(per_step))

    # ------------------------------------------------------------------ checkpoints
    def dump(self) -> dict[str, np.ndarray]:
        return {"level": self.level, "x_mark": self.x_mark, "force": self.force, "since": self.since,
                "clock": np.array([self.tau, self.ticks, int(self.assigned), self.asked, self.clock],
                                  dtype=np.float64),
                "pinned": self.pinned}

    def restore(self, arrays: dict[str, np.ndarray]) -> None:
        for name in ("level", "x_mark", "force", "since"):
            getattr(self, name)[...] = arrays[name]
        tau, ticks, assigned, asked, clock = arrays["clock"]
        self.tau, self.ticks, self.assigned = float(tau), int(ticks), bool(assigned)
        self.asked, self.clock = float(asked), float(clock)
        self.pinned = arrays["pinned"].astype(np.int64)
        self._members()

    # ------------------------------------------------------------------ internals
    def _block(self, k: int) -> float:
        return self.tau * (1 << k)

    def _assign(self, dt: float, impulse: np.ndarray) -> None:
        """New levels from the elements' current steps and the base step ``dt``; level 0's force into
        ``state.force``; the slow levels' opening impulses added to ``impulse`` (every element's force in
        ``state.fe`` is current)."""
        st = self.state
        self.tau = dt
        with np.errstate(divide="ignore"):
            ratio = np.log2(self.numerics.cfl * st.dt_e / (HEADROOM * dt))
        self.level[:] = np.clip(np.floor(np.nan_to_num(ratio, posinf=self.max_level)), 0, self.max_level)
        self.level[self.pinned] = 0
        self._members()
        self.ticks = 0
        self.clock = 0.0
        self.since[:] = 0.0
        self._gather(0, st.force)
        self.force[1:] = 0.0
        for k in range(1, self.top + 1):
            self.x_mark[k] = st.x
            if self.members[k].size:
                self._gather(k, self.force[k])
                impulse += 0.5 * self._block(k) * self.force[k]

    def _reassign(self, dt: float, impulse: np.ndarray) -> np.ndarray:
        """Assign the levels again at a cycle's end (:meth:`_assign`, base step the one last asked for),
        ``state.force`` kept as the old level 0's force for the kick that closes the step; returns the new
        level 0's force, for the kicks after it."""
        st = self.state
        old_force0 = st.force.copy()
        self._assign(self.asked if self.asked > 0.0 else dt, impulse)
        new_force0 = st.force.copy()
        st.force[:] = old_force0
        return new_force0

    def _members(self) -> None:
        self.members = [np.flatnonzero(self.level == k) for k in range(self.max_level + 1)]
        slow = [k for k in range(1, self.max_level + 1) if self.members[k].size]
        self.top = slow[-1] if slow else 0
        self.low = slow[0] if slow else 0       # the shortest slow level present

    def _gather(self, k: int, out: np.ndarray) -> None:
        m = self.mesh
        threads.call(gather_nodal_level, out.shape[0], threads.LIGHT_SERIAL_BELOW,
                     self.state.fe, m.node_ptr, m.node_elem, m.node_local, self.level, k, out)
