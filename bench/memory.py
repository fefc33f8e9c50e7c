"""Memory per SPH particle: the slope of a run's peak resident memory against its particle count.

Runs a short direct impact (2 mm sphere on a 6 x 6 mm block, a few dozen steps) at two spacings per geometry,
each in its own process, and prints the peak resident set size (``ru_maxrss``), the particle count and the
slope in bytes per particle: the constant behind :data:`hvisph.config.budget.BYTES_PER_PARTICLE`.

    python bench/memory.py [--json]
"""

from __future__ import annotations

import json
import subprocess
import sys

CASES = {"rz": (0.05, 0.025), "3d": (0.25, 0.15)}

CHILD = r"""
import json, resource, sys, tempfile
from hvisph.config import DirectConfig
from hvisph.simulation import run_direct
geometry, dx = sys.argv[1], float(sys.argv[2])
cfg = DirectConfig.from_dict({"geometry": geometry, "resolution_mm": dx, "t_end_us": 0.05,
    "crater_window_us": 0.01, "projectile": {"shape": "sphere", "d_mm": 2.0}, "target_depth_mm": 6.0,
    "target_radius_mm": 6.0, "numerics": {"threads": 1},
    "output": {"figures": False, "out_dir": tempfile.mkdtemp(prefix="hvisph-memory-")}})
summary = run_direct(cfg, overwrite=True)
print(json.dumps({"particles": summary["n_particles"], "steps": summary["steps"], "wall_s": summary["wall_s"],
                  "rss_bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024}))
"""


def measure(geometry: str, dx_mm: float) -> dict:
    out = subprocess.run([sys.executable, "-c", CHILD, geometry, str(dx_mm)], capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> None:
    rows = []
    for geometry, spacings in CASES.items():
        small, large = (measure(geometry, dx) for dx in spacings)
        slope = (large["rss_bytes"] - small["rss_bytes"]) / (large["particles"] - small["particles"])
        rows.append({"geometry": geometry, "spacings_mm": spacings, "small": small, "large": large,
                     "bytes_per_particle": slope})
        if "--json" not in sys.argv:
            for dx, r in zip(spacings, (small, large)):
                print(f"{geometry:3s} dx {dx:5.3f} mm: {r['particles']:7,d} particles, peak RSS "
                      f"{r['rss_bytes'] / 2**20:7.1f} MiB, {r['steps']} steps in {r['wall_s']:.1f} s "
                      f"({r['particles'] * r['steps'] / r['wall_s']:,.0f} particle-steps/s)")
            print(f"{geometry:3s} slope: {slope:,.0f} bytes per particle")
    if "--json" in sys.argv:
        print(json.dumps(rows))


if __name__ == "__main__":
    main()
