"""Per-antigen success rules of pioneer-rl (``rules:``), reading B, and their YAML and CLI errors."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from arbiter_core import ArbiterInputError
from arbiter_core.experiments import ConfigError, load_experiment
from arbiter_core.testing import FakeWorld, check_reinforcer
from arbiter_pioneer import ANTIGENS, PioneerReinforcer
from arbiter_pioneer.rules import ANTIGEN_KEYS, GROUP_RULES

from test_rl_rules import FAILURE, SUCCESS, out, rd, score

REPO = Path(__file__).resolve().parent.parent


def test_reading_b_rewards_reversing_only_in_front():
    rf = PioneerReinforcer(object_rule="grew_reverse_centre_only")
    away = (rd(zmin=0.30), rd(zmin=0.40))
    for reverse in (0, 10, 14, 15):
        assert score(rf, 1, *away, out(chosen=reverse)) == SUCCESS       # centre: grew
        assert score(rf, 0, *away, out(chosen=reverse)) == FAILURE       # left: not reversing
        assert score(rf, 2, *away, out(chosen=reverse)) == FAILURE       # right: not reversing
    for d in (0, 1, 2):
        assert score(rf, d, *away, out(chosen=6)) == SUCCESS
        assert score(rf, d, rd(zmin=0.30), rd(zmin=0.29), out(chosen=6)) == FAILURE


def test_reading_b_is_the_per_antigen_table_it_abbreviates():
    b = PioneerReinforcer(object_rule="grew_reverse_centre_only")
    table = PioneerReinforcer(rules={"object_left": "grew_not_reversing", "object_centre": "grew",
                                     "object_right": "grew_not_reversing"})
    cases = [(d, zb, za, c) for d in (0, 1, 2) for zb, za in ((0.3, 0.4), (0.3, 0.3), (0.4, 0.3))
             for c in range(16)]
    for d, zb, za, c in cases:
        assert score(b, d, rd(zmin=zb), rd(zmin=za), out(chosen=c)) == \
            score(table, d, rd(zmin=zb), rd(zmin=za), out(chosen=c))


def test_rules_set_each_antigen_apart_and_keep_the_shorthands_elsewhere():
    rf = PioneerReinforcer(object_rule="cleared", rules={0: "grew", "object right": {"rule": "grew_by_margin",
                                                                                     "margin": 0.2},
                                                         "open": {"rule": "distance", "forward_distance": 0.75}})
    assert rf.rule_of(0) == ("grew", {"min_growth": 0.0})
    assert rf.rule_of(1) == ("cleared", {"object_distance": 0.55})
    assert rf.rule_of(2) == ("grew_by_margin", {"margin": 0.2})
    assert rf.rule_of(3) == ("distance", {"forward_distance": 0.75})
    assert [rf.rule_of(a)[0] for a in range(4, 8)] == ["zav_grew", "moved", "moved", "marker_progress"]
    assert score(rf, 3, rd(odo=0.0), rd(odo=0.7)) == FAILURE
    assert score(rf, 3, rd(odo=0.0), rd(odo=0.75)) == SUCCESS
    assert score(rf, 2, rd(zmin=0.30), rd(zmin=0.45)) == FAILURE
    assert score(rf, 1, rd(zmin=0.30), rd(zmin=0.45)) == FAILURE     # cleared: still an object


def test_an_entry_without_rule_keeps_the_default_rule_with_new_options():
    rf = PioneerReinforcer(open_rule="distance_zav", rules={"open": {"forward_distance": 1.0}})
    assert rf.rule_of(3) == ("distance_zav", {"forward_distance": 1.0})
    stall = PioneerReinforcer(rules={"stalled": {"stall_distance": 0.1}})
    assert rf.rule_of(5) == ("moved", {"stall_distance": 0.01})
    assert stall.rule_of(5) == ("moved", {"stall_distance": 0.1}) and stall.rule_of(6)[1]["stall_distance"] == 0.01
    assert score(stall, 5, rd(odo=0.0), rd(odo=0.05)) == FAILURE
    assert score(stall, 6, rd(odo=0.0), rd(odo=0.05)) == SUCCESS


def test_every_antigen_is_addressable_three_ways():
    for i, (short, table1) in enumerate(zip(ANTIGEN_KEYS, ANTIGENS)):
        default = PioneerReinforcer().rule_of(i)[0]
        for key in (i, str(i), short, table1):
            assert PioneerReinforcer(rules={key: default}).rule_of(i)[0] == default


@pytest.mark.parametrize("rules, message", [
    ({"object_lft": "grew"}, r"^rules: unknown antigen 'object_lft'; did you mean 'object_left'\?; expected 0-7"),
    ({8: "grew"}, r"^rules: unknown antigen 8; expected 0-7"),
    ({"object_left": "grw"}, r"^rules.object_left: unknown rule 'grw' for antigen 0 \(object left\); "
                             r"did you mean 'grew'\?; expected one of grew, "),
    ({"open": "grew"}, r"^rules.open: unknown rule 'grew' for antigen 3 .*expected one of distance, "),
    ({"open": {"rule": "distance", "forward": 1}}, r"^rules.open: unknown option 'forward' of rule 'distance'; "
                                                   r"did you mean 'forward_distance'\?"),
    ({"open": {"forward_distance": -1}}, r"^rules.open.forward_distance: expected a number >= 0, got -1$"),
    ({"open": 3}, r"^rules.open: expected a rule name or a mapping"),
    ({0: "grew", "object_left": "cleared"}, r"^rules: antigen 0 \(object left\) is given twice"),
    ("grew", r"^rules: expected a mapping of antigen -> rule, got 'grew'$"),
])
def test_bad_rules_are_one_line_errors(rules, message):
    with pytest.raises(ArbiterInputError, match=message) as info:
        PioneerReinforcer(rules=rules)
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("flag", ["no", 0, 1, "true", None])
def test_collision_fails_is_a_real_flag(flag):
    with pytest.raises(ArbiterInputError, match=r"^collision_fails: expected true or false, got "):
        PioneerReinforcer(collision_fails=flag)


@pytest.mark.parametrize("group", ["object", "open"])
def test_reinforcer_conformance_under_a_rule_table(group):
    rules = {"object_left": "grew_not_reversing", "object_centre": "grew", "object_right": "cleared",
             "open": {"rule": GROUP_RULES["open"][-1], "forward_distance": 0.75}}
    check_reinforcer("pioneer-rl", "pioneer3dx", world=FakeWorld(), max_examples=5, params={"rules": rules})


CONFIG = """\
components:
  pioneer-rl: {rules: RULES}
