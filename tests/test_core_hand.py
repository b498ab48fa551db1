"""Hand-computed idiotypic steps: every intermediate (S1, alpha, H, S2, S3, Sg, C, beta).

The expected numbers are derived by hand in the comments, never by calling the
implementation. The inputs are dyadic fractions, so every intermediate up to the
final rescaling is exact in binary floating point; only the last division rounds.
"""
from __future__ import annotations

import numpy as np
import pytest

import arbiter_core as ac
from arbiter_core.immune import idiotypic_step
from arbiter_idiotypic import IdiotypicArbiter

TOL = 1e-12


def close(got, want):
    np.testing.assert_allclose(np.asarray(got, dtype=float), np.asarray(want, dtype=float), rtol=0, atol=TOL)


# ---------------------------------------------------------------------------
# Example A: three antibodies, three antigens; one competing antibody, one that is
# not (S1 = 0), and an idiotypic difference (beta != alpha).
#
#   P = [[0.50, 0.25, 0.00],      I = [[0.0, 0.0, 1.0],      C = [1.0, 1.5, 0.5]  (sum 3 = N)
#        [0.25, 0.50, 0.75],           [0.5, 0.0, 0.0],
#        [0.00, 0.00, 1.00]]           [0.0, 0.5, 0.0]]
#   presenting {0, 1}, dominant d = 0;  b = 0.5, k1 = 0.75, k2 = 0.25
#
# Step 1, G (Eq. 3): column d=0 is 2 where P[i,0] > 0, else 0 -> (2, 2, 0);
#   column 1 (presenting, not dominant) is 0.25 for everyone; column 2 (not presenting) 0.
# Step 2, S1 = sum_j P[i,j] G[i,j]:
#   S1[0] = 0.50*2 + 0.25*0.25 = 1.0 + 0.0625 = 1.0625
#   S1[1] = 0.25*2 + 0.50*0.25 = 0.5 + 0.125  = 0.625
#   S1[2] = 0.00*0 + 0.00*0.25 + 1.00*0       = 0.0
#   alpha = argmax = 0.
# Step 3, H: i != alpha and S1[i] > 0 -> H = (0, 1, 0).
# Step 4, with C[alpha] = C[0] = 1.0 and the old C:
#   S2[i] = sum_m P[alpha,m] I[i,m] H_i C_i C_alpha; P[alpha] = (0.5, 0.25, 0):
#     S2[1] = (0.5*0.5 + 0.25*0 + 0*0) * 1 * 1.5 * 1.0 = 0.25 * 1.5 = 0.375;  S2[0] = S2[2] = 0 (H = 0)
#   S3[i] = sum_p (1 - P[i,p]) I[alpha,p] H_i C_i C_alpha; I[alpha] = (0, 0, 1):
#     S3[1] = (1 - 0.75) * 1.0 * 1.5 * 1.0 = 0.375;  S3[0] = S3[2] = 0
#   Sg = S1 - k1*S2 + S3:
#     Sg[0] = 1.0625
#     Sg[1] = 0.625 - 0.75*0.375 + 0.375 = 0.625 - 0.28125 + 0.375 = 0.71875
#     Sg[2] = 0.0
# Step 5, C' = C + b*Sg - k2*C = 0.75*C + 0.5*Sg:
#     C'[0] = 0.75   + 0.53125  = 1.28125  = 82/64
#     C'[1] = 1.125  + 0.359375 = 1.484375 = 95/64
#     C'[2] = 0.375  + 0        = 0.375    = 24/64
#   none negative; total = 201/64; rescaled to sum 3: C = 3 * (82, 95, 24) / 201 = (82, 95, 24) / 67
#     = (1.2238805970149254, 1.4179104477611941, 0.3582089552238806)
#   normalized (Eq. 13): (82, 95, 24) / 201 = (0.4079601990049751, 0.4726368159203980, 0.11940298507462686)
# Step 6, beta = argmax C = 1 (!= alpha: an idiotypic difference).
# ---------------------------------------------------------------------------
A = dict(
    P=[[0.50, 0.25, 0.00], [0.25, 0.50, 0.75], [0.00, 0.00, 1.00]],
    I=[[0.0, 0.0, 1.0], [0.5, 0.0, 0.0], [0.0, 0.5, 0.0]],
    C=[1.0, 1.5, 0.5], presenting={0, 1}, dominant=0, b=0.5, k1=0.75, k2=0.25,
    S1=[1.0625, 0.625, 0.0], alpha=0, H=[False, True, False],
    S2=[0.0, 0.375, 0.0], S3=[0.0, 0.375, 0.0], Sg=[1.0625, 0.71875, 0.0],
    C_next=[1.2238805970149254, 1.4179104477611941, 0.3582089552238806],
    C_norm=[0.4079601990049751, 0.4726368159203980, 0.11940298507462686], beta=1,
)

