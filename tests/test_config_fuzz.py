"""Property-based fuzz of the config models (issue 20): every TOML document is either accepted or refused with
the offending field named, never a traceback.

Four strategies make the documents: fully random tables (any TOML value: strings, integers and floats of any
size, nan and inf, booleans, dates and times, arrays, nested tables; keys mixing the models' field names with
arbitrary text); tables of a model's own keys with random values; structure-aware mutations of each model's
defaults (keys deleted, wrong types, numbers scaled or out of range, unknown keys and materials, empty strings);
and L/D written as text ("5/3", "0/0", "1/0", "-1/3", ...). The property, for every model of a run or a study:

* loading the file gives a config, which must be usable: its TOML and JSON forms load back to the same
  config hash (what a run folder and a sweep rely on), every integer within TOML's 64-bit range;
* or it raises :class:`ConfigError` whose every line starts with a field path (of the model or of the
  document) and which names a key of the document; the CLI of that model then exits with code 2 printing
  those lines and no traceback (only refused documents go to the CLI, so nothing is ever run).

Any other exception fails the test. Examples are derandomized so that CI sees the same documents every time.
"""

from __future__ import annotations

import datetime
import io
import json
import math
import re
import tomllib
import typing
from contextlib import redirect_stderr, redirect_stdout

import pytest
import typer
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import BaseModel

from hvisph.cli import app
from hvisph.config import ConfigError, DirectConfig, SPCConfig, WhippleConfig
from hvisph.config.base import INT64_RANGE
from hvisph.config.toml_text import dumps, toml_key, toml_value
from hvisph.studies.study_config import (
    CalibrationStudyConfig,
    ConvergenceStudyConfig,
    EnsembleStudyConfig,
    EquivalenceStudyConfig,
    SizingStudyConfig,
)

#: the command line of each model whose TOML file the CLI loads (the file path is appended)
CLI_COMMANDS: dict[type[BaseModel], list[str]] = {
    SPCConfig: ["spc", "--config"],
    WhippleConfig: ["whipple", "--config"],
    DirectConfig: ["direct", "--config"],
    EquivalenceStudyConfig: ["equivalence"],
}
#: the click command of the CLI, built once (typer's CliRunner builds it on every call, 30 ms each)
CLI = typer.main.get_command(app)
RUN_MODELS = (SPCConfig, WhippleConfig, DirectConfig)
MODELS = (*CLI_COMMANDS, ConvergenceStudyConfig, SizingStudyConfig, EnsembleStudyConfig, CalibrationStudyConfig)

FUZZ = settings(max_examples=250, deadline=None, derandomize=True, database=None,
                suppress_health_check=[HealthCheck.too_slow])


# --- a TOML writer for any document: the project's for keys and scalars, plus what it refuses by design ------
def toml_document(doc: dict[str, typing.Any]) -> str:
    """TOML text of ``doc``: one ``key = value`` line per top-level key, nested tables written inline."""
    return "".join(f"{toml_key(k)} = {_toml_value(v)}\n" for k, v in doc.items())


def _toml_value(value: typing.Any) -> str:
    if isinstance(value, dict):
        return "{" + ", ".join(f"{toml_key(k)} = {_toml_value(v)}" for k, v in value.items()) + "}"
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)  # nan, inf, -inf
    if isinstance(value, (datetime.date, datetime.time)):
        return value.isoformat()
    return toml_value(value)


# --- strategies ----------------------------------------------------------------------------------------------
def _submodels(annotation: typing.Any) -> list[type[BaseModel]]:
    candidates = (annotation, *typing.get_args(annotation))
    return [c for c in candidates if isinstance(c, type) and issubclass(c, BaseModel)]


def _model_paths(model: type[BaseModel], prefix: str = "") -> set[str]:
    """Dotted paths of every field of ``model``, nested models included."""
    paths = set()
    for name, field in model.model_fields.items():
        paths.add(prefix + name)
        for sub in _submodels(field.annotation):
            paths |= _model_paths(sub, f"{prefix}{name}.")
    return paths


def _literals(annotation: typing.Any) -> set[str]:
    """The choices of every ``Literal[...]`` in ``annotation`` and in the models nested in it."""
    if typing.get_origin(annotation) is typing.Literal:
        return set(typing.get_args(annotation))
    found = set().union(*(_literals(a) for a in typing.get_args(annotation)))
    for sub in _submodels(annotation):
        found |= set().union(*(_literals(f.annotation) for f in sub.model_fields.values()))
    return found


