"""Crater in the target: depth on the axis, profile, opening diameter, deepest point, growth monitor.

Method (physics.md section 6; seed paper section 4.2, docs/physics.md, Sources: "the depth was measured
from the original surface of the undeformed rear wall up to the deepest part of the crater"):

1. Take the target particles, by default only its most massive friends-of-friends cluster (link
   ``1.5 dx``), so that ejecta and spall do not count as wall.
2. Evaluate the colour function ``C`` of those particles (:mod:`kernel_sum`) on the axial line through a
   station, from outside the target (beyond every target particle) into it, in steps of ``dx/4``.
3. The cavity surface is where ``C`` first reaches 0.5 (linear interpolation between samples); the
   depth is its distance below the original surface, ``d = into (s - surface)``. Coming from outside, the
   first material met on the axis is the floor of the cavity, so this is the deepest point of the cavity
   on that line. A line that meets no material is ``through`` (depth ``inf``).
4. Cross-checks, over the target particles within ``2 dx`` of the line: the deepest one with
   ``rho < 0.9 rho0`` or ``damage >= 1`` (crushed or failed material at the floor), and the deepest one
   displaced by more than ``dx`` from its initial position (both lie at or somewhat below the floor).

Opening diameter: along a line *parallel* to the original surface, ``dx/2`` below it, from the axis
outward, the first radius where ``C`` reaches 0.5, times two. Not exactly at the original surface: there
an undisturbed target has ``C = 0.5`` identically (the surface *is* the 0.5 contour), so the crossing
would be decided by lattice noise, and the kernel rounds the rim corner over ``~2h``. Half a spacing
below, undisturbed material reads ``C ~ 0.75``; the radius found differs from the radius at the
surface by ``(dx/2) dr/dd`` of the wall (zero for a vertical wall, ``dx^2/(8R)`` for a hemisphere of
radius ``R``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hvisph.diagnostics.axes import ImpactFrame, footprint_stations, select
from hvisph.diagnostics.debris import largest_cluster
from hvisph.diagnostics.kernel_sum import ColourField

SURFACE_LEVEL = 0.5      # colour-function value at a free surface
SAMPLE_STEP = 0.25       # line sampling step, in units of dx


def target_particles(state, target, frame: ImpactFrame, main_cluster_only: bool = True,
                     link_factor: float = 1.5) -> np.ndarray:
    """Mask of the target particles used for the colour function (its main FoF cluster by default)."""
    mask = select(state, target)
    if not mask.any():
        raise ValueError("crater: the target selection holds no active particle")
    if main_cluster_only:
        idx = np.flatnonzero(mask)
        mask = np.zeros_like(mask)
        mask[idx[largest_cluster(state.x[idx], state.m[idx], link_factor * frame.dx)]] = True
    return mask


def colour_field(state, mask: np.ndarray, frame: ImpactFrame) -> ColourField:
    """Colour function of the masked particles, with the frame's mirror ghosts (and the r-z axis)."""
    return ColourField.from_particles(frame.geometry, state.x[mask], state.m[mask], state.rho[mask],
                                      state.h[mask], frame.mirrors)


def first_crossing(depths: np.ndarray, colour: np.ndarray, level: float = SURFACE_LEVEL) -> np.ndarray:
    """Per row of ``colour`` (sampled at ``depths`` in search order), the depth where ``C`` first reaches
    ``level``, linearly interpolated; ``nan`` where it never does, ``depths[0]`` if it starts there."""
    colour = np.atleast_2d(colour)
    hit = colour >= level
    found = hit.any(axis=1)
    k = np.argmax(hit, axis=1)
    km = np.maximum(k - 1, 0)
    rows = np.arange(colour.shape[0])
    c0, c1 = colour[rows, km], colour[rows, k]
    with np.errstate(invalid="ignore", divide="ignore"):
        t = np.where(k > 0, (level - c0) / (c1 - c0), 0.0)
    d = depths[km] + t * (depths[k] - depths[km])
    return np.where(found, d, np.nan)


