"""Ballistic-limit curve of a Whipple shield: critical diameter vs impact velocity, per obliquity."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from hvisph.shielding.limit import BALLISTIC_LIMIT_KM_S, HYPERVELOCITY_LIMIT_KM_S, ballistic_limit
from hvisph.shielding.validity import capped_obliquity_deg, require_obliquity, require_positive


@dataclass(frozen=True)
class BallisticLimitCurve:
    """dc (mm) on a velocity grid, one row per obliquity, and where each row changes regime.

    ``regime_boundaries_km_s[i]`` holds the impact velocities V = 3/cos(theta) and 7/cos(theta)
    (theta capped at 65 deg) at which row ``i`` leaves the ballistic and enters the hypervelocity regime.
    """

    tb_mm: float
    tw_mm: float
    standoff_mm: float
    velocities_km_s: np.ndarray
    obliquities_deg: tuple[float, ...]
    critical_diameters_mm: np.ndarray
    regime_boundaries_km_s: tuple[tuple[float, float], ...]


def ballistic_limit_curve(
    tb_mm: float,
    tw_mm: float,
    standoff_mm: float,
    *,
    obliquities_deg: Sequence[float] = (0.0,),
    v_min_km_s: float = 0.5,
    v_max_km_s: float = 15.0,
    n_points: int = 291,
    **limit_options: Any,
) -> BallisticLimitCurve:
    """Evaluate :func:`~hvisph.shielding.limit.ballistic_limit` on a velocity grid for each obliquity.

    ``limit_options`` go to ``ballistic_limit`` unchanged (densities, rear wall, yield, variant, spacing).
    """
    v_min = require_positive("v_min_km_s", v_min_km_s)
    v_max = require_positive("v_max_km_s", v_max_km_s)
    if v_max <= v_min:
        raise ValueError(f"v_max_km_s = {v_max_km_s!r}: must be larger than v_min_km_s = {v_min_km_s!r}")
    if int(n_points) < 2:
        raise ValueError(f"n_points = {n_points!r}: must be at least 2")
    angles = tuple(require_obliquity("obliquities_deg", a) for a in obliquities_deg)
    if not angles:
        raise ValueError("obliquities_deg = (): give at least one obliquity")

    velocities = np.linspace(v_min, v_max, int(n_points))
    def dc_mm(v: float, angle: float) -> float:
        result = ballistic_limit(tb_mm, tw_mm, standoff_mm, v, obliquity_deg=angle, **limit_options)
        return result.critical_diameter_mm

    diameters = np.array([[dc_mm(v, a) for v in velocities] for a in angles])
    boundaries = []
    for a in angles:
        cos_t = math.cos(math.radians(capped_obliquity_deg(a)[0]))
        boundaries.append((BALLISTIC_LIMIT_KM_S / cos_t, HYPERVELOCITY_LIMIT_KM_S / cos_t))
    return BallisticLimitCurve(
        tb_mm=float(tb_mm),
        tw_mm=float(tw_mm),
        standoff_mm=float(standoff_mm),
        velocities_km_s=velocities,
        obliquities_deg=angles,
        critical_diameters_mm=diameters,
        regime_boundaries_km_s=tuple(boundaries),
    )


def plot_ballistic_limit_curve(curve: BallisticLimitCurve, out_path: str | Path) -> Path:
    """Write the curve as a PNG (Agg canvas, no pyplot state): one line per obliquity, regime
    boundaries marked by circles on each line and dotted verticals."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg   # imported here: the CLI starts without it
    from matplotlib.figure import Figure

    figure = Figure(figsize=(7.0, 4.5), layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.add_subplot()
    v = curve.velocities_km_s
    rows = zip(curve.obliquities_deg, curve.critical_diameters_mm, curve.regime_boundaries_km_s)
    for angle, dc, bounds in rows:
        used = capped_obliquity_deg(angle)[0]
        label = f"{angle:g} deg" if used == angle else f"{angle:g} deg (as {used:g})"
        (line,) = axes.plot(v, dc, label=label)
        inside = [b for b in bounds if v[0] <= b <= v[-1]]
        axes.plot(inside, np.interp(inside, v, dc), "o", color=line.get_color(), markersize=5)
        for b in inside:
            axes.axvline(b, color=line.get_color(), linestyle=":", linewidth=0.8)
    axes.set_xlabel("impact velocity (km/s)")
    axes.set_ylabel("critical sphere diameter (mm)")
    axes.set_title(
        f"Whipple ballistic limit: tb = {curve.tb_mm:g} mm, tw = {curve.tw_mm:g} mm, "
        f"S = {curve.standoff_mm:g} mm"
        "\n(markers: Vn = 3 and 7 km/s regime boundaries)",
        fontsize=10,
    )
    axes.set_xlim(v[0], v[-1])
    axes.set_ylim(bottom=0.0)
    axes.grid(True, alpha=0.3)
    axes.legend(title="obliquity")
    path = Path(out_path)
    figure.savefig(path, dpi=120)
    return path
