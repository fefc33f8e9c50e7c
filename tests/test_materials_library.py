"""Material model validation, packing and the material library."""

import copy
import math

import numpy as np
import pytest
from pydantic import BaseModel, ValidationError

from hvisph.materials import layout, library
from hvisph.materials.model import MaterialError, MaterialModel


def _data(name="al6061-t6"):
    return copy.deepcopy(library.load(name).model_dump())


def test_library_names_and_refusal():
    names = library.names()
    assert {"al6061-t6", "al2024-t4", "al-tillotson"} <= set(names)
    assert names == sorted(names)
    with pytest.raises(MaterialError) as exc:
        library.load("unobtainium")
    msg = str(exc.value)
    assert "unobtainium" in msg and all(n in msg for n in names)


def test_every_library_file_loads_cites_and_packs():
    for name in library.names():
        model = library.load(name)
        assert model.name == name
        assert model.sources and all(len(s) > 20 for s in model.sources)
        row = model.pack()
        assert row.shape == (layout.N_PARAMS,) and row.dtype == np.float64
        assert not np.any(np.isnan(row))


def test_al6061_pack_is_table_1_in_si():
    # seed paper Table 1 (kPa in the table: 2.6e7 kPa = 26 GPa, 3.24e5 kPa = 324 MPa, 1.14e5 kPa = 114 MPa),
    # density 2703 kg/m3 (Autodyn library)
    row = library.load("al6061-t6").pack()
    expected = {
        layout.EOS_KIND: layout.EOS_MIE_GRUNEISEN, layout.STRENGTH_KIND: layout.STRENGTH_JOHNSON_COOK,
        layout.FAILURE_KIND: layout.FAILURE_JOHNSON_COOK, layout.RHO0: 2703.0, layout.CV: 885.0,
        layout.T_REF: 293.0, layout.T_MELT: 925.0, layout.SHEAR_MODULUS: 2.6e7 * 1e3,
        layout.MG_C0: 5.24e3, layout.MG_S1: 1.4, layout.MG_GAMMA0: 1.97,
        layout.MG_TENSION: layout.MG_TENSION_HUGONIOT,
        layout.JC_A: 3.24e5 * 1e3, layout.JC_B: 1.14e5 * 1e3, layout.JC_N: 0.42, layout.JC_C: 0.002,
        layout.JC_M: 1.34, layout.JC_EPSDOT0: 1.0,
        layout.JCF_D1: -0.77, layout.JCF_D2: 1.45, layout.JCF_D3: -0.47, layout.JCF_D4: 0.0,
        layout.JCF_D5: 1.6, layout.JCF_EPSDOT0: 1.0,
    }
    for col, value in expected.items():
        assert row[col] == pytest.approx(value, rel=1e-15), col
    assert row[layout.P_MIN] == -math.inf          # Table 1 sets no spall cut-off
    tillotson_cols = range(layout.TIL_A, layout.TIL_BETA + 1)
    assert all(row[c] == 0.0 for c in tillotson_cols)


def test_al2024_and_tillotson_pack():
    row = library.load("al2024-t4").pack()
    # docs/materials.md, "Constants" and "Where each constant comes from", al2024-t4 (survey values, [R])
    assert (row[layout.RHO0], row[layout.MG_C0], row[layout.MG_S1], row[layout.MG_GAMMA0]) == (
        2785.0, 5328.0, 1.338, 2.0)
    assert row[layout.SHEAR_MODULUS] == pytest.approx(27.6e9)
    assert row[layout.T_MELT] == 775.0 and row[layout.JC_B] == pytest.approx(426e6)
    till = library.load("al-tillotson").pack()
    # Melosh 1989 aluminium, E_iv = 3.0 and E_cv = 13.9 MJ/kg
    assert till[layout.EOS_KIND] == layout.EOS_TILLOTSON
    assert till[layout.STRENGTH_KIND] == layout.STRENGTH_NONE and till[layout.SHEAR_MODULUS] == 0.0
    assert till[layout.FAILURE_KIND] == layout.FAILURE_NONE
    assert till[layout.TIL_A] == pytest.approx(75.2e9) and till[layout.TIL_B] == pytest.approx(65e9)
    assert (till[layout.TIL_E0], till[layout.TIL_EIV], till[layout.TIL_ECV]) == (5e6, 3e6, 13.9e6)
    cols = (layout.TIL_SMALL_A, layout.TIL_SMALL_B, layout.TIL_ALPHA, layout.TIL_BETA)
    assert tuple(till[c] for c in cols) == (0.5, 1.63, 5.0, 5.0)


def test_pack_table_rows_in_order():
    table = library.pack_table(["al2024-t4", "al6061-t6", "al2024-t4"])
    assert table.shape == (3, layout.N_PARAMS)
    np.testing.assert_array_equal(table[1], library.load("al6061-t6").pack())
    np.testing.assert_array_equal(table[0], table[2])
    with pytest.raises(MaterialError):
        library.pack_table([])