def line_samples(depth_lo: float, depth_hi: float, dx: float) -> np.ndarray:
    n = max(int(math.ceil((depth_hi - depth_lo) / (SAMPLE_STEP * dx))), 1) + 1
    return np.linspace(depth_lo, depth_hi, n)


def line_surface_depths(field: ColourField, frame: ImpactFrame, stations: np.ndarray,
                        depth_lo: float, depth_hi: float) -> np.ndarray:
    """Depth of the first material met on each station's axial line, searching from ``depth_lo``
    (outside) towards ``depth_hi``; ``nan`` where the line meets no material."""
    depths = line_samples(depth_lo, depth_hi, frame.dx)
    return first_crossing(depths, field(frame.line_points(stations, depths)))


def _search_range(state, mask: np.ndarray, frame: ImpactFrame) -> tuple[float, float]:
    d = frame.depth(state.x[mask, frame.axial])
    reach = 2.0 * float(state.h[mask].max()) + frame.dx
    return float(d.min() - reach), float(d.max() + reach)


@dataclass(frozen=True)
class CraterDepth:
    """Crater depth on one axial line (m, below the original surface)."""

    depth_m: float             # colour-function depth (inf when the line meets no target material)
    floor_position_m: float    # axial coordinate of the cavity floor (nan when through)
    depth_particles_m: float   # cross-check: deepest crushed/failed particle near the line (nan if none)
    depth_displaced_m: float   # cross-check: deepest particle near the line moved > dx (nan if none)
    through: bool


def crater_depth(state, target, frame: ImpactFrame, rho0, *, station=None,
                 main_cluster_only: bool = True) -> CraterDepth:
    """Crater depth on the impact axis (or on the axial line through ``station``); see module docstring.

    ``rho0`` is the reference density of the target (scalar or one value per particle).
    """
    mask = target_particles(state, target, frame, main_cluster_only)
    st = frame.axis_station if station is None else np.asarray(station, dtype=float).reshape(1, -1)
    d = float(line_surface_depths(colour_field(state, mask, frame), frame, st,
                                  *_search_range(state, mask, frame))[0])
    through = math.isnan(d)
    # cross-checks on every target particle (failed material may have left the main cluster)
    rho0 = np.broadcast_to(np.asarray(rho0, dtype=float), state.rho.shape)
    off = state.x[:, list(frame.transverse)] - st[0]
    near = select(state, target) & (np.linalg.norm(off, axis=1) < 2.0 * frame.dx)
    failed = near & ((state.rho < 0.9 * rho0) | (state.damage >= 1.0))
    moved = near & (np.linalg.norm(state.x - state.x0, axis=1) > frame.dx)

    def deepest(which):
        return float(frame.depth(state.x[which, frame.axial]).max()) if which.any() else float("nan")

    return CraterDepth(depth_m=math.inf if through else d,
                       floor_position_m=float("nan") if through else float(frame.axial_position(d)),
                       depth_particles_m=deepest(failed), depth_displaced_m=deepest(moved), through=through)


def _default_azimuths(frame: ImpactFrame, x: np.ndarray) -> np.ndarray:
    """Azimuths on the modelled side of every mirror plane: 8 directions in 3D, both sides in planar."""
    if frame.geometry == "rz":
        return np.zeros(1)
    cand = np.arange(8) * np.pi / 4 if frame.geometry == "3d" else np.array([0.0, np.pi])
    keep = np.ones(cand.size, bool)
    for index, pos in frame.mirrors:
        side = 1.0 if np.mean(x[:, index] - pos) >= 0 else -1.0
        comp = np.cos(cand) if index == frame.transverse[0] else np.sin(cand)
        keep &= side * comp > -1e-9
    return cand[keep]


