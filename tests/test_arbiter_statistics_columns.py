"""An arbiter's own ``statistics()`` figures reach Table 5 (md and CSV) and sweep.csv, and a
sweep whose concentrations come from an arbiter other than the idiotypic one does not
label them "Idiotypic diff."."""
from __future__ import annotations

import csv
import io
import sys

import experiment_fakes as fakes
from arbiter_core.experiments import load_experiment, run_experiment
from arbiter_core.views.report import build_report

PLUGIN = '''
from arbiter_core import hookimpl
from arbiter_idiotypic.arbiter import IdiotypicArbiter


class Tally(IdiotypicArbiter):
    """The idiotypic choice, under another name, counting its selections."""

    name = "tally"

    def reset(self, network, rng=None):
        super().reset(network, rng)
        self.picks = 0

    def choose(self, network, match, rng=None):
        self.picks += 1
        return super().choose(network, match, rng)

    def statistics(self):
        return {**super().statistics(), "selections": float(self.picks)}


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
        summary = run_experiment(load_experiment(cfg), out, workers=1, progress=False, log=lambda m: None,
                                 report=build_report)
    finally:
        sys.modules.pop("tally_plugin", None)
    return out, summary


def test_statistics_reach_table5(tmp_path):
    out, summary = _run(tmp_path, CONFIG)
    row = next(r for r in summary["table5"] if (r["stage"], r["system"]) == ("s1", "FR1"))
    assert row["statistics"]["selections"] > 0
    t5 = (out / "table5.md").read_text()
    assert "| selections |" in t5.splitlines()[0] + "|" and "concentration_memory" in t5.splitlines()[0]
    rows = list(csv.DictReader(io.StringIO((out / "table5.csv").read_text())))
    fr1 = next(r for r in rows if (r["stage"], r["system"]) == ("s1", "FR1"))
    assert float(fr1["selections"]) == row["statistics"]["selections"]
    fr2 = next(r for r in rows if (r["stage"], r["system"]) == ("s1", "FR2"))
    assert fr2["selections"] == ""  # an arbiter that does not report it


def test_statistics_reach_sweep_csv_and_the_heading_names_no_idiotypic_difference(tmp_path):
    out, summary = _run(tmp_path, CONFIG + "sweep:\n  p: {path: systems.FR2.params.p, values: [0.2, 0.4]}\n")
    rows = list(csv.DictReader(io.StringIO((out / "sweep.csv").read_text())))
    assert "selections" in rows[0]
    assert all(float(r["selections"]) > 0 for r in rows if r["system"] == "FR1")
    md = (out / "report.md").read_text()
    assert "Idiotypic diff." not in md and "Conc. diff. (%)" in md and "selections" in md
    from arbiter_core.views.sweep_report import difference_labels
    meta = __import__("json").loads((out / "experiment.json").read_text())
    assert difference_labels(meta["config"])["idiotypic_difference_pct"].startswith("chosen ≠ alpha")
