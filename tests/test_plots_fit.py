"""Every figure the reports make keeps its text inside the canvas (matplotlib's tight bbox
within the figure), at the sizes those reports use, down to the smallest: the sweep heat
maps of examples/sweep-small.yaml (a sweep_F.png of 440 x 308 px), the report's
plots and the replay's frame."""
from __future__ import annotations

from pathlib import Path

import pytest
from matplotlib.figure import Figure

from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.experiments import load_experiment, run_experiment
from arbiter_core.views.report import build_report
from seeing_run import make_run

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


@pytest.fixture
def checked_figures(monkeypatch):
    """Wraps Figure.savefig to check, before each save, that every drawn artist lies inside the canvas."""
    seen: list[tuple[str, tuple[float, float], Figure]] = []
    save = Figure.savefig

    def checking(self, fname, *args, **kwargs):
        self.canvas.draw()
        tight = self.get_tightbbox(self.canvas.get_renderer())
        w, h = self.get_figwidth(), self.get_figheight()
        inside = tight.x0 >= -0.01 and tight.y0 >= -0.01 and tight.x1 <= w + 0.01 and tight.y1 <= h + 0.01
        seen.append((Path(str(fname)).name, (w, h), inside, tuple(round(v, 2) for v in tight.extents)))
        return save(self, fname, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", checking)
    return seen


def _outside(seen):
    return [(name, size, extents) for name, size, inside, extents in seen if not inside]


def test_the_sweep_small_plots_keep_their_text_inside(tmp_path, checked_figures):
    exp = load_experiment(EXAMPLES / "sweep-small.yaml", overrides=["time_limit=30", "stages.0.runs={D1: 1, D2: 1}"])
    run_experiment(exp, tmp_path / "out", executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None, report=build_report)
    names = [name for name, *_ in checked_figures]
    assert "sweep_F.png" in names
    size = next(s for n, s, *_ in checked_figures if n == "sweep_F.png")
    assert size == pytest.approx((4.0, 2.8))  # 440 x 308 px at 110 dpi: the smallest the reports make
    assert _outside(checked_figures) == []


def test_the_report_plots_keep_their_text_inside(tmp_path, checked_figures):
    make_run(tmp_path)
    assert {"world_m1.png", "F_boxplot.png", "antibody_usage.png", "concentrations.png"} <= \
        {name for name, *_ in checked_figures}
    assert _outside(checked_figures) == []


def test_the_comparison_plot_keeps_its_text_inside(tmp_path, checked_figures):
    import experiment_fakes as fakes
    from arbiter_core.views.compare import write_comparison
    dirs = []
    for seed in (7, 8):
        cfg = tmp_path / f"e{seed}.yaml"
        cfg.write_text(fakes.CONFIG.replace("seed: 7", f"seed: {seed}"), encoding="utf-8")
        run_experiment(load_experiment(cfg), tmp_path / f"e{seed}", executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None)
        dirs.append(tmp_path / f"e{seed}")
    write_comparison(dirs, tmp_path / "cmp")
    assert [name for name, *_ in checked_figures] == ["compare.png"]
    assert _outside(checked_figures) == []
