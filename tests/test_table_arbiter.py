"""The ``table`` arbiter: a fixed antigen -> antibody policy, registered, conformant, a baseline."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from arbiter_core import ArbiterInputError, ImmuneNetwork, Presentation, create_arbiter
from arbiter_core.episode import Episode
from arbiter_core.experiments import BestOf, load_builtin_paratope, load_experiment, plan, resolve_stage
from arbiter_core.immune import strength_of_match
from arbiter_core.testing import check_arbiter
from arbiter_table import HAND_POLICY, TableArbiter


def network(n=16, l=8, seed=0):
    rng = np.random.default_rng(seed)
    return ImmuneNetwork(rng.uniform(0.5, 0.75, (n, l)), rng.uniform(0, 1, (n, l)))


def test_registered_and_conformant_with_the_hand_policy():
    arb = create_arbiter("table", policy=HAND_POLICY)
    assert isinstance(arb, TableArbiter) and type(arb).baseline is True
    check_arbiter("table", params={"policy": HAND_POLICY}, n=16, l=8, max_examples=10)


def test_the_table_decides_and_alternates_by_the_iteration():
    arb = TableArbiter(policy={"0": 6, 5: [14, 15], 3: 11})
    net = network()
    arb.reset(net)
    chosen = [arb.select(net, Presentation({d}, d)).chosen for d in (0, 5, 3, 5, 5, 0, 5)]
    assert chosen == [6, 15, 11, 15, 14, 6, 14]      # iteration k runs [14, 15][k % 2]
    arb.reset(net)                                   # the alternation starts over
    assert [arb.select(net, Presentation({5}, 5)).chosen for _ in range(3)] == [14, 15, 14]


def test_alpha_is_the_best_match_and_an_unlisted_antigen_runs_it():
    arb = TableArbiter(policy={0: 6})
    net = network(seed=3)
    arb.reset(net)
    sel = arb.select(net, Presentation({2, 3}, 2))
    assert sel.alpha == sel.chosen == int(np.argmax(strength_of_match(net.paratope, Presentation({2, 3}, 2))))
    sel = arb.select(net, Presentation({0}, 0))
    assert sel.chosen == 6 and sel.alpha == int(np.argmax(net.paratope[:, 0]))


def test_no_learning_the_choices_ignore_the_paratope():
    arb = TableArbiter(policy=HAND_POLICY)
    a, b = network(seed=1), network(seed=2)
    arb.reset(a)
    first = [arb.select(a, Presentation({d}, d)).chosen for d in range(8)]
    arb.reset(b)
    assert [arb.select(b, Presentation({d}, d)).chosen for d in range(8)] == first == [6, 0, 7, 11, 12, 15, 3, 13]


@pytest.mark.parametrize("policy, message", [
    ("hand", r"^policy: expected a mapping of antigen -> antibody"),
    ({-1: 3}, r"^policy: antigen: expected an index >= 0, got -1$"),
    ({0: "fast"}, r"^policy.0: expected an index >= 0, got 'fast'$"),
    ({0: []}, r"^policy.0: expected an antibody or a non-empty list"),
    ({0: True}, r"^policy.0: expected an index >= 0, got True$"),
    ({0: 1, "0": 2}, r"^policy: antigen 0 is given twice$"),
])
def test_bad_policies_are_one_line_errors(policy, message):
    with pytest.raises(ArbiterInputError, match=message):
        TableArbiter(policy=policy)


def test_an_index_beyond_the_network_is_refused_at_reset():
    with pytest.raises(ArbiterInputError, match=r"^policy.0: antibody 16 out of range, the network has 16"):
        TableArbiter(policy={0: 16}).reset(network())
    with pytest.raises(ArbiterInputError, match=r"^policy: antigen 8 out of range"):
        TableArbiter(policy={8: 1}).reset(network())


@pytest.mark.parametrize("seed", [1, 2])
def test_the_table_is_the_benchmarks_hand_policy(seed):
    # the same choices as benchmarks/hand_policy.py stepping the episode by hand, so the same run
    ep = Episode("M1", "table", load_builtin_paratope("D1"), seed, time_limit=300, record_trace=False,
                 arbiter_params={"policy": HAND_POLICY}, robot="pioneer3dx")
    by_table = ep.run()
    hand = Episode("M1", None, None, seed, time_limit=300, record_trace=False, robot="pioneer3dx")
    while not hand.done:
        d = hand.presentation.dominant
        hand.step(15 if d == 5 and hand.iterations % 2 else {5: 14}.get(d, HAND_POLICY[d]))
    assert by_table.completed and (by_table.T, by_table.iterations) == (hand.result().T, hand.result().iterations)


CONFIG = """\
robot: pioneer3dx
time_limit: 30
systems:
  I_D: {arbiter: idiotypic}
  R8: {arbiter: R8}
  HAND: {arbiter: table, params: {policy: {0: 6, 1: 0, 2: 7, 3: 11, 4: 12, 5: [14, 15], 6: 3, 7: 13}}}
