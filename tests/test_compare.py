"""``arbiter compare``: several results directories side by side, per (cell, stage, world,
system); differences with Welch and Mann-Whitney tests, Holm over the rows; the
unmatched keys listed; bad input one line and exit 2."""
from __future__ import annotations

import csv
import io

import pytest
from scipy import stats

import experiment_fakes as fakes
from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.results.comparison import compare
from arbiter_core.views.compare import write_comparison
from arbiter_core.errors import ArbiterInputError
from arbiter_core.experiments import load_experiment, run_experiment
from arbiter_core.views.report import build_report
from arbiter_core.results.intervals import holm
from arbiter_core.experiments.output import RUNS_FILE, read_runs

SWEEP = fakes.CONFIG + "sweep:\n  p: {path: systems.FR1.params.p, values: [0.2, 0.4]}\n"


def _run(tmp, name, text):
    cfg = tmp / f"{name}.yaml"
    cfg.write_text(text, encoding="utf-8")
    run_experiment(load_experiment(cfg), tmp / name, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None)
    return tmp / name


@pytest.fixture(scope="module")
def dirs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("compare")
    a = _run(tmp, "a", fakes.CONFIG)
    b = _run(tmp, "b", fakes.CONFIG.replace("seed: 7", "seed: 8"))
    c = _run(tmp, "c", fakes.CONFIG.replace("systems: [I_D, FR1, FR2]", "systems: [I_D, FR1]")
             .replace("systems: [I_D, {best: all, in: s1}]", "systems: [I_D]"))
    return tmp, a, b, c


def test_two_directories_side_by_side(dirs, tmp_path):
    _, a, b, _ = dirs
    result = write_comparison([a, b], tmp_path / "cmp")
    for name in ("compare.md", "compare.csv", "compare.png"):
        assert (tmp_path / "cmp" / name).is_file()
    rows = list(csv.DictReader(io.StringIO((tmp_path / "cmp" / "compare.csv").read_text())))
    ra, rb = read_runs(a / RUNS_FILE), read_runs(b / RUNS_FILE)
    xa = [r["T"] for r in ra if (r["stage"], r["system"]) == ("s1", "FR2")]
    xb = [r["T"] for r in rb if (r["stage"], r["system"]) == ("s1", "FR2")]
    row = next(r for r in rows if (r["stage"], r["system"], r["metric"], r["directory"]) == ("s1", "FR2", "T", "b"))
    assert float(row["mean"]) == pytest.approx(sum(xb) / len(xb))
    assert float(row["difference"]) == pytest.approx(sum(xb) / len(xb) - sum(xa) / len(xa))
    assert float(row["welch_p"]) == pytest.approx(stats.ttest_ind(xb, xa, equal_var=False).pvalue)
    assert float(row["mannwhitney_p"]) == pytest.approx(stats.mannwhitneyu(xb, xa, alternative="two-sided").pvalue)
    assert float(row["low"]) <= float(row["mean"]) <= float(row["high"])
    # Holm over the rows of one metric
    family = [r for r in result["rows"] if r["metric"] == "T" and r["directory"] == "b"]
    assert [r["welch_p_holm"] for r in family] == holm([r["welch_p"] for r in family])
    # s2's chosen system may differ between the two: what is not in both is listed
    md = (tmp_path / "cmp" / "compare.md").read_text()
    assert "| s1 | fake-line | FR2 |" in md and "## T (s)" in md and "## σ (stalls)" in md
    shared = {tuple(k) for k in result["shared"]}
    assert ("", "s1", "fake-line", "I_D") in shared
    for u in result["unmatched"]:
        assert f"- {' / '.join(p for p in u['key'] if p)}: in" in md


def test_different_systems_are_matched_on_what_they_share(dirs):
    _, a, b, c = dirs
    result = compare([a, b, c])
    shared = {tuple(k)[1:] for k in result["shared"]}
    assert shared == {("s1", "fake-line", "I_D"), ("s1", "fake-line", "FR1"), ("s2", "fake-line", "I_D")}
    unmatched = {tuple(u["key"])[1:]: u["in"] for u in result["unmatched"]}
    assert unmatched[("s1", "fake-line", "FR2")] == ["a", "b"]
    assert {r["directory"] for r in result["rows"]} == {"a", "b", "c"}
    assert all(r["baseline"] == "a" for r in result["rows"] if r["directory"] != "a")


def test_a_sweep_is_compared_per_cell(tmp_path):
    s1 = _run(tmp_path, "s1", SWEEP)
    s2 = _run(tmp_path, "s2", SWEEP.replace("seed: 7", "seed: 9"))
    result = write_comparison([s1, s2], tmp_path / "cmp")
    cells = {k[0] for k in result["shared"]}
    assert cells == {"p=0.2", "p=0.4"}
    md = (tmp_path / "cmp" / "compare.md").read_text()
    assert "| Cell | Stage | World | System |" in md and "| p=0.4 | s1 | fake-line | FR1 |" in md


def test_bad_input_is_one_line(dirs, tmp_path):
    _, a, _, _ = dirs
    (tmp_path / "junk").mkdir()
    (tmp_path / "file.txt").write_text("x")
    cases = [([a], "expected at least two results directories, got 1"),
             ([a, tmp_path / "junk"], "no runs.jsonl"),
             ([a, tmp_path / "nowhere"], "no such directory"),
             ([a, tmp_path / "file.txt"], "no such directory")]
    for given, part in cases:
        with pytest.raises(ArbiterInputError) as err:
            write_comparison(given, tmp_path / "out")
        assert part in str(err.value) and "\n" not in str(err.value)
    assert not (tmp_path / "out").exists()  # nothing half-written


