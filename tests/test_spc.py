"""The SPC scenario end to end: layout, a coarse run through the bumper, CLI refusals."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from hvisph.cli import app
from hvisph.config import SPCConfig
from hvisph.materials.eos import pressure_soundspeed
from hvisph.materials.layout import MG_C0, MG_S1, RHO0
from hvisph.materials.library import pack_table
from hvisph.geometry.shapes import cylinder_mass, equal_mass_cylinder_size, sphere_mass
from hvisph.scenarios.spc import BUMPER_BODY, PROJECTILE_BODY, WALL_BODY, build_spc
from hvisph.simulation import run_spc


def test_layout_follows_the_config():
    cfg = SPCConfig().with_overrides(**{"resolution_mm": 0.5, "output.out_dir": "unused"})
    sc = build_spc(cfg)
    p = sc.particles
    z = p.x[:, 0]
    tb = cfg.bumper.thickness_m
    # bumper between its faces, rear wall core starting at bumper rear face + standoff
    assert z[p.body == BUMPER_BODY].min() > 0.0 and z[p.body == BUMPER_BODY].max() < tb
    wall_front = tb + cfg.standoff_m
    assert z[p.body == WALL_BODY].min() == pytest.approx(wall_front + 0.25e-3)
    assert sc.frame.surface == pytest.approx(wall_front)
    # the projectile is the L/D = 1 cylinder with the mass of a 6 mm sphere, in front of the bumper
    D, L = equal_mass_cylinder_size(6e-3, 1.0)
    assert cylinder_mass(D, L, 2703.0) == pytest.approx(sphere_mass(6e-3, 2703.0))
    assert p.m[p.body == PROJECTILE_BODY].sum() == pytest.approx(sphere_mass(6e-3, 2703.0), rel=1e-12)
    assert z[p.body == PROJECTILE_BODY].max() < 0.0
    # the blocker sits in the standoff, the FE far field surrounds the core
    blocker = sc.rigid_bodies[0]
    assert tb < blocker.z1 < blocker.z2 < wall_front
    fe = sc.far_fields[0].mesh
    assert fe.X[:, 0].min() == pytest.approx(wall_front) and fe.X[:, 1].max() == pytest.approx(40e-3)


def test_debris_cloud_blocker_and_budget(tmp_path):
    """One coarse run to 2.5 us: the debris has reached the blocker (11.5 mm: 2.2 us at 0.75 v), whose
    opening is narrowed to 2 mm so that it absorbs some of it early, and not yet the rear wall (26.5 mm:
    3.6 us even at 1.05 v).

    Tip velocity: after the bumper the debris of an Al cylinder through a 1.5 mm Al bumper at 7 km/s leads at a speed
    close to the impact speed: the leading edge of Al-on-Al debris clouds moves at ~0.9-1.0 v
    (Piekutowski's measurements; the paper's model is within 5% of experiment at zero yaw). The coarse
    lattice (0.5 mm, 3 particles through the bumper) allows a wide band: 0.75-1.05 v."""
    cfg = SPCConfig().with_overrides(**{"resolution_mm": 0.5, "t_end_us": 2.5, "crater_window_us": 1.0,
                                        "blocker.opening_radius_mm": 2.0,
                                        "output.out_dir": str(tmp_path / "spc"),
                                        "output.snapshot_every_us": 0.2})
    summary = run_spc(cfg)
    assert summary["status"] == "finished"
    assert 0.75 * 7.0 < summary["tip_velocity_km_s"] < 1.05 * 7.0
    assert 0.0 < summary["largest_fragment_fraction"] <= 1.0
    # the blocker absorbed the outer debris; the budget (particles + blocker tally) closes to 1e-3
    assert summary["blocker_mass_kg"] > 0.0
    assert summary["energy_error"] < 1e-3
    # nothing that reached the blocker's solid part is left in it: every debris particle between its
    # front and back faces is inside the opening (behind the blocker the debris that came through the
    # opening spreads sideways), and some debris has come through
    from hvisph.io.snapshots import read_snapshot
    _, final = read_snapshot(tmp_path / "spc" / "snapshots.h5")
    blocker = build_spc(cfg).rigid_bodies[0]
    debris = final["body"] != WALL_BODY
    z = final["x"][:, 0]
    in_slab = debris & (z > blocker.z1) & (z < blocker.z2)
    assert in_slab.any() and np.all(final["x"][in_slab, 1] < blocker.r_hole)
    assert json.loads((tmp_path / "spc" / "summary.json").read_text())["steps"] == summary["steps"]


def free_surface_velocity(material: str, v: float, steps: int = 20000) -> float:
    """u_fs of a plate of ``material`` hit by the same material at ``v``: the shocked state (up = v/2 on the
    linear Hugoniot) released along its isentrope de = p drho / rho^2 to zero pressure, u_fs = up + integral of
    c drho / rho (docs/physics.md section 7.1), midpoint steps in rho on the library's equation of state."""
    mp = pack_table([material])[0]
    rho0, up = mp[RHO0], 0.5 * v
    us = mp[MG_C0] + mp[MG_S1] * up
    rho, e, u = rho0 * us / (us - up), 0.5 * up**2, up
    drho = (rho - 0.5 * rho0) / steps
    for _ in range(steps):
        p, c = pressure_soundspeed(rho, e, mp)
        if p <= 0.0:
            return u
        rm, em = rho - 0.5 * drho, e - 0.5 * drho * p / rho**2
        pm, cm = pressure_soundspeed(rm, em, mp)
        rho, e, u = rho - drho, e - drho * pm / rm**2, u + drho * cm / rm
    raise AssertionError("the release did not reach zero pressure")


