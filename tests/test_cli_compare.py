"""``hvisph compare``: two ensemble study folders, Welch's test and the paired difference on numbers
worked by hand (the same samples as tests/test_studies_ensemble.py)."""

import json
import math

import pytest
from typer.testing import CliRunner

from hvisph.cli import app


def ensemble_folder(path, depths, failed_seed=None):
    """An ensemble study folder whose members (seeds 1..n) dug ``depths``; ``failed_seed`` failed."""
    path.mkdir()
    runs = [{"seed": k, "status": "finished", "crater_depth_mm": d} for k, d in enumerate(depths, start=1)]
    if failed_seed is not None:
        runs.append({"seed": failed_seed, "status": "failed", "crater_depth_mm": None})
    (path / "ensemble.json").write_text(json.dumps({"study": "ensemble", "runs": runs}))
    return path


def compare(*args):
    res = CliRunner().invoke(app, ["compare", *map(str, args), "--json"])
    assert res.exit_code == 0, res.output
    return json.loads(res.stdout)


def test_welch_and_paired_comparisons(tmp_path):
    a = ensemble_folder(tmp_path / "a", [1.0, 2.0, 3.0], failed_seed=4)    # the failed member is left out
    b = ensemble_folder(tmp_path / "b", [4.0, 6.0, 8.0])
    welch = compare(a, b)
    # means 2 and 6, s^2 = 1 and 4: SE^2 = 1/3 + 4/3, dof = (5/3)^2 / ((1/3)^2/2 + (4/3)^2/2) = 50/17
    assert welch["difference_mm"]["mean"] == pytest.approx(-4.0)
    assert welch["difference_mm"]["standard_error"] == pytest.approx(math.sqrt(5.0 / 3.0))
    assert welch["difference_mm"]["dof"] == pytest.approx(50.0 / 17.0)
    assert welch["ratio"] == pytest.approx(2.0 / 6.0) and welch["depth_mm"]["A"]["n"] == 3
    # paired: differences -3, -4, -5 -> mean -4, s = 1, SE 1/sqrt(3)
    paired = compare(a, b / "ensemble.json", "--paired")
    assert paired["difference_mm"]["mean"] == pytest.approx(-4.0)
    assert paired["difference_mm"]["standard_error"] == pytest.approx(1.0 / math.sqrt(3.0))
    text = CliRunner().invoke(app, ["compare", str(a), str(b)])
    assert text.exit_code == 0 and "A - B = -4.000" in text.output and "Welch" in text.output


def test_a_folder_that_is_no_ensemble_is_refused(tmp_path):
    b = ensemble_folder(tmp_path / "b", [4.0, 6.0, 8.0])
    res = CliRunner().invoke(app, ["compare", str(tmp_path), str(b)])
    assert res.exit_code == 2 and "is not an ensemble study" in res.output
    one = ensemble_folder(tmp_path / "one", [4.0])
    res = CliRunner().invoke(app, ["compare", str(one), str(b)])
    assert res.exit_code == 2 and "at least two" in res.output