# ---------------------------------------------------------------------------
# Example B: suppression drives two concentrations below zero; they clamp to 0.
#
#   P = [[1.00, 0.0],      I = [[0.0, 1.0],      C = [1, 1, 1]
#        [0.50, 0.0],           [1.0, 0.0],
#        [0.25, 0.5]]           [1.0, 0.0]]
#   presenting {0} only, dominant 0;  b = 1, k1 = 4, k2 = 0.5
#
# G: column 0 = 2 for all (every P[i,0] > 0); column 1 not presenting -> 0.
# S1 = (1.0*2, 0.5*2, 0.25*2) = (2, 1, 0.5); alpha = 0; H = (0, 1, 1).
# P[alpha] = (1, 0), I[alpha] = (0, 1), C_i C_alpha = 1:
#   S2[1] = 1*1 + 0*0 = 1;  S2[2] = 1*1 + 0*0 = 1         -> S2 = (0, 1, 1)
#   S3[1] = (1 - 0.0)*1 = 1;  S3[2] = (1 - 0.5)*1 = 0.5   -> S3 = (0, 1, 0.5)
# Sg = S1 - 4*S2 + S3 = (2, 1 - 4 + 1, 0.5 - 4 + 0.5) = (2, -2, -3)
# C' = C + Sg - 0.5*C = 0.5 + Sg = (2.5, -1.5, -2.5) -> clamped (2.5, 0, 0)
# total 2.5 -> rescaled to 3: (3, 0, 0); normalized (1, 0, 0); beta = 0.
# ---------------------------------------------------------------------------
B = dict(
    P=[[1.0, 0.0], [0.5, 0.0], [0.25, 0.5]], I=[[0.0, 1.0], [1.0, 0.0], [1.0, 0.0]],
    C=[1.0, 1.0, 1.0], presenting={0}, dominant=0, b=1.0, k1=4.0, k2=0.5,
    S1=[2.0, 1.0, 0.5], alpha=0, H=[False, True, True],
    S2=[0.0, 1.0, 1.0], S3=[0.0, 1.0, 0.5], Sg=[2.0, -2.0, -3.0],
    C_next=[3.0, 0.0, 0.0], C_norm=[1.0, 0.0, 0.0], beta=0,
)

