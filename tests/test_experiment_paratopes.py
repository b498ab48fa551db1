"""Generated paratope sets (``paratopes: {G: {random: ...}}``) and globs in a stage's ``runs``."""
from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import experiment_fakes as fakes
from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.errors import ArbiterInputError
from arbiter_core.experiments import derive_seed, load_experiment, parse_experiment, plan, run_id
from arbiter_core.experiments.paratopes import expand_glob, natural_key
from arbiter_core.views.report import build_report

ROOT = Path(__file__).resolve().parents[1]


def config(random: str = "{count: 12, low: 0.5, high: 0.6, seed: 1}", runs: str = "{G*: 1}",
           extra: str = "") -> str:
    text = fakes.CONFIG.replace("systems:\n", f"paratopes:\n  G: {{random: {random}}}\n{extra}systems:\n", 1)
    return text.replace("runs: {D1: 2, D2: 2}", f"runs: {runs}", 1)


def write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "exp.yaml"
    p.write_text(text, encoding="utf-8")
    return p


def error_of(tmp_path: Path, text: str) -> str:
    with pytest.raises(ArbiterInputError) as info:
        load_experiment(write(tmp_path, text))
    msg = str(info.value)
    assert "\n" not in msg
    return msg


# -- generation ---------------------------------------------------------------------------

@settings(max_examples=40, deadline=None)
@given(count=st.integers(1, 15), low_pm=st.integers(0, 1000), data=st.data(), seed=st.integers(0, 2**40))
def test_generated_paratopes_are_in_range_and_reproducible(count, low_pm, data, seed):
    low, high = low_pm / 1000, data.draw(st.integers(low_pm, 1000)) / 1000  # per mille: plain YAML numbers
    text = config(f"{{count: {count}, low: {low:.3f}, high: {high:.3f}, seed: {seed}}}")
    exp = parse_experiment(text)
    names = [f"G{i}" for i in range(count)]
    assert [n for n in exp.paratopes if n.startswith("G")] == names
    again = parse_experiment(text)
    for n in names:
        P = exp.paratopes[n]
        assert P.shape == (16, 8)  # the robot's N antibodies x L antigens
        assert np.all((low <= P) & (P <= high))
        assert np.array_equal(P, again.paratopes[n])
    assert exp.fingerprint == again.fingerprint
    if count > 1 and high > low:
        assert not np.array_equal(exp.paratopes["G0"], exp.paratopes["G1"])


def test_members_do_not_depend_on_the_count_and_change_with_the_seed():
    few = parse_experiment(config("{count: 3, seed: 5}", "{G0: 1}"))
    many = parse_experiment(config("{count: 11, seed: 5}", "{G0: 1}"))
    other = parse_experiment(config("{count: 3, seed: 6}", "{G0: 1}"))
    for n in ("G0", "G1", "G2"):
        assert np.array_equal(few.paratopes[n], many.paratopes[n])
        assert not np.array_equal(few.paratopes[n], other.paratopes[n])
    # the default range is the paper's [0.50, 0.75] (Section 3)
    values = np.concatenate([many.paratopes[f"G{i}"].ravel() for i in range(11)])
    assert 0.5 <= values.min() < 0.52 and 0.73 < values.max() <= 0.75


def test_normalized_config_records_the_spec_and_hash():
    exp = parse_experiment(config())
    entry = exp.config["paratopes"]["G3"]
    assert entry["source"] == "random:G" and entry["index"] == 3
    assert entry["random"] == {"count": 12, "low": 0.5, "high": 0.6, "seed": 1}
    assert re.fullmatch(r"[0-9a-f]{16}", entry["sha256"])
    assert len({exp.config["paratopes"][f"G{i}"]["sha256"] for i in range(12)}) == 12
    json.dumps(exp.config)  # experiment.json is written from it
    base = exp.fingerprint
    for changed in ("{count: 12, low: 0.5, high: 0.6, seed: 2}", "{count: 12, low: 0.5, high: 0.61, seed: 1}",
                    "{count: 12, low: 0.4, high: 0.6, seed: 1}", "{count: 13, low: 0.5, high: 0.6, seed: 1}"):
        assert parse_experiment(config(changed)).fingerprint != base, changed
    # not yet drawn (no robot check): the spec still reaches the fingerprint
    lazy = parse_experiment(config(), check=False)
    assert lazy.config["paratopes"]["G0"]["sha256"] is None and "G0" not in lazy.paratopes
    assert parse_experiment(config("{count: 12, low: 0.5, high: 0.6, seed: 2}"), check=False).fingerprint \
        != lazy.fingerprint


