"""Sweeps: the cartesian product of the axes, dotted-path addressing (and --set),
per-cell validation, run ids and seeds, sweep.csv against a hand computation, the
sweep plots, and the CLI on examples/sweep-small.yaml."""
from __future__ import annotations

import copy
import csv
import io
import json
import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import experiment_fakes as fakes
from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.cli import app as cli
from arbiter_core.experiments.addressing import apply_overrides, parse_override, parse_path, set_value
from arbiter_core.experiments import ConfigError, load_experiment
from arbiter_core.errors import ArbiterInputError
from arbiter_core.experiments import derive_seed, plan, run_experiment, run_id
from arbiter_core.views.report import build_report
from arbiter_core.experiments.output import RUNS_FILE, prepare_output, read_runs
from arbiter_core.experiments.sweep import CSV_COLUMNS, Axis, Sweep, cell_id, cells_of, csv_columns

ROOT = Path(__file__).resolve().parents[1]
SMALL = ROOT / "examples" / "sweep-small.yaml"

SWEEP = fakes.CONFIG + """\
sweep:
  b: {path: systems.I_D.params.b, values: [10, 80]}
  len: {path: stages.0.world_options.length, values: [2, 3]}
"""


def write(tmp_path: Path, text: str, name: str = "sweep.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


# -- the cartesian product ---------------------------------------------------------------------

def test_cells_are_the_product_with_the_last_axis_fastest():
    axes = [Axis("b", "systems.I_D.params.b", (10, 40, 80)), Axis("k1", "systems.I_D.params.k1", (0.575, 0.65))]
    cells = cells_of(axes)
    assert cells == [{"b": 10, "k1": 0.575}, {"b": 10, "k1": 0.65}, {"b": 40, "k1": 0.575},
                     {"b": 40, "k1": 0.65}, {"b": 80, "k1": 0.575}, {"b": 80, "k1": 0.65}]
    assert [cell_id(c) for c in cells[:2]] == ["b=10,k1=0.575", "b=10,k1=0.65"]
    assert cell_id({"runs": {"D1": 1}, "world": "M2", "on": True}) == 'runs={"D1":1},world=M2,on=true'


@settings(max_examples=60, deadline=None)
@given(st.lists(st.lists(st.integers(-50, 50), min_size=1, max_size=4, unique=True), min_size=1, max_size=3))
def test_product_covers_every_combination_once(value_lists):
    axes = [Axis(f"a{i}", f"systems.S.params.p{i}", tuple(v)) for i, v in enumerate(value_lists)]
    cells = cells_of(axes)
    assert len(cells) == math.prod(len(v) for v in value_lists)
    assert len({cell_id(c) for c in cells}) == len(cells)
    for c in cells:
        assert list(c) == [a.name for a in axes]
        assert all(c[a.name] in a.values for a in axes)


# -- dotted paths ----------------------------------------------------------------------------------

def test_set_value_reaches_params_lists_and_creates_absent_keys():
    data = {"systems": {"I_D": {"arbiter": "idiotypic", "params": {"b": 80}}, "R8": "R8", "I_D.v2": {"arbiter": "x"}},
            "stages": [{"world": "M1", "runs": {"D1": 6}}, {"world": "M2", "runs": {"D1": 6}}]}
    set_value(data, parse_path("systems.I_D.params.b"), 10)
    set_value(data, parse_path("stages.1.world"), "M3")
    set_value(data, parse_path("stages.0.runs.D1"), 2)
    set_value(data, parse_path("stages.0.world_options.dt"), 0.05)   # absent mapping created
    set_value(data, parse_path("systems.R8.params.p"), 0.5)          # short form expanded
    set_value(data, parse_path("systems.I_D.v2.params.k1"), 0.6)     # a label with a dot
    set_value(data, parse_path("time_limit"), 200)
    assert data["systems"]["I_D"]["params"] == {"b": 10}
    assert data["stages"][1]["world"] == "M3" and data["stages"][0]["runs"] == {"D1": 2}
    assert data["stages"][0]["world_options"] == {"dt": 0.05}
    assert data["systems"]["R8"] == {"arbiter": "R8", "params": {"p": 0.5}}
    assert data["systems"]["I_D.v2"]["params"] == {"k1": 0.6}
    assert data["time_limit"] == 200


KEYS = st.sampled_from(["systems", "I_D", "params", "b", "k1", "stages", "runs", "D1"])


@settings(max_examples=80, deadline=None)
@given(st.lists(KEYS, min_size=1, max_size=5), st.integers(-5, 5), st.dictionaries(KEYS, st.integers(0, 9)))
def test_set_value_puts_the_value_at_its_path_and_changes_nothing_else(parts, value, other):
    data = {"other": dict(other), "stages": [{"runs": {"D1": 1}}]}
    before = copy.deepcopy(data)
    # a path through the stages list needs an index; one through an existing number cannot go on
    blocked = (parts[0] == "stages" and len(parts) > 1) or \
        (parts[0] == "other" and len(parts) > 2 and parts[1] in other)
    if blocked:
        with pytest.raises(ArbiterInputError):
            set_value(data, tuple(parts), value)
        assert data == before  # nothing half-set
        return
    set_value(data, tuple(parts), value)
    node = data
    for part in parts[:-1]:
        node = node[part]
    assert node[parts[-1]] == value
    for key in ("other", "stages"):
        if parts[0] != key:
            assert data[key] == before[key]


@pytest.mark.parametrize("path, message", [
    ("stages.2.world", "stages[2]: index out of range, stages has 2 items"),
    ("stages.first.world", "stages is a list: expected an index (a number), got 'first'"),
    ("systems.I_D.params.b.x", "systems.I_D.params.b is an integer, not a mapping or a list"),
])
def test_set_value_errors_name_the_part_that_cannot_be_followed(path, message):
    data = {"systems": {"I_D": {"params": {"b": 80}}}, "stages": [{}, {}]}
    with pytest.raises(ArbiterInputError, match=message.replace("[", r"\[").replace("]", r"\]")
                       .replace("(", r"\(").replace(")", r"\)")):
        set_value(data, parse_path(path), 1)


@pytest.mark.parametrize("bad", ["", "a..b", ".a", "a b"])
def test_parse_path_rejects_malformed_paths(bad):
    with pytest.raises(ArbiterInputError, match="expected a dotted path"):
        parse_path(bad)


def test_overrides_parse_values_as_yaml_and_leave_the_input_alone():
    assert parse_override("stages.0.runs={D1: 1}")[2] == {"D1": 1}
    assert parse_override("sweep.b.values=[10,80]")[2] == [10, 80]
    assert parse_override("p_max=.inf")[2] == math.inf
    data = {"time_limit": 30, "stages": [{"runs": {"D1": 2}}]}
    out = apply_overrides(data, ["time_limit=200", "stages.0.runs={D1: 1}"])
    assert out == {"time_limit": 200, "stages": [{"runs": {"D1": 1}}]}
    assert data == {"time_limit": 30, "stages": [{"runs": {"D1": 2}}]}
    with pytest.raises(ArbiterInputError, match="--set time_limit: expected PATH=VALUE"):
        apply_overrides(data, ["time_limit"])


@pytest.mark.parametrize("text, number", [("1e9", 1e9), ("1E+9", 1e9), ("2.5e-3", 2.5e-3), ("2.0", 2.0)])
def test_set_reads_numbers_as_the_file_does(tmp_path, text, number):
    assert parse_override(f"time_limit={text}")[2] == number
    assert parse_override(f"x=-{text}")[2] == -number
    from_set = load_experiment(write(tmp_path, fakes.CONFIG), overrides=[f"time_limit={text}"])
    from_file = load_experiment(write(tmp_path, fakes.CONFIG.replace("time_limit: 30", f"time_limit: {text}"),
                                      "file.yaml"))
    assert from_set.stages[0].time_limit == from_file.stages[0].time_limit == number


# -- loading a sweep ----------------------------------------------------------------------------

def test_every_cell_is_an_experiment_with_its_values(tmp_path):
    sw = load_experiment(write(tmp_path, SWEEP))
    assert isinstance(sw, Sweep)
    assert [c.cell for c in sw.cells] == [{"b": 10, "len": 2}, {"b": 10, "len": 3}, {"b": 80, "len": 2},
                                         {"b": 80, "len": 3}]
    for c in sw.cells:
        assert c.systems["I_D"].params == {"b": c.cell["b"], "k1": 0.65, "k2": 0.05}
        assert c.stages[0].world_options == {"length": c.cell["len"]}
        assert c.stages[1].world_options == {"length": 2}
    assert sw.total_runs == 4 * 20
    assert len({c.fingerprint for c in sw.cells}) == 4


def test_run_ids_and_seeds_carry_the_cell_and_a_plain_file_keeps_its_own(tmp_path):
    plain = load_experiment(write(tmp_path, fakes.CONFIG, "plain.yaml"))
    tasks, _ = plan(plain, [])
    t = tasks[0]
    seed = derive_seed(7, "s1", "fake-line", "I_D", "D1", 0)   # the formula of docs/experiments.md
    assert (t.seed, t.run_id) == (seed, run_id("s1", "fake-line", "I_D", "D1", 0, seed))
    assert all(t.cell is None for t in tasks)
    sw = load_experiment(write(tmp_path, SWEEP))
    stasks, complete = plan(sw, [])
    assert not complete  # stage s2 chooses per cell, after that cell's s1
    assert len(stasks) == 4 * (12 + 4)  # s1, and the I_D runs of s2 (its best system waits)
    assert len({t.run_id for t in stasks}) == 64
    first = next(t for t in stasks if t.cell == {"b": 80, "len": 2} and t.run_id.endswith("/D1/0/" + str(t.seed)))
    cell_seed = derive_seed(7, {"b": 80, "len": 2}, "s1", "fake-line", "I_D", "D1", 0)
    assert first.seed == cell_seed != seed
    assert first.run_id == f"b=80,len=2/s1/fake-line/I_D/D1/0/{cell_seed}"
    assert len({t.seed for t in stasks}) == 64  # every cell's runs have their own seeds


def test_paper_yaml_plans_todays_run_ids():
    exp = load_experiment(ROOT / "examples" / "paper.yaml")
    tasks, _ = plan(exp, [])
    for t in tasks:
        s = derive_seed(2010, t.stage, t.world, t.system, t.paratope, t.replicate)
        assert t.run_id == f"{t.stage}/{t.world}/{t.system}/{t.paratope}/{t.replicate}/{s}"


def _line_of(text: str, start: str) -> int:
    return next(i for i, line in enumerate(text.splitlines(), 1) if line.startswith(start))


@pytest.mark.parametrize("old, new, axis, expected", [
    ("values: [10, 80]", "values: [10, -1]", "b", "sweep.b: value -1: systems.I_D.params: b: expected a number"),
    ("systems.I_D.params.b", "systems.I_D.parms.b", "b",
     "sweep.b: value 10: systems.I_D.parms: unknown key 'parms'; did you mean 'params'?"),
    ("stages.0.world_options.length", "stages.5.world_options.length", "len",
     "sweep.len: value 2: path stages.5.world_options.length: stages[5]: index out of range, stages has 2 items"),
    ("stages.0.world_options.length", "stages.0.world_options.lenght", "len",
     "sweep.len: value 2: stages[0].world: "),
])
def test_a_bad_axis_is_one_line_at_the_axis(tmp_path, old, new, axis, expected):
    text = SWEEP.replace(old, new, 1)
    with pytest.raises(ConfigError) as err:
        load_experiment(write(tmp_path, text))
    msg = str(err.value)
    where = f"{tmp_path / 'sweep.yaml'}:{_line_of(text, '  ' + axis + ':')}:{len(axis) + 5}: "
    assert msg.startswith(where + expected) and "\n" not in msg


@pytest.mark.parametrize("sweep, expected", [
    ("sweep: {b: {path: systems.I_D.params.b, values: []}}", "sweep.b.values: expected a non-empty list"),
    ("sweep: {b: {path: systems.I_D.params.b, values: [1, 1]}}", "sweep.b.values[1]: value 1 is listed twice"),
    ("sweep: {b: {path: executor.kind, values: [local]}}", "sweep.b.path: a sweep cannot vary 'executor'"),
    ("sweep: {F: {path: time_limit, values: [10]}}", "sweep.F: axis name 'F' is a column of sweep.csv"),
    ("sweep: {b: {path: time_limit, value: [10]}}", "sweep.b.value: unknown key 'value'; did you mean 'values'?"),
    ("sweep: {b: {path: time_limit, values: [10]}, c: {path: time_limit, values: [20]}}",
     "sweep.c.path: axis 'b' already sweeps time_limit"),
    ("sweep: []", "sweep: expected a mapping of axis name"),
    ("sweep: {b: {path: time_limit, values: [10], 3: x}}", "sweep.b[3]: expected a string key, got an integer 3"),
    ("sweep: {b: {path: time_limit}}", "sweep.b: missing required key 'values'"),
    ("sweep: {b: 10}", "sweep.b: expected {path: DOTTED.PATH, values: [...]}, got an integer"),
])
def test_a_malformed_sweep_is_reported_at_its_key(tmp_path, sweep, expected):
    with pytest.raises(ConfigError, match=expected.replace("[", r"\[").replace("]", r"\]")):
        load_experiment(write(tmp_path, fakes.CONFIG + sweep + "\n"))


def test_an_interaction_of_two_axes_is_reported_at_the_cell(tmp_path):
    # each value is fine alone (with the file's other values), M1 with a length option is not
    text = fakes.CONFIG + """\
sweep:
  w: {path: stages.0.world, values: [fake-line, M1]}
  len: {path: stages.0.world_options.length, values: [2]}
"""
    with pytest.raises(ConfigError) as err:
        load_experiment(write(tmp_path, text))
    msg = str(err.value)
    assert msg.startswith(f"{tmp_path / 'sweep.yaml'}:{_line_of(text, 'sweep:') + 1}:3: sweep: cell w=M1,len=2: "
                          f"stages[0].world: ")
    assert "length" in msg


def test_set_overrides_the_file_and_errors_name_the_set(tmp_path):
    p = write(tmp_path, SWEEP)
    sw = load_experiment(p, overrides=["sweep.b.values=[40]", "stages.0.runs={D1: 1}"])
    assert [c.cell for c in sw.cells] == [{"b": 40, "len": 2}, {"b": 40, "len": 3}]
    assert [c.cell for c in load_experiment(p, overrides=["sweep.len=null"]).cells] == [{"b": 10}, {"b": 80}]
    assert sw.cells[0].stages[0].runs == {"D1": 1}
    with pytest.raises(ConfigError, match=r"^--set time_limit=soon: time_limit: expected a finite number"):
        load_experiment(p, overrides=["stages.0.runs={D1: 1}", "time_limit=soon"])
    with pytest.raises(ConfigError, match=r"^--set stages.0.runs.D9=1: stages\[0\].runs.D9: unknown paratope"):
        load_experiment(p, overrides=["stages.0.runs.D9=1"])
    with pytest.raises(ArbiterInputError, match=r"^--set stages.4.runs=1: stages\[4\]: index out of range"):
        load_experiment(p, overrides=["stages.4.runs=1"])
    # a problem of the file itself is reported as the file's, not blamed on a --set
    with pytest.raises(ConfigError, match=r"^\S+sweep.yaml:5:1: time_limt: unknown key"):
        load_experiment(write(tmp_path, SWEEP.replace("time_limit: 30", "time_limt: 30")),
                        overrides=["stages.0.runs={D1: 1}"])


def test_sweep_null_by_set_is_a_plain_experiment(tmp_path):
    exp = load_experiment(write(tmp_path, SWEEP), overrides=["sweep=null"])
    assert not isinstance(exp, Sweep) and exp.total_runs == 20


# -- sweep.csv against a hand computation ----------------------------------------------------------

HAND = """\
name: hand
seed: 1
robot: fakebot
plugins: [experiment_fakes]
systems:
  I_D: {arbiter: idiotypic}
  FR: {arbiter: fake-random}
stages:
  - {name: s1, world: fake-line, systems: [I_D, FR], runs: {D1: 2}}
sweep:
  p: {path: systems.FR.params.p, values: [0.1, 0.9]}
"""


def _record(cell, system, rep, T, stalls, completed, mu, stall=None, free=None, memory=None):
    rid = f"{cell_id(cell)}/s1/fake-line/{system}/D1/{rep}/0"
    rec = {"run_id": rid, "cell": cell, "stage": "s1", "world": "fake-line", "system": system, "paratope": "D1",
           "replicate": rep, "seed": 0, "T": T, "stalls": stalls, "completed": completed, "mu_rate": mu,
           "idiotypic_difference_stall": stall, "idiotypic_difference_free": free, "antibody_usage": None,
           "trace": None}
    if memory is not None:
        rec["concentration_memory"] = memory
    return rec


def test_sweep_csv_matches_a_hand_computation(tmp_path):
    sw = load_experiment(write(tmp_path, HAND))
    out = tmp_path / "out"
    prepare_output(sw, out)
    c1, c2 = {"p": 0.1}, {"p": 0.9}
    recs = [
        # cell p=0.1: mean T 25, mean sigma 2, phi 12.5
        _record(c1, "I_D", 0, 10.0, 1, True, 0.2, stall=0.5, free=0.1, memory=0.01),
        _record(c1, "I_D", 1, 20.0, 3, True, 0.4, stall=None, free=0.3, memory=0.03),
        _record(c1, "FR", 0, 30.0, 0, False, 0.1),
        _record(c1, "FR", 1, 40.0, 4, True, 0.3),
        # cell p=0.9: mean T 50, mean sigma 1, phi 50
        _record(c2, "I_D", 0, 60.0, 2, False, 0.0, stall=0.0, free=0.0),
        _record(c2, "I_D", 1, 40.0, 0, True, 0.5, stall=None, free=0.5),
        _record(c2, "FR", 0, 50.0, 1, True, 1.0),
        _record(c2, "FR", 1, 50.0, 1, True, 0.0),
    ]
    (out / RUNS_FILE).write_text("".join(json.dumps(r) + "\n" for r in recs))
    summary = build_report(out, plots=False)
    rows = list(csv.reader(io.StringIO((out / "sweep.csv").read_text())))
    columns = csv_columns(["idiotypic_difference_pct", "idiotypic_difference_stall_pct", "idiotypic_difference_free_pct",
                           "concentration_memory_pct"])   # the idiotypic arbiter's declared figures after mu
    assert rows[0] == ["p", *columns]
    got = [dict(zip(rows[0], r)) for r in rows[1:]]
    assert [(r["p"], r["system"]) for r in got] == [("0.1", "I_D"), ("0.1", "FR"), ("0.9", "I_D"), ("0.9", "FR")]
    # F = (T + phi sigma) / 2 with the cell's own phi (12.5, then 50)
    expect = [
        dict(n=2, completed_pct=100, T=15, stalls=2, F=((10 + 12.5) / 2 + (20 + 37.5) / 2) / 2, mu_pct=30,
             idiotypic_difference_pct=30, idiotypic_difference_stall_pct=50, idiotypic_difference_free_pct=20,
             concentration_memory_pct=2),
        dict(n=2, completed_pct=50, T=35, stalls=2, F=((30 + 0) / 2 + (40 + 50) / 2) / 2, mu_pct=20),
        dict(n=2, completed_pct=50, T=50, stalls=1, F=((60 + 100) / 2 + (40 + 0) / 2) / 2, mu_pct=25,
             idiotypic_difference_pct=25, idiotypic_difference_stall_pct=0, idiotypic_difference_free_pct=25),
        dict(n=2, completed_pct=100, T=50, stalls=1, F=((50 + 50) / 2 + (50 + 50) / 2) / 2, mu_pct=50),
    ]
    for row, exp in zip(got, expect):
        assert row["stage"] == "s1" and row["world"] == "fake-line"
        for col in columns[3:]:
            if col in exp:
                assert float(row[col]) == pytest.approx(exp[col]), col
            else:
                assert row[col] == "", col  # does not apply: no concentrations (or no memory recorded)
    assert summary["n_runs"] == 8 and [c["n_runs"] for c in summary["cells"]] == [4, 4]
    report = (out / "report.md").read_text()
    assert "[sweep.csv](sweep.csv)" in report and "`systems.FR.params.p` in 0.1, 0.9" in report
    table = report[report.index("| p | Stage"):].splitlines()
    assert table[:3] == [
        "| p | Stage | World | System | n | Completed (%) | T | σ | F | μ (%) | Idiotypic diff. (%) "
        "| Idiotypic diff. in stalls (%) | Idiotypic diff. free (%) | Conc. memory (%) | stall / free "
        "| stall / free per run | Lock-ins |",
        "|---|---|---|---|" + "---:|" * 13,
        "| 0.1 | s1 | fake-line | I_D | 2 | 100 | 15.0 | 2.00 | 20.0 | 30.0 | 30.0 | 50.0 | 20.0 | 2.0 "
        "| n/a | n/a | n/a |"]
    assert table[3] == ("| 0.1 | s1 | fake-line | FR | 2 | 50 | 35.0 | 2.00 | 30.0 | 20.0 | n/a | n/a | n/a | n/a "
                        "| n/a | n/a | n/a |")  # missing values read n/a in every Markdown table


def test_a_sweep_runs_every_cell_and_chooses_best_per_cell(tmp_path):
    sw = load_experiment(write(tmp_path, SWEEP), overrides=["stages.0.runs={D1: 2}", "stages.1.runs={D1: 1}"])
    out = tmp_path / "out"
    summary = run_experiment(sw, out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None, report=build_report)
    recs = read_runs(out / RUNS_FILE)
    assert len(recs) == sw.total_runs == 4 * (6 + 2) == summary["n_runs"]
    for cell in sw.cells:
        prefix = cell_id(cell.cell) + "/"
        mine = [r for r in recs if r["run_id"].startswith(prefix)]
        assert all(r["cell"] == cell.cell for r in mine) and len(mine) == 8
        # stage s2 ran I_D and the best (lowest mean F) of FR1, FR2 in this cell's own s1
        s1 = [r for r in summary["rows"] if r["b"] == cell.cell["b"] and r["len"] == cell.cell["len"]
              and r["stage"] == "s1"]
        best = min((r for r in s1 if r["system"] != "I_D"), key=lambda r: r["F"])["system"]
        assert {r["system"] for r in mine if r["stage"] == "s2"} == {"I_D", best}


def test_sweep_plots_lines_for_one_axis_and_heatmaps_for_two(tmp_path):
    from matplotlib.image import AxesImage
    from arbiter_core.results.reader import load_output
    from arbiter_core.views.sweep_plots import sweep_figures, sweep_plots
    from arbiter_core.views.sweep_report import sweep_rows
    reduce = ["stages.0.runs={D1: 2}", "stages.1.runs={D1: 1}", "stages.0.systems=[I_D, FR1]"]
    one_axis = "sweep={b: {path: systems.I_D.params.b, values: [10, 40, 80]}}"
    for overrides in (reduce, [*reduce, one_axis]):
        out = tmp_path / str(len(overrides))
        run_experiment(load_experiment(write(tmp_path, SWEEP), overrides=overrides), out, executor=ExecutorSettings(workers=1),
                       progress=False, log=lambda m: None)
        meta, recs = load_output(out)
        axes = meta["config"]["sweep"]
        rows, samples = sweep_rows(meta, recs)
        metrics = ("F", "idiotypic_difference_pct", "concentration_memory_pct")
        figures = sweep_figures(axes, rows, samples, metrics)
        memory = any(r["concentration_memory_pct"] is not None for r in rows)  # where runs record it
        assert list(figures) == ["plots/sweep_F.png", "plots/sweep_idiotypic_difference_pct.png"] + \
            (["plots/sweep_concentration_memory_pct.png"] if memory else [])
        fig = figures["plots/sweep_F.png"]
        if len(axes) == 1:
            # a panel per stage, a line per system of that stage through its rows' F in axis order
            panels = fig.axes
            assert [ax.get_title() for ax in panels] == ["s1 in fake-line", "s2 in fake-line"]
            for ax, stage in zip(panels, ("s1", "s2")):
                assert not ax.images
                systems = list(dict.fromkeys(r["system"] for r in rows if r["stage"] == stage))
                assert [line.get_label() for line in ax.lines] == systems
                for line in ax.lines:
                    want = [next(r["F"] for r in rows if r["stage"] == stage and r["system"] == line.get_label()
                                 and r["b"] == b) for b in (10, 40, 80)]
                    assert list(line.get_xdata()) == [10.0, 40.0, 80.0]
                    assert list(line.get_ydata()) == pytest.approx(want)
                assert len(ax.collections) == len(systems)  # one band per line
        else:
            # a heat map per (stage, system), b down and len across, plus the colour bar
            keys = list(dict.fromkeys((r["stage"], r["system"]) for r in rows))
            heat = [ax for ax in fig.axes if ax.images]
            assert len(heat) == len(keys) and len(fig.axes) == len(keys) + 1
            assert all(not ax.lines for ax in heat)
            for ax, (stage, system) in zip(heat, keys):
                assert ax.get_title() == f"{system} in fake-line ({stage})"
                grid = ax.images[0].get_array()
                assert isinstance(ax.images[0], AxesImage) and grid.shape == (2, 2)
                for i, b in enumerate((10, 80)):
                    for j, length in enumerate((2, 3)):
                        row = next(r for r in rows if (r["stage"], r["system"], r["b"], r["len"])
                                   == (stage, system, b, length))
                        assert grid[i, j] == pytest.approx(row["F"])
        images = sweep_plots(out, axes, rows, samples, metrics=metrics)
        assert images == list(figures)
        for image in images:
            assert (out / image).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_sweep_bands_use_the_files_confidence_and_bootstrap_and_a_seed_per_row(tmp_path, monkeypatch):
    from arbiter_core.results.intervals import bootstrap_mean_ci, wilson_ci
    from arbiter_core.results.intervals import ci_seed
    from arbiter_core.views.sweep_plots import band
    from arbiter_core.views.sweep_report import sweep_rows
    sw = load_experiment(write(tmp_path, HAND + "report: {confidence: 0.8, bootstrap: 300}\n"))
    out = tmp_path / "out"
    prepare_output(sw, out)
    recs = [_record({"p": p}, system, rep, 10.0 + 7 * rep + 30 * p, rep, bool(rep), 0.1 * rep)
            for p in (0.1, 0.9) for system in ("I_D", "FR") for rep in (0, 1)]
    (out / RUNS_FILE).write_text("".join(json.dumps(r) + "\n" for r in recs))
    meta = json.loads((out / "experiment.json").read_text())
    rows, samples = sweep_rows(meta, recs)
    keys = [s["seed_key"] for s in samples]
    assert keys == [[1, "p=0.1/s1", "I_D"], [1, "p=0.1/s1", "FR"], [1, "p=0.9/s1", "I_D"], [1, "p=0.9/s1", "FR"]]
    for s in samples:
        assert band("T", s, confidence=0.8, n_boot=300) == bootstrap_mean_ci(
            s["T"], confidence=0.8, n_boot=300, seed=ci_seed(*s["seed_key"], "T"))
        k, n = s["completed"]
        assert band("completed_pct", s, confidence=0.8) == tuple(100 * x for x in wilson_ci(k, n, confidence=0.8))
        assert band("completed_pct", s, confidence=0.8) != band("completed_pct", s, confidence=0.99)
    seeds = {ci_seed(*s["seed_key"], m) for s in samples for m in ("T", "F")}
    assert len(seeds) == 2 * len(samples) and 0 not in seeds
    # the report draws the plots with the file's settings, and says so in the title
    import arbiter_core.views.sweep_plots as sweep_plots_module
    drawn = []
    real = sweep_plots_module.sweep_figures
    monkeypatch.setattr(sweep_plots_module, "sweep_figures",
                        lambda *a, **kw: drawn.append((kw, real(*a, **kw))) or drawn[-1][1])
    build_report(out)
    (kw, figures), = drawn
    assert {k: v for k, v in kw.items() if k != "labels"} == {"confidence": 0.8, "n_boot": 300, "plot_axes": None}
    assert kw["labels"]["concentration_memory_pct"] == "Conc. memory (%)"   # as the idiotypic arbiter declares it
    assert figures["plots/sweep_T.png"].texts[-1].get_text().endswith("mean per cell, 80 % band")


# -- the command line --------------------------------------------------------------------------

REDUCE = ["--set", "time_limit=20", "--set", "stages.0.runs={D1: 1}"]


def test_cli_validate_says_cells_and_runs(capsys):
    code, out, _ = run_cli(capsys, "validate", str(SMALL))
    assert code == 0
    assert "sweep 'sweep-small', 4 cells, 24 runs" in out
    code, out, _ = run_cli(capsys, "validate", str(SMALL), *REDUCE)
    assert code == 0 and "4 cells, 4 runs" in out


def test_cli_runs_the_small_sweep_reduced_and_reports_it(tmp_path, capsys):
    out = tmp_path / "small"
    code, text, err = run_cli(capsys, "run", str(SMALL), "--out", str(out), "--workers", "1", *REDUCE)
    assert code == 0, err
    assert "Sweep of 4 cells" in text and "| b | k1 |" in text
    assert "_ci" not in text and "[" not in text.split("| b | k1 |", 1)[1]   # no interval column as a raw list
    rows = list(csv.DictReader(io.StringIO((out / "sweep.csv").read_text())))
    assert [(r["b"], r["k1"]) for r in rows] == [("10", "0.575"), ("10", "0.65"), ("80", "0.575"), ("80", "0.65")]
    assert all(r["system"] == "I_D" and r["n"] == "1" and r["world"] == "M1" for r in rows)
    assert all(float(r["T"]) <= 20 and r["idiotypic_difference_pct"] != "" for r in rows)
    recs = read_runs(out / RUNS_FILE)
    assert sorted(cell_id(r["cell"]) for r in recs) == ["b=10,k1=0.575", "b=10,k1=0.65", "b=80,k1=0.575",
                                                        "b=80,k1=0.65"]
    plots = {p.name for p in (out / "plots").glob("sweep_*.png")}
    applies = {c for c in list(rows[0])[list(rows[0]).index("n") + 1:] if any(r[c] != "" for r in rows)}  # a plot per metric that applies
    assert plots == {f"sweep_{c}.png" for c in applies} and {"F", "T", "completed_pct"} <= applies
    report = (out / "report.md").read_text()
    assert "a sweep of 4 cells" in report and "(plots/sweep_F.png)" in report
    (out / "sweep.csv").unlink()
    code, text, _ = run_cli(capsys, "report", str(out), "--no-plots")
    assert code == 0 and (out / "sweep.csv").exists() and "Sweep of 4 cells" in text
    # another --set is another configuration: refused in the same --out
    code, _, err = run_cli(capsys, "run", str(SMALL), "--out", str(out), "--workers", "1",
                           "--set", "time_limit=30", "--set", "stages.0.runs={D1: 1}")
    assert code == 2 and "holds results of a different configuration" in err and err.count("\n") == 1


def test_cli_bad_set_is_exit_2_one_line(capsys):
    code, _, err = run_cli(capsys, "validate", str(SMALL), "--set", "sweep.b.values=[10, -5]")
    assert code == 2 and err.count("\n") == 1
    assert "--set sweep.b.values=[10, -5]: sweep.b: value -5: systems.I_D.params: b:" in err
    code, _, err = run_cli(capsys, "validate", str(SMALL), "--set", "stages.0.world=M9")
    assert code == 2 and "--set stages.0.world=M9: stages[0].world" in err


def test_sweep_phi_stage_pools_phi_over_the_cells(tmp_path):
    """report.sweep_phi: stage scores F with one phi per stage over every cell's runs."""
    sw = load_experiment(write(tmp_path, HAND + "report: {sweep_phi: stage}\n"))
    out = tmp_path / "out"
    prepare_output(sw, out)
    c1, c2 = {"p": 0.1}, {"p": 0.9}
    recs = [
        _record(c1, "I_D", 0, 10.0, 1, True, 0.2), _record(c1, "I_D", 1, 20.0, 3, True, 0.4),
        _record(c1, "FR", 0, 30.0, 0, False, 0.1), _record(c1, "FR", 1, 40.0, 4, True, 0.3),
        _record(c2, "I_D", 0, 60.0, 2, False, 0.0), _record(c2, "I_D", 1, 40.0, 0, True, 0.5),
        _record(c2, "FR", 0, 50.0, 1, True, 1.0), _record(c2, "FR", 1, 50.0, 1, True, 0.0),
    ]
    (out / RUNS_FILE).write_text("".join(json.dumps(r) + "\n" for r in recs))
    summary = build_report(out, plots=False)
    # all 8 runs: mean T 300 / 8 = 37.5, mean sigma 12 / 8 = 1.5, phi 25
    phi = 25.0
    F = {(r["cell"]["p"], r["system"]): [] for r in recs}
    for r in recs:
        F[r["cell"]["p"], r["system"]].append((r["T"] + phi * r["stalls"]) / 2)
    got = {(row["p"], row["system"]): row["F"] for row in summary["rows"]}
    assert got == pytest.approx({k: sum(v) / len(v) for k, v in F.items()})
    assert summary["sweep_phi"] == "stage"
    assert "pooled over every cell" in (out / "report.md").read_text()


def test_sweep_phi_must_be_cell_or_stage(tmp_path):
    with pytest.raises(ConfigError, match=r"report.sweep_phi: expected one of: cell, stage"):
        load_experiment(write(tmp_path, HAND + "report: {sweep_phi: pooled}\n"))


def _hand_records():
    c1, c2 = {"p": 0.1}, {"p": 0.9}
    return [
        _record(c1, "I_D", 0, 10.0, 1, True, 0.2, stall=0.5, free=0.1), _record(c1, "I_D", 1, 20.0, 3, True, 0.4, free=0.3),
        _record(c1, "FR", 0, 30.0, 0, False, 0.1), _record(c1, "FR", 1, 40.0, 4, True, 0.3),
        _record(c2, "I_D", 0, 60.0, 2, False, 0.0, stall=0.0, free=0.0), _record(c2, "I_D", 1, 40.0, 0, True, 0.5, free=0.5),
        _record(c2, "FR", 0, 50.0, 1, True, 1.0), _record(c2, "FR", 1, 50.0, 1, True, 0.0),
    ]


def test_reference_rank_per_cell(tmp_path):
    """sweep_ranks.csv: the reference's rank by mean F in each cell (F as in the hand computation above)."""
    sw = load_experiment(write(tmp_path, HAND + "reference: I_D\n"))
    out = tmp_path / "out"
    prepare_output(sw, out)
    (out / RUNS_FILE).write_text("".join(json.dumps(r) + "\n" for r in _hand_records()))
    summary = build_report(out, plots=False)
    ranks = summary["reference_ranks"]
    # cell 0.1: I_D F 20, FR F 28.75 -> first; cell 0.9: I_D F 50, FR F 50 -> tie, shares rank 1
    assert [(r["p"], r["rank"], r["systems"], r["best"]) for r in ranks] == [(0.1, 1, 2, "I_D"), (0.9, 1, 2, "I_D")]
    assert ranks[0]["reference_F"] == pytest.approx(20.0) and ranks[0]["best_F"] == pytest.approx(20.0)
    rows = list(csv.reader(io.StringIO((out / "sweep_ranks.csv").read_text())))
    assert rows[0][:5] == ["p", "stage", "world", "reference", "rank"]
    assert "first in 2 of 2" in (out / "report.md").read_text()


def test_targets_rank_the_cells_by_relative_distance(tmp_path):
    text = HAND + ("report:\n  targets: {system: I_D, stage: s1, values: {T: 20, idiotypic_difference_pct: 25}}\n")
    sw = load_experiment(write(tmp_path, text))
    out = tmp_path / "out"
    prepare_output(sw, out)
    (out / RUNS_FILE).write_text("".join(json.dumps(r) + "\n" for r in _hand_records()))
    summary = build_report(out, plots=False)
    # cell 0.1: T 15, diff 30 -> 5/20 + 5/25 = 0.45; cell 0.9: T 50, diff 25 -> 30/20 + 0 = 1.5
    got = [(d["p"], d["rank"], d["distance"]) for d in summary["target_distances"]]
    assert got == [(0.1, 1, pytest.approx(0.45)), (0.9, 2, pytest.approx(1.5))]
    rows = list(csv.reader(io.StringIO((out / "sweep_targets.csv").read_text())))
    assert rows[0] == ["p", "rank", "stage", "system", "feasible", "distance", "T", "idiotypic_difference_pct"]
    assert rows[1][:2] == ["0.1", "1"]
    assert "Closest to the targets" in (out / "report.md").read_text()


def test_sweep_plot_axes_choose_the_heat_map_axes_and_lines(tmp_path):
    """report.sweep_plot_axes: [k1, p] draws k1 down and p across; [p] draws lines against p,
    one per system and value of the other axis."""
    out = _two_axis_sweep(tmp_path, "report: {plots: false}\n")
    recs = [json.loads(line) for line in (out / RUNS_FILE).read_text().splitlines()]
    from arbiter_core.views.sweep_plots import sweep_figures
    from arbiter_core.views.sweep_report import sweep_rows
    meta = json.loads((out / "experiment.json").read_text())
    rows, samples = sweep_rows(meta, recs)
    axes = meta["config"]["sweep"]
    heat, = sweep_figures(axes, rows, samples, metrics=("T",), plot_axes=["p", "k1"]).values()
    lines, = sweep_figures(axes, rows, samples, metrics=("T",), plot_axes=["p"]).values()
    panels = [ax for ax in heat.axes if ax.images]
    assert len(panels) == 2 and panels[0].get_ylabel() == "p" and panels[0].get_xlabel() == "k1"
    assert [t.get_text() for t in panels[0].get_xticklabels()] == ["0.5", "0.65"]
    ax = lines.axes[0]
    assert ax.get_xlabel().startswith("p ") and not ax.images
    assert sorted(line.get_label() for line in ax.lines) == ["FR, k1=0.5", "FR, k1=0.65", "I_D, k1=0.5", "I_D, k1=0.65"]
    T_of = {line.get_label(): list(line.get_ydata()) for line in ax.lines}
    assert T_of["I_D, k1=0.65"] == pytest.approx([66.0, 66.0])   # mean of 65 + {0, 1, 2}


@pytest.mark.parametrize("report", ["report: {plots: false, sweep_phi: stage}\n",
                                    "report:\n  plots: false\n  targets: {system: I_D, values: {T: 20}}\n"])
def test_sweep_report_keys_in_a_file_without_a_sweep_are_an_error_at_the_key(tmp_path, capsys, report):
    key = "sweep_phi" if "sweep_phi" in report else "targets"
    base = fakes.CONFIG.replace("report: {plots: false}\n", "")
    lines = (base + report).splitlines()
    line = next(i for i, text in enumerate(lines, 1) if key in text)
    col = 1 + lines[line - 1].index(key)
    p = write(tmp_path, base + report, "plain.yaml")
    with pytest.raises(ConfigError, match=f"^{re.escape(str(p))}:{line}:{col}: report.{key}: only for a file "
                                          f"with a sweep"):
        load_experiment(p)
    code, _, err = run_cli(capsys, "validate", str(p))
    assert code == 2 and err.count("\n") == 1 and f"report.{key}: only for a file with a sweep" in err
    # the same keys are fine with a sweep; and --set sweep=null on such a file is named as the cause
    swept = write(tmp_path, base + report + "sweep:\n  b: {path: systems.I_D.params.b, values: [10]}\n")
    assert isinstance(load_experiment(swept), Sweep)
    with pytest.raises(ConfigError, match=f"^--set sweep=null: report.{key}: only for a file with a sweep"):
        load_experiment(swept, overrides=["sweep=null"])


def test_runs_go_to_the_cell_their_record_names_even_when_one_cell_id_prefixes_another(tmp_path):
    """Axis values with '/' (a world file path, a label): cell d=x/s1's run ids start with 'd=x/'."""
    text = HAND.replace("  p: {path: systems.FR.params.p, values: [0.1, 0.9]}",
                        "  d: {path: systems.FR.description, values: [x, x/s1]}")
    sw = load_experiment(write(tmp_path, text))
    assert [cell_id(c.cell) for c in sw.cells] == ["d=x", "d=x/s1"]
    out = tmp_path / "out"
    prepare_output(sw, out)
    T = {"x": 10.0, "x/s1": 50.0}
    recs = [_record({"d": d}, system, rep, T[d] + rep, 0, True, 0.0) for d in T for system in ("I_D", "FR")
            for rep in (0, 1)]
    assert all(r["run_id"].startswith("d=x/") for r in recs)
    (out / RUNS_FILE).write_text("".join(json.dumps(r) + "\n" for r in recs))
    summary = build_report(out, plots=False)
    assert [c["n_runs"] for c in summary["cells"]] == [4, 4]
    assert [(r["d"], r["system"], r["n"], r["T"]) for r in summary["rows"]] == [
        ("x", "I_D", 2, 10.5), ("x", "FR", 2, 10.5), ("x/s1", "I_D", 2, 50.5), ("x/s1", "FR", 2, 50.5)]


def _two_axis_sweep(tmp_path, report: str):
    """HAND with a k1 axis too: cells (k1, p) over {0.5, 0.65} x {0.1, 0.9}, T depending on k1 only."""
    text = HAND.replace("sweep:\n", "sweep:\n  k1: {path: systems.I_D.params.k1, values: [0.5, 0.65]}\n") + report
    sw = load_experiment(write(tmp_path, text))
    out = tmp_path / "out"
    prepare_output(sw, out)
    recs = []
    for k1 in (0.5, 0.65):
        for p in (0.1, 0.9):
            cell = {"k1": k1, "p": p}
            for s in ("I_D", "FR"):
                for r in range(3):
                    rec = _record(cell, s, r, 100 * k1 + r, r, r > 0, p)
                    rec["run_id"] = f"{cell_id(cell)}/s1/fake-line/{s}/D1/{r}/0"
                    recs.append(rec)
    (out / RUNS_FILE).write_text("".join(json.dumps(r) + "\n" for r in recs))
    return out


def test_axis_effects_test_each_plot_axis_with_the_others_pooled(tmp_path):
    from scipy import stats
    out = _two_axis_sweep(tmp_path, "report: {plots: false, sweep_plot_axes: [k1]}\n")
    summary = build_report(out)
    eff = {(e["p"], e["system"], e["metric"]): e for e in summary["axis_effects"]}
    # tested axis k1, grouped by p: T is 50 + r at k1 0.5 and 65 + r at 0.65
    e = eff["0.1", "I_D", "T"]
    assert (e["axis"], e["levels"], e["n"]) == ("k1", 2, 6)
    assert e["p_value"] == pytest.approx(stats.kruskal([50, 51, 52], [65, 66, 67]).pvalue)
    assert eff["0.1", "I_D", "stalls"]["p_value"] == pytest.approx(1.0)      # stalls 0, 1, 2 at both k1 values
    rows = list(csv.reader(io.StringIO((out / "sweep_effects.csv").read_text())))
    assert rows[0] == ["p", "stage", "system", "axis", "metric", "levels", "n", "H", "p_value"]


def test_region_contrast_compares_the_box_with_the_rest(tmp_path):
    out = _two_axis_sweep(tmp_path, "report: {plots: false, sweep_region: {k1: [0.6, 0.7]}}\n")
    summary = build_report(out)
    got = {(c["p"], c["system"], c["metric"]): c for c in summary["region_contrast"]}
    c = got["0.9", "FR", "T"]
    assert (c["inside"], c["outside"], c["n_inside"], c["n_outside"]) == (66.0, 51.0, 3, 3)
    assert got["0.9", "FR", "completed_pct"]["inside"] == pytest.approx(200 / 3)
    assert "k1 in [0.6, 0.7] against the rest" in (out / "report.md").read_text()


def test_summary_rows_carry_the_plots_bands(tmp_path):
    from arbiter_core.views.sweep_plots import band
    from arbiter_core.views.sweep_report import sweep_rows
    out = _two_axis_sweep(tmp_path, "report: {plots: false, confidence: 0.9, bootstrap: 500}\n")
    summary = build_report(out)
    meta = json.loads((out / "experiment.json").read_text())
    rows, samples = sweep_rows(meta, [json.loads(line) for line in (out / RUNS_FILE).read_text().splitlines()])
    for got, row, sample in zip(summary["rows"], rows, samples):
        assert got["F_ci"] == pytest.approx(list(band("F", sample, confidence=0.9, n_boot=500)))
        assert got["F_ci"][0] <= row["F"] <= got["F_ci"][1]
        assert got["completed_pct_ci"] == pytest.approx(list(band("completed_pct", sample, confidence=0.9)))
        assert got["concentration_memory_pct_ci"] is None                  # not recorded by these runs


@pytest.mark.parametrize("report,words", [
    ("{targets: {system: XX, values: {T: 1}}}", "report.targets.system: unknown system 'XX'"),
    ("{targets: {system: I_D, stage: nope, values: {T: 1}}}", "report.targets.stage: unknown stage 'nope'"),
    ("{targets: {system: I_D, values: {speed: 1}}}", "report.targets.values.speed: unknown metric 'speed'"),
    ("{targets: {system: I_D, values: {T: 0}}}", "report.targets.values.T: expected a target other than 0"),
    ("{targets: {system: I_D, values: {}}}", "report.targets.values: expected a non-empty mapping"),
    ("{targets: {values: {T: 1}}}", "report.targets: missing required key 'system'"),
    ("{sweep_region: {q: [0, 1]}}", "report.sweep_region.q: unknown axis 'q'"),
    ("{sweep_region: {p: [1, 0]}}", "report.sweep_region.p: expected low <= high"),
    ("{sweep_region: {p: 0.5}}", "report.sweep_region.p: expected [low, high]"),
    ("{sweep_plot_axes: [q]}", "report.sweep_plot_axes[0]: unknown axis 'q'"),
])
def test_bad_sweep_report_keys_are_one_line_errors(tmp_path, report, words):
    with pytest.raises(ConfigError, match=re.escape(words)):
        load_experiment(write(tmp_path, HAND + f"report: {report}\n"))


def test_targets_scaled_by_spread_with_a_required_range():
    """scale: spread divides each term by the metric's spread over the cells (floored at a
    cell mean's standard error); require ranks infeasible cells last."""
    from arbiter_core.results.sweep_rank import target_distances
    rows = [{"b": b, "stage": "s", "system": "I", "T": T, "stalls": S, "completed_pct": c}
            for b, T, S, c in ((1, 200.0, 10.0, 100.0), (2, 400.0, 30.0, 100.0), (3, 220.0, 20.0, 50.0))]
    samples = [{"T": [T - 1, T + 1], "stalls": [S, S]} for T, S in ((200, 10), (400, 30), (220, 20))]
    targets = {"system": "I", "values": {"T": 218.0, "stalls": 21.0}, "scale": "spread",
               "require": {"completed_pct": [90, 100]}}
    out = target_distances(["b"], rows, targets, samples)
    sT, sS = np.std([200, 400, 220], ddof=1), np.std([10, 30, 20], ddof=1)
    assert [r["b"] for r in out] == [1, 2, 3] and [r["feasible"] for r in out] == [True, True, False]
    assert out[0]["distance"] == pytest.approx(18 / sT + 11 / sS)
    assert out[2]["distance"] == pytest.approx(2 / sT + 1 / sS)   # closest, but infeasible
    flat = [{**r, "T": 300.0} for r in rows]                          # T does not vary: the floor holds
    out = target_distances(["b"], flat, {**targets, "require": {}}, samples)
    assert out[0]["distance"] - abs(21 - flat[out[0]["b"] - 1]["stalls"]) / sS == pytest.approx(82.0)
