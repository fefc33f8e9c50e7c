"""Debris-cloud diagnostics: fragments by friends-of-friends, leading edge, unfragmented core.

Fragments (physics.md section 6). Two particles are *friends* when ``|x_i - x_j| <= b``, link length
``b = 1.5 dx0`` by default: beyond the nearest (``dx0``) and diagonal (``sqrt 2 dx0``) lattice neighbours,
short of the next shell (``2 dx0``), so intact material stays one piece while material pulled apart by
more than half a spacing separates. A fragment is a connected component of the friend graph
(``scipy.spatial.cKDTree.query_pairs`` + ``scipy.sparse.csgraph.connected_components``). Its mass is
``M_k = sum m_i`` and its velocity the mass-weighted ``V_k = sum m_i v_i / M_k``.

In r-z every particle is a ring, so a fragment is a ring (or a disc on the axis): its ``V_k[1]`` is the
ring's mean radial (expansion) speed and counts of fragments are not counts of pieces. Report
mass-velocity distributions there (:func:`mass_velocity_histogram`); fragment counts need 3D.

Leading edge (tip): over debris particles near the axis (radial distance < ``2 dx``), the extreme axial
coordinate along the flight direction (``frame.into``), or the axial position ahead of which a mass
fraction ``1 - q`` lies (mass quantile ``q``, e.g. 0.995, robust to stray particles). The tip velocity
is the least-squares slope of tip positions over output frames.

Unfragmented core (seed paper section 4.1, docs/physics.md, Sources: past some L/D a rod keeps an
unfragmented piece after the bumper, L/D = 3 in its Fig. 7): the largest fragment of projectile material
carries more than
``core_fraction`` of the projectile mass and more than ``core_intact`` of its own mass is *intact*:
solid (``T < T_melt`` of its material, when the melt temperatures are given) and undamaged (damage < 1).
Melt counts as broken up: with zero Johnson-Cook strength it accrues no plastic strain, so its damage
stays 0, yet a liquid has no cohesion to hold a piece together (it disperses into droplets); a contiguous
melt cloud is one friends-of-friends cluster but not a solid core.
Default ``core_fraction = 0.1``: a projectile broken up at 7 km/s leaves fragments of a few per cent of
its mass at most, while the rear part of a rod that the bumper shock never fully crossed is a large
fraction of the rod; 0.1 sits between the two and is many particles at any usable resolution. Evaluate
it once the cloud has formed (before the bumper impact the whole projectile is trivially one "core").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from hvisph.diagnostics.axes import ImpactFrame, select


def friends_of_friends(x: np.ndarray, link_length: float) -> np.ndarray:
    """Cluster label of every point (``0 .. K-1``, arbitrary order): points closer than ``link_length``
    are linked and clusters are the connected components."""
    x = np.asarray(x, dtype=float)
    if not link_length > 0:
        raise ValueError(f"friends-of-friends link_length must be > 0, got {link_length!r}")
    n = x.shape[0]
    if n == 0:
        return np.zeros(0, np.int64)
    pairs = cKDTree(x).query_pairs(link_length, output_type="ndarray")
    graph = coo_matrix((np.ones(pairs.shape[0], np.int8), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    return connected_components(graph, directed=False)[1].astype(np.int64)


@dataclass(frozen=True)
class Fragments:
    """Fragments of a particle set, ordered by decreasing mass (fragment 0 is the largest)."""

    labels: np.ndarray              # (n,) fragment index of each particle
    mass: np.ndarray                # (K,) M_k
    velocity: np.ndarray            # (K, dim) mass-weighted velocity V_k
    centre: np.ndarray              # (K, dim) centre of mass
    count: np.ndarray               # (K,) particles per fragment
    intact_fraction: np.ndarray     # (K,) mass fraction that is intact (nan without an intact mask)

    @property
    def n(self) -> int:
        return self.mass.shape[0]


def find_fragments(x: np.ndarray, v: np.ndarray, m: np.ndarray, link_length: float,
                   intact: np.ndarray | None = None) -> Fragments:
    """Friends-of-friends fragments with their masses, velocities and centres (see module docstring);
    ``intact`` (boolean per particle) gives each fragment's intact mass fraction."""
    x, v, m = (np.asarray(a, dtype=float) for a in (x, v, m))
    raw = friends_of_friends(x, link_length)
    k = int(raw.max()) + 1 if raw.size else 0
    raw_mass = np.bincount(raw, weights=m, minlength=k)
    order = np.argsort(-raw_mass, kind="stable")
    rank = np.empty(k, np.int64)
    rank[order] = np.arange(k)
    labels = rank[raw]
    mass = raw_mass[order]

    def weighted_mean(a):
        return np.stack([np.bincount(labels, weights=m * a[:, c], minlength=k) for c in range(a.shape[1])],
                        axis=1) / mass[:, None]

    if intact is None:
        intact_fraction = np.full(k, np.nan)
    else:
        intact_fraction = np.bincount(labels, weights=m * np.asarray(intact, dtype=bool), minlength=k) / mass
    return Fragments(labels=labels, mass=mass, velocity=weighted_mean(v), centre=weighted_mean(x),
                     count=np.bincount(labels, minlength=k), intact_fraction=intact_fraction)


def intact_particles(state, melt_temperature: np.ndarray | None = None) -> np.ndarray:
    """Particles that are undamaged (damage < 1) and, when ``melt_temperature`` (T_melt per material
    id, K) is given, solid (T < T_melt of their material)."""
    intact = state.damage < 1.0
    if melt_temperature is not None:
        intact &= state.T < np.asarray(melt_temperature, dtype=float)[state.mat]
    return intact


