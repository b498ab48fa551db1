"""Table 6 says what its levels mean: each column names the direction tested (worse than the
reference) and whether it is raw or Holm-corrected, and the rule under the table (report.md, the
terminal, the HTML page; table6.csv's header) says that a low level is no evidence of better."""
from __future__ import annotations

import csv
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import stats as scipy_stats

from arbiter_core.cli import app as cli
from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.experiments import load_experiment, run_experiment
from arbiter_core.results.stats import table6_rule, welch_p
from arbiter_core.results.tables import table6_markdown

CONFIG = """\
name: labels
seed: 7
robot: fakebot
plugins: [experiment_fakes]
time_limit: 5
systems:
  I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05}}
  FR1: {arbiter: fake-random, params: {p: 0.2}}
  FR2: {arbiter: fake-random, params: {p: 0.6}}
stages:
  - {name: s1, world: fake-line, systems: [I_D, FR1, FR2], runs: {D1: 3}}
report: {plots: false}
"""

#: The situation a reader met: raw T level 62.2 (mean worse, not significantly), Holm 0.0 (p capped).
ROWS = [{"stage": "m1", "world": "M1", "system": "R3", "reference": "I_D", "T": 62.2, "stalls": 40.0, "F": 55.0,
         "T_holm": 0.0, "stalls_holm": 0.0, "F_holm": 0.0},
        {"stage": "m1", "world": "M1", "system": "R8", "reference": "I_D", "T": 1.5, "stalls": 3.0, "F": 2.0,
         "T_holm": 0.0, "stalls_holm": 0.0, "F_holm": 0.0}]


def test_the_columns_name_the_direction_and_the_correction_and_the_rule_follows():
    text = table6_markdown(ROWS)
    head = text.splitlines()[0]
    assert head == ("| Stage | World | System | T worse (raw) | σ worse (raw) | F worse (raw) | T worse (Holm) "
                    "| σ worse (Holm) | F worse (Holm) |")
    rule = text.rstrip("\n").splitlines()[-1]
    assert rule == table6_rule("I_D")
    assert "the system's mean is greater, i.e. worse, than I_D's" in rule
    assert "A low level means no evidence that it is worse, not that it is better" in rule
    assert "the raw level of the opposite test (better than I_D) is 100 - L" in rule
    assert "a Holm level of 0.0 says only that the adjusted p reached 1" in rule


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.lists(st.floats(0, 1500, allow_nan=False), min_size=2, max_size=12),
       st.lists(st.floats(0, 1500, allow_nan=False), min_size=2, max_size=12))
def test_the_rule_is_true_a_raw_level_L_is_100_minus_L_for_better(x, ref):
    """What the rule under the table claims: the one-tailed levels of "worse" and "better" add to 100."""
    p_worse = welch_p(x, ref)
    if p_worse is None or np.ptp(x) == 0 or np.ptp(ref) == 0:
        return
    p_better = float(scipy_stats.ttest_ind(x, ref, equal_var=False, alternative="less").pvalue)
    assert 100 * (1 - p_worse) == pytest.approx(100 - 100 * (1 - p_better), abs=1e-6)


def test_report_md_terminal_html_and_csv_carry_the_labels(tmp_path, capsys):
    cfg = tmp_path / "labels.yaml"
    cfg.write_text(CONFIG)
    out = tmp_path / "out"
    run_experiment(load_experiment(cfg), out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None)
    assert cli.main(["report", str(out), "--html", "--html-runs", "0"]) == 0
    terminal = capsys.readouterr().out
    rule = table6_rule("I_D")
    assert rule in terminal and "| T worse (raw) |" in terminal
    assert rule in (out / "report.md").read_text() and rule in (out / "table6.md").read_text()
    page = (out / "report.html").read_text()
    t6 = re.search(r'<table id="table6".*?</table>\s*<p class="rule">([^<]*)</p>', page, re.S)
    assert t6 and "T worse (raw)" in t6.group(0) and "F worse (Holm)" in t6.group(0)
    assert "not that it is better" in t6.group(1)
    with open(out / "table6.csv", newline="") as fh:
        header = next(csv.reader(fh))
    assert header == ["stage", "world", "system", "T_worse_level", "stalls_worse_level", "F_worse_level",
                      "T_worse_level_holm", "stalls_worse_level_holm", "F_worse_level_holm", "reference", "n",
                      "n_reference"]
