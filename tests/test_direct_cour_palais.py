"""Direct impact against the Cour-Palais semi-infinite crater (issue 3): one coarse run in the default suite
(d/dx = 10, about 15 s), the series at d/dx = 20 slow (2-6 min per run on 2 cores).

Run the slow ones with ``python3 -m pytest -m slow tests/test_direct_cour_palais.py``. Reference depths are the
Cour-Palais / Christiansen equation (E. L. Christiansen et al., Handbook for Designing MMOD Protection,
NASA/TM-2009-214785 (2009), eq. 4-1): a 6 mm Al sphere into 6061-T6 at 7 km/s, P_inf = 12.17 mm
(tests/test_shielding_crater.py; docs/validation.md, "Direct impact vs Cour-Palais"); at 5 and 3 km/s the
equation scaled by (V/7)^(2/3), 9.72 and 6.92 mm.

What is compared: the depth of the void when the crater has stopped growing (``cavity_final_depth_mm``),
with the projectile's material that lines the floor counted as wall -- the crater of a recovered target,
the experiments the equation was fitted to. The target's own crater (``crater_depth_mm``, the SPC
model's metric, the paper's "rear wall" crater) lies below the lining: 1.16 x P_inf on average over
d/dx = 10-30 for the 6 mm sphere at 7 km/s, the void 1.11 x (docs/validation.md).

Resolution: d/dx = 20 (20 particles across the sphere, 0.3 mm); the 6 mm series over d/dx = 10-30 moves
by +-2.5% (void) without a trend. Tolerance 15%, the issue's.

Size: the continuum model (Mie-Grueneisen, Johnson-Cook with C = 0.002 on ln(rate)) is scale-invariant
up to the rate term, so P/d at a fixed d/dx must not change with the sphere's size. Between a 2 and a 6 mm
sphere the strain rate changes by 3x, the flow stress by C ln 3 = 0.2%; the crater floor is read to
about a quarter of a spacing (d/20 / 4 = 1.25% of d over a depth of 2.2 d: 0.6%) per run, so the
tolerance on the ratio of P/d is 3%. Cour-Palais' own d^(19/18) is an empirical size effect (6% from 2
to 6 mm) the continuum model does not have: the reason the smaller spheres sit further above it.
"""

import pytest

from hvisph.config import DirectConfig
from hvisph.simulation import run_direct

D_OVER_DX = 20


#: the default suite's coarse run: 10 particles across the sphere (0.6 mm), about 15 s on 2 cores
COARSE_D_OVER_DX = 10


def _direct(tmp_path, d_mm: float, v_km_s: float, d_over_dx: float = D_OVER_DX) -> dict:
    cfg = DirectConfig().with_overrides(**{
        "projectile.shape": "sphere", "projectile.d_mm": d_mm, "projectile.velocity_km_s": v_km_s,
        "resolution_mm": d_mm / d_over_dx, "t_end_us": 40.0, "output.figures": False,
        "output.out_dir": str(tmp_path / f"d{d_mm}v{v_km_s}"),
    })
    summary = run_direct(cfg)
    assert summary["status"] == "finished" and summary["stop_reason"] == "crater stopped growing"
    assert summary["energy_error"] < 1e-3
    return summary


def test_coarse_6mm_sphere_at_7_km_s_within_15_percent_of_cour_palais(tmp_path):
    """The default suite's full impact against an independent reference. At d/dx = 10 the slow series'
    void moves by +-2.5% from its d/dx = 20 value (module docstring), well inside the 15% tolerance, which is
    the slow tests' own; measured 1.10 x Cour-Palais (docs/validation.md)."""
    depth = _direct(tmp_path, 6.0, 7.0, COARSE_D_OVER_DX)["cavity_final_depth_mm"]
    assert depth == pytest.approx(12.17, rel=0.15)


@pytest.mark.slow
@pytest.mark.parametrize("v_km_s, p_inf_mm", [(7.0, 12.17), (5.0, 9.72), (3.0, 6.92)])
def test_6mm_sphere_crater_within_15_percent_of_cour_palais(tmp_path, v_km_s, p_inf_mm):
    summary = _direct(tmp_path, 6.0, v_km_s)
    depth = summary["cavity_final_depth_mm"]
    print(f"6 mm at {v_km_s} km/s: void {depth:.2f} mm = {depth / p_inf_mm:.3f} x Cour-Palais "
          f"(target's crater {summary['crater_depth_mm']:.2f} mm)")
    assert depth == pytest.approx(p_inf_mm, rel=0.15)


@pytest.mark.slow
def test_crater_depth_over_diameter_does_not_depend_on_size(tmp_path):
    ratios = [_direct(tmp_path, d, 7.0)["crater_depth_mm"] / d for d in (2.0, 6.0)]
    print(f"P/d at 2 and 6 mm: {ratios[0]:.3f}, {ratios[1]:.3f}")
    assert ratios[0] == pytest.approx(ratios[1], rel=0.03)
