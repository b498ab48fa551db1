"""An arbiter's own ``statistics()`` figures reach Table 5 (md and CSV) and sweep.csv; the
figures an arbiter declares are named by their headings, in the terminal's, the Markdown's
and the HTML's Table 5 alike, and give a sweep its columns."""
from __future__ import annotations

import csv
import io
import json
import sys

import experiment_fakes as fakes
from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.experiments import load_experiment, run_experiment
from arbiter_core.views.report import build_report

PLUGIN = '''
from arbiter_core import hookimpl
from arbiter_core.figures import RunFigure
from arbiter_idiotypic.arbiter import IdiotypicArbiter


class Tally(IdiotypicArbiter):
    """The idiotypic choice, under another name, counting its selections."""

    name = "tally"
    figures = (RunFigure("tally_share", "Tally share"),)

    def reset(self, network, rng=None):
        super().reset(network, rng)
        self.picks = 0

    def select(self, network, presentation, rng):
        self.picks += 1
        return super().select(network, presentation, rng)

    def statistics(self):
        return {**super().statistics(), "selections": float(self.picks), "tally_share": 0.25}


@hookimpl
def arbiter_register(register):
    register.add_arbiter(Tally)
'''

CONFIG = (fakes.CONFIG.replace("plugins: [experiment_fakes]", "plugins: [experiment_fakes, tally_plugin]")
          .replace("FR1: {arbiter: fake-random, params: {p: 0.2}}", "FR1: {arbiter: tally}"))


def _run(tmp_path, text):
    (tmp_path / "tally_plugin.py").write_text(PLUGIN, encoding="utf-8")
    cfg = tmp_path / "exp.yaml"
    cfg.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    try:
        summary = run_experiment(load_experiment(cfg), out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None,
                                 report=build_report)
    finally:
        sys.modules.pop("tally_plugin", None)
    return out, summary


def test_statistics_reach_table5(tmp_path):
    out, summary = _run(tmp_path, CONFIG)
    row = next(r for r in summary["table5"] if (r["stage"], r["system"]) == ("s1", "FR1"))
    assert row["statistics"]["selections"] > 0 and row["statistics"]["tally_share"] == 0.25
    head = (out / "table5.md").read_text().splitlines()[0] + "|"
    assert "| selections |" in head and "| Tally share |" in head and "| Conc. memory |" in head
    assert "concentration_memory" not in head and "tally_share" not in head   # declared: their headings
    rows = list(csv.DictReader(io.StringIO((out / "table5.csv").read_text())))
    fr1 = next(r for r in rows if (r["stage"], r["system"]) == ("s1", "FR1"))
    assert float(fr1["selections"]) == row["statistics"]["selections"]
    fr2 = next(r for r in rows if (r["stage"], r["system"]) == ("s1", "FR2"))
    assert fr2["selections"] == ""  # an arbiter that does not report it
    records = [json.loads(x) for x in (out / "runs.jsonl").read_text().splitlines()]
    assert all("tally_share" in r and "concentration_memory" in r for r in records)   # every record carries them
    assert {r["tally_share"] for r in records if r["system"] == "FR2"} == {None}


def test_table5_reads_the_same_on_the_terminal_and_in_the_html(tmp_path, capsys):
    from arbiter_core.cli.run import print_tables
    from arbiter_core.views.html_report import build_html
    out, summary = _run(tmp_path, CONFIG.replace("FR2: {arbiter: fake-random, params: {p: 0.5}}",
                                                "FR2: {arbiter: fake-random, params: {p: 0.5}}\n  HAND: {arbiter: table, params: {policy: {0: 3}}}"
                                                ).replace("systems: [I_D, FR1, FR2]", "systems: [I_D, FR1, FR2, HAND]"))
    print_tables(summary)
    terminal = capsys.readouterr().out
    page = build_html(out, summary)
    for label in ("HAND (baseline)", "Tally share", "Conc. memory"):
        assert label in terminal and label in page


def test_declared_figures_are_a_sweep_s_columns_under_their_headings(tmp_path):
    out, summary = _run(tmp_path, CONFIG + "sweep:\n  p: {path: systems.FR2.params.p, values: [0.2, 0.4]}\n")
    rows = list(csv.DictReader(io.StringIO((out / "sweep.csv").read_text())))
    assert "selections" in rows[0] and "tally_share_pct" in rows[0] and "tally_share" not in rows[0]
    assert all(float(r["selections"]) > 0 and float(r["tally_share_pct"]) == 25.0 for r in rows if r["system"] == "FR1")
    assert all(r["tally_share_pct"] == "" for r in rows if r["system"] == "FR2")
    md = (out / "report.md").read_text()
    assert "Tally share (%)" in md and "selections" in md and "Idiotypic diff. (%)" in md
