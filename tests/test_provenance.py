"""Results record what made them (Python, numpy, scipy, the core, every plugin that
provided a used component, with its source hash); resuming into a directory made with
other versions is refused with one line naming what changed, ``--force`` reruns; the
reports print the provenance at the top."""
from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

import numpy
import scipy

import experiment_fakes as fakes
from arbiter_core import cli
from arbiter_core.experiments.provenance import differences
from arbiter_core.experiments.output import META_FILE, RUNS_FILE, read_runs



def _setup(tmp_path: Path, name: str) -> tuple[Path, Path, Path]:
    """A copy of the fakes plugin as module ``name`` beside a config that uses it (each
    test its own name: a config's plugin folder stays on sys.path)."""
    plugin = tmp_path / f"{name}.py"
    shutil.copy(fakes.__file__, plugin)
    cfg = tmp_path / "exp.yaml"
    cfg.write_text(fakes.CONFIG.replace("plugins: [experiment_fakes]", f"plugins: [{name}]"), encoding="utf-8")
    return plugin, cfg, tmp_path / "out"


def _run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_the_results_record_their_versions_and_the_report_prints_them(tmp_path, capsys):
    plugin, cfg, out = _setup(tmp_path, "fakes_copy")
    try:
        code, _, err = _run(capsys, "run", str(cfg), "--out", str(out), "--workers", "1", "--no-report")
        assert code == 0, err
        code, _, err = _run(capsys, "report", str(out), "--html", "--no-plots")
        assert code == 0, err
    finally:
        sys.modules.pop("fakes_copy", None)
    for name in (META_FILE, "summary.json"):
        prov = json.loads((out / name).read_text())["provenance"]
        assert prov["python"] == ".".join(map(str, sys.version_info[:3]))
        assert (prov["numpy"], prov["scipy"]) == (numpy.__version__, scipy.__version__)
        assert prov["core"]["distribution"] == "idiotypic-arbiter" and prov["core"]["version"]
        assert set(prov["plugins"]) == {"fakes_copy", "idiotypic"}
        own = prov["plugins"]["fakes_copy"]
        assert own["distribution"] is None and len(own["source_sha256"]) == 64
        assert {"arbiter:fake-random", "world:fake-line", "robot:fakebot"} <= set(own["components"])
        idio = prov["plugins"]["idiotypic"]
        assert (idio["package"], idio["distribution"]) == ("arbiter_idiotypic", "idiotypic-arbiter")
        assert idio["components"] == ["arbiter:idiotypic"]
    report = (out / "report.md").read_text().splitlines()
    assert report[2].startswith(f"- Python {prov['python']}, numpy {numpy.__version__}, scipy {scipy.__version__}")
    assert any(line.startswith("- plugin fakes_copy (fakes_copy, no distribution") for line in report[:6])
    page = (out / "report.html").read_text()
    assert page.index('class="provenance"') < page.index("Table 5")
    assert f"numpy {numpy.__version__}" in page


def test_a_changed_plugin_or_version_is_refused_and_force_reruns(tmp_path, capsys):
    plugin, cfg, out = _setup(tmp_path, "fakes_edited")
    argv = ("run", str(cfg), "--out", str(out), "--workers", "1", "--no-report")
    try:
        assert _run(capsys, *argv)[0] == 0
        first = {r["run_id"]: r for r in read_runs(out / RUNS_FILE)}
        plugin.write_text(plugin.read_text() + "\n# an edit that could change select()\n")
        code, _, err = _run(capsys, *argv)
        assert code == 2 and err.count("\n") == 1, err
        assert "holds results made with other versions (plugin fakes_edited source changed" in err
        assert len(read_runs(out / RUNS_FILE)) == 20  # nothing discarded
        code, _, err = _run(capsys, *argv, "--force")
        assert code == 0, err
        assert "20 runs done" in err
        again = {r["run_id"]: r for r in read_runs(out / RUNS_FILE)}
        assert again.keys() == first.keys()
        # a recorded numpy version that is not this one
        meta = json.loads((out / META_FILE).read_text())
        meta["provenance"]["numpy"] = "1.0.0"
        (out / META_FILE).write_text(json.dumps(meta))
        code, _, err = _run(capsys, *argv)
        assert code == 2 and f"numpy 1.0.0 -> {numpy.__version__}" in err and err.count("\n") == 1
        # the same versions resume (nothing to do)
        meta["provenance"]["numpy"] = numpy.__version__
        (out / META_FILE).write_text(json.dumps(meta))
        code, _, err = _run(capsys, *argv)
        assert code == 0 and "0 runs done" in err, err
    finally:
        sys.modules.pop("fakes_edited", None)


def test_differences_name_each_change():
    old = {"python": "3.11.7", "numpy": "2.0", "scipy": "1.1", "core": {"version": "0.1.0", "source_sha256": "a" * 64},
           "plugins": {"p": {"version": "1", "source_sha256": "b" * 64}, "q": {"version": "1"}}}
    new = {"python": "3.11.7", "numpy": "2.1", "scipy": "1.1", "core": {"version": "0.1.0", "source_sha256": "c" * 64},
           "plugins": {"p": {"version": "2", "source_sha256": "b" * 64}, "r": {"version": "1"}}}
    assert differences(old, new) == ["numpy 2.0 -> 2.1", "core source changed (sha256 aaaaaaaaaaaa -> cccccccccccc)",
                                     "plugin p 1 -> 2", "plugin q no longer used", "plugin r now used"]
    assert differences(new, new) == []