reference: I_D
stages:
  - {name: m1, world: M1, systems: [I_D, R8, HAND], runs: {D1: 1}}
  - name: m2
    world: M2
    systems: [I_D, BEST]
    runs: {D1: 1}
"""


def test_best_all_leaves_the_baseline_out_unless_named(tmp_path: Path):
    cfg = tmp_path / "hand.yaml"
    cfg.write_text(CONFIG.replace("BEST", "{best: all, in: m1}"), encoding="utf-8")
    exp = load_experiment(cfg)
    assert exp.baselines == frozenset({"HAND"}) and exp.stages[1].systems[1].named is False
    # HAND finishes M1's 30 s far ahead of R8, yet best: all picks R8
    records = [{"run_id": t.run_id, "stage": "m1", "system": t.system, "T": 30.0 if t.system != "HAND" else 5.0,
                "stalls": 1} for t in plan(exp, [])[0]]
    assert resolve_stage(exp, exp.stages[1], records) == ["I_D", "R8"]
    cfg.write_text(CONFIG.replace("BEST", "{best: [R8, HAND], in: m1}"), encoding="utf-8")
    named = load_experiment(cfg)
    assert named.stages[1].systems[1] == BestOf(("R8", "HAND"), "m1", "F")
    assert resolve_stage(named, named.stages[1], records) == ["I_D", "HAND"]
    json.dumps(named.config)


def test_a_baseline_is_labelled_and_out_of_phi_and_the_holm_family():
    from arbiter_core.results.stats import analyse

    def rec(system, i, T, stalls):
        return {"run_id": f"{system}{i}", "stage": "m1", "world": "M1", "system": system, "T": T,
                "stalls": stalls, "completed": True, "mu_rate": 0.1}
    runs = [rec("I_D", i, 300 + 10 * i, 20 + i) for i in range(4)] + \
           [rec("R8", i, 400 + 10 * i, 30 + i) for i in range(4)]
    hand = [rec("HAND", i, 80 + i, 1) for i in range(4)]
    plain, withhand = analyse(runs, reference="I_D"), analyse(runs + hand, reference="I_D", baselines={"HAND"})
    a, b = plain["stages"][0], withhand["stages"][0]
    assert b["phi"] == a["phi"] and b["mean_F"] == a["mean_F"]           # the baseline changes no one's F
    assert b["systems"]["R8"]["F"] == a["systems"]["R8"]["F"]
    row6 = {r["system"]: r for r in withhand["table6"]}
    assert row6["R8"]["F_holm"] == {r["system"]: r for r in plain["table6"]}["R8"]["F_holm"]
    assert row6["HAND"]["baseline"] and row6["HAND"]["F_holm"] is None
    assert [r["system"] for r in withhand["table5"] if r["baseline"]] == ["HAND"]
    assert b["systems"]["HAND"]["good_pct"] == 100.0
    from arbiter_core.results.tables import table5_markdown, table6_markdown
    assert "| HAND (baseline) |" in table5_markdown(withhand["table5"])
    assert "| HAND (baseline) |" in table6_markdown(withhand["table6"])
