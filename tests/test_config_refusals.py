"""What the input fuzzer's long run found ``validate`` and ``run`` mishandling, each now one line
naming where, exit 2, nothing written: a time limit whose iterations cannot be counted, keys of
different kinds in one mapping, a YAML value inside itself, a generated paratope set too large
to list, and a table policy beyond the robot's network (which used to fail the run, not validate)."""
from __future__ import annotations

import pytest

import experiment_fakes as fakes
from arbiter_core import cli


def run_cli(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    cap = capsys.readouterr()
    return code, cap.err.strip().splitlines()


def refused(capsys, tmp_path, text, *extra, command="validate"):
    cfg = tmp_path / "exp.yaml"
    cfg.write_text(text, encoding="utf-8")
    args = [command, cfg, *extra] + (["--out", tmp_path / "out"] if command == "run" else [])
    code, err = run_cli(capsys, *args)
    assert code == 2 and len(err) == 1, err
    assert not (tmp_path / "out").exists()
    return err[0]


@pytest.mark.parametrize("old,new,where", [
    ("time_limit: 30", "time_limit: 1.0e+308", "exp.yaml:5:13: time_limit"),
    ("    world_options: {length: 2}", "    world_options: {length: 2}\n    time_limit: 2.0e+9", "stages[1].time_limit")])
def test_a_time_limit_beyond_a_billion_seconds_is_refused_at_its_line(tmp_path, capsys, old, new, where):
    line = refused(capsys, tmp_path, fakes.CONFIG.replace(old, new))
    assert where in line and "expected a number <= 1e+09" in line


def test_keys_of_different_kinds_are_refused_naming_the_mapping(tmp_path, capsys):
    text = fakes.CONFIG.replace("FR1: {arbiter: fake-random, params: {p: 0.2}}",
                                "FR1: {arbiter: table, params: {policy: {0: 1, x: 2}}}")
    line = refused(capsys, tmp_path, text)
    assert line.endswith("systems.FR1.params.policy: keys of different kinds, an integer 0 and a string 'x': "
                         "expected keys of one kind (all numbers or all names)")
    line = refused(capsys, tmp_path, fakes.CONFIG.replace("report: {plots: false}", "report: {plots: false, 2.5: 1}"))
    assert "report: keys of different kinds, a string 'plots' and a number 2.5" in line


def test_a_value_inside_itself_is_refused_in_the_file_and_in_a_set(tmp_path, capsys):
    line = refused(capsys, tmp_path, fakes.CONFIG.replace("name: tiny", "name: tiny\ndescription: &a [*a]"))
    assert "description[0]: a value inside itself (a YAML alias within its own anchor, such as &a [*a])" in line
    line = refused(capsys, tmp_path, fakes.CONFIG, "--set", "systems.FR1.params.p=&b [*b]")
    assert line.startswith("arbiter validate: error: --set systems.FR1.params.p=&b [*b]: ")
    assert "a value inside itself" in line
    shared = fakes.CONFIG.replace("name: tiny", "name: tiny\ndescription: &s [x]\nx_note: *s")
    assert "x_note" in refused(capsys, tmp_path, shared)      # an alias shared, not circular, reaches the schema


def test_a_generated_set_larger_than_it_can_list_is_refused(tmp_path, capsys):
    text = fakes.CONFIG.replace("time_limit: 30", "time_limit: 30\nparatopes:\n  G: {random: {count: 6000000000000000, "
                                "seed: 1}}").replace("runs: {D1: 2, D2: 2}", "runs: {G: 1}")
    line = refused(capsys, tmp_path, text)
    assert line.endswith("paratopes.G.random.count: expected at most 100,000 members of a generated set, got "
                         "6,000,000,000,000,000")


@pytest.mark.parametrize("command", ["validate", "run"])
def test_a_table_policy_beyond_the_network_fails_before_any_run(tmp_path, capsys, command):
    text = fakes.CONFIG.replace("FR2: {arbiter: fake-random, params: {p: 0.5}}",
                                "FR2: {arbiter: table, params: {policy: {0: 1000000000}}}")
    line = refused(capsys, tmp_path, text, command=command)
    assert line.endswith("systems.FR2.params: policy.0: antibody 1000000000 out of range, the network has 16 (0..15)")