FIELD_NAMES = sorted({path.split(".")[-1] for m in MODELS for path in _model_paths(m)})
LITERALS = sorted(set().union(*(_literals(m) for m in MODELS)))

#: L/D written as text: the fractions the paper uses and the ways a fraction can go wrong
LD_TEXTS = ["5/3", " 5 / 3 ", "2", "1.5", "0/0", "1/0", "-1/3", "0/3", "5/3/1", "1e400", "nan", "inf", "", "abc",
            "9" * 400 + "/1", "1/" + "9" * 400, "１/３"]
STRINGS = st.sampled_from(["", " ", *LITERALS, "al6061-t6", "unobtainium", "tcp://head:8786", "runs/x",
                           *LD_TEXTS]) | st.text(max_size=12)
NUMBERS = st.sampled_from([0, -1, 1, 3, 2**63 - 1, 2**63, -(2**63) - 1, 10**400, 0.0, -0.0, 5e-324, 1e-300, 0.5,
                           0.999999, 1.0, 1.3, 90.0, 100.0, 1e6, 1e308, -1e308, math.inf, -math.inf, math.nan])
SCALARS = (STRINGS | NUMBERS | st.integers() | st.floats() | st.booleans() | st.dates()
           | st.datetimes(timezones=st.none() | st.just(datetime.timezone.utc)) | st.times())
KEYS = st.sampled_from(FIELD_NAMES) | st.text(max_size=8)
VALUES = st.recursive(SCALARS, lambda inner: st.lists(inner, max_size=4) | st.dictionaries(KEYS, inner, max_size=4),
                      max_leaves=12)
RANDOM_DOCS = st.dictionaries(KEYS, VALUES, max_size=6)
#: factors of the "scale" mutation: sign flips, zero, and numbers that overflow or underflow what they derive
SCALE_FACTORS = [-1, 0, 0.1, 0.5, 1.5, 2, 10, 1000, 10**20, 1e300, 1e-300]


def _like(default: typing.Any) -> st.SearchStrategy:
    """Values of the type of a field's ``default``, to get past its type check to its range and the rules."""
    if isinstance(default, bool):
        return st.booleans()
    if isinstance(default, int):
        return st.integers() | NUMBERS | st.sampled_from([default * f for f in SCALE_FACTORS])
    if isinstance(default, float):
        return st.floats() | NUMBERS | st.sampled_from([default * f for f in SCALE_FACTORS])
    if isinstance(default, str):
        return STRINGS
    return st.lists(NUMBERS | STRINGS, max_size=5) if isinstance(default, tuple) else SCALARS


def shaped_docs(cfg: BaseModel) -> st.SearchStrategy[dict[str, typing.Any]]:
    """Documents with up to three of the keys of ``cfg``'s model, each with a value like its default in ``cfg``
    or any value (a nested model's: a shaped table); few keys, so that documents are often accepted or get as
    far as the rules between fields."""
    values = {}
    for name, field in type(cfg).model_fields.items():
        default, subs = getattr(cfg, name), _submodels(field.annotation)
        if subs:
            values[name] = shaped_docs(default if isinstance(default, BaseModel) else subs[0]()) | VALUES
        else:
            values[name] = _like(default) | VALUES
    keys = st.lists(st.sampled_from(list(values)), max_size=3, unique=True)
    return keys.flatmap(lambda chosen: st.fixed_dictionaries({k: values[k] for k in chosen}))


SHAPED_DOCS = st.one_of(*(st.tuples(st.just(m), shaped_docs(m())) for m in MODELS))


def _default_doc(model: type[BaseModel], complete: bool) -> dict[str, typing.Any]:
    """The default config of ``model`` as a document: ``complete``, with the derived values (as a run folder's
    config.toml), or as a user writes it, without them."""
    cfg = model()
    return cfg.to_toml_dict() if complete else _without_derived(cfg, cfg.to_toml_dict())


def _without_derived(cfg: BaseModel, data: dict[str, typing.Any]) -> dict[str, typing.Any]:
    """``data`` (``cfg`` dumped) less the values filled from others (default None and not given)."""
    for name, field in type(cfg).model_fields.items():
        value = getattr(cfg, name)
        if field.default is None and name not in cfg.model_fields_set:
            data.pop(name, None)
        elif isinstance(value, BaseModel):
            _without_derived(value, data[name])
    return data