def test_default_run_debris_tip_between_measured_leading_edges_and_the_free_surface_velocity(tmp_path):
    """The README's default run (0.5 mm) until its debris has crossed the standoff (wall at 16.5 mm: 2.4 us at
    v). Its tip velocity, fitted over the free flight, must lie between the measured leading edges of Al
    debris clouds, 0.8-1.0 v (Piekutowski's radiographs of Al spheres on Al bumpers, as the project's issue 20
    gives them; the primary table is not yet checked), and the
    free-surface velocity of the shocked bumper on its release isentrope, the fastest that bumper material
    can leave: 1.033 v here (computed below), plus 5% for a shock smeared over the three particles through
    the bumper. Measured 1.047 v (docs/validation.md): within the bounds, above the measured leading edges,
    as the seed paper found of its model (it overestimated tip velocities, by under 5% at zero yaw)."""
    v = 7.0e3
    cfg = SPCConfig().with_overrides(**{"resolution_mm": 0.5, "t_end_us": 3.0, "crater_window_us": 1.0,
                                        "output.out_dir": str(tmp_path / "spc"), "output.figures": False})
    tip = run_spc(cfg)["tip_velocity_km_s"] * 1e3
    assert 0.8 * v < tip < 1.05 * free_surface_velocity("al6061-t6", v)


@pytest.mark.parametrize("args,field", [
    (["--standoff-mm", "5"], "blocker.distance_from_bumper_mm"),
    (["--obliquity-deg", "95"], "projectile.obliquity_deg"),
    (["--ld", "-1"], "projectile.ld"),
])
def test_cli_spc_refuses_bad_input_before_compute(tmp_path, args, field):
    res = CliRunner().invoke(app, ["spc", *args, "--out", str(tmp_path / "bad")])
    assert res.exit_code == 2
    assert field in res.output
    assert not (tmp_path / "bad").exists()


def test_oblique_impact_is_a_half_model_in_3d():
    """A 45 deg impact is not axisymmetric: 3D with the y = 0 mirror only, so the SPH core and the FE far
    field both span x of either sign (the quarter mesh mirrored across x = 0)."""
    cfg = SPCConfig().with_overrides(**{"resolution_mm": 0.5, "projectile.obliquity_deg": 45.0,
                                        "rear_wall.sph_core_radius_mm": 10.0, "rear_wall.sph_core_depth_mm": 16.0,
                                        "rear_wall.fe_radius_mm": 14.0, "rear_wall.fe_depth_mm": 20.0,
                                        "output.out_dir": "unused"})
    sc = build_spc(cfg)
    assert sc.geometry == "3d" and sc.symmetry_planes == (1,)
    wall = sc.particles.x[sc.particles.body == WALL_BODY]
    assert wall[:, 0].min() < 0.0 < wall[:, 0].max() and wall[:, 1].min() > 0.0
    X = sc.far_fields[0].mesh.X
    assert X[:, 0].min() == pytest.approx(-14e-3) and X[:, 0].max() == pytest.approx(14e-3)
    assert "sym_x" not in sc.far_fields[0].mesh.node_sets
    # the projectile velocity is tilted 45 deg from the wall normal (z)
    v = sc.particles.v[sc.particles.body == PROJECTILE_BODY][0]
    assert np.degrees(np.arctan2(v[0], v[2])) == pytest.approx(45.0)


def test_oblique_shot_line_is_aimed_at_the_wall_axis():
    """At 45 deg the shot line (centre of mass + velocity) meets the rear wall's front face on the axis;
    the bumper and the blocker's opening are centred where it crosses their mid-planes (x = -(a_w - a))."""
    cfg = SPCConfig().with_overrides(**{"resolution_mm": 0.5, "projectile.obliquity_deg": 45.0,
                                        "rear_wall.sph_core_radius_mm": 10.0, "rear_wall.sph_core_depth_mm": 16.0,
                                        "rear_wall.fe_radius_mm": 14.0, "rear_wall.fe_depth_mm": 20.0,
                                        "output.out_dir": "unused"})
    sc = build_spc(cfg)
    p = sc.particles
    a_w = sc.frame.surface
    proj = p.body == PROJECTILE_BODY
    c = np.average(p.x[proj], axis=0, weights=p.m[proj])
    v = p.v[proj][0]
    assert c[0] + (a_w - c[2]) * v[0] / v[2] == pytest.approx(0.0, abs=1e-12)
    bumper = p.x[p.body == BUMPER_BODY]
    tb = cfg.bumper.thickness_m
    assert 0.5 * (bumper[:, 0].min() + bumper[:, 0].max()) == pytest.approx(-(a_w - 0.5 * tb), abs=1e-12)
    blk = sc.rigid_bodies[0]
    assert blk.centre == pytest.approx(-(a_w - 0.5 * (blk.z1 + blk.z2)), abs=1e-12)
    assert sc.crater_search
