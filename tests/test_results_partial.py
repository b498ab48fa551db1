"""Partial results say so: planned and finished runs per stage and system in summary.json,
report.md, the terminal's Table 5 and the HTML page whenever they differ; and the HTML
tables sort within each stage, the stages kept apart."""
from __future__ import annotations

import json
import re
import shutil
import subprocess
from html.parser import HTMLParser

import pytest

import experiment_fakes as fakes
from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.experiments import load_experiment, run_experiment
from arbiter_core.views.report import build_report
from arbiter_core.views.html_report import SORT_JS, write_html_report
from arbiter_core.results.tables import table5_markdown
from arbiter_core.views.report import build_report
from arbiter_core.experiments.output import RUNS_FILE


@pytest.fixture(scope="module")
def full_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("partial")
    cfg = tmp / "exp.yaml"
    cfg.write_text(fakes.CONFIG, encoding="utf-8")
    out = tmp / "full"
    run_experiment(load_experiment(cfg), out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None, report=build_report)
    return out


def _partial_copy(full, tmp_path, keep):
    out = tmp_path / "part"
    shutil.copytree(full, out)
    lines = (out / RUNS_FILE).read_text().splitlines(keepends=True)
    (out / RUNS_FILE).write_text("".join(line for line in lines if keep(json.loads(line))))
    return out


def test_a_complete_run_is_not_marked(full_run):
    summary = json.loads((full_run / "summary.json").read_text())
    assert summary["partial"] is False
    assert all(r["finished"] == r["planned"] == 4 for r in summary["runs_planned"])
    assert len(summary["runs_planned"]) == 5
    assert "Partial" not in (full_run / "report.md").read_text()
    assert " of " not in table5_markdown(summary["table5"])


def test_a_partial_run_says_what_is_missing_everywhere(full_run, tmp_path, capsys):
    # s1's FR2 keeps one run of four, and s2 (which waits for s1) none
    seen = {"n": 0}

    def keep(r):
        if r["stage"] == "s2":
            return False
        if r["system"] == "FR2":
            seen["n"] += 1
            return seen["n"] == 1
        return True

    out = _partial_copy(full_run, tmp_path, keep)
    summary = build_report(out)
    assert summary["partial"] is True
    rows = {(r["stage"], r["system"]): (r["finished"], r["planned"]) for r in summary["runs_planned"]}
    assert rows == {("s1", "I_D"): (4, 4), ("s1", "FR1"): (4, 4), ("s1", "FR2"): (1, 4),
                    ("s2", "I_D"): (0, 4), ("s2", "best of {FR1, FR2} in s1"): (0, 4)}
    md = (out / "report.md").read_text()
    assert "**Partial results: 9 of 20 planned runs finished.**" in md
    assert "| s1 | FR2 | 1 | 4 |" in md and "| s2 | best of {FR1, FR2} in s1 | 0 | 4 |" in md
    assert "| s1 | I_D | 4 | 4 |" not in md
    t5 = table5_markdown(summary["table5"])  # what the terminal prints
    fr2 = next(line for line in t5.splitlines() if "| FR2 |" in line)
    assert "| 1 of 4 |" in fr2
    assert "4 of 4" not in t5
    from arbiter_core import cli
    assert cli.main(["report", str(out), "--no-plots"]) == 0  # the terminal's tables
    printed = capsys.readouterr().out
    assert printed.index("**Partial results: 9 of 20 planned runs finished.**") < printed.index("Table 5")
    assert "| 1 of 4 |" in printed
    page = write_html_report(out, summary).read_text()
    assert "Partial results: 9 of 20 planned runs finished." in page
    assert 'id="partial"' in page
    assert re.search(r'<td data-value="1 of 4">1 of 4</td>', page)  # FR2's n in the page's Table 5


class _Cells(HTMLParser):
    """The data-value of every cell of one table, by row."""

    def __init__(self, table_id):
        super().__init__()
        self.table_id, self.inside, self.rows, self.columns = table_id, False, [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "table":
            self.inside = a.get("id") == self.table_id
            self.group = a.get("data-group") if self.inside else getattr(self, "group", None)
        elif self.inside and tag == "tr":
            self.rows.append([])
        elif self.inside and tag == "td":
            self.rows[-1].append(a.get("data-value"))
        elif self.inside and tag == "th":
            self.columns.append(a.get("data-key"))

    def handle_endtag(self, tag):
        if tag == "table":
            self.inside = False


def _sorted_by_the_page(keys, groups, direction):
    node = shutil.which("node")
    if node is None:
        pytest.skip("no node here to run the page's sort")
    script = SORT_JS + f"\nconsole.log(JSON.stringify(arbiterSortOrder({json.dumps(keys)},{json.dumps(groups)},"
    script += f"{json.dumps(direction)})));"
    return json.loads(subprocess.run([node, "-e", script], capture_output=True, text=True, check=True,
                                     timeout=30).stdout)


def test_sorting_table5_keeps_the_stages_apart(full_run):
    page = write_html_report(full_run).read_text()
    cells = _Cells("table5")
    cells.feed(page)
    rows = [r for r in cells.rows if r]
    assert cells.group == "stage"
    f_col, stage_col = cells.columns.index("F"), cells.columns.index("stage")
    keys = [[0, float(r[f_col])] for r in rows]
    groups = [r[stage_col] for r in rows]
    stages = list(dict.fromkeys(groups))
    assert len(stages) == 2
    for direction in ("asc", "desc"):
        order = _sorted_by_the_page(keys, groups, direction)
        got = [rows[k] for k in order]
        assert [r[stage_col] for r in got] == sorted(groups, key=stages.index)  # stages apart, in their order
        for stage in stages:
            fs = [float(r[f_col]) for r in got if r[stage_col] == stage]
            assert fs == sorted(fs, reverse=direction == "desc")
    # by a text column: alphabetical within each stage
    sys_col = cells.columns.index("system")
    order = _sorted_by_the_page([[1, r[sys_col]] for r in rows], groups, "asc")
    got = [rows[k] for k in order]
    assert [r[stage_col] for r in got] == sorted(groups, key=stages.index)
    assert re.search(r"data-group=\"stage\"", page)