def test_runs_ids_and_seeds_of_a_generated_paratope():
    exp = parse_experiment(config(runs="{G3: 2, D1: 1}"))
    tasks, _ = plan(exp, [])
    t = next(t for t in tasks if t.stage == "s1" and t.system == "FR1" and t.paratope == "G3"
             and t.replicate == 1)
    seed = derive_seed(exp.seed, "s1", "fake-line", "FR1", "G3", 1)
    assert t.seed == seed and t.run_id == run_id("s1", "fake-line", "FR1", "G3", 1, seed)
    assert t.run_id == f"s1/fake-line/FR1/G3/1/{seed}"
    assert np.array_equal(np.array(t.paratope_values), exp.paratopes["G3"])


# -- globs in runs ----------------------------------------------------------------------------

def test_natural_order():
    names = ["G10", "G2", "G1", "G0", "D1", "G11", "H"]
    assert expand_glob("G*", names) == ["G0", "G1", "G2", "G10", "G11"]
    assert sorted(["a10b", "a9b", "a9a"], key=natural_key) == ["a9a", "a9b", "a10b"]


@pytest.mark.parametrize("runs,expected", [
    ("{G*: 3}", {f"G{i}": 3 for i in range(12)}),
    ("{'G[0-4]': 2}", {f"G{i}": 2 for i in range(5)}),
    ("{'G1?': 1, D*: 2}", {"G10": 1, "G11": 1, "D1": 2, "D2": 2, "D3": 2}),
    ("{D2: 4, 'G?': 1}", {"D2": 4, **{f"G{i}": 1 for i in range(10)}}),
])
def test_globs_expand_in_natural_order(runs, expected):
    stage = parse_experiment(config(runs=runs)).stages[0]
    assert stage.runs == expected
    assert list(stage.runs) == list(expected)


def test_glob_config_runs_every_member(tmp_path):
    exp = load_experiment(write(tmp_path, config("{count: 3, seed: 4}", "{G*: 2}")))
    tasks, _ = plan(exp, [])
    s1 = [t for t in tasks if t.stage == "s1" and t.system == "I_D"]
    assert [(t.paratope, t.replicate) for t in s1] == [(p, r) for p in ("G0", "G1", "G2") for r in (0, 1)]
    assert exp.stages[0].runs_per_system == 6


# -- bad input ---------------------------------------------------------------------------------

@pytest.mark.parametrize("random,runs,expected", [
    ("{count: 0, seed: 1}", "{D1: 1}", r"exp\.yaml:\d+:\d+: paratopes\.G\.random\.count: expected an integer >= 1, got 0"),
    ("{count: 2.5, seed: 1}", "{D1: 1}", r"paratopes\.G\.random\.count: expected an integer, got a number 2.5"),
    ("{count: 2}", "{D1: 1}", r"paratopes\.G\.random: missing required key 'seed'"),
    ("{count: 2, seed: x}", "{D1: 1}", r"paratopes\.G\.random\.seed: expected an integer, got a string 'x'"),
    ("{count: 2, seed: -3}", "{D1: 1}", r"paratopes\.G\.random\.seed: expected an integer >= 0, got -3"),
    ("{count: 2, seed: 1, low: -0.1}", "{D1: 1}", r"paratopes\.G\.random\.low: expected a number >= 0.0, got -0.1"),
    ("{count: 2, seed: 1, low: 0.7, high: 0.6}", "{D1: 1}", r"paratopes\.G\.random\.high: expected a number >= 0.7, got 0.6"),
    ("{count: 2, seed: 1, high: 1.5}", "{D1: 1}", r"paratopes\.G\.random\.high: expected a number <= p_max = 1, got 1.5"),
    ("{count: 2, seed: 1, hihg: 0.7}", "{D1: 1}", r"paratopes\.G\.random\.hihg: unknown key 'hihg'; did you mean 'high'\?"),
    ("{count: 2, seed: 1}", "{H*: 1}", r"exp\.yaml:\d+:\d+: stages\[0\]\.runs\.H\*: no paratope matches 'H\*'; "
                                       r"available: D1, D2, D3, G0, G1"),
    ("{count: 2, seed: 1}", "{G: 1}", r"stages\[0\]\.runs\.G: 'G' is a generated set; name its paratopes "
                                      r"\(G0 \.\. G1\) or a glob such as 'G\*'"),
    ("{count: 2, seed: 1}", "{G*: 1, G1: 2}", r"stages\[0\]\.runs\.G1: paratope G1 is already named by 'G\*'"),
    ("{count: 2, seed: 1}", "{G*: 0}", r"stages\[0\]\.runs\.G\*: expected an integer >= 1, got 0"),
])
def test_bad_generated_paratopes_and_globs(tmp_path, random, runs, expected):
    msg = error_of(tmp_path, config(random, runs))
    assert re.search(expected, msg), msg


