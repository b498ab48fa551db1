"""Learning diagnostics (arbiter_core.results.learning) on hand-built traces: the numbers add up."""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arbiter_core.results.learning import (LearningGroup, argmax_changes, door_crossings, durations, landscape_counts,
                                   room_grid, turns)
from arbiter_core.protocols import Door, WorldMap

N, L = 4, 3


def two_rooms() -> WorldMap:
    """4 m x 2 m, split at x = 2 by a wall with a door between y = 0.5 and 1.5."""
    walls = np.array([[[0, 0], [4, 0]], [[4, 0], [4, 2]], [[4, 2], [0, 2]], [[0, 2], [0, 0]],
                      [[2, 0], [2, 0.5]], [[2, 1.5], [2, 2]]], dtype=float)
    door = Door(np.array([[2, 0.5], [2, 1.5]], dtype=float), np.zeros((4, 2)))
    return WorldMap("two", (0, 0, 4, 2), walls, [], [door], (0.5, 1.0, 0.0))


def trace(dominant, chosen, tau, x=None, y=None, theta=None, delta=0.5, P0=None):
    k = len(dominant)
    P0 = np.full((N, L), 0.5) if P0 is None else P0
    x = np.linspace(0.5, 3.5, k) if x is None else np.asarray(x, float)
    return {"time": np.arange(k) * delta, "x": x, "y": np.full(k, 1.0) if y is None else np.asarray(y, float),
            "theta": np.zeros(k) if theta is None else np.asarray(theta, float),
            "dominant": np.asarray(dominant), "chosen": np.asarray(chosen), "tau": np.asarray(tau, float),
            "initial_paratope": P0, "final_paratope": P0}


def test_durations_end_at_t():
    assert durations(np.array([0.0, 0.5, 1.0]), 1.3).tolist() == pytest.approx([0.5, 0.5, 0.3])
    assert durations(np.array([]), 3.0).tolist() == []


def test_landscape_counts_by_hand():
    c = landscape_counts(np.array([0, 0, 1, 0]), np.array([2, 2, 3, 1]), np.array([0.1, -0.1, 0.1, 0.1]), (L, N))
    assert c[0, 2].tolist() == [2, 0.0, 1] and c[1, 3].tolist() == [1, 0.1, 1] and c[0, 1].tolist() == [1, 0.1, 1]
    assert c[..., 0].sum() == 4


def test_argmax_changes_by_hand():
    P0 = np.array([[0.5, 0.5, 0.5], [0.4, 0.5, 0.5], [0.3, 0.5, 0.5], [0.2, 0.5, 0.5]])
    # column 0: antibody 1 to 0.5 (a tie, the lowest index stays), to 0.6 (change to 1), then antibody 0
    # to 0.6 (a tie again: back to 0, a second change)
    changes, final = argmax_changes(P0, np.array([1, 1, 0]), np.array([0, 0, 0]), np.array([0.1, 0.1, 0.1]))
    assert changes.tolist() == [2, 0, 0] and final.tolist()[0] == 0
    changes, final = argmax_changes(P0, np.array([0]), np.array([0]), np.array([-0.2]))
    assert changes.tolist() == [1, 0, 0] and final.tolist()[0] == 1


def test_turns():
    assert turns(np.linspace(0, 4 * math.pi, 81)) == pytest.approx(2.0)
    assert turns(np.array([0.0, 3.0, -3.0])) == pytest.approx((3 + (2 * math.pi - 6)) / (2 * math.pi))
    assert turns(np.array([1.0])) == 0.0


def test_rooms_from_geometry_and_door_crossings():
    wm = two_rooms()
    label, rooms = room_grid(wm)
    assert rooms == 2 and label.shape == (4, 8)
    assert (label[:, :4] == 0).all() and (label[:, 4:] == 1).all()      # the start's room is room 0
    x = np.array([0.5, 1.5, 2.5, 3.5])
    assert door_crossings(x, np.full(4, 1.0), [d.line for d in wm.doors], 1) == [2]
    assert door_crossings(x, np.full(4, 1.0), [d.line for d in wm.doors], 0) == [None]
    # crossed after the last traced pose: the last iteration
    assert door_crossings(x[:2], np.full(2, 1.0), [d.line for d in wm.doors], 1) == [1]


