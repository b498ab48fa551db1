"""One strict validator (arbiter_core.validation) for the schema, create_* and the CLI:
bools and strings are not numbers, a flag is a real bool; each case one input error."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import arbiter_core as ac
from arbiter_core.validation import check_antigen_indices, check_flag, check_index, check_number

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("value", [True, False, np.bool_(True), "0.5", "1", b"1", None, [1.0], float("nan"), float("inf")])
def test_check_number_refuses_what_is_not_a_finite_number(value):
    with pytest.raises(ac.ArbiterInputError, match=r"^x: expected a (finite )?number"):
        check_number("x", value)


@given(st.one_of(st.integers(-10**6, 10**6), st.floats(-1e6, 1e6, allow_nan=False), st.integers(0, 9).map(np.int64)))
def test_check_number_takes_every_real_number_as_a_float(value):
    out = check_number("x", value)
    assert isinstance(out, float) and out == float(value)


@pytest.mark.parametrize("value", [0, 1, "no", "false", None])
def test_a_flag_is_a_real_bool(value):
    with pytest.raises(ac.ArbiterInputError, match="x: expected true or false"):
        check_flag("x", value)


@pytest.mark.parametrize("value", [True, -1, 3, 1.0, "1"])
def test_check_index(value):
    with pytest.raises(ac.ArbiterInputError, match="out of range, expected 0..2"):
        check_index("i", value, 3)


@pytest.mark.parametrize("value", ["56", [5, True], [5, -1], 5, [5, 6.0]])
def test_antigen_indices(value):
    with pytest.raises(ac.ArbiterInputError, match="stall_antigens"):
        check_antigen_indices("stall_antigens", value)


@pytest.mark.parametrize("make, message", [
    (lambda: ac.create_arbiter("memory", similar=True), "similar: expected a finite number, got a boolean True"),
    (lambda: ac.create("reinforcer", "pioneer-rl", collision_fails="no"), "collision_fails: expected true or false"),
    (lambda: ac.reinforce(ac.ImmuneNetwork(np.full((16, 8), 0.5)), ac.Selection(0, 0), dominant=7, tau="0.1"),
     "tau: expected a finite number, got a string"),
    (lambda: ac.reinforce(ac.ImmuneNetwork(np.full((16, 8), 0.5)), True, dominant=7, tau=0.1), "chosen:"),
    (lambda: ac.Presentation.by_priority({3, 7}, (1, 2)), "presenting: antigen 3 has no priority"),
    (lambda: ac.create_arbiter("idiotypic", b="80"), "b: expected a finite number, got a string"),
    (lambda: ac.create_arbiter("R8", stall_antigens=[5, True]), r"stall_antigens\[1\]"),
    (lambda: ac.create_arbiter("memory", stall_antigens="56"), "stall_antigens: expected a list"),
])
def test_each_bad_value_is_one_input_error_naming_it(make, message):
    with pytest.raises(ac.ArbiterInputError, match=message) as info:
        make()
    assert "\n" not in str(info.value)


def test_a_string_set_where_a_number_belongs_fails_validate(tmp_path):
    done = subprocess.run([sys.executable, "-m", "arbiter_core.cli", "validate", str(ROOT / "examples" / "paper.yaml"),
                           "--set", 'systems.I_D.params.b="80"'], capture_output=True, text=True)
    assert done.returncode == 2, done.stdout
    assert done.stderr.startswith("arbiter validate: error: --set systems.I_D.params.b=\"80\": ")
    assert "b: expected a finite number, got a string '80'" in done.stderr and done.stderr.count("\n") == 1


# -- one validator: the schema, the worlds and every plugin use these checks -------------------------

SOURCES = [ROOT / "arbiter_core", ROOT / "plugins", ROOT / "sims"]
VALIDATION = ROOT / "arbiter_core" / "validation.py"


def test_no_hand_written_number_check_outside_the_validator():
    """``isinstance(x, bool) or not isinstance(x, (int, float))`` and the like: each is a
    second opinion on what a number is; :mod:`arbiter_core.validation` has the one."""
    import re
    pattern = re.compile(r"isinstance\([^)]*\bbool\b")
    found = [f"{path.relative_to(ROOT)}:{n}: {line.strip()}"
             for folder in SOURCES for path in sorted(folder.rglob("*.py")) if path != VALIDATION
             for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1) if pattern.search(line)]
    assert not found, "\n".join(found)


@pytest.mark.parametrize("value, kind", [(None, "null"), ({}, "an empty mapping"), ([], "an empty list"),
                                         ("", "an empty string"), ({"a": 1}, "a mapping"), (True, "a boolean"),
                                         (2.5, "a number"), (3, "an integer"), ("x", "a string")])
def test_kind_of_says_what_a_value_is(value, kind):
    from arbiter_core.validation import kind_of
    assert kind_of(value) == kind


@pytest.mark.parametrize("value", [True, np.bool_(False), 1.0, "1", None, np.float64(2.0)])
def test_check_integer_refuses_what_is_not_an_integer(value):
    from arbiter_core.validation import check_integer
    with pytest.raises(ac.ArbiterInputError, match=r"^n: expected an integer, got "):
        check_integer("n", value)


@given(st.one_of(st.integers(0, 10**9), st.integers(0, 9).map(np.int64)))
def test_check_integer_takes_every_integer_as_an_int(value):
    from arbiter_core.validation import check_integer
    out = check_integer("n", value, low=0)
    assert type(out) is int and out == value


@pytest.mark.parametrize("field, check, text, options", [
    ("integer_field", "check_integer", "x: 2.5", {"minimum": 1}),
    ("integer_field", "check_integer", "x: 0", {"minimum": 1}),
    ("number_field", "check_number", "x: yes", {}),
    ("number_field", "check_number", "x: .nan", {}),
    ("number_field", "check_number", "x: 0", {"positive": True}),
    ("number_field", "check_number", "x: 7", {"maximum": 5}),
    ("flag_field", "check_flag", "x: 1", {}),
])
def test_the_schema_fields_are_the_validator_with_a_position(field, check, text, options):
    from arbiter_core import validation
    from arbiter_core.experiments import schema
    data, src = schema.parse_yaml("\n" + text + "\n", "f.yaml")
    with pytest.raises(schema.ConfigError) as positioned:
        getattr(schema, field)(src, data["x"], ("x",), **options)
    translate = {"minimum": "low", "maximum": "high"}
    kwargs = {translate.get(k, k): v for k, v in options.items() if k != "positive"}
    if options.get("positive"):
        kwargs.update(low=0.0, strict_low=True)
    with pytest.raises(ac.ArbiterInputError) as plain:
        getattr(validation, check)("x", data["x"], **kwargs)
    assert str(positioned.value) == f"f.yaml:2:4: {plain.value}"


def test_an_unknown_name_has_one_wording():
    from arbiter_core.errors import UnknownComponentError, unknown
    assert str(UnknownComponentError("arbiter", "idiotipic", ["R8", "idiotypic"])) == \
        unknown("arbiter", "idiotipic", ["idiotypic", "R8"]) == \
        "unknown arbiter 'idiotipic'; did you mean 'idiotypic'? available: R8, idiotypic"
    assert unknown("world", "Q", []) == "unknown world 'Q'; available: none"


# -- what a new user met: wording of bad configs ---------------------------------------------------------

def config_error(tmp_path, text, name="exp.yaml"):
    from arbiter_core.experiments import load_experiment
    (tmp_path / name).write_text(text, encoding="utf-8")
    with pytest.raises(ac.ArbiterInputError) as info:
        load_experiment(tmp_path / name)
    assert "\n" not in str(info.value)
    return str(info.value)


STAGES = "stages: [{name: s1, world: M1, systems: [I_D], runs: {D1: 1}}]\nrobot: pioneer3dx\n"


def test_an_empty_mapping_is_not_called_a_mapping(tmp_path):
    msg = config_error(tmp_path, "systems: {}\n" + STAGES)
    assert msg.endswith("exp.yaml:1:10: systems: expected a non-empty mapping of label -> arbiter, got an empty mapping")


def test_a_nan_in_a_paratope_file_is_named_by_line_and_column(tmp_path):
    rows = [",".join(["0.6"] * 8)] * 16
    rows[4] = "0.6,0.6,0.6,nan,0.6,0.6,0.6,0.6"
    (tmp_path / "P.csv").write_text("# a paratope\n" + "\n".join(rows) + "\n")
    msg = config_error(tmp_path, "paratopes: {P: P.csv}\nsystems: {I_D: {arbiter: idiotypic}}\n"
                       + STAGES.replace("D1: 1", "P: 1"))
    assert msg.endswith(f"paratopes.P: {tmp_path / 'P.csv'}:6: column 4: expected a finite number, got 'nan'"), msg


@pytest.mark.parametrize("text, key", [
    ("systems: {I_D: {arbiter: idiotypic}}\n" + STAGES.replace("{D1: 1}", "{D1:1}"), "D1:1"),
    ("systems: {I_D: {arbiter:idiotypic}}\n" + STAGES, "arbiter:idiotypic"),
])
def test_a_flow_mapping_without_the_space_gets_a_hint(tmp_path, text, key):
    msg = config_error(tmp_path, text)
    name, _, value = key.partition(":")
    assert msg.endswith(f"; hint: YAML reads {key!r} as one key with no value; put a space after the colon: "
                        f"{{{name}: {value}}}"), msg


def test_an_unknown_key_without_a_close_one_is_punctuated(tmp_path):
    msg = config_error(tmp_path, "systems: {I_D: {arbiter: idiotypic, zzz: 1}}\n" + STAGES)
    assert msg.endswith("exp.yaml:1:37: systems.I_D.zzz: unknown key 'zzz'; "
                        "expected one of: arbiter, params, description")