def _paths(node: typing.Any, prefix: tuple = ()) -> list[tuple]:
    """Paths (tuples of keys and list indices) to every table, array and value under ``node``, itself first."""
    found = [prefix]
    if isinstance(node, dict):
        for key, value in node.items():
            found += _paths(value, prefix + (key,))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            found += _paths(value, prefix + (index,))
    return found


def _get(doc: typing.Any, path: tuple) -> typing.Any:
    for part in path:
        doc = doc[part]
    return doc


#: the mutations of a default document, numbers (the ranges and the rules between fields) most often
MUTATIONS = ["scale", "scale", "scale", "number", "number", "delete", "value", "string", "unknown_key", "table"]


@st.composite
def mutated_docs(draw) -> tuple[type[BaseModel], dict[str, typing.Any]]:
    """A model and a default document of it with one to three mutations, each at a random place it applies to."""
    model = draw(st.sampled_from(MODELS))
    doc = _default_doc(model, complete=draw(st.booleans()))
    for _ in range(draw(st.integers(1, 3))):
        mutation = draw(st.sampled_from(MUTATIONS))
        kind = {"scale": _is_number, "unknown_key": lambda v: isinstance(v, dict)}.get(mutation, lambda v: True)
        places = [p for p in _paths(doc) if kind(_get(doc, p)) and (p or mutation == "unknown_key")]
        if not places:
            continue
        path = draw(st.sampled_from(places))
        if mutation == "unknown_key":
            _get(doc, path)[draw(KEYS)] = draw(SCALARS)
            continue
        parent, key = _get(doc, path[:-1]), path[-1]
        if mutation == "delete":
            del parent[key]
        elif mutation == "scale":
            parent[key] *= draw(st.sampled_from(SCALE_FACTORS))
        else:
            parent[key] = draw({"value": VALUES, "number": NUMBERS, "string": STRINGS,
                                "table": st.dictionaries(KEYS, SCALARS, max_size=2)}[mutation])
    return model, doc


