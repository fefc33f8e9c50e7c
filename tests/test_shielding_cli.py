"""``hvisph ble`` commands and the ballistic-limit curve.

The CLI is checked on the same worked numbers as the library (tests/test_shielding_design.py,
test_shielding_limit.py and test_shielding_crater.py, which give their equations' sources),
to half a unit of the quoted last digit.
"""

import json
import math

import pytest
import typer
from typer.testing import CliRunner

from hvisph.cli.ble import register
from hvisph.shielding import ballistic_limit, ballistic_limit_curve, plot_ballistic_limit_curve

runner = CliRunner()


@pytest.fixture(scope="module")
def app():
    app = typer.Typer()

    @app.callback()
    def _root() -> None:
        """test root"""

    register(app)
    return app


def run_json(app, *args):
    result = runner.invoke(app, ["ble", *args, "--json"])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def test_design_json(app):
    out = run_json(app, "design", "--d-mm", "6", "--v-km-s", "7", "--standoff-mm", "15")
    assert out["bumper_thickness_mm"] == pytest.approx(1.50, abs=0.005)
    assert out["rear_wall_thickness_mm"] == pytest.approx(8.79, abs=0.005)
    assert any("S/d" in w for w in out["warnings"])  # S/d = 2.5 < 15


def test_design_json_oblique(app):
    # tw ~ Vn: 7/cos(45 deg) at 45 deg equals the normal 7 km/s wall, 3.40 mm at S = 100 mm
    v = f"{7.0 / math.cos(math.radians(45.0)):.12f}"
    out = run_json(app, "design", "--d-mm", "6", "--v-km-s", v, "--standoff-mm", "100", "--obliquity-deg", "45")
    assert out["rear_wall_thickness_mm"] == pytest.approx(3.40, abs=0.005)
    assert out["warnings"] == []


def test_limit_json(app):
    out = run_json(app, "limit", "--tb-mm", "1.5", "--tw-mm", "3", "--standoff-mm", "100", "--v-km-s", "7")
    assert out["critical_diameter_mm"] == pytest.approx(5.52, abs=0.005)
    assert out["regime"] == "hypervelocity"
    # hypervelocity dc ~ sigma^(1/3): at 70 ksi, 5.517 (70/40)^(1/3) = 6.651 mm
    strong = run_json(app, "limit", "--tb-mm", "1.5", "--tw-mm", "3", "--standoff-mm", "100", "--v-km-s", "7",
                      "--yield-ksi", "70")
    assert strong["critical_diameter_mm"] == pytest.approx(out["critical_diameter_mm"] * 1.75 ** (1 / 3), rel=1e-12)


def test_crater_json(app):
    out = run_json(app, "crater", "--d-mm", "6", "--v-km-s", "7")
    assert out["depth_mm"] == pytest.approx(12.17, abs=0.005)
    assert out["perforation_thickness_mm"] == pytest.approx(1.8 * out["depth_mm"], rel=1e-12)


def test_table_output_shows_values_and_warnings(app):
    result = runner.invoke(app, ["ble", "design", "--d-mm", "6", "--v-km-s", "7", "--standoff-mm", "15"])
    assert result.exit_code == 0, result.output
    assert "rear_wall_thickness_mm" in result.stdout and "8.787" in result.stdout
    assert "warning" in result.stdout


def test_bad_input_exits_2_with_the_rule(app):
    result = runner.invoke(app, ["ble", "crater", "--d-mm", "-6", "--v-km-s", "7"])
    assert result.exit_code == 2
    assert "d_mm" in result.output and "> 0" in result.output


def test_curve_command_writes_png(app, tmp_path):
    out = tmp_path / "curve.png"
    result = runner.invoke(app, ["ble", "curve", "--tb-mm", "1.5", "--tw-mm", "3", "--standoff-mm", "100",
                                 "--obliquity-deg", "0", "--obliquity-deg", "45", "--out", str(out)])
    assert result.exit_code == 0, result.output
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_curve_rows_are_the_pointwise_limit_and_boundaries_sit_at_vn_3_and_7(tmp_path):
    curve = ballistic_limit_curve(1.5, 3.0, 100.0, obliquities_deg=(0.0, 60.0, 70.0), n_points=30)
    assert curve.velocities_km_s[0] == 0.5 and curve.velocities_km_s[-1] == 15.0
    assert curve.critical_diameters_mm.shape == (3, 30)
    for i, angle in enumerate(curve.obliquities_deg):
        for j in (0, 13, 29):
            v = curve.velocities_km_s[j]
            expected = ballistic_limit(1.5, 3.0, 100.0, v, obliquity_deg=angle).critical_diameter_mm
            assert curve.critical_diameters_mm[i, j] == expected
    # V = Vn / cos(theta): 3 and 7 at 0 deg, 6 and 14 at 60 deg; 70 deg is evaluated at 65 deg
    assert curve.regime_boundaries_km_s[0] == pytest.approx((3.0, 7.0), rel=1e-12)
    assert curve.regime_boundaries_km_s[1] == pytest.approx((6.0, 14.0), rel=1e-12)
    cos65 = math.cos(math.radians(65.0))
    assert curve.regime_boundaries_km_s[2] == pytest.approx((3.0 / cos65, 7.0 / cos65), rel=1e-12)
    path = plot_ballistic_limit_curve(curve, tmp_path / "c.png")
    assert path.stat().st_size > 1000


def test_curve_refuses_bad_ranges():
    with pytest.raises(ValueError, match="v_max_km_s"):
        ballistic_limit_curve(1.5, 3.0, 100.0, v_min_km_s=5.0, v_max_km_s=2.0)
    with pytest.raises(ValueError, match="obliquities_deg"):
        ballistic_limit_curve(1.5, 3.0, 100.0, obliquities_deg=(95.0,))


def test_registered_on_the_hvisph_app():
    from hvisph.cli import app as hvisph_app

    result = runner.invoke(hvisph_app, ["ble", "--help"])
    assert result.exit_code == 0
    for command in ("design", "limit", "crater", "curve"):
        assert command in result.stdout
