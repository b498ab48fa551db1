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
    (lambda: ac.create_arbiter("memory", similar=True), "similar: expected a number, got bool True"),
    (lambda: ac.create("reinforcer", "pioneer-rl", collision_fails="no"), "collision_fails: expected true or false"),
    (lambda: ac.reinforce(ac.ImmuneNetwork(np.full((16, 8), 0.5)), ac.Selection(0, 0), dominant=7, tau="0.1"),
     "tau: expected a number, got str"),
    (lambda: ac.reinforce(ac.ImmuneNetwork(np.full((16, 8), 0.5)), True, dominant=7, tau=0.1), "chosen:"),
    (lambda: ac.Presentation.by_priority({3, 7}, (1, 2)), "presenting: antigen 3 has no priority"),
    (lambda: ac.create_arbiter("idiotypic", b="80"), "b: expected a number, got str"),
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
    assert "b: expected a number, got str '80'" in done.stderr and done.stderr.count("\n") == 1
