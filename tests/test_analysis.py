"""``arbiter analyze``: hand-built traces with known answers for each item, Eq. 14
replayed exactly, and one real small run of the Pioneer in M1 through the CLI."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arbiter_core import TABLE3_IDIOTOPE, ImmuneNetwork, cli, reinforce
from arbiter_core.results.analysis import (REPLAY_TOLERANCE, alternative_rank, iterations_since_run, markdown,
                                           replay_paratope)
from arbiter_core.views.analysis import analyze
from arbiter_core.results.intervals import wilson_ci
from arbiter_core.immune import ranked
from arbiter_core.registry import get_registry
from arbiter_core.experiments.output import META_FILE, RUNS_FILE

N, L = 16, 8


def pioneer_antibodies() -> list[str]:
    return list(get_registry().get("robot", "pioneer3dx").antibodies)


def write_results(out: Path, traces: dict[str, dict[str, np.ndarray]], *, system: str = "X",
                  world: str = "W") -> Path:
    """A results directory as ``arbiter run`` writes it, with hand-built traces."""
    (out / "traces").mkdir(parents=True)
    meta = {"format": 1, "name": "hand", "config": {"p_max": 1.0, "components": {}, "idiotope": None,
                                                     "plugins": []},
            "antibodies": pioneer_antibodies(), "antigens": [str(j) for j in range(L)]}
    (out / META_FILE).write_text(json.dumps(meta))
    with open(out / RUNS_FILE, "w") as fh:
        for rid, tr in traces.items():
            np.savez(out / "traces" / f"{rid}.npz", **tr)
            fh.write(json.dumps({"run_id": rid, "world": world, "system": system, "arbiter": "x",
                                 "T": 0.5 * len(tr["chosen"]), "doors_crossed": 0,
                                 "trace": f"traces/{rid}.npz"}) + "\n")
    return out


def trace(alpha, chosen, stalled, tau, S1=None, dominant=None, P0=None, concentrations=None):
    n = len(alpha)
    P0 = np.full((N, L), 0.5) if P0 is None else P0
    dominant = np.zeros(n, dtype=np.int8) if dominant is None else np.asarray(dominant, dtype=np.int8)
    if S1 is None:
        S1 = np.tile(-np.arange(N, dtype=np.float32), (n, 1))   # rank of i = i + 1
    tr = {"alpha": np.asarray(alpha, np.int8), "chosen": np.asarray(chosen, np.int8),
          "stalled": np.asarray(stalled, bool), "tau": np.asarray(tau, np.float32),
          "dominant": dominant, "S1": np.asarray(S1, np.float32), "initial_paratope": P0,
          "time": np.arange(n, dtype=np.float32) * 0.5, "x": np.zeros(n, np.float32), "y": np.zeros(n, np.float32),
          "theta": np.zeros(n, np.float32)}
    tr["final_paratope"] = replay_paratope(P0, tr["chosen"].astype(int), dominant.astype(int),
                                           tr["tau"].astype(float))[-1].astype(np.float32)
    c, d = int(chosen[-1]), int(dominant[-1])
    tr["final_paratope"][c, d] = min(1.0, max(0.0, tr["final_paratope"][c, d] + tau[-1]))
    if concentrations is not None:
        tr["concentrations"] = np.asarray(concentrations, np.float32)
    return tr


# -- the pure pieces ---------------------------------------------------------------------------

def test_alternative_rank_counts_antibodies_ahead_other_than_alpha():
    S1 = np.array([0.2, 1.0, 0.5, 0.5, 0.9])
    assert alternative_rank(S1, alpha=1, chosen=4) == 2
    assert alternative_rank(S1, alpha=1, chosen=2) == 3     # tie with 3: the lower index first
    assert alternative_rank(S1, alpha=1, chosen=3) == 4
    assert alternative_rank(S1, alpha=1, chosen=0) == 5


@given(st.lists(st.integers(0, 4), min_size=5, max_size=5), st.integers(0, 4), st.integers(0, 4))
def test_alternative_rank_is_the_position_in_ranked_when_alpha_is_first(scores, a, c):
    S1 = np.array(scores, dtype=float)
    alpha = int(ranked(S1)[0])
    if c == alpha:
        return
    assert alternative_rank(S1, alpha, c) == list(ranked(S1)).index(c) + 1


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(st.integers(0, N - 1), st.integers(0, L - 1),
                          st.sampled_from([0.1, -0.1, -0.4, 0.3, 0.0])), min_size=1, max_size=40),
       st.floats(0.5, 1.0))
def test_replay_paratope_matches_eq14_step_by_step(steps, p_max):
    P0 = np.random.default_rng(len(steps)).uniform(0, 0.5, (N, L))
    net = ImmuneNetwork(P0.copy(), p_max=p_max)
    chosen, dom, tau = (np.array(x) for x in zip(*steps))
    P = replay_paratope(P0, chosen, dom, tau, p_max)
    for t, (c, d, r) in enumerate(steps):
        assert np.array_equal(P[t], net.paratope)
        reinforce(net, c, d, r, p_max=p_max)


def test_iterations_since_run_known_answer():
    gap = iterations_since_run(np.array([0, 1, 0, 0, 2]), 3)
    assert gap.tolist() == [[0, 0, 0], [1, 0, 0], [2, 1, 0], [1, 2, 0], [1, 3, 0]]


# -- the four items on hand-built traces ---------------------------------------------------------

def test_items_on_a_hand_built_trace(tmp_path):
    # 8 iterations: alpha is 1 (slow-right-15) in all; alternatives 2 (rank 3 by S1) in a stall,
    # 3 (rank 4) free, 2 free. S1 = -i except antibody 1 on top.
    S1 = np.tile(-np.arange(N, dtype=float), (8, 1))
    S1[:, 1] = 5.0
    alpha = [1] * 8
    chosen = [1, 2, 1, 3, 1, 2, 1, 1]
    stalled = [True, True, False, False, False, False, True, False]
    tau = [0.1, 0.1, -0.1, 0.1, 0.1, -0.1, -0.1, 0.1]
    conc = np.ones((8, N))
    conc[:, 1] = 2.0      # antibody 1 runs often: high concentration at small gaps
    out = write_results(tmp_path / "r", {"a": trace(alpha, chosen, stalled, tau, S1=S1, concentrations=conc)})
    res = analyze(out, plots=True)
    (g,) = res["groups"]
    assert g["rank_histogram"] == {"stall": {"3": 1}, "free": {"4": 1, "3": 1}}
    r = g["difference_rates"]
    assert (r["stall"]["iterations"], r["stall"]["differing"]) == (3, 1)
    assert (r["free"]["iterations"], r["free"]["differing"]) == (5, 2)
    sr = g["success_rate"]
    assert sr["stall"]["alpha"]["rate"] == 0.5 and sr["stall"]["alternative"]["rate"] == 1.0
    assert sr["free"]["alpha"]["rate"] == pytest.approx(2 / 3) and sr["free"]["alternative"]["rate"] == 0.5
    # action (Table 2, axes scaled by their span 180 deg/s and 2.15 m/s): 1 -> 2 is 30 deg/s apart
    sim = g["similarity"]
    assert sim["action"]["n"] == 3
    d12 = 30 / 180
    d13 = np.hypot(15 / 180, (1.0 - 0.06) / 2.15)
    assert sim["action"]["chosen_distance"] == pytest.approx((2 * d12 + d13) / 3)
    # idiotope: row 1 of Table 3 has 1.0 at antigen 2; rows 2 and 3 have 1.0 at antigens 0 and 1
    d = np.linalg.norm(TABLE3_IDIOTOPE - TABLE3_IDIOTOPE[1], axis=1)
    assert sim["idiotope"]["chosen_distance"] == pytest.approx(np.sqrt(2))
    assert sim["idiotope"]["baseline_distance"] == pytest.approx(np.delete(d, 1).mean())
    # paratope: every row starts at 0.5, dominant 0: at t=1 P[1, 0] = 0.6 vs P[2, 0] = 0.5; at t=3
    # P[1, 0] = 0.5 = P[3, 0]; at t=5 P[1, 0] = 0.6 = P[2, 0]
    assert sim["paratope"]["chosen_distance"] == pytest.approx(0.1 / 3, abs=1e-6)
    assert g["paratope_replay_max_error"] < 1e-6
    mem = {b["from"]: (b["n"], b["mean_concentration"]) for b in g["memory"]["bins"]}
    assert sum(n for n, _ in mem.values()) == 7 + 6 + 4   # antibody 1 from t=1, 2 from t=2, 3 from t=4
    assert g["memory"]["spearman"] < 0
    assert (out / "analysis.json").exists() and json.loads((out / "analysis.json").read_text()) == res
    md = (out / "analysis.md").read_text()
    for heading in ("Difference rates", "Rank of alternatives", "Success", "Similarity", "Memory"):
        assert f"**{heading}" in md
    assert (out / "plots" / "analysis_W_X.png").stat().st_size > 0


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(st.integers(0, N - 1), st.integers(0, N - 1), st.booleans()), min_size=1,
                max_size=30))
def test_rank_histogram_counts_sum_to_the_split_differing_iterations(rows):
    from arbiter_core.results.analysis import _Group
    g = _Group("W", "X", "x", N)
    S1 = np.random.default_rng(len(rows)).uniform(0, 1, (len(rows), N))
    alpha = S1.argmax(axis=1)
    chosen = np.array([c for _, c, _ in rows])
    stalled = np.array([s for _, _, s in rows])
    g.add({"alpha": alpha, "chosen": chosen, "stalled": stalled, "tau": np.zeros(len(rows)), "S1": S1,
           "dominant": np.zeros(len(rows), int)}, None, TABLE3_IDIOTOPE, 1.0)
    res = g.result()
    for split, mask in (("stall", stalled), ("free", ~stalled)):
        differing = int(np.sum((chosen != alpha) & mask))
        assert sum(res["rank_histogram"][split].values()) == differing
        assert res["difference_rates"][split]["differing"] == differing
        assert all(2 <= int(k) <= N for k in res["rank_histogram"][split])


def test_markdown_says_when_a_system_keeps_no_concentrations(tmp_path):
    out = write_results(tmp_path / "r", {"a": trace([0, 0], [0, 1], [False, False], [0.1, 0.1])})
    res = analyze(out, plots=False)
    assert "keeps no concentrations" in markdown(res)
    assert not (out / "plots").exists()


def test_each_group_links_its_own_plot_only(tmp_path):
    out = tmp_path / "r"
    write_results(out, {"a": trace([0, 0], [0, 1], [False, False], [0.1, 0.1])}, system="R1")
    with open(out / RUNS_FILE, "a") as fh:
        np.savez(out / "traces" / "b.npz", **trace([0, 0], [1, 1], [False, False], [0.1, 0.1]))
        fh.write(json.dumps({"run_id": "b", "world": "W", "system": "R10", "arbiter": "x", "T": 1.0,
                             "doors_crossed": 0, "trace": "traces/b.npz"}) + "\n")
    analyze(out, plots=True)
    md = (out / "analysis.md").read_text()
    r1, r10 = md.split("## R10 in W")
    assert "(plots/analysis_W_R1.png)" in r1 and "R10.png" not in r1
    assert "(plots/analysis_W_R10.png)" in r10 and "R1.png" not in r10


def test_a_replay_off_the_traced_paratope_is_flagged(tmp_path):
    good = trace([0, 0], [0, 1], [False, False], [0.1, 0.1])
    bad = {**good, "final_paratope": good["final_paratope"] + np.float32(0.01)}
    res = analyze(write_results(tmp_path / "good", {"a": good}), plots=False)
    assert res["groups"][0]["paratope_replay_max_error"] < REPLAY_TOLERANCE
    assert "**Warning.**" not in (tmp_path / "good" / "analysis.md").read_text()
    res = analyze(write_results(tmp_path / "bad", {"a": bad}), plots=False)
    assert res["groups"][0]["paratope_replay_max_error"] == pytest.approx(0.01, rel=1e-3)
    md = (tmp_path / "bad" / "analysis.md").read_text()
    assert "**Warning.** The paratope replayed through Eq. 14 ends up to 0.01 from the traced" in md


def test_success_intervals_are_wilson_95(tmp_path):
    out = write_results(tmp_path / "r", {"a": trace([0] * 4, [0, 0, 0, 1], [False] * 4, [0.1, -0.1, 0.2, 0.1])})
    alpha = analyze(out, plots=False)["groups"][0]["success_rate"]["free"]["alpha"]
    assert (alpha["successes"], alpha["iterations"]) == (2, 3)
    assert alpha["interval"] == pytest.approx(list(wilson_ci(2, 3, confidence=0.95)))


# -- bad input -----------------------------------------------------------------------------------

def run_cli(capsys, *argv):
    code = cli.main(list(argv))
    return (code,) + capsys.readouterr()


def test_bad_directories_are_one_line_errors(tmp_path, capsys):
    code, _, err = run_cli(capsys, "analyze", str(tmp_path / "none"))
    assert code == 2 and "none: no such directory" in err and err.count("\n") == 1
    (tmp_path / "empty").mkdir()
    code, _, err = run_cli(capsys, "analyze", str(tmp_path / "empty"))
    assert code == 2 and "no runs.jsonl" in err and err.count("\n") == 1
    tr = trace([0], [1], [False], [0.1])
    del tr["S1"]
    out = write_results(tmp_path / "old", {"a": tr})
    code, _, err = run_cli(capsys, "analyze", str(out))
    assert code == 2 and "has no S1 column" in err and "Traceback" not in err
    assert not (out / "analysis.json").exists() and not (out / "analysis.md").exists()


# -- a real small run ------------------------------------------------------------------------------

SMALL = """
name: small
seed: 3
robot: pioneer3dx
time_limit: 40
systems:
  I_D: {arbiter: idiotypic}
  R8: {arbiter: R8}