def _is_number(value: typing.Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


@st.composite
def ld_docs(draw) -> tuple[type[BaseModel], dict[str, typing.Any]]:
    """A model's document with each L/D it holds (``projectile.ld``, a study's ``spc.projectile.ld`` and the
    equivalence study's ``ld`` list) written as text, for a cylinder or a sphere."""
    model = draw(st.sampled_from(MODELS))
    projectile = {"ld": draw(st.sampled_from(LD_TEXTS)), "shape": draw(st.sampled_from(["cylinder", "sphere"]))}
    doc: dict[str, typing.Any] = {"projectile": projectile}
    if model not in RUN_MODELS:
        doc = {"spc": doc}
    if model is EquivalenceStudyConfig:
        doc["ld"] = draw(st.lists(st.sampled_from(LD_TEXTS) | NUMBERS, min_size=0, max_size=4))
    return model, doc


# --- the property --------------------------------------------------------------------------------------------
def _dotted(path: tuple) -> str:
    """``path`` as the errors write it: a TOML dotted key."""
    return ".".join(toml_key(str(part)) for part in path)


def assert_names_fields(exc: ConfigError, model: type[BaseModel], doc: dict[str, typing.Any]) -> None:
    """Each problem line starts with ``path = `` for a field path of the model or a path of the document, and
    some line names a key of the document (its path, or the key as a word of a cross-field rule)."""
    paths = _paths(doc)[1:]
    doc_paths = {_dotted(p) for p in paths}
    known = doc_paths | _model_paths(model)
    for line in exc.problems:
        assert any(line.startswith(p + " = ") for p in known), f"problem names no field: {line!r}"
    words = {str(p[-1]) for p in paths if re.fullmatch(r"\w+", str(p[-1]))}
    named = any(line.startswith(p + " = ") for line in exc.problems for p in doc_paths) or any(
        re.search(rf"\b{re.escape(w)}\b", line) for line in exc.problems for w in words)
    assert named, f"no problem names a key of the document: {exc.problems}"


def _ints(node: typing.Any) -> list[int]:
    if isinstance(node, dict):
        return [i for v in node.values() for i in _ints(v)]
    if isinstance(node, list):
        return [i for v in node for i in _ints(v)]
    return [node] if type(node) is int else []


def assert_usable(cfg: BaseModel, model: type[BaseModel], tmp_file) -> None:
    """An accepted config reloads from its JSON form (a sweep's) and, for a run, from its TOML (a run
    folder's) to the same hash; its integers fit TOML's (and the solver's) 64 bits."""
    data = cfg.to_toml_dict()
    assert all(INT64_RANGE[0] <= i <= INT64_RANGE[1] for i in _ints(data)), data
    again = model.from_dict(json.loads(json.dumps(data, allow_nan=False)))
    assert again.config_hash() == cfg.config_hash()
    if model in RUN_MODELS:
        tmp_file.write_text(cfg.to_toml(), encoding="utf-8")
        assert model.from_toml(tmp_file).config_hash() == cfg.config_hash()


def assert_cli_refuses(model: type[BaseModel], path, exc: ConfigError) -> None:
    """The model's command exits with code 2 and prints the problems, one per line (any other exception
    propagates and fails the test: it is the traceback a user would see)."""
    printed = io.StringIO()
    with redirect_stdout(printed), redirect_stderr(printed), pytest.raises(SystemExit) as exit_info:
        CLI.main([*CLI_COMMANDS[model], str(path)], prog_name="hvisph")
    assert exit_info.value.code == 2, printed.getvalue()
    lines = {line.removeprefix("  ") for line in printed.getvalue().splitlines()}
    assert all(problem in lines for problem in exc.problems), (exc.problems, printed.getvalue())


def check(model: type[BaseModel], doc: dict[str, typing.Any], folder) -> None:
    """The property (module docstring) for one document."""
    path = folder / "config.toml"
    path.write_text(toml_document(doc), encoding="utf-8")
    try:
        cfg = model.from_toml(path)
    except ConfigError as exc:
        assert_names_fields(exc, model, doc)
        if model in CLI_COMMANDS:
            assert_cli_refuses(model, path, exc)
    else:
        assert_usable(cfg, model, folder / "reloaded.toml")


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """One folder for the documents of every example (each example overwrites its file)."""
    return tmp_path_factory.mktemp("fuzz")


@FUZZ
@given(model=st.sampled_from(MODELS), doc=RANDOM_DOCS)
def test_random_documents_are_accepted_or_refused_by_field(folder, model, doc):
    check(model, doc, folder)


@FUZZ
@given(case=SHAPED_DOCS)
def test_documents_of_the_models_keys_are_accepted_or_refused_by_field(folder, case):
    check(*case, folder)


@FUZZ
@given(case=mutated_docs())
def test_mutated_defaults_are_accepted_or_refused_by_field(folder, case):
    check(*case, folder)


@FUZZ
@given(case=ld_docs())
def test_ld_as_text_is_accepted_or_refused_by_field(folder, case):
    check(*case, folder)


def test_toml_writer_of_the_fuzz_reads_back():
    """The documents are the ones meant: the writer above round-trips every kind of TOML value."""
    doc = {"a b": {"c": [1, 2.5, "x\x7f\n", True, {"d": datetime.date(2000, 1, 2)}]}, "": -0.0,
           "t": datetime.time(1, 2, 3, 4), "dt": datetime.datetime(1, 2, 3, 4, 5, 6, tzinfo=datetime.timezone.utc),
           "big": 10**400, "inf": -math.inf}
    assert tomllib.loads(toml_document(doc)) == doc


# --- regressions: one per finding of the fuzz (and of probing the inputs it is built from) -----------------------
def _refusal(model: type[BaseModel], data: dict[str, typing.Any]) -> list[str]:
    with pytest.raises(ConfigError) as info:
        model.from_dict(data)
    return info.value.problems


def test_ld_fraction_too_large_for_a_float_is_refused_by_field():
    """``"999...9/1"`` (400 digits) raised OverflowError from float(Fraction)."""
    [problem] = _refusal(SPCConfig, {"projectile": {"ld": "9" * 400 + "/1"}})
    assert problem.startswith("projectile.ld = '999") and problem.endswith("the fraction p/q is too large for a number")


def test_ld_fraction_with_too_many_digits_is_refused_without_python_advice():
    """A 5000-digit p was refused with int()'s advice to call sys.set_int_max_str_digits()."""
    [problem] = _refusal(SPCConfig, {"projectile": {"ld": "9" * 5000 + "/1"}})
    assert problem.startswith("projectile.ld = ") and problem.endswith("p and q of a fraction p/q have too many digits")


@pytest.mark.parametrize("key, shown", [("", '""'), ("a b", '"a b"'), ("a.b", '"a.b"'), ("a\nb", r'"a\nb"'),
                                        ("\x85", r'"\U00000085"')])
def test_key_that_is_not_bare_is_named_quoted_on_one_line(key, shown):
    """An unknown key was named raw: an empty key gave a line starting `` = ``, a line break split the line."""
    [problem] = _refusal(WhippleConfig, {"bumper": {key: 1}})
    assert problem.startswith(f"bumper.{shown} = 1: unknown key") and len(problem.splitlines()) == 1


def test_dumps_escapes_unprintable_characters_in_keys_and_strings():
    """A DEL in a key was written raw (TOML refuses it); C1 controls and line separators stay on their line."""
    table = {"\x7f\x85": "a\x85b\u2028c\x7f"}
    text = dumps(table)
    assert tomllib.loads(text) == table and text.rstrip("\n").isprintable()


@pytest.mark.parametrize("model, data, field", [
    (EnsembleStudyConfig, {"members": 2**63}, "members"),
    (SPCConfig, {"numerics": {"threads": 2**70}}, "numerics.threads"),
    (DirectConfig, {"numerics": {"checkpoint_every_steps": 10**30}}, "numerics.checkpoint_every_steps"),
])
def test_integer_outside_64_bits_is_refused_by_field(model, data, field):
    """Integers beyond TOML's 64 bits were accepted (tomllib reads them; the solver's int64 does not)."""
    [problem] = _refusal(model, data)
    assert problem.startswith(f"{field} = ") and problem.endswith("must be a 64-bit integer (TOML's range, "
                                                                  "-2**63 to 2**63 - 1)")
    assert EnsembleStudyConfig.from_dict({"members": 2**63 - 1}).members == 2**63 - 1


def test_direct_default_target_size_overflow_is_refused_naming_d_mm():
    """``d_mm = 1e308`` was accepted with an infinite derived target size, which no run folder can write."""
    [problem] = _refusal(DirectConfig, {"projectile": {"d_mm": 1e308}})
    assert problem == ("projectile.d_mm = 1e+308: too large for the default target size 8 x d_mm (it overflows): "
                       "give target_depth_mm and target_radius_mm")
    given = DirectConfig.from_dict({"projectile": {"d_mm": 1e308}, "target_depth_mm": 1e308,
                                    "target_radius_mm": 1e308})
    assert math.isfinite(given.target_depth_mm) and given.to_toml()


def test_file_not_utf8_is_refused_with_line(tmp_path):
    """Bytes that are not UTF-8 raised UnicodeDecodeError."""
    path = tmp_path / "latin1.toml"
    path.write_bytes("t_end_us = 40.0\n# 40 \u00b5s\n".encode("latin-1"))
    with pytest.raises(ConfigError, match=r"latin1\.toml: not UTF-8 text, as TOML must be \(byte 0xb5 at line 2\)"):
        SPCConfig.from_toml(path)


def test_integer_longer_than_int_digit_limit_is_refused_with_line(tmp_path):
    """An integer of more than 4300 digits raised int()'s ValueError out of tomllib."""
    path = tmp_path / "long.toml"
    path.write_text("t_end_us = 40.0\n[numerics]\nthreads = " + "1" * 5000 + "\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"TOML syntax error: an integer of more than \d+ digits .*\(at line 3\)"):
        SPCConfig.from_toml(path)


def test_integer_too_long_to_print_is_shown_by_size(tmp_path):
    """A hexadecimal integer of 5000 digits is read, but printing it in the message raised ValueError."""
    path = tmp_path / "hex.toml"
    path.write_text("[numerics]\nthreads = 0x" + "f" * 5000 + "\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"numerics\.threads = <an integer of 20000 bits>: .*64-bit integer"):
        SPCConfig.from_toml(path)


def test_long_value_is_cut_in_the_problem_line():
    """A value was shown whole (a 400-digit L/D, a long string): cut in the middle with its length, the rule at
    the line's end stays in sight."""
    [problem] = _refusal(SPCConfig, {"output": {"x": "y" * 1000}})
    assert re.fullmatch(r"output\.x = 'y{59}\.\.\.y{11}' \(1002 characters\): unknown key; allowed keys: .*", problem)


def test_config_folder_is_refused_by_the_cli_not_a_traceback(tmp_path):
    """``hvisph spc --config FOLDER`` raised IsADirectoryError."""
    printed = io.StringIO()
    with redirect_stdout(printed), redirect_stderr(printed), pytest.raises(SystemExit) as exit_info:
        CLI.main(["spc", "--config", str(tmp_path)], prog_name="hvisph")
    assert exit_info.value.code == 2
    assert f"{tmp_path}: cannot read the config file: Is a directory" in printed.getvalue()
