"""Sweep throughput: runs per second of a study of many cells, local and Dask.

The study: the idiotypic system I_D in maze world M1 at the paper's
1500 s time limit, 40 cells (b from 10 to 160) x 12 runs (6 from D1, 6 from D2),
traces written as in ``examples/paper.yaml``; the report is not built (it is not
part of the runs). It runs once on the ``local`` executor (``--workers`` processes)
and once on a Dask ``LocalCluster`` on loopback (``--workers`` worker processes,
one thread each), each into a fresh output directory, and prints one JSON line
per executor with the runs per second. The paper protocol today does about
5 runs/s on 2 cores; a sweep should do no worse per run.

    python benchmarks/sweep_throughput.py [--cells 40] [--runs 12] [--time-limit 1500]
                                          [--workers 2] [--executors local,dask]

Quick check that it works (not a figure): ``--cells 2 --runs 2 --time-limit 20``.
``--peer`` also runs ``examples/paper.yaml`` (no sweep) in the same sitting; ``--engine``
runs the same runs as a sweep over an axis that changes nothing and as one plain
experiment, which isolates the sweep engine's own cost. Runs
differ in length (a run that finishes early is cheap), so each line also gives the
iterations per second, the like-for-like figure.
"""
from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np

from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.experiments import parse_experiment
from arbiter_core.experiments import run_experiment
from arbiter_core.experiments.output import RUNS_FILE, read_runs

STUDY = """\
name: sweep-throughput
seed: 2010
robot: pioneer3dx
time_limit: {time_limit}
systems:
  I_D: {{arbiter: idiotypic, params: {{b: 80, k1: 0.65, k2: 0.05}}}}
stages:
  - {{name: m1, world: M1, systems: [I_D], runs: {{D1: {d1}, D2: {d2}}}}}
sweep:
  b: {{path: systems.I_D.params.b, values: {values}}}
report: {{traces: true, plots: false}}
"""


def study(cells: int, runs: int, time_limit: float) -> str:
    values = [round(float(v), 3) for v in np.linspace(10, 160, cells)] if cells > 1 else [80]
    return STUDY.format(time_limit=time_limit, d1=(runs + 1) // 2, d2=runs // 2, values=values)


def engine_pair(cells: int, runs: int, time_limit: float) -> tuple[str, str]:
    """The same runs twice: a sweep whose axis changes nothing a run does (the system's
    description), and one experiment with as many replicates; the difference is the
    sweep engine's own cost."""
    text = STUDY.format(time_limit=time_limit, d1=(runs + 1) // 2, d2=runs // 2, values="[]")
    swept = text.replace("  b: {path: systems.I_D.params.b, values: []}",
                         f"  cell: {{path: systems.I_D.description, values: {[f'c{i}' for i in range(cells)]}}}")
    plain = text.split("sweep:")[0].replace(f"D1: {(runs + 1) // 2}, D2: {runs // 2}",
                                            f"D1: {cells * ((runs + 1) // 2)}, D2: {cells * (runs // 2)}")
    return swept, plain + "report: {traces: true, plots: false}\n"


def measure(text: str, executor: str, workers: int, cells: int, name: str = "sweep-throughput.yaml") -> dict:
    sweep = parse_experiment(text, filename=name)
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "out"
        if executor == "dask":
            from distributed import LocalCluster
            with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                              dashboard_address=":0", silence_logs=50) as cluster:
                start = time.perf_counter()
                run_experiment(sweep, out, executor=ExecutorSettings(kind="dask", address=cluster.scheduler_address),
                               progress=False, log=lambda m: None)
                wall = time.perf_counter() - start
        else:
            start = time.perf_counter()
            run_experiment(sweep, out, executor=ExecutorSettings(kind="local", workers=workers), progress=False,
                           log=lambda m: None)
            wall = time.perf_counter() - start
        iterations = sum(r["iterations"] for r in read_runs(out / RUNS_FILE))
    n = sweep.total_runs
    return {"benchmark": "sweep_throughput", "study": Path(name).stem, "executor": executor, "workers": workers,
            "cells": cells, "runs": n, "wall_s": round(wall, 2), "runs_per_s": round(n / wall, 2),
            "iterations_per_s": round(iterations / wall), "cpus": os.cpu_count(), "python": platform.python_version()}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--cells", type=int, default=40)
    p.add_argument("--runs", type=int, default=12, help="runs per cell (half from D1, half from D2)")
    p.add_argument("--time-limit", type=float, default=1500.0)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--executors", default="local,dask")
    p.add_argument("--peer", action="store_true",
                   help="also run examples/paper.yaml (no sweep) on the local executor, the same sitting's peer")
    p.add_argument("--engine", action="store_true",
                   help="only the engine's cost: the same runs as a sweep over a no-op axis and as one "
                        "experiment, on the local executor")
    args = p.parse_args()
    if args.engine:
        swept, plain = engine_pair(args.cells, args.runs, args.time_limit)
        print(json.dumps(measure(swept, "local", args.workers, args.cells, name="engine-sweep.yaml")), flush=True)
        print(json.dumps(measure(plain, "local", args.workers, 1, name="engine-plain.yaml")), flush=True)
        return
    text = study(args.cells, args.runs, args.time_limit)
    for executor in args.executors.split(","):
        print(json.dumps(measure(text, executor.strip(), args.workers, args.cells)), flush=True)
    if args.peer:
        paper = Path(__file__).resolve().parents[1] / "examples" / "paper.yaml"
        print(json.dumps(measure(paper.read_text(), "local", args.workers, 1, name=str(paper))), flush=True)


if __name__ == "__main__":
    main()