@dataclass(frozen=True)
class CraterProfile:
    """Crater depth against distance from the axis."""

    radii_m: np.ndarray      # (n_r,)
    azimuths: np.ndarray     # (n_az,) rad
    depth_m: np.ndarray      # (n_az, n_r); inf where the line meets no target material

    @property
    def mean_depth_m(self) -> np.ndarray:
        """Depth averaged over azimuths, (n_r,)."""
        return self.depth_m.mean(axis=0)


def crater_profile(state, target, frame: ImpactFrame, radii, *, azimuths=None,
                   main_cluster_only: bool = True) -> CraterProfile:
    """Depth of the cavity surface below the original surface at distances ``radii`` from the axis.

    ``azimuths`` (rad) default to directions on the modelled side of every mirror plane (8 in full 3D,
    the two sides in planar, none to choose in r-z).
    """
    mask = target_particles(state, target, frame, main_cluster_only)
    az = _default_azimuths(frame, state.x[mask]) if azimuths is None else np.atleast_1d(azimuths)
    radii = np.atleast_1d(np.asarray(radii, dtype=float))
    stations = frame.radial_stations(radii, az)
    d = line_surface_depths(colour_field(state, mask, frame), frame, stations.reshape(-1, stations.shape[-1]),
                            *_search_range(state, mask, frame))
    return CraterProfile(radii_m=radii, azimuths=np.asarray(az, dtype=float),
                         depth_m=np.where(np.isnan(d), np.inf, d).reshape(stations.shape[:2]))


@dataclass(frozen=True)
class CraterOpening:
    """Opening of the cavity near the original surface."""

    diameter_m: float          # 2 x mean opening radius over the azimuths
    radius_m: np.ndarray       # (n_az,) opening radius per azimuth (nan if no material found)
    azimuths: np.ndarray       # (n_az,)
    level_depth_m: float       # depth below the original surface of the measuring line


def crater_opening(state, target, frame: ImpactFrame, *, azimuths=None, level_depth: float | None = None,
                   main_cluster_only: bool = True) -> CraterOpening:
    """Opening diameter of the cavity at ``level_depth`` (default ``dx/2``) below the original surface.

    Along each azimuth, from the axis outward, the first radius where the colour function reaches 0.5;
    0 when the axis itself is in material at that level (no cavity that deep).
    """
    mask = target_particles(state, target, frame, main_cluster_only)
    level = 0.5 * frame.dx if level_depth is None else float(level_depth)
    az = _default_azimuths(frame, state.x[mask]) if azimuths is None else np.atleast_1d(azimuths)
    r_max = float(frame.radial_distance(state.x[mask]).max() + 2.0 * state.h[mask].max())
    radii = line_samples(0.0, r_max, frame.dx)
    pts = frame.line_points(frame.radial_stations(radii, az).reshape(-1, len(frame.transverse)),
                            np.array([level]))
    colour = colour_field(state, mask, frame)(pts).reshape(len(az), radii.size)
    radius = first_crossing(radii, colour)
    return CraterOpening(diameter_m=float(2.0 * np.mean(radius)), radius_m=radius,
                         azimuths=np.asarray(az, dtype=float), level_depth_m=level)


@dataclass(frozen=True)
class DeepestPoint:
    """Deepest point of the cavity over a set of stations (off-axis craters in 3D)."""

    depth_m: float
    station: np.ndarray     # (n_transverse,) where it lies
    stations: np.ndarray    # (n, n_transverse) stations searched
    depths_m: np.ndarray    # (n,) depth at each (inf where through)


