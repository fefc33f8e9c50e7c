"""What reaches the rear wall: mass, axial momentum and kinetic energy of the debris crossing its plane,
summed over discs about the impact axis, read from a run's snapshots.

Between snapshots at t_k and t_{k+1} a debris particle in free flight (constant velocity v, axial component
v_a > 0 towards the wall face at a_w) crosses the face exactly when, at t_k,

    a_w - v_a (t_{k+1} - t_k) < a <= a_w,

so every particle that flies freely to the wall is counted once, with its state just before it lands and
at the distance from the axis where it lands, however far it flies between two snapshots. With a blocker
(a :class:`~hvisph.rigid.RigidBlocker`, axial faces z1 < z2 and hole radius R_h), a particle still in
front of its rear face at t_k counts only when its straight path passes through the hole: its lateral
distance from the opening's axis is at most R_h where the path meets z = max(a, z1) and z = z2 (the hole
is convex, so a straight path inside it at both ends is inside it throughout). That is the debris that
came through the opening; what the blocker stops is left out.
Per disc of radius R about the axis: mass M = sum m, axial momentum P = sum m v_a, axial kinetic energy
K = sum m v_a^2 / 2, internal energy U = sum m e (e from the reference state, the heat of the shock and
of the plastic work the debris carries), the molten mass (particles with T >= T_melt of their material, when
the melt temperatures are given: the share of the payload that lands as liquid, without strength), and the
areal densities over the disc's area pi R^2 (a 3D model with symmetry planes holds 1/2^k of the disc, k the
planes through the axis). In r-z every particle is a ring of mass m, its radius r + v_r t in free flight.

Positions along the axis grow towards the wall (the scenarios' convention: the projectile flies in +a).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass

import h5py
import numpy as np

from hvisph.io.snapshots import list_snapshots, read_snapshot
from hvisph.rigid import RigidBlocker

_AXIAL = {"rz": 0, "3d": 2}


def _lateral_distance(x: np.ndarray, v: np.ndarray, tau: np.ndarray, geometry: str, centre_x: float) -> np.ndarray:
    """Distance from the opening's axis after a free flight of ``tau`` (module docstring)."""
    if geometry == "rz":
        return np.abs(x[:, 1] + v[:, 1] * tau)
    return np.hypot(x[:, 0] + v[:, 0] * tau - centre_x, x[:, 1] + v[:, 1] * tau)


def _through_opening(x: np.ndarray, v: np.ndarray, ax: int, geometry: str,
                     blocker: RigidBlocker | None) -> np.ndarray:
    """Whether each particle's straight path (v_a > 0) passes the blocker through its hole, or starts
    behind the blocker; all True without a blocker."""
    a, va = x[:, ax], v[:, ax]
    if blocker is None:
        return np.ones(a.size, bool)
    enter = np.maximum(blocker.z1 - a, 0.0) / va
    leave = np.maximum(blocker.z2 - a, 0.0) / va
    return ((_lateral_distance(x, v, enter, geometry, blocker.centre) <= blocker.r_hole)
            & (_lateral_distance(x, v, leave, geometry, blocker.centre) <= blocker.r_hole)) | (a >= blocker.z2)


@dataclass(frozen=True)
class WallPayload:
    """Debris landing on the wall within each radius (SI)."""

    radii_m: np.ndarray
    mass_kg: np.ndarray
    momentum_kg_m_s: np.ndarray
    kinetic_energy_j: np.ndarray
    internal_energy_j: np.ndarray
    molten_mass_kg: np.ndarray   # nan without melt temperatures
    area_m2: np.ndarray          # the model's share of each disc

    @property
    def areal_momentum(self) -> np.ndarray:
        """Axial momentum per unit area (kg/(m s)) within each radius."""
        return self.momentum_kg_m_s / self.area_m2

    @property
    def areal_kinetic_energy(self) -> np.ndarray:
        """Axial kinetic energy per unit area (J/m^2) within each radius."""
        return self.kinetic_energy_j / self.area_m2

    @property
    def areal_internal_energy(self) -> np.ndarray:
        """Internal energy per unit area (J/m^2) within each radius."""
        return self.internal_energy_j / self.area_m2

    @property
    def mean_velocity(self) -> np.ndarray:
        """Mass-averaged axial velocity (m/s) within each radius (nan where no mass landed)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return self.momentum_kg_m_s / self.mass_kg

    @property
    def molten_fraction(self) -> np.ndarray:
        """Molten share of the landing mass within each radius (nan where no mass landed or no melt
        temperatures were given)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return self.molten_mass_kg / self.mass_kg


def wall_payload(snapshots: str | os.PathLike, *, wall_face: float, radii: Sequence[float], wall_body: int,
                 blocker: RigidBlocker | None = None, symmetry_planes: int = 0,
                 melt_temperature: np.ndarray | None = None) -> WallPayload:
    """The :class:`WallPayload` of the run whose snapshot file is ``snapshots`` (module docstring): debris =
    every active particle not of ``wall_body``; ``wall_face`` is an axial position (m), ``blocker`` the
    rigid blocker whose hole the debris must pass (None: no blocker), ``symmetry_planes`` the planes
    through the axis of a 3D model (0 in r-z), ``melt_temperature`` T_melt per material id (K; the run's
    material table column)."""
    infos = list_snapshots(snapshots)
    if len(infos) < 2:
        raise ValueError(f"{os.fspath(snapshots)!r}: the payload needs two snapshots or more, found {len(infos)}")
    with h5py.File(snapshots, "r") as f:
        geometry = str(f.attrs["geometry"])
    if geometry not in _AXIAL:
        raise ValueError(f"wall payload: geometry {geometry!r} has no impact axis (r-z or 3d)")
    if blocker is not None and not blocker.z2 < wall_face:
        raise ValueError(f"the blocker's rear face z2 = {blocker.z2!r} must lie before wall_face = {wall_face!r}")
    ax = _AXIAL[geometry]
    radii = np.sort(np.asarray(radii, dtype=float))
    mass, momentum, energy, heat, molten = (np.zeros(radii.size) for _ in range(5))
    t_melt = None if melt_temperature is None else np.asarray(melt_temperature, dtype=float)
    for now, nxt in zip(infos[:-1], infos[1:]):
        dt = nxt.time_s - now.time_s
        _, s = read_snapshot(snapshots, now.index)
        a, v = s["x"][:, ax], s["v"][:, ax]
        lands = s["active"] & (s["body"] != wall_body) & (v > 0.0) & (a <= wall_face) & (a > wall_face - v * dt)
        lands[lands] = _through_opening(s["x"][lands], s["v"][lands], ax, geometry, blocker)
        m, va = s["m"][lands], v[lands]
        r = _lateral_distance(s["x"][lands], s["v"][lands], (wall_face - a[lands]) / va, geometry, 0.0)
        within = r[None, :] <= radii[:, None]
        mass += within @ m
        momentum += within @ (m * va)
        energy += within @ (0.5 * m * va * va)
        heat += within @ (m * s["e"][lands])
        if t_melt is not None:
            molten += within @ (m * (s["T"][lands] >= t_melt[s["mat"][lands]]))
    area = math.pi * radii**2 / 2.0**symmetry_planes
    if t_melt is None:
        molten[:] = np.nan
    return WallPayload(radii, mass, momentum, energy, heat, molten, area)