def test_a_group_of_two_runs_adds_up_by_hand():
    g = LearningGroup(N, L, world_map=two_rooms())
    # run 1: 4 iterations of 0.5 s through the door; run 2: 2 iterations, the second ending at T = 1.5
    g.add(trace([0, 0, 1, 2], [1, 1, 3, 0], [0.1, 0.1, -0.1, 0.1]), T=2.0, doors_crossed=1)
    g.add(trace([2, 2], [0, 0], [0.1, 0.1], x=[0.5, 1.0]), T=1.5, doors_crossed=0)
    r = g.result()
    land = r["reward_landscape"]
    assert sum(c["n"] for c in land["cells"]) == g.iterations == 6
    cell = next(c for c in land["cells"] if (c["antigen"], c["antibody"]) == (2, 0))
    assert cell == {"antigen": 2, "antibody": 0, "n": 3, "mean_tau": pytest.approx(0.1), "success": 1.0}
    tba = r["time_by_antigen"]
    assert tba["seconds"] == pytest.approx(3.5) and sum(tba["share"].values()) == pytest.approx(1.0)
    assert tba["share"]["2"] == pytest.approx((0.5 + 0.5 + 1.0) / 3.5)
    pol = r["learned_policy"]
    assert all(sum(v["final_argmax"].values()) == 2 for v in pol["antigens"].values())
    assert pol["antigens"]["0"]["most_common"] == 0 and pol["antigens"]["0"]["final_argmax"] == {"0": 1, "1": 1}
    rooms = r["looping"]["rooms"]
    assert [x["room"] for x in rooms] == [1, 2]
    assert rooms[0]["time_mean_s"] + rooms[1]["time_mean_s"] == pytest.approx(3.5 / 2)
    assert r["markers"]["doors_crossed"] == {"0": 1, "1": 1}


@settings(max_examples=30, deadline=None)
@given(st.lists(st.lists(st.tuples(st.integers(0, L - 1), st.integers(0, N - 1), st.sampled_from([-0.2, -0.1, 0.1])),
                         min_size=1, max_size=30), min_size=1, max_size=4))
def test_the_numbers_add_up_on_any_traces(runs):
    g = LearningGroup(N, L)
    for steps in runs:
        d, c, t = (np.array(v) for v in zip(*steps))
        g.add(trace(d, c, t, theta=np.cumsum(t)), T=len(d) * 0.5, doors_crossed=0)
    r = g.result()
    assert sum(c["n"] for c in r["reward_landscape"]["cells"]) == sum(len(s) for s in runs)
    assert sum(r["time_by_antigen"]["share"].values()) == pytest.approx(1.0)
    for v in r["learned_policy"]["antigens"].values():
        assert sum(v["final_argmax"].values()) == len(runs)
    assert 0 <= r["learned_policy"]["share_at_zero"] <= 1


def test_markers_first_sight_to_crossing_by_hand():
    g = LearningGroup(N, 8, world_map=two_rooms())
    tr = trace([3, 7, 7, 3], [0, 1, 1, 0], [0.1] * 4, x=[0.5, 1.0, 1.5, 2.5], P0=np.full((N, 8), 0.5))
    g.add(tr, T=2.0, doors_crossed=1)
    m = g.result()["markers"]
    assert m["iterations_share"] == 0.5
    assert m["distance_per_iteration"] == pytest.approx((0.5 + 1.0) / 2)
    assert m["first_sight_to_crossing"] == {"0": {"runs": 1, "median_s": pytest.approx(1.0)}}


SMALL = """\
seed: 3
robot: pioneer3dx
time_limit: 150
systems:
  I_D: {arbiter: idiotypic}
  HAND: {arbiter: table, params: {policy: {0: 6, 1: 0, 2: 7, 3: 11, 4: 12, 5: [14, 15], 6: 3, 7: 13}}}
reference: I_D
stages:
  - {name: m1, world: M1, systems: [I_D, HAND], runs: {D1: 1}}
executor: {kind: local, workers: 1}
report: {trajectories: 0, traces: true, plots: false}
"""


def test_arbiter_analyze_writes_the_five_sections_and_they_add_up(tmp_path):
    import json

    from arbiter_core.experiments import load_experiment, run_experiment
    from arbiter_core.views.analysis import analyze
    cfg = tmp_path / "small.yaml"
    cfg.write_text(SMALL)
    out = tmp_path / "out"
    run_experiment(load_experiment(cfg), out, report=None)
    res = analyze(out, plots=True)
    runs = {json.loads(x)["system"]: json.loads(x) for x in (out / "runs.jsonl").read_text().splitlines()}
    for g in res["groups"]:
        rec = runs[g["system"]]
        assert sum(c["n"] for c in g["reward_landscape"]["cells"]) == g["iterations"] == rec["iterations"]
        assert sum(g["time_by_antigen"]["share"].values()) == pytest.approx(1.0)
        assert g["time_by_antigen"]["seconds"] == pytest.approx(rec["T"], abs=1e-3)
        assert all(sum(v["final_argmax"].values()) == 1 for v in g["learned_policy"]["antigens"].values())
        rooms = g["looping"]["rooms"]
        assert len(rooms) == 6 and sum(r["time_mean_s"] for r in rooms) == pytest.approx(rec["T"], abs=1e-3)
        assert g["markers"]["doors_crossed"] == {str(rec["doors_crossed"]): 1}
        assert len(g["markers"]["first_sight_to_crossing"]) <= rec["doors_crossed"]
    hand = next(g for g in res["groups"] if g["system"] == "HAND")
    assert hand["looping"]["rooms"][1]["time_mean_s"] > 0 or runs["HAND"]["doors_crossed"] == 0
    md = (out / "analysis.md").read_text()
    assert md.count("**What it learned**") == 2 and md.count("**Where its time went.**") == 2
    assert (out / "plots" / "landscape_M1_HAND.png").exists() and "(plots/landscape_M1_I_D.png)" in md