def largest_cluster(x: np.ndarray, m: np.ndarray, link_length: float) -> np.ndarray:
    """Boolean mask of the most massive friends-of-friends cluster."""
    labels = friends_of_friends(x, link_length)
    return labels == np.argmax(np.bincount(labels, weights=np.asarray(m, dtype=float)))


def tip_position(x: np.ndarray, m: np.ndarray, frame: ImpactFrame, quantile: float | None = None,
                 near_axis: float = 2.0) -> float:
    """Axial coordinate of the leading edge of the particles within ``near_axis * dx`` of the axis.

    With ``quantile = None`` the most advanced particle along ``frame.into``; otherwise the position
    reached by the mass fraction ``quantile`` counted from the rear (the first particle, in flight order,
    at which the cumulative mass reaches ``quantile`` times the near-axis mass). ``nan`` when no particle
    is near the axis.
    """
    if quantile is not None and not 0.0 < quantile <= 1.0:
        raise ValueError(f"tip quantile must be in (0, 1], got {quantile!r}")
    near = frame.radial_distance(x) < near_axis * frame.dx
    if not near.any():
        return float("nan")
    advance = frame.into * x[near, frame.axial]
    if quantile is None:
        return float(frame.into * advance.max())
    order = np.argsort(advance)
    cum = np.cumsum(np.asarray(m, dtype=float)[near][order])
    k = int(np.searchsorted(cum, quantile * cum[-1] * (1.0 - 1e-12)))
    return float(frame.into * advance[order][k])


def tip_velocity(times: np.ndarray, tips: np.ndarray) -> float:
    """Least-squares slope d(tip)/dt of tip positions over frames (axial velocity, signed)."""
    times, tips = np.asarray(times, dtype=float), np.asarray(tips, dtype=float)
    if times.shape != tips.shape or times.size < 2:
        raise ValueError(f"tip_velocity needs >= 2 (time, tip) pairs of equal length, got "
                         f"{times.shape} and {tips.shape}")
    if np.ptp(times) == 0:
        raise ValueError("tip_velocity: the frame times must not all be equal")
    return float(np.polyfit(times, tips, 1)[0])


def mass_velocity_histogram(fragments: Fragments, component: int, bins) -> tuple[np.ndarray, np.ndarray]:
    """Fragment mass per bin of the velocity component ``component``: ``(edges, mass)``."""
    mass, edges = np.histogram(fragments.velocity[:, component], bins=bins, weights=fragments.mass)
    return edges, mass


@dataclass(frozen=True)
class DebrisCloud:
    """Summary of the debris cloud at one output time."""

    fragments: Fragments              # all debris particles
    projectile_fragments: Fragments   # projectile material alone
    largest_projectile_fraction: float
    unfragmented_core: bool
    tip_position_m: float             # axial coordinate of the leading edge
    max_radial_velocity_m_s: float
    com_velocity_m_s: np.ndarray      # (dim,); in r-z (v_z, 0): a ring carries no net radial momentum


def debris_cloud(state, debris, projectile, frame: ImpactFrame, *, projectile_mass: float | None = None,
                 link_factor: float = 1.5, core_fraction: float = 0.1, core_intact: float = 0.5,
                 melt_temperature: np.ndarray | None = None, tip_quantile: float | None = None,
                 tip_near_axis: float = 2.0) -> DebrisCloud:
    """Fragments, leading edge, radial and centre-of-mass velocity of the debris cloud.

    ``debris`` and ``projectile`` select particles (mask or body ids, see :func:`axes.select`); the
    projectile is normally part of the debris. ``projectile_mass`` defaults to the mass of the selected
    active projectile particles (pass the initial mass when particles may have been removed).
    ``melt_temperature``: T_melt per material id (K); given, molten particles do not count as intact
    (:func:`intact_particles`).
    ``tip_near_axis``: the leading edge is taken over the debris within this many spacings of the axis
    (:func:`tip_position`); ``inf`` takes all of it (an oblique cloud, which travels off the axis).
    """
    for name, value in (("core_fraction", core_fraction), ("core_intact", core_intact)):
        if not 0.0 <= value <= 1.0:
            raise ValueError(f"debris_cloud: {name} must be in [0, 1], got {value!r}")
    deb, proj = select(state, debris), select(state, projectile)
    if not deb.any() or not proj.any():
        raise ValueError("debris_cloud: the debris and projectile selections must not be empty")
    link = link_factor * frame.dx
    x, v, m = state.x[deb], state.v[deb], state.m[deb]
    intact = intact_particles(state, melt_temperature)
    frags = find_fragments(x, v, m, link, intact[deb])
    pfrags = find_fragments(state.x[proj], state.v[proj], state.m[proj], link, intact[proj])
    m_proj = float(state.m[proj].sum()) if projectile_mass is None else float(projectile_mass)
    if not m_proj > 0:
        raise ValueError(f"debris_cloud: projectile_mass must be > 0, got {projectile_mass!r}")
    fraction = float(pfrags.mass[0] / m_proj)
    com = (m[:, None] * v).sum(axis=0) / m.sum()
    if frame.geometry == "rz":
        com[1] = 0.0
    return DebrisCloud(
        fragments=frags, projectile_fragments=pfrags, largest_projectile_fraction=fraction,
        unfragmented_core=bool(fraction > core_fraction and pfrags.intact_fraction[0] > core_intact),
        tip_position_m=tip_position(x, m, frame, tip_quantile, near_axis=tip_near_axis),
        max_radial_velocity_m_s=float(frame.radial_velocity(x, v).max()),
        com_velocity_m_s=com,
    )
