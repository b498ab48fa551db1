"""The same runs give the same numbers whatever order they finished in: every table, CSV
and JSON field of a report is rebuilt identically from a shuffled ``runs.jsonl``."""
from __future__ import annotations

import random

import experiment_fakes as fakes
from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.experiments import load_experiment, run_experiment
from arbiter_core.views.report import build_report
from arbiter_core.views.report import build_report
from arbiter_core.experiments.output import RUNS_FILE

SWEEP = fakes.CONFIG + "sweep:\n  p: {path: systems.FR1.params.p, values: [0.2, 0.4]}\n"
REPORT_FILES = ("summary.json", "table5.md", "table5.csv", "table6.md", "table6.csv", "report.md")
SWEEP_FILES = ("summary.json", "sweep.csv", "sweep.md", "report.md")


def _outputs(out, names):
    return {name: (out / name).read_text(encoding="utf-8") for name in names if (out / name).exists()}


def _shuffled_report_is_identical(tmp_path, text, names, seed):
    cfg = tmp_path / "exp.yaml"
    cfg.write_text(text, encoding="utf-8")
    out = tmp_path / "out"
    run_experiment(load_experiment(cfg), out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None)
    build_report(out)
    before = _outputs(out, names)
    lines = (out / RUNS_FILE).read_text(encoding="utf-8").splitlines(keepends=True)
    for k in range(3):  # three different finishing orders
        random.Random(seed + k).shuffle(lines)
        (out / RUNS_FILE).write_text("".join(lines), encoding="utf-8")
        build_report(out)
        after = _outputs(out, names)
        assert after.keys() == before.keys()
        for name in before:
            assert after[name] == before[name], f"{name} changed when runs.jsonl was shuffled"
    return before


def test_a_shuffled_runs_file_gives_the_same_report(tmp_path):
    got = _shuffled_report_is_identical(tmp_path, fakes.CONFIG, REPORT_FILES, 1)
    assert "_low" in got["table5.csv"] and len(got) == len(REPORT_FILES)


def test_a_shuffled_sweep_gives_the_same_report(tmp_path):
    got = _shuffled_report_is_identical(tmp_path, SWEEP, SWEEP_FILES, 5)
    assert "sweep.csv" in got and "summary.json" in got
