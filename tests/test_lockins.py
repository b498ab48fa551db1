"""Lock-ins (arbiter_core.lockins): the definition on hand-built arrays and against a
brute-force reading of it, and on a real pinned trace (I_D in M2 under examples/paper.yaml,
seed 2010, run D1/5), where a run record counts them."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from arbiter_core.experiments.experiment import lockin_fields
from arbiter_core.lockins import MIN_LENGTH, Stretch, lockin_counts, lockin_stretches

FIXTURE = Path(__file__).parent / "fixtures" / "traces" / "I_D-M2-lockin.npz"


def pinned() -> dict[str, np.ndarray]:
    with np.load(FIXTURE) as z:
        return {k: z[k] for k in z.files}


def pinned_results(tmp_path: Path) -> Path:
    """A results directory holding the pinned run: its record, its trace and the paper's
    configuration trimmed to I_D in M2."""
    import shutil
    out = tmp_path / "paper"
    (out / "traces").mkdir(parents=True)
    record = json.loads(FIXTURE.with_suffix(".json").read_text())
    shutil.copy(FIXTURE, out / record["trace"])
    shutil.copy(FIXTURE.parent / "experiment.json", out / "experiment.json")
    (out / "runs.jsonl").write_text(json.dumps(record) + "\n")
    return out


def arrays(chosen, tau, others=1.0, n=4):
    """S1 where the chosen antibody matches 0.5 and every other antibody ``others``."""
    chosen = np.asarray(chosen)
    S1 = np.full((len(chosen), n), others, dtype=np.float32)
    S1[np.arange(len(chosen)), chosen] = 0.5
    return chosen, np.asarray(tau, np.float32), S1


def test_a_stretch_of_failures_of_one_antibody_is_a_lockin_from_min_length():
    for k in (MIN_LENGTH - 1, MIN_LENGTH, 50):
        c, t, S = arrays([2] * k, [-0.1] * k)
        assert lockin_stretches(c, t, S) == ([Stretch(0, k, 2)] if k >= MIN_LENGTH else [])


def test_a_success_another_antibody_or_no_alternative_ends_a_stretch():
    c, t, S = arrays([1] * 60, [-0.2] * 60)
    t[25] = 0.0                                              # tau = 0 is not a failure
    assert lockin_stretches(c, t, S) == [Stretch(0, 25, 1), Stretch(26, 34, 1)]
    c2 = c.copy()
    c2[30] = 3
    assert lockin_stretches(c2, np.full(60, -0.1, np.float32), S) == [Stretch(0, 30, 1), Stretch(31, 29, 1)]
    S[40] = 0.0                                              # nothing else matches at iteration 40
    S[40, 1] = 0.5
    assert lockin_stretches(c, np.full(60, -0.1, np.float32), S, min_length=5) == [
        Stretch(0, 40, 1), Stretch(41, 19, 1)]
    assert lockin_counts(c, np.full(60, -0.1, np.float32), S, min_length=5) == (2, 59)


def test_the_locked_antibodys_own_match_does_not_count_as_an_alternative():
    c, t, S = arrays([0] * 30, [-0.1] * 30, others=0.0)
    assert lockin_stretches(c, t, S) == []


def brute_force(chosen, tau, S1, k):
    """Every maximal stretch of the definition, found iteration by iteration."""
    ok = [tau[i] < 0 and any(S1[i, j] > 0 for j in range(S1.shape[1]) if j != chosen[i]) for i in range(len(chosen))]
    out, i = [], 0
    while i < len(chosen):
        if not ok[i]:
            i += 1
            continue
        j = i
        while j + 1 < len(chosen) and ok[j + 1] and chosen[j + 1] == chosen[i]:
            j += 1
        if j - i + 1 >= k:
            out.append(Stretch(i, j - i + 1, int(chosen[i])))
        i = j + 1
    return out


@settings(max_examples=200, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 2), st.sampled_from([-0.2, -0.1, 0.0, 0.1]),
                          st.sampled_from([0.0, 0.3])), max_size=80), st.integers(1, 6))
def test_the_stretches_are_the_definitions(rows, k):
    chosen = np.array([r[0] for r in rows], dtype=np.int8)
    tau = np.array([r[1] for r in rows], dtype=np.float32)
    S1 = np.full((len(rows), 3), 0.0, dtype=np.float32).reshape(len(rows), 3)
    for i, r in enumerate(rows):
        S1[i, (r[0] + 1) % 3] = r[2]                         # the one alternative matches, or not
        S1[i, r[0]] = 0.4
    assert lockin_stretches(chosen, tau, S1, k) == brute_force(chosen, tau, S1, k)


def test_min_length_must_be_positive():
    with pytest.raises(ValueError, match="min_length"):
        lockin_stretches(np.zeros(3, int), np.zeros(3), np.zeros((3, 2)), 0)


def test_the_pinned_run_locks_into_fast_left_15_while_stalled():
    tr = pinned()
    found = lockin_stretches(tr["chosen"], tr["tau"], tr["S1"])
    assert [(s.antibody, s.length) for s in found] == [(4, 1738)]
    s = found[0]
    span = slice(s.start, s.start + s.length)
    assert np.bincount(tr["dominant"][span]).argmax() == 5                 # antigen 5, stalled
    assert np.all(tr["tau"][span] < 0) and np.mean(tr["collided"][span]) > 0.9
    assert s.start + s.length == 3000                                      # it lasts to the time limit


def test_a_run_record_counts_its_lockins_from_the_trace():
    tr = pinned()
    record = json.loads((FIXTURE.with_suffix(".json")).read_text())
    assert record["iterations"] == len(tr["chosen"]) and not record["completed"]
    assert lockin_fields(tr) == {"lockins": 1, "lockin_iterations": 1738}
    assert lockin_fields(None) == {"lockins": None, "lockin_iterations": None}
    assert lockin_fields({k: v for k, v in tr.items() if k != "S1"})["lockins"] is None


def test_the_diagnostic_shows_the_locked_antibody_held_up_by_s3():
    """On the pinned run: the recomputed network terms reproduce the traced concentrations
    through Eqs. 11 and 13, and the locked antibody's Sg beats alpha's only through S3."""
    from arbiter_core.network import TABLE3_IDIOTOPE
    from arbiter_core.results.run_traces import replay_paratope
    from arbiter_core.results.lockins import LockinGroup, lockin_markdown
    from arbiter_idiotypic import IdiotypicArbiter
    tr = pinned()
    arb = IdiotypicArbiter(b=80, k1=0.65, k2=0.05, step=1.0)
    P = replay_paratope(tr["initial_paratope"], tr["chosen"].astype(int), tr["dominant"].astype(int),
                        tr["tau"].astype(float))
    C = tr["concentrations"].astype(float)
    for t in (1, 1500, 2999):                                       # Eq. 11 with the recomputed Sg, then Eq. 13
        Sg = arb.global_match(P[t], TABLE3_IDIOTOPE, C[t - 1], tr["S1"][t], int(tr["alpha"][t]))["Sg"]
        grown = np.maximum(C[t - 1] + 80 * Sg - 0.05 * C[t - 1], 0)
        np.testing.assert_allclose(16 * grown / grown.sum(), C[t], rtol=1e-5, atol=1e-5)
    group = LockinGroup()
    group.add("pinned", tr, paratopes=P, idiotope=TABLE3_IDIOTOPE, arbiter=arb,
              start_concentrations=arb.start_concentrations(16))
    res = group.result([f"ab{i}" for i in range(16)], [f"ag{j}" for j in range(8)])
    assert (res["count"], res["iterations"], res["runs_with"]) == (1, 1738, 1)
    assert res["by_antibody_antigen"][0] == {"antibody": 4, "antibody_name": "ab4", "antigen": 5,
                                                  "antigen_name": "ag5", "count": 1, "iterations": 1738}
    lo, alt = res["network"]["locked"], res["network"]["alternative"]
    assert lo["S1"] < 0.5 < 2.0 < alt["S1"]                         # the locked antibody hardly matches ...
    assert lo["C"] > alt["C"] and lo["Sg"] > alt["Sg"]               # ... yet it leads on C and Sg
    assert lo["S3"] > 1.0 and lo["S3"] > alt["Sg"] - lo["S1"] + 0.65 * lo["S2"]   # S3 is what holds it there
    assert alt["S3"] == 0.0                                          # the best alternative is alpha: no network term
    assert res["locked_is_alpha_share"] == 0.0 and res["stalled_share"] > 0.8
    span = np.arange(3000 - 1738, 3000)
    column = P[span, :, tr["dominant"][span].astype(int)]
    assert res["floor_share"] == pytest.approx(np.mean(column[:, 4] == 0))      # fast-left-15's stall score
    assert res["column_floor_share"] == pytest.approx(np.mean(column.max(axis=1) == 0))
    text = " ".join(lockin_markdown({"lockins": res}))
    assert "1 in 1 of 1 runs, 1738 iterations" in text and "ab4 with ag5 dominant" in text and "S3" in text


def test_arbiter_analyze_reports_the_pinned_lockin(tmp_path):
    """``arbiter analyze`` on a results directory holding the pinned run (its record and the
    paper's configuration, trimmed to I_D in M2): the group's lock-ins, with Sg, in both files."""
    from arbiter_core.cli import app as cli
    out = pinned_results(tmp_path)
    assert cli.main(["analyze", str(out), "--no-plots"]) == 0
    group = json.loads((out / "analysis.json").read_text())["groups"][0]
    lk = group["lockins"]
    assert (group["world"], group["system"], lk["count"], lk["iterations"]) == ("M2", "I_D", 1, 1738)
    assert lk["by_antibody_antigen"][0]["antibody_name"] == "fast-left-15"
    assert lk["network"]["locked"]["Sg"] > lk["network"]["alternative"]["Sg"]
    text = (out / "analysis.md").read_text()
    assert "**Lock-ins**" in text and "fast-left-15 with stalled dominant: 1 (1738 iterations)" in text


def test_analyze_lockins_only_writes_the_lockins_alone(tmp_path):
    from arbiter_core.cli import app as cli
    out = pinned_results(tmp_path)
    assert cli.main(["analyze", str(out), "--lockins-only"]) == 0
    assert not (out / "analysis.json").exists()
    got = json.loads((out / "lockins.json").read_text())["groups"]
    assert [(g["world"], g["system"], g["lockins"]["count"], g["lockins"]["iterations"]) for g in got] == [
        ("M2", "I_D", 1, 1738)]
    text = (out / "lockins.md").read_text()
    assert "|  | M2 | I_D | 1 | 1 | 1 | 57.9 |" in text and "**Lock-ins**" in text


def test_a_lockin_says_how_often_the_locked_score_sat_at_the_floor():
    """``floor_share``: the locked antibody's P for the dominant antigen at 0 (Eq. 14 cannot
    lower it); ``column_floor_share``: every antibody's at 0."""
    from arbiter_core.results.lockins import LockinGroup
    chosen, tau, S1 = arrays([2] * 40, [-0.1] * 40)
    P = np.full((40, 4, 3), 0.3)
    P[:, 2, 1] = np.where(np.arange(40) < 10, 0.2, 0.0)              # antibody 2's score for antigen 1: 0 from t = 10
    P[30:, :, 1] = 0.0                                               # everyone's from t = 30
    trace = {"chosen": chosen, "tau": tau, "S1": S1, "alpha": chosen, "dominant": np.ones(40, np.int8)}
    group = LockinGroup()
    group.add("hand", trace, paratopes=lambda: P)
    res = group.result()
    assert res["count"] == 1 and res["floor_share"] == pytest.approx(0.75) and res["column_floor_share"] == 0.25
    group.add("no paratopes", trace)
    assert group.result()["floor_share"] == pytest.approx(0.75)     # a lock-in without P does not count