# ---------------------------------------------------------------------------
# Example C: nothing matches and every concentration is 0: reset to all ones.
#
#   P = [[0, 0.5], [0, 0.25], [0, 1]],  I = Table-3-like 0.5s,  C = (0, 0, 0)
#   presenting {0}, dominant 0;  b = 80, k1 = 0.65, k2 = 0.05 (the paper's values)
#
# G: column 0 = 0 for all (P[i,0] = 0); column 1 not presenting -> 0.  S1 = (0, 0, 0).
# alpha = 0 (all tied: lowest index). H = (0, 0, 0) (S1 not > 0). S2 = S3 = 0, Sg = 0.
# C' = 0 + 80*0 - 0.05*0 = (0, 0, 0): every value 0 -> reset to (1, 1, 1); normalized 1/3 each;
# beta = 0 (all tied: lowest index).
# ---------------------------------------------------------------------------
C_EX = dict(
    P=[[0.0, 0.5], [0.0, 0.25], [0.0, 1.0]], I=[[0.5, 0.5], [0.0, 0.5], [0.5, 0.0]],
    C=[0.0, 0.0, 0.0], presenting={0}, dominant=0, b=80.0, k1=0.65, k2=0.05,
    S1=[0.0, 0.0, 0.0], alpha=0, H=[False, False, False],
    S2=[0.0, 0.0, 0.0], S3=[0.0, 0.0, 0.0], Sg=[0.0, 0.0, 0.0],
    C_next=[1.0, 1.0, 1.0], C_norm=[1 / 3, 1 / 3, 1 / 3], beta=0,
)

# ---------------------------------------------------------------------------
# Example D: ties for alpha and for beta go to the lowest index.
#
#   P = [[0.5], [0.5], [0.25]], I = 0, C = (1, 1, 1); presenting {0}, d = 0; b = 1, k1 = 0.65, k2 = 0
#
# S1 = (1, 1, 0.5): antibodies 0 and 1 tie -> alpha = 0. H = (0, 1, 1). I = 0 -> S2 = S3 = 0, Sg = S1.
# C' = 1 + S1 = (2, 2, 1.5), total 5.5 -> *3/5.5: (12/11, 12/11, 9/11)
#   = (1.0909090909090908, 1.0909090909090908, 0.8181818181818182); normalized (4/11, 4/11, 3/11)
# beta: 0 and 1 tie -> 0.
# ---------------------------------------------------------------------------
D = dict(
    P=[[0.5], [0.5], [0.25]], I=[[0.0], [0.0], [0.0]], C=[1.0, 1.0, 1.0],
    presenting={0}, dominant=0, b=1.0, k1=0.65, k2=0.0,
    S1=[1.0, 1.0, 0.5], alpha=0, H=[False, True, True],
    S2=[0.0, 0.0, 0.0], S3=[0.0, 0.0, 0.0], Sg=[1.0, 1.0, 0.5],
    C_next=[1.0909090909090908, 1.0909090909090908, 0.8181818181818182],
    C_norm=[0.36363636363636365, 0.36363636363636365, 0.2727272727272727], beta=0,
)

EXAMPLES = {"A-difference": A, "B-clamp": B, "C-all-zero": C_EX, "D-ties": D}


def network(ex):
    return ac.ImmuneNetwork(paratope=ex["P"], idiotope=ex["I"], concentrations=ex["C"])


@pytest.mark.parametrize("ex", EXAMPLES.values(), ids=EXAMPLES.keys())
def test_every_intermediate(ex):
    net = network(ex)
    step = idiotypic_step(net, ac.Presentation(ex["presenting"], ex["dominant"]), ex["b"], ex["k1"], ex["k2"])
    close(step.S1, ex["S1"])
    assert step.alpha == ex["alpha"]
    assert list(np.asarray(step.H, dtype=bool)) == ex["H"]
    close(step.S2, ex["S2"])
    close(step.S3, ex["S3"])
    close(step.Sg, ex["Sg"])
    close(step.concentrations, ex["C_next"])
    assert step.beta == ex["beta"]
    # the step itself does not touch the network
    close(net.concentrations, ex["C"])


@pytest.mark.parametrize("ex", EXAMPLES.values(), ids=EXAMPLES.keys())
def test_select_updates_concentrations_in_place(ex):
    net = network(ex)
    P0 = net.paratope.copy()
    arb = IdiotypicArbiter(b=ex["b"], k1=ex["k1"], k2=ex["k2"])
    sel = arb.select(net, ac.Presentation(ex["presenting"], ex["dominant"]), rng=np.random.default_rng(0))
    assert (sel.alpha, sel.chosen) == (ex["alpha"], ex["beta"])
    assert sel.differs == (ex["alpha"] != ex["beta"])
    close(net.concentrations, ex["C_next"])
    close(net.normalized_concentrations, ex["C_norm"])
    assert np.array_equal(net.paratope, P0)


