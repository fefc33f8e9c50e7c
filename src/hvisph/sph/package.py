"""Physics packages: the calls the SPH integrator makes to everything that is not the SPH core's own.

:class:`hvisph.sph.solver.SPHSolver` advances the particles by kick-drift-kick (its module docstring).
A package (an FE far field, a rigid blocker, a body force) is stepped at the same stages, so that every
part of the model sees the same time levels; one step of size dt calls, in this order,

    kick(dt/2)                    first half kick with the package's rates of the last evaluation
    drift(dt)                     positions, and what moves with them (FE element update)
    constrain(particles)          after the drift: constraints on the particles (rigid contact); a
                                  particle whose ``active`` flag it clears leaves the state
    pair_sources()                sources the package adds to the SPH pair sums at the new positions
                                  (FE boundary particles), or None
    take_pair_rates(acc, dedt)    the pair sums' acceleration and de/dt on those sources, from their
                                  pairs with the particles and other packages' sources (a package's
                                  own sources among themselves are its own business and left out)
    add_rates(particles, acc, dedt)   terms on the particles' rates after the SPH core's (a body force)
    evaluate()                    the package's own rates at the new positions
    kick(dt/2)                    second half kick

and around the steps

    attach(solver)                once, when the solver is built
    start(solver)                 once, before the first rate evaluation of a new run (not on resume)
    time_step()                   the package's vote for the next step (s); the solver takes the smallest
    align_step(dt)                the step the package takes instead of the chosen dt (<= dt), for a
                                  package whose clock needs steps that land on given times
    energy()                      :class:`EnergyShare`: what the package holds, in the run's budget
    momentum()                    momentum the package holds (dim,), or None when it holds none
    dump() / restore(arrays)      the package's state for a checkpoint: a dict of named arrays

Energy accounting: the run's budget is the particles' kinetic and internal energy plus every package's
share, so a package that exchanges energy with the particles books it (a dashpot's absorbed work, the
energy a blocker takes, the potential of a body force) and E_total stays constant to the integrator's
accuracy; the energy guard watches that total.

:class:`Package` is the base: every call does nothing, votes no time step and holds nothing, so a new
package overrides only the stages it acts in (docs/architecture.md, "A new physics package").
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:  # the solver imports this module
    from hvisph.sph.solver import SPHSolver
    from hvisph.sph.state import Particles


class EnergyShare(NamedTuple):
    """A package's part of the run's energy budget (J): ``kinetic`` and ``internal`` energy of the bodies
    it carries, and ``outside``: energy it has taken out of the bodies (absorbed, removed) or holds as a
    potential."""

    kinetic: float = 0.0
    internal: float = 0.0
    outside: float = 0.0


class Package:
    """A physics package with no effect: the base of every package (module docstring)."""

    #: prefix of the package's arrays in a checkpoint; the solver numbers packages of one kind 0, 1, ...
    kind = "package"

    def attach(self, solver: SPHSolver) -> None:
        """Called once, when ``solver`` is built."""

    def start(self, solver: SPHSolver) -> None:
        """Called once, before the first rate evaluation of a new run."""

    def kick(self, half_dt: float) -> None:
        """Advance the package's velocities by ``half_dt`` with its last rates."""

    def drift(self, dt: float) -> None:
        """Advance the package's positions by ``dt``."""

    def constrain(self, particles: Particles) -> None:
        """Act on the particles after the drift (in place); clear ``particles.active`` to remove some."""

    def pair_sources(self) -> dict[str, np.ndarray] | None:
        """Sources for the SPH pair sums (the keys of :meth:`SPHSolver.sources`), or None."""
        return None

    def take_pair_rates(self, acc: np.ndarray, dedt: np.ndarray) -> None:
        """The pair sums' acceleration (n_sources, 3) and de/dt (n_sources,) on :meth:`pair_sources`."""

    def add_rates(self, particles: Particles, acc: np.ndarray, dedt: np.ndarray) -> None:
        """Add the package's terms to the particles' acceleration and de/dt (in place)."""

    def evaluate(self) -> None:
        """The package's own rates at the current positions."""

    def time_step(self) -> float:
        """The package's largest stable step (s); inf: no limit."""
        return math.inf

    def align_step(self, dt: float) -> float:
        """The step to take instead of the chosen ``dt`` (at most ``dt``), for a package whose own clock
        needs steps that land on given times."""
        return dt

    def energy(self) -> EnergyShare:
        """What the package holds of the run's energy (J)."""
        return EnergyShare()

    def momentum(self) -> np.ndarray | None:
        """Momentum the package's bodies carry (dim,), or None."""
        return None

    def dump(self) -> dict[str, np.ndarray]:
        """The package's state, for a checkpoint."""
        return {}

    def restore(self, arrays: dict[str, np.ndarray]) -> None:
        """Take back what :meth:`dump` gave."""
