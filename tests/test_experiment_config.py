"""Experiment configs: parsing, validation (every bad-input case), seeds, run ids, paratopes."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import experiment_fakes as fakes
from arbiter_core.errors import ArbiterInputError
from arbiter_core.experiments import (BUILTIN_PARATOPES, BestOf, ConfigError, ExecutorSettings, derive_seed,
                                     load_builtin_paratope, load_experiment, parse_experiment, plan,
                                     run_id)

ROOT = Path(__file__).resolve().parents[1]


def write(tmp_path: Path, text: str, name: str = "exp.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def error_of(tmp_path: Path, text: str) -> str:
    path = write(tmp_path, text)
    with pytest.raises(ArbiterInputError) as info:
        load_experiment(path)
    msg = str(info.value)
    assert "\n" not in msg
    return msg


# -- a valid config -----------------------------------------------------------------------

def test_valid_config_is_normalized(tmp_path):
    exp = load_experiment(write(tmp_path, fakes.CONFIG))
    assert exp.name == "tiny" and exp.seed == 7 and exp.robot == "fakebot"
    assert list(exp.systems) == ["I_D", "FR1", "FR2"]
    assert exp.systems["I_D"].params == {"b": 80, "k1": 0.65, "k2": 0.05}
    assert exp.reference == "I_D"  # the idiotypic system, by default
    s1, s2 = exp.stages
    assert s1.runs == {"D1": 2, "D2": 2} and s1.time_limit == 30
    assert s2.systems == ("I_D", BestOf(("FR1", "FR2"), "s1", "F"))
    assert s2.world_options == {"length": 2}
    assert exp.total_runs == 3 * 4 + 2 * 4
    assert exp.uses_concentrations == {"I_D": True, "FR1": False, "FR2": False}
    assert len(exp.antibodies) == 16 and len(exp.antigens) == 8
    assert set(exp.paratopes) == {"D1", "D2", "D3"}
    assert exp.executor == ExecutorSettings() and exp.config["executor"] == {"kind": "local", "workers": None, "address": None}


def test_fingerprint_ignores_executor_and_report_but_not_results(tmp_path):
    base = load_experiment(write(tmp_path, fakes.CONFIG)).fingerprint
    other = fakes.CONFIG.replace("report: {plots: false}", "report: {plots: true}\nexecutor: {kind: local, workers: 1}")
    assert load_experiment(write(tmp_path, other, "b.yaml")).fingerprint == base
    changed = fakes.CONFIG.replace("time_limit: 30", "time_limit: 31")
    assert load_experiment(write(tmp_path, changed, "c.yaml")).fingerprint != base


def test_plan_waits_for_the_stage_it_depends_on(tmp_path):
    exp = load_experiment(write(tmp_path, fakes.CONFIG))
    tasks, complete = plan(exp, [])
    assert not complete
    # stage 1 in full, and the stage-2 system already known (I_D) can start at once
    assert len(tasks) == 12 + 4
    assert {t.system for t in tasks if t.stage == "s2"} == {"I_D"}
    ids = [t.run_id for t in tasks]
    assert len(set(ids)) == len(ids)


def test_run_ids_and_seeds_are_stable_and_distinct(tmp_path):
    exp = load_experiment(write(tmp_path, fakes.CONFIG))
    a, _ = plan(exp, [])
    b, _ = plan(load_experiment(write(tmp_path, fakes.CONFIG, "again.yaml")), [])
    assert [t.run_id for t in a] == [t.run_id for t in b]
    seeds = [t.seed for t in a]
    assert len(set(seeds)) == len(seeds)
    t = a[0]
    assert t.seed == derive_seed(7, t.stage, t.world, t.system, t.paratope, t.replicate)
    assert t.run_id == run_id(t.stage, t.world, t.system, t.paratope, t.replicate, t.seed)
    assert 0 <= t.seed < 2**63
    # a different base seed gives different seeds
    exp2 = load_experiment(write(tmp_path, fakes.CONFIG.replace("seed: 7", "seed: 8"), "s8.yaml"))
    assert plan(exp2, [])[0][0].seed != t.seed


def test_shorthands(tmp_path):
    text = """
robot: fakebot
plugins: [experiment_fakes]
systems: {A: fake-random, B: idiotypic}
reference: B
executor: local
stages:
  - {world: fake-line, systems: [A, B], runs: {D3: 1}}
