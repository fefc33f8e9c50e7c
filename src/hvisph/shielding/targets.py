"""Engineering properties of aluminium target / rear-wall alloys used by the shielding equations.

Values (density g/cm^3, Brinell hardness, target sound speed Ct km/s, yield stress ksi) from
S. Ryan and E. L. Christiansen, Micrometeoroid and Orbital Debris (MMOD) Shield Ballistic Limit Analysis
Program, NASA/TM-2009-214789, NASA Johnson Space Center (2010), its table of target materials.
These are the inputs of empirical equations, not hydrocode material models (see
:mod:`hvisph.materials` for those).
"""

from __future__ import annotations

from dataclasses import dataclass

from hvisph.shielding.validity import require_positive


@dataclass(frozen=True)
class TargetMaterial:
    """A target or rear-wall alloy: what Cour-Palais and the Whipple equations need of it."""

    name: str
    density_g_cm3: float
    brinell_hardness: float
    sound_speed_km_s: float
    yield_ksi: float

    def __post_init__(self) -> None:
        for field in ("density_g_cm3", "brinell_hardness", "sound_speed_km_s", "yield_ksi"):
            require_positive(f"{self.name}.{field}", getattr(self, field))


TARGET_MATERIALS: dict[str, TargetMaterial] = {
    m.name: m
    for m in (
        TargetMaterial("6061-T6", 2.70, 95.0, 5.05, 40.0),
        TargetMaterial("2024-T3", 2.77, 120.0, 5.11, 50.0),
        TargetMaterial("7075-T6", 2.80, 150.0, 5.04, 73.0),
        TargetMaterial("2219-T87", 2.84, 130.0, 5.10, 57.0),
    )
}


def target_material(material: str | TargetMaterial) -> TargetMaterial:
    """Look a target alloy up by name (case-insensitive, an ``Al`` prefix allowed), or pass one through."""
    if isinstance(material, TargetMaterial):
        return material
    key = str(material).strip().upper().removeprefix("AL").strip(" -")
    if key not in TARGET_MATERIALS:
        raise ValueError(f"target material = {material!r}: must be one of {', '.join(TARGET_MATERIALS)}")
    return TARGET_MATERIALS[key]
