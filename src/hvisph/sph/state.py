"""Particle state: plain struct-of-arrays NumPy data, one container for every body of a run.

Geometry conventions (docs/physics.md sections 1-2; r-z: section 2.1):

* ``"planar"`` -- 2D plane strain, positions ``(x, y)``;
* ``"rz"``     -- axisymmetric, positions ``(z, r)`` with ``r >= 0`` (axis is ``r = 0``); the mass of a
  particle is the mass of its ring, ``m = 2 pi r rho A``;
* ``"3d"``     -- positions ``(x, y, z)``.

The deviatoric stress is always stored as six components of a symmetric 3x3 tensor,
``S = (S00, S11, S22, S01, S02, S12)``, where indices 0 and 1 follow the in-plane position axes and 2 is
the third direction: the out-of-plane (plane-strain) direction in planar, the hoop direction theta in
r-z (``S00 = S_zz, S11 = S_rr, S22 = S_tt, S01 = S_zr``), z in 3D. Plasticity and damage code can then
treat every geometry alike.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

GEOMETRIES = ("planar", "rz", "3d")


def spatial_dim(geometry: str) -> int:
    """Number of position components for a geometry name."""
    if geometry not in GEOMETRIES:
        raise ValueError(f"geometry must be one of {GEOMETRIES}, got {geometry!r}")
    return 3 if geometry == "3d" else 2


@dataclass
class Particles:
    """Struct-of-arrays particle state (SI units). Arrays have length ``n`` on axis 0."""

    x: np.ndarray          # (n, dim) position
    v: np.ndarray          # (n, dim) velocity
    m: np.ndarray          # (n,) mass (ring mass in r-z)
    rho: np.ndarray        # (n,) density
    e: np.ndarray          # (n,) specific internal energy (0 at the reference state)
    h: np.ndarray          # (n,) smoothing length
    S: np.ndarray          # (n, 6) deviatoric stress, see module docstring
    p: np.ndarray          # (n,) pressure (derived from rho, e each stage)
    cs: np.ndarray         # (n,) bulk sound speed (derived)
    eps_p: np.ndarray      # (n,) equivalent plastic strain
    epsdot_p: np.ndarray   # (n,) equivalent plastic strain rate
    damage: np.ndarray     # (n,) Johnson-Cook damage in [0, 1]
    T: np.ndarray          # (n,) temperature
    mat: np.ndarray        # (n,) int32 material index (row of the packed material table)
    body: np.ndarray       # (n,) int32 body index
    x0: np.ndarray         # (n, dim) initial position (for displacement diagnostics)
    active: np.ndarray     # (n,) bool; False once removed (e.g. absorbed by a rigid blocker)

    @property
    def n(self) -> int:
        return self.m.shape[0]

    @property
    def dim(self) -> int:
        return self.x.shape[1]

    @classmethod
    def allocate(cls, n: int, dim: int) -> "Particles":
        """Zero-initialised state for ``n`` particles in ``dim`` spatial dimensions."""
        f = np.zeros
        return cls(
            x=f((n, dim)), v=f((n, dim)), m=f(n), rho=f(n), e=f(n), h=f(n), S=f((n, 6)),
            p=f(n), cs=f(n), eps_p=f(n), epsdot_p=f(n), damage=f(n), T=f(n),
            mat=np.zeros(n, np.int32), body=np.zeros(n, np.int32), x0=f((n, dim)),
            active=np.ones(n, dtype=bool),
        )

    @classmethod
    def concatenate(cls, parts: list["Particles"]) -> "Particles":
        """Join the particle sets of several bodies into one container."""
        return cls(**{fl.name: np.concatenate([getattr(p, fl.name) for p in parts]) for fl in fields(cls)})

    def arrays(self) -> dict[str, np.ndarray]:
        """Name -> array mapping (used by snapshots and checkpoints)."""
        return {fl.name: getattr(self, fl.name) for fl in fields(self)}

    def copy(self) -> "Particles":
        return Particles(**{k: a.copy() for k, a in self.arrays().items()})