def test_high_is_checked_against_p_max(tmp_path):
    text = config("{count: 2, seed: 1, low: 0.3, high: 0.7}", "{D1: 1}").replace("seed: 7", "seed: 7\np_max: 0.6")
    assert re.search(r"paratopes\.G\.random\.high: expected a number <= p_max = 0\.6, got 0\.7",
                     error_of(tmp_path, text))


def test_the_value_must_be_a_random_spec(tmp_path):
    text = fakes.CONFIG.replace("systems:\n", "paratopes:\n  G: {randm: {count: 2, seed: 1}}\nsystems:\n", 1)
    assert re.search(r"paratopes\.G\.randm: unknown key 'randm'; did you mean 'random'\?", error_of(tmp_path, text))


def test_a_paratope_is_a_file_or_a_generated_set(tmp_path):
    text = fakes.CONFIG.replace("systems:\n", "paratopes:\n  G: [1, 2]\nsystems:\n", 1)
    assert re.search(r"exp\.yaml:7:6: paratopes\.G: expected a CSV file or \{random: \{count, seed, low, high\}\}, "
                     r"got a list \[1, 2\]", error_of(tmp_path, text))


def test_names_must_not_clash(tmp_path):
    np.savetxt(tmp_path / "mine.csv", np.full((16, 8), 0.6), delimiter=",")
    msg = error_of(tmp_path, config("{count: 4, seed: 1}", "{D1: 1}", "  G2: mine.csv\n"))
    assert re.search(r"exp\.yaml:\d+:3: paratopes\.G2: paratope name 'G2' clashes with generated set 'G'", msg), msg
    msg = error_of(tmp_path, config("{count: 11, seed: 1}", "{D1: 1}", "  G1: {random: {count: 1, seed: 2}}\n"))
    assert re.search(r"paratopes\.G1: generated paratope G10 clashes with generated set 'G'", msg), msg
    text = fakes.CONFIG.replace("systems:\n", "paratopes:\n  D: {random: {count: 3, seed: 1}}\nsystems:\n", 1)
    msg = error_of(tmp_path, text)
    assert re.search(r"exp\.yaml:\d+:3: paratopes\.D: generated paratope D1 clashes with the built-in paratope D1", msg)


def test_cli_validate_reports_a_glob_that_matches_nothing(tmp_path):
    path = write(tmp_path, config(runs="{X*: 1}"))
    done = subprocess.run([sys.executable, "-m", "arbiter_core.cli", "validate", str(path)], capture_output=True,
                          text=True, env={"PYTHONPATH": str(ROOT / "tests"), "PATH": "/usr/bin:/bin"})
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and re.search(r"exp\.yaml:\d+:\d+: stages\[0\]\.runs\.X\*: no paratope matches", lines[0])
    assert "Traceback" not in done.stderr


def test_many_paratopes_example_reduced(tmp_path):
    """examples/paratopes-many.yaml, reduced (2 generated paratopes, 1 run each, 2 systems, 30 s)."""
    from arbiter_core.experiments import RUNS_FILE, read_runs, run_experiment
    text = (ROOT / "examples" / "paratopes-many.yaml").read_text()
    full = load_experiment(ROOT / "examples" / "paratopes-many.yaml")
    assert full.stages[0].runs == {f"G{i}": 3 for i in range(10)} and full.total_runs == 300
    small = (text.replace("count: 10", "count: 2").replace("{G*: 3}", "{G*: 1}")
             .replace("systems: [I_D, R1, R2, R3, R4, R5, R6, R7, R8, R9]", "systems: [I_D, R8]")
             .replace("time_limit: 1500", "time_limit: 30").replace("plots: true", "plots: false"))
    assert small.count("count: 2") == 1 and "{G*: 1}" in small and "time_limit: 30" in small
    (tmp_path / "small.yaml").write_text(small)
    summary = run_experiment(load_experiment(tmp_path / "small.yaml"), tmp_path / "out", executor=ExecutorSettings(workers=1),
                             progress=False, log=lambda m: None, report=build_report)
    recs = read_runs(tmp_path / "out" / RUNS_FILE)
    assert sorted((r["system"], r["paratope"]) for r in recs) == [
        ("I_D", "G0"), ("I_D", "G1"), ("R8", "G0"), ("R8", "G1")]
    for row in summary["table5"]:
        assert row["T_ci"][0] <= row["T"] <= row["T_ci"][1]
        assert row["completed_pct_ci"] is not None
    assert "T_holm" in summary["table6"][0]
