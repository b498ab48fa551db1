"""The readings of the network the paper leaves open: Eq. 11's step h, the total the
concentrations are scaled to, Eq. 14 without an upper clamp (p_max = inf), and the
concentration memory each run records."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import Phase, given, settings
from hypothesis import strategies as st

from arbiter_core.experiments.execution import ExecutorSettings
import arbiter_core as ac
from arbiter_core.experiments import ConfigError, load_builtin_paratope
from arbiter_core.experiments import RUNS_FILE, RunSettings, RunTask, load_experiment, read_runs, run_experiment
from arbiter_core.experiments.experiment import figure_fields
from arbiter_core.immune import idiotypic_step, total_of
from arbiter_core.testing import check_arbiter, networks, presentations, scenarios
from arbiter_core.views.report import build_report
from arbiter_idiotypic import IdiotypicArbiter

FAST = settings(max_examples=80, deadline=None)
NO_SHRINK = settings(phases=[Phase.explicit, Phase.generate])


def net_of(P, I, C):
    return ac.ImmuneNetwork(paratope=P, idiotope=I, concentrations=C, p_max=math.inf)


def close(a, b):
    np.testing.assert_allclose(np.asarray(a, dtype=float), np.asarray(b, dtype=float), rtol=1e-12, atol=1e-15)


# -- hand-computed steps --------------------------------------------------------------------------
#
# Example H (no network terms): P = [[0.5], [0.25]], I = 0, C = (1, 1); presenting {0}, d = 0;
# b = 1, k1 = 0, k2 = 0.5, h = 0.5.
#   S1 = 2 P[:, 0] = (1, 0.5): alpha = 0; I = 0 so S2 = S3 = 0 and Sg = S1.
#   C(t+1) = C + h (b Sg - k2 C) = (1 + 0.5 (1 - 0.5), 1 + 0.5 (0.5 - 0.5)) = (1.25, 1.0), sum 2.25.
#   total N = 2: (2.5 / 2.25, 2 / 2.25) = (10/9, 8/9); total 1: (5/9, 4/9). beta = 0.
#   carried (1 - h k2) C = (0.75, 0.75), both below C(t+1): memory = 1.5 / 2.25 = 2/3.
H = dict(P=[[0.5], [0.25]], I=[[0.0], [0.0]], C=[1.0, 1.0], presenting={0}, dominant=0,
         b=1.0, k1=0.0, k2=0.5, h=0.5, S1=[1.0, 0.5], Sg=[1.0, 0.5], alpha=0, beta=0,
         C_N=[10 / 9, 8 / 9], C_1=[5 / 9, 4 / 9], memory=2 / 3)

# Example S (suppression drives one antibody down): P = [[0.5, 0.5], [0.25, 0]],
# I = [[0, 1], [1, 0]], C = (1, 1); presenting {0, 1}, d = 0; b = 2, k1 = 4, k2 = 0.2, h = 0.5.
#   S1 = (2 * 0.5 + 0.25 * 0.5, 2 * 0.25 + 0) = (1.125, 0.5): alpha = 0, H = (0, 1).
#   S2[1] = (P[0,0] I[1,0] + P[0,1] I[1,1]) C1 C0 = 0.5;  S3[1] = ((1-0.25) I[0,0] + (1-0) I[0,1]) = 1.
#   Sg = (1.125, 0.5 - 4 * 0.5 + 1) = (1.125, -0.5).
#   C(t+1) = (1 + 0.5 (2.25 - 0.2), 1 + 0.5 (-1 - 0.2)) = (2.025, 0.4), sum 2.425 = 97/40.
#   total N = 2: (162/97, 32/97); total 1: (81/97, 16/97). beta = 0.
#   carried (1 - 0.1) C = (0.9, 0.9); antibody 1 ends below its carried term, so only its
#   0.4 counts: memory = (0.9 + 0.4) / 2.425 = 52/97.
S = dict(P=[[0.5, 0.5], [0.25, 0.0]], I=[[0.0, 1.0], [1.0, 0.0]], C=[1.0, 1.0], presenting={0, 1},
         dominant=0, b=2.0, k1=4.0, k2=0.2, h=0.5, S1=[1.125, 0.5], S2=[0.0, 0.5], S3=[0.0, 1.0],
         Sg=[1.125, -0.5], alpha=0, beta=0, C_N=[162 / 97, 32 / 97], C_1=[81 / 97, 16 / 97], memory=52 / 97)

# Example Z (clamped at 0): as S with k1 = 10: Sg[1] = 0.5 - 5 + 1 = -3.5,
#   C(t+1)[1] = 1 + 0.5 (-7 - 0.2) = -2.6 -> 0; C(t+1) = (2.025, 0), sum 2.025.
#   total N: (2, 0); total 1: (1, 0); memory = 0.9 / 2.025 = 4/9 (the dead antibody carries nothing).
Z = dict(S, k1=10.0, S2=[0.0, 0.5], S3=[0.0, 1.0], Sg=[1.125, -3.5], C_N=[2.0, 0.0], C_1=[1.0, 0.0],
         memory=4 / 9)

# Example P (p_max = inf, P > 1): P = [[2.5], [1.5]], I = [[1], [1]], C = (1, 1); presenting {0};
# b = 1, k1 = 0.4, k2 = 0, h = 1.
#   S1 = (5, 3): alpha = 0, H = (0, 1). S2[1] = 2.5 * 1 = 2.5; S3[1] = (1 - 1.5) * 1 = -0.5 (with
#   P > 1 Eq. 8's stimulation turns negative). Sg = (5, 3 - 1 + (-0.5)) = (5, 1.5).
#   C(t+1) = (6, 2.5), sum 8.5: total N = 2: (24/17, 10/17); total 1: (12/17, 5/17); beta = 0.
#   carried C = (1, 1): memory = 2 / 8.5 = 4/17.
PX = dict(P=[[2.5], [1.5]], I=[[1.0], [1.0]], C=[1.0, 1.0], presenting={0}, dominant=0,
          b=1.0, k1=0.4, k2=0.0, h=1.0, S1=[5.0, 3.0], S2=[0.0, 2.5], S3=[0.0, -0.5], Sg=[5.0, 1.5],
          alpha=0, beta=0, C_N=[24 / 17, 10 / 17], C_1=[12 / 17, 5 / 17], memory=4 / 17)

EXAMPLES = {"H-step": H, "S-suppressed": S, "Z-clamped": Z, "P-above-1": PX}


@pytest.mark.parametrize("total", [None, 1.0])
@pytest.mark.parametrize("ex", EXAMPLES.values(), ids=EXAMPLES.keys())
def test_hand_computed_steps(ex, total):
    net = net_of(ex["P"], ex["I"], ex["C"])
    step = idiotypic_step(net, ac.Presentation(ex["presenting"], ex["dominant"]), ex["b"], ex["k1"], ex["k2"],
                          h=ex["h"], total=total)
    close(step.S1, ex["S1"])
    close(step.Sg, ex["Sg"])
    for field in ("S2", "S3"):
        if field in ex:
            close(getattr(step, field), ex[field])
    assert (step.alpha, step.beta) == (ex["alpha"], ex["beta"])
    close(step.concentrations, ex["C_N"] if total is None else ex["C_1"])
    assert step.memory == pytest.approx(ex["memory"], rel=1e-12)
    close(net.concentrations, ex["C"])  # the step does not touch the network


def test_every_antibody_dying_restarts_at_equal_shares_of_the_total():
    # P = 0: S1 = 0, Sg = 0; C = 0 stays 0 -> restart at total / N each; nothing was carried.
    net = net_of([[0.0], [0.0], [0.0]], [[0.0], [0.0], [0.0]], [0.0, 0.0, 0.0])
    step = idiotypic_step(net, ac.Presentation({0}, 0), 80.0, 0.65, 0.05, h=0.1, total=1.0)
    close(step.concentrations, [1 / 3, 1 / 3, 1 / 3])
    assert step.memory == 0.0


def test_with_no_suppressed_antibody_memory_is_the_carried_share_of_the_new_total():
    # Sg >= 0 everywhere: memory = sum (1 - h k2) C / sum C(t+1), the carried share as docs/assumptions.md defines it.
    # Example H at h = 1: C(t+1) = (1 + 1 - 0.5, 1 + 0.5 - 0.5) = (1.5, 1.0); carried (0.5, 0.5): 1 / 2.5.
    net = net_of(H["P"], H["I"], H["C"])
    step = idiotypic_step(net, ac.Presentation({0}, 0), 1.0, 0.0, 0.5)
    assert step.memory == pytest.approx(0.4, rel=1e-12)


def test_the_arbiter_averages_memory_over_its_steps_and_forgets_it_at_reset():
    arb = IdiotypicArbiter(b=1.0, k1=0.0, k2=0.5, step=0.5, total=1.0)
    net = net_of(H["P"], H["I"], H["C"])
    assert arb.statistics() == {"concentration_memory": None}
    arb.reset(net, np.random.default_rng(0))
    close(net.concentrations, [0.5, 0.5])      # starts at equal shares of total = 1
    # step 1 from (0.5, 0.5): C(t+1) = 0.5 + 0.5 (Sg - 0.25) = (0.875, 0.625), sum 1.5; carried
    # 0.75 * 0.5 = 0.375 each: memory 0.75 / 1.5 = 0.5; C = (7/12, 5/12).
    # step 2: C(t+1) = (7/12 + 0.5 (1 - 7/24), 5/12 + 0.5 (0.5 - 5/24)) = (45/48, 27/48), sum 1.5;
    #   carried 0.75 C = (7/16, 5/16), sum 0.75: memory 0.5 again; C = (45/72, 27/72) = (0.625, 0.375).
    pres = ac.Presentation({0}, 0)
    for _ in range(2):
        arb.select(net, pres, np.random.default_rng(0))
    close(net.concentrations, [0.625, 0.375])
    assert arb.statistics()["concentration_memory"] == pytest.approx(0.5, rel=1e-12)
    arb.reset(net, np.random.default_rng(0))
    assert arb.statistics() == {"concentration_memory": None}


def test_defaults_are_the_printed_step_bit_for_bit():
    # h = 1 and total = N give exactly the arithmetic of Eq. 11 as printed, rescaled by N
    # (sums left to right: docs/assumptions.md, "Compiled kernels").
    rng = np.random.default_rng(5)
    for _ in range(50):
        net = ac.ImmuneNetwork(rng.uniform(0, 1, (16, 8)), ac.TABLE3_IDIOTOPE, rng.uniform(0, 3, 16))
        pres = ac.Presentation({0, 3, 7}, 0)
        step = idiotypic_step(net, pres, 80.0, 0.65, 0.05)
        C = net.concentrations
        old = np.maximum(C + 80.0 * step.Sg - 0.05 * C, 0.0)
        old = old / total_of(old) * 16                    # the sum taken left to right
        assert np.array_equal(step.concentrations, old)


# -- properties over step and total -----------------------------------------------------------------

readings = st.fixed_dictionaries({
    "b": st.one_of(st.sampled_from([80.0, 1.0]), st.floats(1e-3, 200.0)),
    "k1": st.one_of(st.sampled_from([0.0, 0.65, 5.0]), st.floats(0.0, 5.0)),
    "k2": st.one_of(st.sampled_from([0.0, 0.05, 0.999]), st.floats(0.0, 1.0, exclude_max=True)),
    "step": st.one_of(st.sampled_from([1.0, 0.1, 0.01]), st.floats(1e-6, 1.0, exclude_min=True)),
    "total": st.one_of(st.none(), st.sampled_from([1.0, 16.0]), st.floats(1e-6, 1e6)),
})


@FAST
@given(scenarios(), readings)
def test_concentrations_stay_finite_nonnegative_and_sum_to_total(scenario, p):
    net, steps, seed = scenario
    arb = IdiotypicArbiter(**p)
    rng = np.random.default_rng(seed)
    arb.reset(net, rng)
    total = net.n_antibodies if p["total"] is None else p["total"]
    assert math.isclose(net.concentrations.sum(), total, rel_tol=1e-12)
    for pres, tau in steps:
        step = idiotypic_step(net, pres, p["b"], p["k1"], p["k2"], h=p["step"], total=p["total"])
        assert 0.0 <= step.memory <= 1.0
        sel = arb.select(net, pres, rng)
        C = net.concentrations
        assert np.array_equal(C, step.concentrations)
        assert np.all(np.isfinite(C)) and np.all(C >= 0), C
        assert math.isclose(C.sum(), total, rel_tol=1e-12), (C.sum(), total)
        assert sel.chosen == int(np.flatnonzero(C == C.max())[0])
        ac.reinforce(net, sel, pres.dominant, tau, p_max=math.inf)
    memory = arb.statistics()["concentration_memory"]
    assert 0.0 <= memory <= 1.0


@st.composite
def unbounded_networks(draw):
    """Networks whose paratope has grown past 1 (p_max = inf), up to values an episode can reach."""
    net = draw(networks())
    scale = draw(st.sampled_from([1.0, 3.0, 300.0]))
    return ac.ImmuneNetwork(net.paratope * scale, net.idiotope, net.concentrations, p_max=math.inf)


@FAST
@given(unbounded_networks(), st.data(), readings)
def test_no_nan_with_a_paratope_above_one(net, data, p):
    pres = data.draw(presentations(net.n_antigens))
    step = idiotypic_step(net, pres, p["b"], p["k1"], p["k2"], h=p["step"], total=p["total"])
    total = net.n_antibodies if p["total"] is None else p["total"]
    assert np.all(np.isfinite(step.concentrations)) and np.all(step.concentrations >= 0)
    assert math.isclose(step.concentrations.sum(), total, rel_tol=1e-12)
    assert np.all(np.isfinite(step.Sg)) and math.isfinite(step.memory)


def test_the_conformance_kit_passes_with_non_default_readings():
    for params in ({"step": 0.01, "total": 1.0}, {"step": 0.5, "total": 1000.0, "b": 10.0}):
        check_arbiter("idiotypic", params=params, max_examples=30)


@pytest.mark.parametrize("params, key", [({"step": 0.0}, "step"), ({"step": 1.5}, "step"),
                                         ({"step": math.nan}, "step"), ({"total": 0}, "total"),
                                         ({"total": -1.0}, "total"), ({"total": math.inf}, "total"),
                                         ({"total": "N"}, "total")])
def test_bad_readings_are_named(params, key):
    with pytest.raises(ac.ArbiterInputError, match=f"^{key}: expected"):
        IdiotypicArbiter(**params)


# -- p_max = inf ------------------------------------------------------------------------------------

def test_reinforce_without_an_upper_clamp():
    net = ac.ImmuneNetwork([[0.9, 0.5]], np.zeros((1, 2)), p_max=math.inf)
    assert ac.reinforce(net, 0, dominant=0, tau=0.3, p_max=math.inf) == pytest.approx(1.2)
    assert ac.reinforce(net, 0, dominant=0, tau=0.3, p_max=math.inf) == pytest.approx(1.5)
    assert ac.reinforce(net, 0, dominant=1, tau=-0.7, p_max=math.inf) == 0.0   # still clamped at 0
    capped = ac.ImmuneNetwork([[0.9, 0.5]], np.zeros((1, 2)))
    assert ac.reinforce(capped, 0, dominant=0, tau=0.3) == 1.0


def test_a_paratope_above_one_needs_p_max_inf():
    ac.ImmuneNetwork([[1.7]], np.zeros((1, 1)), p_max=math.inf)
    with pytest.raises(ac.ArbiterInputError, match="paratope: expected values <= 1"):
        ac.ImmuneNetwork([[1.7]], np.zeros((1, 1)))


def test_roulette_eq15_with_unbounded_scores():
    # Eq. 15 with P[:, d] = (30, 3, 1) and alpha = 0 excluded: 3/4 and 1/4 for antibodies 1 and 2.
    arb = ac.create("arbiter", "probabilistic", condition="always",
                    cases={"always": {"mu": 1.0, "alternative": "roulette"}})
    net = ac.ImmuneNetwork([[30.0], [3.0], [1.0]], np.zeros((3, 1)), p_max=math.inf)
    rng = np.random.default_rng(11)
    arb.reset(net, rng)
    chosen = [arb.select(net, ac.Presentation({0}, 0), rng).chosen for _ in range(4000)]
    counts = np.bincount(chosen, minlength=3)
    assert counts[0] == 0
    # binomial(4000, 0.75): sd 27.4; 4.5 sd either side
    assert abs(counts[1] - 3000) < 125


# -- through an experiment: YAML, runs.jsonl -----------------------------------------------------------

CONFIG = """\
seed: 7
time_limit: 4
p_max: .inf
report: {plots: false, traces: false}
systems:
  I_D: {arbiter: idiotypic, params: {b: 80, k1: 0.65, k2: 0.05, step: 0.01}}
  I_D_sum1: {arbiter: idiotypic, params: {step: 0.1, total: 1}}
  I_D_printed: {arbiter: idiotypic}
  RL: {arbiter: rl-only}
