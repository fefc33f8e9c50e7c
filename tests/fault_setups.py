"""The coarse run the fault tests interrupt, refuse and resume."""


def coarse_direct_toml(t_end_us: float, checkpoint_every_steps: int | None = None) -> str:
    """A direct impact on a coarse lattice (d/dx = 6): a second or two per run, physics not resolved; with
    ``checkpoint_every_steps`` a checkpoint that often (10: about seven in a 1 us run)."""
    checkpoint = "" if checkpoint_every_steps is None else f"checkpoint_every_steps = {checkpoint_every_steps}\n"
    return f"""\
resolution_mm = 1.0
t_end_us = {t_end_us!r}
crater_window_us = 0.5
target_depth_mm = 8.0
target_radius_mm = 8.0

[projectile]
shape = "sphere"

[numerics]
threads = 1
{checkpoint}
[output]
snapshot_every_us = 0.25
figures = false
"""
