"""The semi-infinite plate crater (SPC) model of the paper (seed paper sections 3.2-3.3; docs/physics.md,
Sources).

Layout along the impact axis a (index 0 in r-z, 2 in 3D), projectile flying in +a:

* bumper: 0 <= a <= t_b (SPH disc of radius ``bumper.radius_mm``), body 1;
* rigid blocker: t_b + distance <= a <= t_b + distance + thickness, an annulus r_hole <= r <= r_out;
* rear wall: front face at a_w = t_b + standoff; SPH core r <= R_core, a_w <= a <= a_w + D_core
  (body 2), joined to a finite-element far field out to ``fe_radius_mm`` and ``fe_depth_mm``, with
  non-reflecting dashpots on its outer faces (``rear_wall.nonreflecting``);
* projectile (body 0): leading face ``gap`` in front of the bumper.

The crater is measured on the rear wall (body 2): frame surface a_w, into +1; on the axis for normal
impacts, as the deepest point over the core for oblique or yawed ones (the shot line is aimed at the
wall's axis, :mod:`hvisph.scenarios.parts`). Core sizes are rounded
to whole particle spacings (the FE interface lies on the core's lattice faces).
"""

from __future__ import annotations

from hvisph.config import SPCConfig
from hvisph.scenarios.parts import BUMPER_BODY, PROJECTILE_BODY, WALL_BODY, ShieldLayout, whole_spacings
from hvisph.scenarios.scenario import Scenario

__all__ = ["BUMPER_BODY", "PROJECTILE_BODY", "WALL_BODY", "build_spc"]


def build_spc(cfg: SPCConfig) -> Scenario:
    """Particles, blocker and FE far field of the SPC scenario described by ``cfg``; a config over its
    particle budget is refused before any lattice is built."""
    cfg.require_budget()
    layout = ShieldLayout.of(cfg)
    rw = cfg.rear_wall
    core_r = whole_spacings(rw.sph_core_radius_m, layout.dx)
    core_d = whole_spacings(rw.sph_core_depth_m, layout.dx)
    particles = layout.assemble([layout.projectile(), layout.bumper(), layout.wall_core(core_r, core_d)])
    far = layout.far_field(core_r, core_d, layout.wall_front + rw.fe_depth_m)
    return Scenario(particles=particles, table=layout.table, geometry=cfg.geometry, symmetry_planes=layout.planes,
                    frame=layout.frame(particles.dim), target_body=WALL_BODY, target_rho0=layout.rho[rw.material],
                    projectile_body=PROJECTILE_BODY, far_fields=(far,), rigid_bodies=layout.blockers(),
                    debris_bodies=(PROJECTILE_BODY, BUMPER_BODY), debris_from=cfg.bumper.thickness_m,
                    sph_depth=core_d, crater_search=cfg.projectile.oblique)
