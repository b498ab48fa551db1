"""``replications: K``: the whole protocol K times from K derived seeds into one directory,
resumable, and its report (rank distribution, pooled Tables 5 and 6, power, each
replication's tables), run end to end on the fake robot and on a reduced paper file."""
from __future__ import annotations

import csv
import json
import re
from pathlib import Path

import pytest

import experiment_fakes as fakes
from arbiter_core.cli import app as cli
from arbiter_core.experiments import ConfigError, ExecutorSettings, parse_experiment, run_experiment
from arbiter_core.experiments.planning import plan
from arbiter_core.experiments.replications import Replications, replication_seed
from arbiter_core.results.stats import analyse
from arbiter_core.results.tables import table6_csv_keys
from arbiter_core.views.report import build_report

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
TEXT = fakes.CONFIG + "replications: 3\n"


def test_each_replication_is_the_file_with_its_own_seed():
    reps = parse_experiment(TEXT)
    single = parse_experiment(fakes.CONFIG)
    assert isinstance(reps, Replications) and reps.count == 3 and reps.total_runs == 3 * single.total_runs
    assert reps.seeds == {k: replication_seed(7, k) for k in range(3)} and len(set(reps.seeds.values())) == 3
    for k, cell in enumerate(reps.cells):
        assert cell.cell == {"replication": k} and cell.systems == single.systems and cell.stages == single.stages
    tasks, complete = plan(reps, [])
    assert not complete                                           # the later stage waits for its own first
    ids = [t.run_id for t in tasks]
    assert len(ids) == len(set(ids)) and all(re.match(r"^replication=\d/", i) for i in ids)
    assert len({t.seed for t in tasks}) == len(tasks)
    assert parse_experiment(TEXT).fingerprint == reps.fingerprint != parse_experiment(
        fakes.CONFIG + "replications: 4\n").fingerprint


@pytest.mark.parametrize("extra, words", [
    ("replications: 0\n", "replications: expected an integer >= 1, got 0"),
    ("replications: two\n", "replications: expected an integer, got"),
    ("replications: 2\nsweep:\n  b: {path: systems.I_D.params.b, values: [1, 2]}\n",
     "sweep: a file runs either a sweep or replications, not both"),
])
def test_bad_replications_are_one_line_errors(extra, words):
    with pytest.raises(ConfigError, match=re.escape(words)):
        parse_experiment(fakes.CONFIG + extra)