reference: I_D
stages:
  - {name: m1, world: M1, systems: [I_D, R8], runs: {D1: 1}}
executor: {kind: local, workers: 1}
report: {trajectories: 0, traces: true, plots: false}
"""


def test_real_small_run_through_the_cli(tmp_path, capsys):
    cfg = tmp_path / "small.yaml"
    cfg.write_text(SMALL)
    out = tmp_path / "out"
    code, _, err = run_cli(capsys, "run", str(cfg), "--out", str(out), "--no-report")
    assert code == 0, err
    code, stdout, err = run_cli(capsys, "analyze", str(out))
    assert code == 0, err
    assert "M1 I_D" in stdout and "M1 R8" in stdout
    res = json.loads((out / "analysis.json").read_text())
    runs = {json.loads(line)["system"]: json.loads(line) for line in (out / RUNS_FILE).read_text().splitlines()}
    for g in res["groups"]:
        rec = runs[g["system"]]
        assert g["iterations"] == rec["iterations"]
        r = g["difference_rates"]
        assert r["all"]["differing"] == rec["mu_count"]
        assert r["stall"]["iterations"] == rec["stall_iterations"]
        assert g["paratope_replay_max_error"] < 1e-4
        assert all(v is not None for v in g["similarity"].values()) or r["all"]["differing"] == 0
    by = {g["system"]: g for g in res["groups"]}
    assert by["I_D"]["memory"] is not None and by["R8"]["memory"] is None
    assert (out / "plots" / "analysis_M1_I_D.png").exists() and (out / "analysis.md").exists()


def test_choice_fit_recovers_the_parameters_of_simulated_choices():
    from arbiter_core.results.analysis import choice_fit
    rng = np.random.default_rng(4)
    K, M = 1500, 15
    zS, zM, D = rng.normal(size=(K, M)), rng.normal(size=(K, M)), rng.uniform(0, 2, (K, M))
    L = (0.7 * zS + 0.3 * zM) / 0.5 - 1.0 * D
    p = np.exp(L - L.max(axis=1, keepdims=True))
    p /= p.sum(axis=1, keepdims=True)
    y = np.array([rng.choice(M, p=row) for row in p])
    fit = choice_fit(zS, zM, D, y)
    assert fit["recency"] == "prefer" and fit["n"] == K
    assert 0.6 <= fit["w"] <= 0.8 and 0.4 <= fit["temperature"] <= 0.7 and 0.5 <= fit["similar"] <= 2.0
    assert fit["loglik"] > fit["loglik_without_similar"] > fit["loglik_uniform"]
    assert choice_fit(zS[:0], zM[:0], D[:0], y[:0]) is None