def test_the_command_line(dirs, tmp_path, capsys, monkeypatch):
    from arbiter_core import cli
    _, a, b, _ = dirs
    monkeypatch.chdir(tmp_path)
    code = cli.main(["compare", str(a), str(b)])
    out, err = capsys.readouterr()
    assert code == 0, err
    default = tmp_path / "results" / "compare"   # under results/, which .gitignore holds
    assert (default / "compare.md").is_file() and (default / "compare.png").is_file()
    assert not (tmp_path / "compare").exists()
    assert "shared by 2 directories" in out
    code = cli.main(["compare", str(a), str(b), "-o", str(tmp_path / "elsewhere"), "--no-plots"])
    capsys.readouterr()
    assert code == 0 and (tmp_path / "elsewhere" / "compare.csv").is_file()
    assert not (tmp_path / "elsewhere" / "compare.png").exists()
    (tmp_path / "junk").mkdir()
    for argv, part in ((["compare", str(a)], "expected at least two results directories, got 1"),
                       (["compare", str(a), str(tmp_path / "junk")], "no runs.jsonl")):
        code = cli.main(argv)
        _, err = capsys.readouterr()
        assert code == 2 and err.startswith("arbiter compare: error: ") and part in err
        assert err.count("\n") == 1 and "Traceback" not in err


def test_a_world_matched_under_another_name(dirs, tmp_path, capsys):
    """--world NAME=AS pairs the same maze run under two names (two simulators)."""
    import json
    from arbiter_core.cli import app
    tmp, a, b, _ = dirs
    renamed = tmp_path / "renamed"
    renamed.mkdir()
    (renamed / "experiment.json").write_text((b / "experiment.json").read_text())
    lines = [json.loads(x) for x in (b / RUNS_FILE).read_text().splitlines()]
    (renamed / RUNS_FILE).write_text("".join(json.dumps({**r, "world": "sim2:" + r["world"]}) + "\n" for r in lines))
    with pytest.raises(ArbiterInputError, match="no \\(cell, stage, world, system\\) in common") as err:
        compare([a, renamed])
    assert str(err.value).endswith("match them with --world sim2:fake-line=fake-line")
    plain = compare([a, b])
    aliased = compare([a, renamed], worlds={"sim2:fake-line": "fake-line"})
    assert aliased["shared"] == plain["shared"]
    assert [r["mean"] for r in aliased["rows"]] == [r["mean"] for r in plain["rows"]]
    assert app.main(["compare", str(a), str(renamed), "--world", "sim2:fake-line=fake-line",
                     "-o", str(tmp_path / "c"), "--no-plots"]) == 0
    assert app.main(["compare", str(a), str(renamed), "--world", "nonsense"]) == 2
    assert "--world nonsense: expected NAME=AS" in capsys.readouterr().err


def _interval_of(result, key, metric, directory):
    row = next(r for r in result["rows"] if (r["cell"], r["stage"], r["system"], r["metric"], r["directory"])
               == (*key, metric, directory))
    return [row["low"], row["high"]]


def test_compare_gives_the_intervals_of_the_directory_s_own_report(tmp_path):
    """One interval rule: compare's interval of a directory's mean is the one its report prints."""
    cfg = tmp_path / "exp.yaml"
    cfg.write_text(fakes.CONFIG.replace("report: {", "report: {confidence: 0.9, bootstrap: 500, "), encoding="utf-8")
    out = tmp_path / "one"
    summary = run_experiment(load_experiment(cfg), out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None,
                             report=build_report)
    result = compare([out, out])
    assert result["confidence"] == [0.9, 0.9] and result["n_boot"] == [500, 500]
    for row in summary["table5"]:
        for metric in ("T", "stalls"):
            for label in result["labels"]:
                assert _interval_of(result, ("", row["stage"], row["system"]), metric, label) == row[f"{metric}_ci"]


def test_compare_gives_a_sweep_s_intervals_as_its_report(tmp_path):
    cfg = tmp_path / "sweep.yaml"
    cfg.write_text(SWEEP, encoding="utf-8")
    out = tmp_path / "sw"
    summary = run_experiment(load_experiment(cfg), out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None,
                             report=build_report)
    result = compare([out, out])
    for row in summary["rows"]:
        for metric in ("T", "stalls"):
            got = _interval_of(result, (f"p={row['p']}", row["stage"], row["system"]), metric, result["labels"][0])
            assert got == pytest.approx(row[f"{metric}_ci"], rel=1e-12)


def test_an_undefined_test_stays_undefined_through_holm_and_no_phi_is_compared(dirs):
    """What replaced the retired simulator script: a test that cannot be made is None, never a
    (Holm) p of 1, and F, whose phi is each directory's own, is not compared."""
    from arbiter_core.results.comparison import mann_whitney, welch_two_sided
    assert welch_two_sided([300.0], [280.0, 310.0]) is None               # one run on a side
    assert welch_two_sided([300.0, 300.0], [300.0, 300.0]) is None        # neither varies, equal means
    assert welch_two_sided([300.0, 300.0], [280.0, 280.0]) == 0.0
    assert mann_whitney([], [280.0]) is None
    assert holm([None, 0.01, 0.04]) == [None, 0.02, 0.04]
    _, a, b, _ = dirs
    result = compare([a, b])
    assert {r["metric"] for r in result["rows"]} == {"T", "stalls"}