def test_replications_run_resume_and_report(tmp_path):
    reps = parse_experiment(TEXT)
    out = tmp_path / "out"
    first = parse_experiment(fakes.CONFIG + "replications: 2\n")
    assert first.seeds == {k: reps.seeds[k] for k in (0, 1)}     # a replication's seed does not depend on K
    run_experiment(reps, out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None)
    recs = [json.loads(line) for line in (out / "runs.jsonl").read_text().splitlines()]
    assert len(recs) == reps.total_runs and {r["cell"]["replication"] for r in recs} == {0, 1, 2}
    lines = (out / "runs.jsonl").read_text().splitlines()
    (out / "runs.jsonl").write_text("\n".join(lines[:25]) + "\n")  # as if stopped part way
    messages = []
    summary = run_experiment(reps, out, executor=ExecutorSettings(workers=1), progress=False, log=messages.append, report=build_report)
    assert "25 already in" in messages[0] and summary["n_runs"] == reps.total_runs
    for k in range(3):                                            # each replication's tables: its own analysis
        mine = [r for r in recs if r["cell"]["replication"] == k]
        own = analyse(mine, stages=[("s1", "fake-line"), ("s2", "fake-line")], reference="I_D",
                      order=["I_D", "FR1", "FR2"], seed=reps.seeds[k])
        assert summary["per_replication"][str(k)]["table5"] == json.loads(json.dumps(own["table5"]))
    ranks = {(r["stage"], r["system"]): r for r in summary["ranks"]}
    assert sum(r["best"] for (st, _), r in ranks.items() if st == "s1") >= 3
    assert all(r["replications"] == 3 for (st, _), r in ranks.items() if st == "s1")
    pooled = {(r["stage"], r["system"]): r for r in summary["table5"]}
    assert pooled[("s1", "I_D")]["n"] == 12 and pooled[("s1", "I_D")]["replications"] == 3
    for name in ("report.md", "ranks.csv", "table5.csv", "table6.csv", "power.csv", "replications_table5.csv",
                 "replications_table6.csv", "summary.json"):
        assert (out / name).exists(), name
    with open(out / "replications_table5.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    assert {r["replication"] for r in rows} == {"0", "1", "2"}
    text = (out / "report.md").read_text()
    for heading in ("## Rank by mean F", "## Table 5 pooled", "## Table 6 pooled", "## The power of the paper's design",
                    "### Replication 2"):
        assert heading in text
    claims = {p["claim"]: p for p in summary["power"]}
    best = claims["I_D has the lowest mean F of the learners in s1 (fake-line)"]
    assert best["replications"] == 3 and best["held"] == ranks[("s1", "I_D")]["best"]


def test_the_paper_replications_file_reduced_runs_through_the_cli(tmp_path, capsys):
    out = tmp_path / "reps"
    assert cli.main(["run", str(EXAMPLES / "paper-replications.yaml"), "--out", str(out), "--workers", "1",
                     "--set", "replications=2", "--set", "time_limit=20", "--set", "stages.0.runs={D1: 1}",
                     "--set", "stages.1.runs={D1: 1}", "--set", "report.plots=false"]) == 0
    printed = capsys.readouterr().out
    assert "2 replications" in printed and "Table 5 pooled over the replications" in printed
    summary = json.loads((out / "summary.json").read_text())
    m1 = [r for r in summary["ranks"] if r["stage"] == "m1"]
    assert len(m1) == 10 and {r["system"] for r in m1} == {"I_D", *(f"R{i}" for i in range(1, 10))}  # HAND: baseline
    assert any(p["claim"].startswith("I_D has the lowest mean F of the learners in m2") for p in summary["power"])
    assert cli.main(["report", str(out), "--no-plots"]) == 0                 # the report again, from the directory
    again = capsys.readouterr().out
    assert "m1 I_D: best in" in again and "Table 5 pooled over the replications" in again
    assert printed.count("Conc. memory") == again.count("Conc. memory") == 1   # pooled Table 5, headed as declared
    check_tables_as_the_paper_report_shows_them(out)


def header(path: Path) -> list[str]:
    with open(path, newline="") as fh:
        return next(csv.reader(fh))


def check_tables_as_the_paper_report_shows_them(out: Path) -> None:
    """Tables 5 and 6 of a replications directory under the headings and CSV names of a
    single experiment's report: the arbiters' statistics under their declared headings in
    the pooled and every replication's Table 5, Table 6's levels named by their direction."""
    text = (out / "report.md").read_text()
    assert "concentration_memory" not in text
    heads = [line for line in text.splitlines() if line.startswith("| Stage | World | System | T |")]
    assert len(heads) == 3 and all("| Conc. memory |" in h for h in heads)   # pooled, replications 0 and 1
    six = [line for line in text.splitlines() if line.startswith("| Stage | World | System | T worse")]
    assert len(six) == 3 and all("| T worse (raw) |" in h and "| F worse (Holm) |" in h for h in six)
    assert header(out / "table6.csv") == table6_csv_keys()
    assert header(out / "replications_table6.csv") == ["replication", *table6_csv_keys()]
    with open(out / "table6.csv", newline="") as fh:
        levels = {r["system"]: r["F_worse_level_holm"] for r in csv.DictReader(fh) if r["stage"] == "m1"}
    assert levels.pop("HAND") == "" and len(levels) == 9 and all(levels.values())  # a baseline: no Holm level
    for name in ("table5.csv", "replications_table5.csv"):
        assert "concentration_memory" in header(out / name), name
    summary = json.loads((out / "summary.json").read_text())
    pooled = {(r["stage"], r["system"]): r for r in summary["table5"]}
    assert 0.0 <= pooled[("m1", "I_D")]["statistics"]["concentration_memory"] <= 1.0
    assert pooled[("m1", "R1")]["statistics"] == {}