"""
    exp = load_experiment(write(tmp_path, text))
    assert exp.systems["A"].arbiter == "fake-random" and exp.reference == "B"
    assert exp.stages[0].name == "stage1" and exp.stages[0].time_limit is None
    assert exp.name == "exp"  # the file's stem


def test_user_paratope_file(tmp_path):
    P = np.full((16, 8), 0.6)
    np.savetxt(tmp_path / "mine.csv", P, delimiter=",")
    text = fakes.CONFIG.replace("systems:\n", "paratopes: {mine: mine.csv}\nsystems:\n", 1).replace(
        "runs: {D1: 2, D2: 2}", "runs: {mine: 1}")
    exp = load_experiment(write(tmp_path, text))
    assert np.array_equal(exp.paratopes["mine"], P)


# -- bad input: one line, file:line:column where there is a position -------------------------

def test_yaml_syntax_error_gives_file_line_column(tmp_path):
    msg = error_of(tmp_path, "seed: 1\nsystems: {A: [1, 2}\n")
    assert re.match(r".*exp\.yaml:2:\d+: YAML syntax error", msg), msg


def test_duplicate_key(tmp_path):
    msg = error_of(tmp_path, fakes.CONFIG.replace("seed: 7", "seed: 7\nseed: 8"))
    assert "exp.yaml:3:1: seed: duplicate key 'seed'" in msg


@pytest.mark.parametrize("old,new,expected", [
    ("systems:\n", "sytems: {}\nsystems:\n", r"exp\.yaml:\d+:1: sytems: unknown key 'sytems'; did you mean 'systems'\?"),
    ("    runs: {D1: 2, D2: 2}", "    rnus: 3\n    runs: {D1: 2, D2: 2}",
     r"exp\.yaml:\d+:5: stages\[0\]\.rnus: unknown key 'rnus'; did you mean 'runs'\?"),
    ("report: {plots: false}", "report: {plot: false}", r"report\.plot: unknown key 'plot'; did you mean 'plots'\?"),
    ("seed: 7", "seed: seven", r"exp\.yaml:2:7: seed: expected an integer, got a string 'seven'"),
    ("seed: 7", "seed: -1", r"seed: expected an integer >= 0, got -1"),
    ("time_limit: 30", "time_limit: -5", r"time_limit: expected a number > 0, got -5"),
    ("time_limit: 30", "time_limit: .inf", r"time_limit: expected a finite number"),
    ("runs: {D1: 2, D2: 2}", "runs: {D1: 0, D2: 2}", r"stages\[0\]\.runs\.D1: expected an integer >= 1, got 0"),
    ("runs: {D1: 2, D2: 2}", "runs: {D1: 2.5}", r"stages\[0\]\.runs\.D1: expected an integer, got a number 2.5"),
    ("runs: {D1: 2, D2: 2}", "runs: [D1, D2]", r"stages\[0\]\.runs: expected a mapping of paratope -> replicates"),
    ("runs: {D1: 2, D2: 2}", "runs: {D4: 2}", r"stages\[0\]\.runs\.D4: unknown paratope 'D4'; available: D1, D2, D3"),
    ("world: fake-line\n    systems: [I_D, FR1, FR2]", "world: fake-lin\n    systems: [I_D, FR1, FR2]",
     r"stages\[0\]\.world: unknown world 'fake-lin'; did you mean 'fake-line'\?"),
    ("systems: [I_D, FR1, FR2]", "systems: [I_D, FR3]", r"stages\[0\]\.systems\[1\]: unknown system 'FR3'; did you mean 'FR2'\? available: FR1, FR2, I_D"),
    ("systems: [I_D, FR1, FR2]", "systems: [I_D, I_D]", r"system 'I_D' listed twice"),
    ("{arbiter: fake-random, params: {p: 0.2}}", "{arbiter: fake-rando}",
     r"systems\.FR1\.arbiter: unknown arbiter 'fake-rando'; did you mean 'fake-random'\?"),
    ("{arbiter: fake-random, params: {p: 0.2}}", "{arbiter: fake-random, params: {p: 2}}",
     r"exp\.yaml:8:\d+: systems\.FR1\.params: p: expected a number in \[0, 1\], got 2"),
    ("{arbiter: fake-random, params: {p: 0.2}}", "{arbiter: fake-random, params: {q: 2}}",
     r"systems\.FR1\.params: arbiter 'fake-random': unknown parameter 'q'"),
    ("params: {b: 80, k1: 0.65, k2: 0.05}", "params: {b: -80}", r"systems\.I_D\.params: b: expected a number in \(0, "),
    ("{arbiter: fake-random, params: {p: 0.2}}", "{arbiter: fake-random, param: {p: 2}}",
     r"systems\.FR1\.param: unknown key 'param'; did you mean 'params'\?"),
    ("world_options: {length: 2}", "world_options: {length: -2}", r"stages\[1\]\.world: length: expected a number > 0"),
    ("world_options: {length: 2}", "world_options: {lenght: 2}", r"stages\[1\]\.world: world 'fake-line': unknown parameter 'lenght'"),
    ("{best: all, in: s1}", "{best: all, in: s3}", r"stages\[1\]\.systems\[1\]\.in: unknown earlier stage 's3'"),
    ("{best: all, in: s1}", "{best: all, in: s1, by: G}", r"stages\[1\]\.systems\[1\]\.by: unknown metric 'G'"),
    ("{best: all, in: s1}", "{best: [FR1, FR9], in: s1}", r"stages\[1\]\.systems\[1\]\.best\[1\]: unknown system 'FR9'"),
    ("robot: fakebot", "robot: fakebt", r"robot: unknown robot 'fakebt'; did you mean 'fakebot'\?"),
    ("plugins: [experiment_fakes]", "plugins: [experiment_fakes, no_such_module_xyz]",
     r"plugins: plugins\[1\]: cannot import 'no_such_module_xyz'"),
    ("report: {plots: false}", "report: {plots: false}\nexecutor: {kind: dusk}", r"executor\.kind: unknown executor 'dusk'; did you mean 'dask'\?"),
    ("report: {plots: false}", "report: {plots: false}\nexecutor: {workers: 0}", r"executor\.workers: expected an integer >= 1, got 0"),
    ("report: {plots: false}", "report: {plots: 3}", r"report\.plots: expected true or false, got an integer 3"),
    ("report: {plots: false}", "report: {plots: false}\ncomponents: {laser: {noise: 0}}",
     r"components\.laser: unknown component of robot 'fakebot' 'laser'"),
])
def test_bad_values(tmp_path, old, new, expected):
    text = fakes.CONFIG.replace(old, new, 1)
    assert text != fakes.CONFIG
    msg = error_of(tmp_path, text)
    assert re.search(expected, msg), msg


@pytest.mark.parametrize("text,expected", [
    ("", "empty configuration"),
    ("- 1\n- 2\n", "expected a mapping, got a list"),
    ("seed: 1\n", "missing required key 'systems'"),
    ("robot: pioneer3dx\n"
     "systems: {A: idiotypic}\nstages: []\n", "stages: expected a non-empty list"),
    ("robot: pioneer3dx\n"
     "systems: {A: idiotypic}\nstages:\n  - {world: M1, systems: [A]}\n", "stages[0]: missing required key 'runs'"),
    ("robot: pioneer3dx\n"
     "systems: {'a b': idiotypic}\nstages: []\n", "expected a name of letters"),
])
def test_structural_errors(tmp_path, text, expected):
    assert expected in error_of(tmp_path, text)


def test_missing_file(tmp_path):
    with pytest.raises(ArbiterInputError, match="file not found"):
        load_experiment(tmp_path / "nope.yaml")


@pytest.mark.parametrize("content,expected", [
    ("\n".join([",".join(["0.6"] * 8)] * 15), r"paratope mine \(mine\.csv\): expected a 16 x 8 matrix for robot 'fakebot', got 15 x 8"),
    ("\n".join([",".join(["0.6"] * 8)] * 15 + [",".join(["1.5"] * 8)]), r"expected values in \[0, 1\], found 0.6 .. 1.5"),
    ("\n".join([",".join(["0.6"] * 8)] * 15 + ["0.6,0.6,x,0.6,0.6,0.6,0.6,0.6"]), r"mine\.csv:16: expected numbers"),
    ("\n".join([",".join(["0.6"] * 8)] * 15 + ["0.6,0.6"]), r"mine\.csv:16: expected 8 values per row"),
    ("# nothing\n", r"mine\.csv: no values"),
    (None, r"mine\.csv: file not found"),
])
def test_bad_paratope_files(tmp_path, content, expected):
    if content is not None:
        (tmp_path / "mine.csv").write_text(content)
    text = fakes.CONFIG.replace("systems:\n", "paratopes: {mine: mine.csv}\nsystems:\n", 1).replace(
        "runs: {D1: 2, D2: 2}", "runs: {mine: 1}")
    msg = error_of(tmp_path, text)
    assert re.search(expected, msg), msg
    assert re.match(r".*exp\.yaml:\d+:\d+: paratopes\.mine: ", msg), msg


def test_config_error_is_an_input_error():
    assert issubclass(ConfigError, ArbiterInputError)
    with pytest.raises(ConfigError, match=r"^<config>:1:7: seed: expected an integer"):
        parse_experiment("seed: x\nsystems: {A: idiotypic}\nstages: []\n", check=False)


# -- the shipped paratopes --------------------------------------------------------------------

@pytest.mark.parametrize("name", BUILTIN_PARATOPES)
def test_builtin_paratopes(name):
    P = load_builtin_paratope(name)
    assert P.shape == (16, 8)
    assert P.min() >= 0.5 and P.max() <= 0.75
    assert np.unique(P).size > 100  # random, not constant


def test_builtin_paratopes_differ_and_regenerate_identically(tmp_path):
    mats = [load_builtin_paratope(n) for n in BUILTIN_PARATOPES]
    assert not np.array_equal(mats[0], mats[1]) and not np.array_equal(mats[1], mats[2])
    subprocess.run([sys.executable, str(ROOT / "examples" / "make_paratopes.py"), str(tmp_path)],
                   check=True, capture_output=True)
    for n in BUILTIN_PARATOPES:
        shipped = (ROOT / "arbiter_core" / "data" / "paratopes" / f"{n}.csv").read_bytes()
        assert (tmp_path / f"{n}.csv").read_bytes() == shipped


def test_unknown_builtin_paratope():
    with pytest.raises(ArbiterInputError, match="unknown paratope 'D0'; available: D1, D2, D3"):
        load_builtin_paratope("D0")


def test_paper_yaml_states_the_protocol():
    """examples/paper.yaml: stage 1 in M1 (I_D + R1..R9, 6 from D1 + 6 from D2), stage 2 in
    M2 (I_D + the best of R1..R9 by mean F in stage 1, 6 from D1 + 6 from D3), each with the
    HAND baseline, under the chosen RL reading; paper-first-rules.yaml is the same protocol
    without HAND under the first reading."""
    exp = parse_experiment((ROOT / "examples" / "paper.yaml").read_text(), check=False)
    s1, s2 = exp.stages
    rs = tuple(f"R{i}" for i in range(1, 10))
    assert s1.world == "M1" and s1.systems == ("I_D",) + rs + ("HAND",) and s1.runs == {"D1": 6, "D2": 6}
    assert s2.world == "M2" and s2.systems == ("I_D", BestOf(rs, s1.name, "F"), "HAND")
    assert s2.runs == {"D1": 6, "D3": 6}
    assert exp.systems["I_D"].arbiter == "idiotypic" and exp.systems["HAND"].arbiter == "table"
    assert exp.systems["I_D"].params == {"b": 80, "k1": 0.65, "k2": 0.05, "step": 1.0}
    assert exp.components["pioneer-rl"] == {"object_rule": "grew_reverse_centre_only", "collision_fails": True,
                                            "rules": {"open": {"rule": "distance", "forward_distance": 0.75}}}
    assert all(exp.systems[r].arbiter == r for r in rs)
    assert exp.reference == "I_D" and exp.robot == "pioneer3dx"
    assert exp.total_runs == 168
    first = parse_experiment((ROOT / "examples" / "paper-first-rules.yaml").read_text(), check=False)
    assert first.components["pioneer-rl"] == {"object_rule": "grew", "open_rule": "distance",
                                              "forward_distance": 0.25, "collision_fails": True}
    assert [(s.world, s.systems, s.runs) for s in first.stages] == [
        ("M1", ("I_D",) + rs, {"D1": 6, "D2": 6}), ("M2", ("I_D", BestOf(rs, "m1", "F")), {"D1": 6, "D3": 6})]
    assert first.total_runs == 144


def test_best_all_leaves_out_a_baseline_unless_named(tmp_path):
    """``best: all`` never picks a system whose arbiter is a baseline (Arbiter.baseline);
    naming it in ``best: [...]`` lets it compete."""
    import arbiter_core as ac
    from arbiter_core.experiments import plan, resolve_stage

    class Fixed(ac.Arbiter):
        """Always alpha: a stand-in baseline."""
        name = "fixed-baseline"
        baseline = True

        def select(self, network, presentation, rng=None):
            S1 = ac.strength_of_match(network.paratope, presentation)
            alpha = int(S1.argmax())
            return ac.Selection(alpha, alpha)

    class Plugin:
        @ac.hookimpl
        def arbiter_register(register):
            register.add_arbiter(Fixed)

    reg = ac.registry_from_plugins([Plugin], entry_points=True)
    text = ("seed: 1\nrobot: pioneer3dx\ntime_limit: 20\nsystems: {I_D: idiotypic, R1: R1, BASE: fixed-baseline}\n"
            "stages:\n  - {name: a, world: M1, systems: [I_D, R1, BASE], runs: {D1: 1}}\n"
            "  - {name: b, world: M1, systems: [{best: all, in: a}], runs: {D1: 1}}\n"
            "  - {name: c, world: M1, systems: [{best: [R1, BASE], in: a}], runs: {D1: 1}}\n")
    exp = parse_experiment(text, registry=reg)
    assert exp.baselines == frozenset({"BASE"})
    tasks, _ = plan(exp, [])
    records = [{"run_id": t.run_id, "stage": t.stage, "system": t.system, "T": T, "stalls": 0}
               for t, T in zip(tasks, (900.0, 800.0, 10.0))]
    assert resolve_stage(exp, exp.stage("b"), records) == ["R1"]       # BASE is best but a baseline
    assert resolve_stage(exp, exp.stage("c"), records) == ["BASE"]     # named, it competes
