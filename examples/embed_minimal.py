"""The smallest embedding of an arbiter: scripted antigens, a scripted reinforcer, no simulator.

A robot stack that already knows which situations (antigens) present at each control
step only needs the network, an arbiter and Eq. 14:

    arb = ac.create_arbiter("idiotypic", b=80, k1=0.65, k2=0.05)
    net = ac.ImmuneNetwork(paratope=P, idiotope=ac.TABLE3_IDIOTOPE)
    sel = arb.select(net, presentation, rng)       # alpha and the chosen antibody
    ac.reinforce(net, sel, dominant=presentation.dominant, tau=tau)

Here the antigens follow a fixed script (the robot drives, meets an obstacle, gets
stuck, backs out, sees a door) and the RL score of every action comes from a
:class:`~arbiter_core.testing.ScriptedReinforcer`: a penalty while the robot is stalled,
a reward otherwise. Each line shows the antigens presenting, the dominant one, alpha
(the best match, Eq. 6), the chosen antibody (beta for the idiotypic arbiter, Eq. 12;
``*`` marks chosen != alpha) and the tau it earned. Run it::

    python examples/embed_minimal.py                       # the idiotypic arbiter
    python examples/embed_minimal.py --arbiter R8 --seed 3 # any registered arbiter
"""
from __future__ import annotations

import argparse

import numpy as np

import arbiter_core as ac
from arbiter_core.testing import ScriptedReinforcer

#: Table 1: antigen names and priorities (higher is more urgent)
ANTIGENS = ("object left", "object centre", "object right", "Z_av >= 0.45", "Z_av < 0.45",
            "stalled", "blocked behind", "door marker")
PRIORITIES = (2, 2, 2, 0, 3, 4, 5, 1)
STALLED = {5, 6}

#: Table 2: antibody names, by index
ANTIBODIES = ("reverse spin 1", "slow right 15", "slow left 15", "fast centre", "fast left 15",
              "fast right 15", "slow right 35", "slow left 35", "fast left 35", "fast right 35",
              "reverse spin 2", "wander max", "wander min", "track blobs", "reverse 1", "reverse 2")

#: The scripted antigens: what presents at each iteration, as (antigen set, repeats).
SCRIPT = [
    ({3}, 3),            # open space
    ({3, 7}, 2),         # a door marker comes into view
    ({1, 4}, 2),         # an obstacle in the centre, the space closes in
    ({1, 4, 5}, 3),      # stalled against it
    ({4, 5, 6}, 2),      # stalled and blocked behind
    ({0, 4}, 2),         # free again, the obstacle now on the left
    ({3, 7}, 3),         # the door again
]


def presentations():
    for antigens, repeats in SCRIPT:
        for _ in range(repeats):
            yield ac.Presentation.by_priority(antigens, PRIORITIES)


def tau_for(index, presentation, outcome):
    """The scripted RL score: -0.1 for acting while stalled, +0.1 otherwise."""
    return -0.1 if STALLED & presentation.presenting else 0.1


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arbiter", default="idiotypic", help="a registered arbiter name")
    parser.add_argument("--seed", type=int, default=0, help="seeds the initial paratope and the arbiter")
    args = parser.parse_args(argv)

    rng = np.random.default_rng(args.seed)
    P = rng.uniform(0.50, 0.75, size=(16, 8))       # like the paper's D1-D3
    net = ac.ImmuneNetwork(paratope=P, idiotope=ac.TABLE3_IDIOTOPE)
    arb = ac.create_arbiter(args.arbiter)
    reinforcer = ScriptedReinforcer(taus=tau_for)
    arb.reset(net, rng)
    reinforcer.reset()

    print(f"{'it':>3}  {'presenting':<12} {'dominant':<16} {'alpha':>5}  {'chosen':>6}   tau   behaviour")
    differences = 0
    for i, pres in enumerate(presentations()):
        sel = arb.select(net, pres, rng)
        tau = reinforcer.next_tau(pres)
        ac.reinforce(net, sel, dominant=pres.dominant, tau=tau)
        differences += sel.differs
        mark = "*" if sel.differs else " "
        shown = ",".join(str(j) for j in sorted(pres.presenting))
        print(f"{i:>3}  {shown:<12} {pres.dominant} {ANTIGENS[pres.dominant]:<14} {sel.alpha:>5}  "
              f"{sel.chosen:>5}{mark} {tau:+.1f}   {ANTIBODIES[sel.chosen]}")
    total = sum(r for _, r in SCRIPT)
    print(f"{total} iterations with {args.arbiter}: {differences} chose an antibody other than alpha")


if __name__ == "__main__":
    main()