systems:
  I_D: {arbiter: idiotypic}
stages:
  - {name: m1, world: M1, systems: [I_D], runs: {D1: 1}}
robot: pioneer3dx
"""


def test_a_rule_table_in_the_experiment_file(tmp_path: Path):
    cfg = tmp_path / "rules.yaml"
    cfg.write_text(CONFIG.replace("RULES", "{object_left: grew_not_reversing, open: {rule: distance, "
                                           "forward_distance: 0.75}}"), encoding="utf-8")
    exp = load_experiment(cfg)
    assert exp.components["pioneer-rl"]["rules"]["open"] == {"rule": "distance", "forward_distance": 0.75}
    cfg.write_text(CONFIG.replace("RULES", "{object_left: grew_not_reversin}"), encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_experiment(cfg)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{cfg}:2:")
    assert "unknown rule 'grew_not_reversin'" in message and "did you mean 'grew_not_reversing'?" in message


SWEEP = """\
robot: pioneer3dx
time_limit: 20
components:
  pioneer-rl: {object_rule: grew}
systems:
  I_D: {arbiter: idiotypic}
stages:
  - {name: m1, world: M1, systems: [I_D], runs: {D1: 1}}
sweep:
  fd: {path: components.pioneer-rl.rules.open.forward_distance, values: [0.25, 0.75]}
  obj: {path: components.pioneer-rl.object_rule, values: [grew, grew_reverse_centre_only]}
report: {trajectories: 0, traces: false, plots: false}
"""


def run_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "arbiter_core.cli", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=120)


def test_rules_sweep_by_dotted_path_and_bad_names_write_nothing(tmp_path: Path):
    cfg = tmp_path / "sweep.yaml"
    cfg.write_text(SWEEP, encoding="utf-8")
    done = run_cli("validate", str(cfg), cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "4 cells" in done.stdout
    bad = run_cli("run", str(cfg), "--set", "sweep.obj.values=[grew, grew_revers_centre_only]",
                  "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1, bad.stderr
    assert "did you mean 'grew_reverse_centre_only'?" in bad.stderr and "Traceback" not in bad.stderr
    assert not (tmp_path / "out").exists()
    bad = run_cli("run", str(cfg), "--set", "components.pioneer-rl.rules={objet_centre: grew}",
                  "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert bad.returncode == 2 and "did you mean 'object_centre'?" in bad.stderr
    assert not (tmp_path / "out").exists()