stages:
  - {name: m1, world: M1, systems: [I_D, I_D_sum1, I_D_printed, RL], runs: {D1: 1}}
robot: pioneer3dx
"""


def test_readings_reach_the_run_records(tmp_path: Path):
    cfg = tmp_path / "readings.yaml"
    cfg.write_text(CONFIG, encoding="utf-8")
    exp = load_experiment(cfg)
    assert exp.p_max == math.inf
    out = tmp_path / "out"
    run_experiment(exp, out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None, report=build_report)
    recs = {r["system"]: r for r in read_runs(out / RUNS_FILE)}
    for line in (out / RUNS_FILE).read_text().splitlines():
        assert "concentration_memory" in json.loads(line)
    assert recs["RL"]["concentration_memory"] is None
    small_step, sum1, printed = (recs[s]["concentration_memory"] for s in ("I_D", "I_D_sum1", "I_D_printed"))
    assert all(isinstance(m, float) for m in (small_step, sum1, printed))
    # at h = 1, b = 80 and C of sum N (about 1 each), b Sg (about 80 x S1 ~ 100) dwarfs the carried
    # 0.95 C; at h = 0.01, h b Sg is about C, so a good share is carried; with C of sum 1 (about 1/16
    # each) even h = 0.1 carries little
    assert 0.0 < sum1 < printed < 0.05 < 0.2 < small_step < 1.0


@pytest.mark.parametrize("value, problem", [("2", "got an integer 2"), ("-.inf", "got a number -inf"),
                                            (".nan", "got a number nan"), ("0", "got an integer 0")])
def test_p_max_is_a_number_up_to_one_or_inf(tmp_path: Path, value, problem):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(CONFIG.replace("p_max: .inf", f"p_max: {value}"), encoding="utf-8")
    with pytest.raises(ConfigError, match=rf"bad.yaml:3:\d+: p_max: expected a number in \(0, 1\] or \.inf, {problem}"):
        load_experiment(cfg)


# -- the statistics() hook ----------------------------------------------------------------------------

D1 = load_builtin_paratope("D1")


class Counting(ac.Arbiter):
    """Always alpha; reports how many selections it made (and whatever ``extra`` says)."""

    name = "counting"

    def __init__(self, extra=None):
        self.extra, self.n = extra or {}, 0

    def reset(self, network, rng):
        self.n = 0

    def select(self, network, presentation, rng):
        self.n += 1
        a = int(np.argmax(ac.strength_of_match(network.paratope, presentation)))
        return ac.Selection(a, a)

    def statistics(self):
        return {"selections": self.n, **self.extra}


def test_an_arbiters_statistics_reach_the_episode_result():
    res = ac.run_episode("M1", Counting(), D1, 3, time_limit=2.0, robot="pioneer3dx")
    assert res.arbiter_statistics == {"selections": float(res.iterations)} and res.iterations == 4
    assert isinstance(res.arbiter_statistics["selections"], float)
    idio = ac.run_episode("M1", "idiotypic", D1, 3, time_limit=2.0, robot="pioneer3dx")
    assert 0.0 < idio.arbiter_statistics["concentration_memory"] < 1.0
    assert ac.run_episode("M1", "R1", D1, 3, time_limit=1.0, robot="pioneer3dx").arbiter_statistics == {}


@pytest.mark.parametrize("extra, problem", [({"bad": math.nan}, "bad: expected a finite number or None"),
                                            ({"flag": True}, "flag: expected a finite number or None"),
                                            ({"two words": 1.0}, "expected names as keys")])
def test_bad_statistics_are_named(extra, problem):
    with pytest.raises(ac.ArbiterInputError, match=f"^arbiter 'counting': statistics\\(\\): .*{problem}"):
        ac.run_episode("M1", Counting(extra), D1, 3, time_limit=0.5, robot="pioneer3dx")
    with pytest.raises(AssertionError, match=problem):
        check_arbiter(Counting(extra), max_examples=5, settings=NO_SHRINK)


def _task(figures=()):
    """A run task of an arbiter declaring ``figures``, in an experiment with the idiotypic arbiter."""
    settings = RunSettings(robot="pioneer3dx", components={}, idiotope=None, delta=None, p_max=1.0, plugins=(),
                           plugin_dir=None, trace=False, figures=IdiotypicArbiter.figures)
    return RunTask(run_id="x", stage="s", world="M1", world_options={}, time_limit=None, system="C",
                   arbiter="counting", params={}, uses_concentrations=False, figures=tuple(figures), paratope="D1",
                   paratope_values=((0.5,),), replicate=0, seed=1, settings=settings)


def test_statistics_become_record_fields():
    from types import SimpleNamespace

    def res(stats):
        return SimpleNamespace(arbiter_statistics=stats, mu_rate=0.2, difference_rate_stall=0.3,
                               difference_rate_free=0.1)
    nulls = {"idiotypic_difference_stall": None, "idiotypic_difference_free": None}
    assert figure_fields(_task(), res({})) == (nulls, {"concentration_memory": None})
    assert figure_fields(_task(), res({"selections": 4.0}))[1] == {"concentration_memory": None, "selections": 4.0}
    assert figure_fields(_task(), res({"concentration_memory": 0.25}))[1] == {"concentration_memory": 0.25}
    # the idiotypic arbiter's own runs carry its difference rates; mu_rate is not written twice
    own = figure_fields(_task(IdiotypicArbiter.figures), res({"concentration_memory": 0.5}))
    assert own == ({"idiotypic_difference_stall": 0.3, "idiotypic_difference_free": 0.1}, {"concentration_memory": 0.5})
    for name in ("T", "idiotypic_difference_stall", "lockins"):
        with pytest.raises(ac.ArbiterInputError, match=f"arbiter 'counting': statistics\\(\\) name '{name}' clashes"):
            figure_fields(_task(), res({name: 2.0}))


