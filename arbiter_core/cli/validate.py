"""``arbiter validate CONFIG``: check an experiment file the way ``run`` would, run nothing."""
from __future__ import annotations

import argparse
from typing import Any

from arbiter_core.cli.options import add_set, notes_unless_refused
from arbiter_core.experiments.loading import load_experiment
from arbiter_core.experiments.estimate import estimate
from arbiter_core.experiments.replications import Replications
from arbiter_core.experiments.sweep import Sweep, cell_id

NAME = "validate"
HELP = "check an experiment config the way 'run' would, run nothing"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("config", help="an experiment file (YAML, docs/experiments.md)")
    add_set(parser)


#: What validate checked in every world (arbiter_core.worldcheck), as its first line says.
WORLDS_CHECKED = "every world checked for robot {robot!r}: start free, doors reachable in order"


def plural(n: int, word: str) -> str:
    """``1 stage``, ``2 stages``."""
    return f"{n} {word}{'' if n == 1 else 's'}"


def run(args: argparse.Namespace) -> int:
    """Load and validate the file (every component created, every world opened); print what it plans."""
    with notes_unless_refused():
        exp = load_experiment(args.config, overrides=args.overrides or ())
    if isinstance(exp, Replications):
        print(f"{args.config}: ok: {plural(exp.count, 'replication')} of experiment {exp.name!r} from seed "
              f"{exp.base_seed}, {plural(exp.total_runs, 'run')} in all; {WORLDS_CHECKED.format(robot=exp.base.robot)}")
        print(f"  {estimate(exp, exp.executor.workers).line()}")
        show_stages(exp.base)
        return 0
    if isinstance(exp, Sweep):
        return show_sweep(args.config, exp)
    print(f"{args.config}: ok: experiment {exp.name!r}, {plural(exp.total_runs, 'run')} in "
          f"{plural(len(exp.stages), 'stage')}; {WORLDS_CHECKED.format(robot=exp.robot)}")
    print(f"  {estimate(exp, exp.executor.workers).line()}")
    show_stages(exp)
    return 0


def show_stages(exp: Any) -> None:
    """One line per stage: its world, systems, runs and time limit."""
    for st in exp.stages:
        systems = ", ".join(e if isinstance(e, str) else f"best of {{{', '.join(e.among)}}} in {e.stage} by {e.by}"
                            for e in st.systems)
        runs = ", ".join(f"{n} from {p}" for p, n in st.runs.items())
        print(f"  {st.name} in {st.world}: {systems}; {runs} each; time limit "
              f"{'world default' if st.time_limit is None else f'{st.time_limit:g} s'}")


def show_sweep(config: str, sweep: Sweep) -> int:
    """What a sweep plans: its cells, runs and axes."""
    axes = ", ".join(f"{a.name} ({a.path}: {plural(len(a.values), 'value')})" for a in sweep.axes)
    print(f"{config}: ok: sweep {sweep.name!r}, {plural(len(sweep.cells), 'cell')}, "
          f"{plural(sweep.total_runs, 'run')}; axes {axes}; {WORLDS_CHECKED.format(robot=sweep.base.robot)}")
    for st in sweep.base.stages:
        runs = ", ".join(f"{n} from {p}" for p, n in st.runs.items())
        print(f"  {st.name} in {st.world}: {plural(len(st.systems), 'system')}; {runs} each (in the first cell)")
    print(f"  {estimate(sweep, sweep.executor.workers).line()}")
    ids = [cell_id(c.cell) for c in sweep.cells]
    print(f"  cells: {'; '.join(ids[:12])}{f'; ... ({len(ids) - 12} more)' if len(ids) > 12 else ''}")
    return 0