def deepest_point(state, target, frame: ImpactFrame, *, stations=None, spacing: float | None = None,
                  main_cluster_only: bool = True) -> DeepestPoint:
    """Deepest cavity point over ``stations``; by default a grid of spacing ``spacing`` (default ``dx``)
    over the target's initial footprint (``x0`` of all its particles), kept ``2 h`` inside its lateral
    edges (which would otherwise read as holes). Located to within half a station spacing."""
    mask = target_particles(state, target, frame, main_cluster_only)
    if stations is None:
        margin = 2.0 * float(state.h[mask].max())
        footprint = state.x0[select(state, target, active_only=False)]
        stations = footprint_stations(frame, footprint, frame.dx if spacing is None else spacing, margin)[0]
    stations = np.asarray(stations, dtype=float).reshape(-1, len(frame.transverse))
    d = line_surface_depths(colour_field(state, mask, frame), frame, stations, *_search_range(state, mask, frame))
    d = np.where(np.isnan(d), np.inf, d)
    k = int(np.argmax(d))
    return DeepestPoint(depth_m=float(d[k]), station=stations[k], stations=stations, depths_m=d)


@dataclass
class CraterGrowthMonitor:
    """Says when the crater depth has stopped growing (or, with ``settle``, a measure has settled).

    Rule: after each sample ``(t, depth)``, take the samples with ``t_k >= t - window_s`` and the latest one
    before them, so that the samples cover the whole window (the record must be at least ``window_s``
    long; a non-finite depth in it, a line through the target, never counts as stopped).

    * Growth (default): the crater has stopped growing when the window brought no new maximum: the
      deepest sample in it exceeds the deepest sample up to its start by less than ``tolerance_m``. That
      bounds the growth rate over the window by ``tolerance_m / window_s`` (the defaults, 0.05 mm over
      2 us, 25 m/s: under 1% of the impact speed), and a crater that recedes after its peak
      has stopped growing too. :attr:`depth_m` is then the deepest sample: the depth of the cavity when
      it stopped growing (the seed paper ran its SPC model "up to the point when the crater has stopped
      increasing in size"). The recession after the peak, 0.1 mm/us for as long as a run goes on in a
      direct impact at 5 km/s (10.3 mm at 12 us, 7.6 mm at 40 us), is failed, strengthless material
      flowing back onto the floor, which the colour function then counts as wall.
    * ``settle``: stopped when ``max - min`` of those samples is below ``tolerance_m`` (a bulge that has
      stopped moving either way); :attr:`depth_m` is the latest sample.

    (Without the earlier sample, a 2 us window over samples 1 us apart compared two samples only: an SPC
    crater still growing at 2.5 mm/us stopped at 6 us on a 1 us pause between two waves of debris.)
    """

    tolerance_m: float
    window_s: float
    settle: bool = False
    times: list = field(default_factory=list, init=False)
    depths: list = field(default_factory=list, init=False)

    def __post_init__(self) -> None:
        for name in ("tolerance_m", "window_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"CraterGrowthMonitor.{name} must be a positive finite number, got {value!r}")

    def add(self, time: float, depth: float) -> bool:
        """Record a sample; returns :attr:`stopped`."""
        if self.times and not time > self.times[-1]:
            raise ValueError(f"CraterGrowthMonitor.add: time must increase, got {time!r} after {self.times[-1]!r}")
        self.times.append(float(time))
        self.depths.append(float(depth))
        return self.stopped

    @property
    def stopped(self) -> bool:
        if not self.times:
            return False
        t = np.asarray(self.times)
        before = np.flatnonzero(t <= t[-1] - self.window_s)
        if before.size == 0:
            return False
        start = before[-1]
        d = np.asarray(self.depths)
        window = d[start:]
        if not np.all(np.isfinite(window)):
            return False
        if self.settle:
            return bool(np.ptp(window) < self.tolerance_m)
        prior = d[:start + 1]
        prior = prior[np.isfinite(prior)]
        return bool(prior.size > 0 and window.max() - prior.max() < self.tolerance_m)

    @property
    def depth_m(self) -> float:
        """The deepest finite sample (growth rule) or the latest sample (``settle``); nan if none."""
        if not self.depths:
            return float("nan")
        if self.settle:
            return self.depths[-1]
        finite = [d for d in self.depths if math.isfinite(d)]
        return max(finite) if finite else float("nan")
