"""The report's figures: concentrations as an antibody x time heat map with
integer antibody ticks, trajectory panels in a grid with one legend, and a labelled mean line
in the F box plots. Asserts on the figure objects, and on the PNGs of a tiny real run."""
from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from arbiter_core.views import report
from arbiter_core.registry import get_registry
from arbiter_core.views.report import build_report

NAMES = [f"behaviour-{j}" for j in range(16)]


def fake_trace(n_ab=16, k=200, seed=0):
    rng = np.random.default_rng(seed)
    C = rng.uniform(0.2, 2.0, (k, n_ab))
    alpha = rng.integers(0, n_ab, k)
    chosen = np.where(rng.random(k) < 0.3, rng.integers(0, n_ab, k), alpha)
    return {"time": 0.5 * np.arange(k), "concentrations": C, "alpha": alpha, "chosen": chosen,
            "stalled": rng.random(k) < 0.1}


def _draw(fig):
    fig.canvas.draw()
    return fig


def test_concentrations_are_a_heat_map_with_one_tick_per_antibody():
    tr = fake_trace()
    fig = _draw(report.concentration_figure(tr, NAMES, "run x"))
    heat, sel = [ax for ax in fig.axes if ax.get_ylabel() == "antibody"]
    assert len(heat.collections) == 1 and heat.get_legend() is None and not heat.lines
    values = np.asarray(heat.collections[0].get_array()).reshape(16, 200)
    np.testing.assert_allclose(values.T, tr["concentrations"] / tr["concentrations"].sum(axis=1, keepdims=True))
    assert list(heat.get_yticks()) == list(range(16))
    assert [t.get_text() for t in heat.get_yticklabels()] == [f"{j} behaviour-{j}" for j in range(16)]
    assert list(sel.get_yticks()) == list(range(-1, 16))
    assert [t.get_text() for t in sel.get_yticklabels()][:2] == ["stalled", "0 behaviour-0"]
    assert heat.get_xlim() == (0.0, 100.0) and sel.get_xlim() == heat.get_xlim()
    assert any(ax.get_ylabel() == "normalized concentration" for ax in fig.axes)   # the colour bar
    assert fig.get_figwidth() == 10 and fig.get_figheight() > 8


def test_many_antibodies_get_integer_ticks_without_names():
    fig = _draw(report.concentration_figure(fake_trace(n_ab=40), [f"b{j}" for j in range(40)], "run y"))
    for ax in [ax for ax in fig.axes if ax.get_ylabel() == "antibody"]:
        ticks = ax.get_yticks()
        assert len(ticks) >= 3 and np.array_equal(ticks, np.round(ticks))
        assert not any("b" in t.get_text() for t in ax.get_yticklabels())


@given(st.integers(1, 40), st.floats(0.2, 3.0))
def test_trajectory_grid_has_no_empty_row(n, aspect):
    rows, cols = report.trajectory_grid(n, aspect)
    assert 1 <= cols <= n and rows * cols >= n and (rows - 1) * cols < n


def test_ten_wide_panels_make_a_grid_not_a_strip():
    assert report.trajectory_grid(10, 12 / 21) == (4, 3)
    assert report.trajectory_grid(10, 1.0) == (3, 4)


needs_m1 = pytest.mark.skipif("M1" not in get_registry().names("world"), reason="world M1 is not registered")


class RoomMap:
    """A 21 m x 12 m room (M1's extent) as a WorldMap: four walls, no doors."""
    name, start, robot_radius, bounds = "room", (1.0, 1.0, 0.0), 0.25, (0.0, 0.0, 21.0, 12.0)
    walls = np.array([[[0, 0], [21, 0]], [[21, 0], [21, 12]], [[21, 12], [0, 12]], [[0, 12], [0, 0]]], float)
    obstacles: list = []
    doors: list = []


def test_trajectory_figure_panels_end_markers_and_one_legend():
    wm = RoomMap()
    systems = {f"S{i}": {"F": 100.0 + i} for i in range(10)}
    stage = {"world": "M1", "stage": "m1", "systems": systems}
    rng = np.random.default_rng(1)
    paths = {s: [(run, rng.uniform(1, 10, (30, 2)), done) for run, done in (("D1#0", True), ("D2#0", False))]
             for s in systems}
    fig = _draw(report.trajectory_figure(stage, wm, paths, 2))
    shown = [ax for ax in fig.axes if ax.axison]
    assert [ax.get_title() for ax in shown] == [f"S{i}: F = {100 + i}" for i in range(10)]
    assert len(fig.axes) == 12                           # 4 x 3, two spare cells
    w, h = fig.get_size_inches() * fig.dpi
    assert 0.6 < h / w < 1.6
    for ax in shown:
        assert ax.get_window_extent().width > 0.25 * w   # panels a quarter of the width or more
        ends = [ln.get_marker() for ln in ax.lines if ln.get_linestyle() == "None" and len(ln.get_xdata()) == 1]
        assert ends == ["o", "X"]
        assert ax.get_legend() is None
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None] + list(fig.legends)
    assert len(legends) == 1
    assert [t.get_text() for t in legends[0].get_texts()] == [
        "run D1#0", "run D2#0", "end: finished", "end: time limit"]


def test_f_boxplot_labels_its_dashed_line():
    stages = [{"world": w, "stage": s, "mean_F": m, "systems": {"A": {}, "B": {}},
               "runs": [{"system": "A", "F": 1.0}, {"system": "A", "F": 3.0}, {"system": "B", "F": 5.0}]}
              for w, s, m in (("M1", "m1", 3.0), ("M2", "m2", 4.5))]
    fig = _draw(report.f_boxplot_figure(stages, {"A": "red", "B": "blue"}))
    (legend,) = fig.legends
    texts = [t.get_text().replace("\n", " ") for t in legend.get_texts()]  # wrapped to fit a narrow figure
    assert texts[0] == "the stage's mean F over all its runs (a run below it is good)"
    assert legend.legend_handles[0].get_linestyle() == "--"
    for ax, m in zip(fig.axes, (3.0, 4.5)):
        (dashed,) = [ln for ln in ax.lines if ln.get_linestyle() == "--"]
        assert list(dashed.get_ydata()) == [m, m]
        assert ax.get_title().replace("\n", " ").endswith(f"dashed: the stage's mean F = {m:.0f}")


TINY = """\
name: tiny-plots
seed: 3
robot: pioneer3dx
time_limit: 5
systems:
  I_D: {arbiter: idiotypic}
  R8: {arbiter: R8}
stages:
  - {name: m1, world: M1, systems: [I_D, R8], runs: {D1: 1}}
report: {trajectories: 1}
executor: {kind: local, workers: 1}
"""


@needs_m1
def test_the_pngs_of_a_real_run(tmp_path):
    from PIL import Image
    from arbiter_core.experiments import load_experiment, run_experiment
    (tmp_path / "tiny.yaml").write_text(TINY)
    out = tmp_path / "out"
    run_experiment(load_experiment(tmp_path / "tiny.yaml"), out, progress=False, log=lambda m: None, report=build_report)
    w, h = Image.open(out / "plots" / "world_m1.png").size
    assert w == 770 and 0.6 < h / w < 1.6                # two panels stacked, 7 in wide at 110 dpi
    w, h = Image.open(out / "plots" / "concentrations.png").size
    assert (w, h) == (1100, int(110 * (3.2 + 0.36 * 16)))