def test_min_pressure_and_elastic_kind_pack():
    data = _data()
    data["eos"]["min_pressure_gpa"] = -1.2
    data["strength"] = {"kind": "elastic", "shear_modulus_gpa": 26.0}
    data["failure"] = {"kind": "none"}
    row = MaterialModel.model_validate(data).pack()
    assert row[layout.P_MIN] == pytest.approx(-1.2e9)
    assert row[layout.STRENGTH_KIND] == layout.STRENGTH_ELASTIC and row[layout.SHEAR_MODULUS] == 26e9
    assert row[layout.FAILURE_KIND] == layout.FAILURE_NONE


@pytest.mark.parametrize("path, value, words", [
    (("density_kg_m3",), -5.0, ["density_kg_m3", "-5.0", "greater than or equal to 10"]),
    (("density_kg_m3",), 2.7, ["density_kg_m3", "2.7", "greater than or equal to 10"]),   # g/cm3 typo
    (("eos", "c1_m_s"), 0.0, ["c1_m_s", "0.0", "greater than or equal to 100"]),
    (("strength", "shear_modulus_gpa"), 26e9, ["shear_modulus_gpa", "26000000000.0", "less than or equal"]),
    (("strength", "yield_mpa"), float("nan"), ["yield_mpa", "finite"]),
    (("thermal", "melt_temperature_k"), 250.0, ["melt_temperature_k = 250.0", "reference_temperature_k"]),
    (("failure", "d1"), -2.0, ["d1 + d2", "-0.55", "positive"]),
    (("eos", "tension"), "cubic", ["tension", "cubic", "'hugoniot' or 'linear'"]),
    (("eos", "kind"), "ideal-gas", ["eos", "ideal-gas", "mie-grueneisen"]),
    (("eos", "min_pressure_gpa"), 1.0, ["min_pressure_gpa", "1.0", "less than or equal to 0"]),
    (("sources",), [], ["sources", "at least 1"]),
])
def test_validation_errors_name_field_value_rule(path, value, words):
    data = _data()
    target = data
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    with pytest.raises(MaterialError) as exc:
        MaterialModel.from_mapping(data, source="test.toml")
    msg = str(exc.value)
    assert "test.toml" in msg
    for w in words:
        assert w in msg, (w, msg)


def test_tillotson_energy_order_and_extra_keys():
    data = _data("al-tillotson")
    data["eos"]["e_cv_mj_kg"] = 2.0
    with pytest.raises(MaterialError, match=r"e_cv_mj_kg = 2.0 must be above e_iv_mj_kg = 3.0"):
        MaterialModel.from_mapping(data)
    data = _data()
    data["strength"]["yield_strength_mpa"] = 324.0  # misspelled key
    expected = r"strength.johnson-cook.yield_strength_mpa = 324.0: Extra inputs"
    with pytest.raises(MaterialError, match=expected):
        MaterialModel.from_mapping(data)


def test_plain_pydantic_model_raises_validation_error():
    # the general config layer wraps pydantic errors itself: the model must stay a plain BaseModel
    assert issubclass(MaterialModel, BaseModel)
    data = _data()
    data["density_kg_m3"] = -1.0
    with pytest.raises(ValidationError):
        MaterialModel.model_validate(data)


def test_load_file_reports_bad_toml(tmp_path):
    bad = tmp_path / "broken.toml"
    bad.write_text("name = \n")
    with pytest.raises(MaterialError, match="broken.toml: not valid TOML"):
        library.load_file(bad)
    good = tmp_path / "mine.toml"
    good.write_text((library.DATA_DIR / "al6061-t6.toml").read_text().replace("density_kg_m3 = 2703.0",
                                                                                "density_kg_m3 = 2700.0"))
    assert library.load_file(good).density_kg_m3 == 2700.0


def test_material_profiles():
    """The paper profile is the plain Johnson-Cook model: no spall, no triaxiality clip; the default keeps
    every section; an unknown profile is refused by name."""
    from hvisph.materials import layout
    from hvisph.materials.model import MaterialError

    default = library.pack_table(["al6061-t6"])[0]
    paper = library.pack_table(["al6061-t6"], "paper")[0]
    assert default[layout.SPALL_KIND] == layout.SPALL_PRINCIPAL_STRESS and default[layout.SPALL_STRESS] == 1.2e9
    assert default[layout.JCF_MAX_TRIAXIALITY] == 1.0
    assert paper[layout.SPALL_KIND] == layout.SPALL_NONE and paper[layout.JCF_MAX_TRIAXIALITY] == float("inf")
    differ = np.nonzero(default != paper)[0]
    assert set(differ) == {layout.SPALL_KIND, layout.SPALL_STRESS, layout.JCF_MAX_TRIAXIALITY}
    with pytest.raises(MaterialError, match="profile 'papr'"):
        library.load("al6061-t6").pack("papr")