def test_example_a_then_reinforce():
    # After example A, beta = 1 runs; Eq. 14 with tau = +0.5 on P[1, d=0] = 0.25 -> 0.75,
    # then tau = +0.5 again -> min(1, 1.25) = 1.0, then tau = -2 -> max(0, -1.0) = 0.0.
    net = network(A)
    arb = IdiotypicArbiter(b=A["b"], k1=A["k1"], k2=A["k2"])
    sel = arb.select(net, ac.Presentation({0, 1}, 0), rng=np.random.default_rng(0))
    assert ac.reinforce(net, sel, dominant=0, tau=0.5) == 0.75
    assert net.last_tau == 0.5
    assert ac.reinforce(net, sel, dominant=0, tau=0.5) == 1.0
    assert ac.reinforce(net, sel, dominant=0, tau=-2.0) == 0.0
    assert net.paratope[1].tolist() == [0.0, 0.5, 0.75]
    # nothing else moved
    assert net.paratope[[0, 2]].tolist() == [[0.50, 0.25, 0.00], [0.00, 0.00, 1.00]]


def test_example_a_second_step():
    # Continue example A with the same presentation, starting from C = (82, 95, 24)/67.
    # S1, alpha = 0 and H = (0, 1, 0) are unchanged (P unchanged). C_alpha C_1 = 82*95/67^2 = 7790/4489.
    #   S2[1] = 0.25 * 7790/4489 = 1947.5/4489;  S3[1] = 0.25 * 7790/4489 = 1947.5/4489
    #   Sg[1] = 0.625 - 0.75*1947.5/4489 + 1947.5/4489 = 0.625 + 0.25*1947.5/4489 = 0.625 + 486.875/4489
    # C' = 0.75*C + 0.5*Sg:
    #   C'[0] = 0.75*82/67 + 0.53125
    #   C'[1] = 0.75*95/67 + 0.3125 + 243.4375/4489
    #   C'[2] = 0.75*24/67
    # Over 4489: C'[0] = (0.75*82*67 + 0.53125*4489)/4489 = (4120.5 + 2384.78125)/4489 = 6505.28125/4489
    #            C'[1] = (0.75*95*67 + 0.3125*4489 + 243.4375)/4489 = (4773.75 + 1402.8125 + 243.4375)/4489
    #                  = 6420/4489
    #            C'[2] = (0.75*24*67)/4489 = 1206/4489
    # total = (6505.28125 + 6420 + 1206)/4489 = 14131.28125/4489; rescaled to 3:
    #   3 * (6505.28125, 6420, 1206) / 14131.28125 = (19515.84375, 19260, 3618) / 14131.28125
    #   = (1.3810385204809366, 1.3629337396423271, 0.2560277398767362); beta = 0 (= alpha again)
    net = network(A)
    arb = IdiotypicArbiter(b=A["b"], k1=A["k1"], k2=A["k2"])
    pres = ac.Presentation({0, 1}, 0)
    arb.select(net, pres, rng=np.random.default_rng(0))
    sel = arb.select(net, pres, rng=np.random.default_rng(0))
    assert (sel.alpha, sel.chosen) == (0, 0)
    close(net.concentrations, [1.3810385204809366, 1.3629337396423271, 0.2560277398767362])


def test_reset_restores_ones():
    net = network(A)
    arb = IdiotypicArbiter(b=A["b"], k1=A["k1"], k2=A["k2"])
    arb.select(net, ac.Presentation({0, 1}, 0), rng=np.random.default_rng(0))
    arb.reset(net, np.random.default_rng(0))
    assert net.concentrations.tolist() == [1.0, 1.0, 1.0]
