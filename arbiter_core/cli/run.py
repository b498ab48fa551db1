"""``arbiter run CONFIG``: run an experiment (resuming its output directory), then report it."""
from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

from arbiter_core.cli.options import (add_no_plots, add_out, add_set, non_negative_int, notes_unless_refused,
                                      positive_int, positive_seconds, seconds)
from arbiter_core.experiments.experiment import MAX_RUNS, run_experiment
from arbiter_core.experiments.loading import load_experiment
from arbiter_core.results.completeness import partial_lines
from arbiter_core.results.tables import table5_markdown, table6_markdown
from arbiter_core.views.report import build_report
from arbiter_core.views.sweep_report import MAX_TABLE_ROWS, sweep_markdown

NAME = "run"
HELP = "run an experiment (resumes an existing output directory)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("config", help="an experiment file (YAML, docs/experiments.md)")
    add_set(parser)
    add_out(parser, "output directory", "results/<the config file's name without .yaml>")
    parser.add_argument("--executor", default=None,
                        help="executor kind: local or dask (default: the file's executor.kind, else local)")
    parser.add_argument("--scheduler", default=None, metavar="ADDRESS",
                        help="dask scheduler address, e.g. tcp://HOST:8786 (implies --executor dask; default: none)")
    parser.add_argument("--connect-timeout", type=positive_seconds, default=None, metavar="SECONDS",
                        help="how long to wait for the dask scheduler (default: executor.timeout, else 10)")
    parser.add_argument("--workers", type=positive_int, default=None,
                        help="local worker processes (default: all cores; 1 runs in-process)")
    parser.add_argument("--force", action="store_true",
                        help="discard results in the output directory recorded with a different configuration "
                             "or other versions (provenance) and rerun")
    parser.add_argument("--no-report", action="store_true",
                        help="skip tables and plots (run 'arbiter report' later)")
    add_no_plots(parser)
    parser.add_argument("--max-runs", type=non_negative_int, default=MAX_RUNS, metavar="N",
                        help=f"refuse a plan of more than N runs (default {MAX_RUNS:,}; 0: no limit)")
    parser.add_argument("--progress-interval", type=seconds, default=5.0, metavar="SECONDS",
                        help="when stderr is not a terminal: a progress line at most every SECONDS (default 5; "
                             "0: one per run)")


def run(args: argparse.Namespace) -> int:
    """Run every planned run not yet in the output directory, build the report, print Tables 5 and 6."""
    with notes_unless_refused():
        exp = load_experiment(args.config, overrides=args.overrides or ())
    out = Path(args.out) if args.out else Path("results") / Path(args.config).stem

    def report(out_dir: Any, **kwargs: Any) -> dict[str, Any]:
        return build_report(out_dir, plots=False if args.no_plots else None, **kwargs)

    executor = exp.executor.override(kind=args.executor, workers=args.workers, address=args.scheduler,
                                     timeout=args.connect_timeout)
    summary = run_experiment(exp, out, executor=executor, force=args.force, max_runs=args.max_runs,
                             report=None if args.no_report else report, progress_interval=args.progress_interval)
    if summary:
        if summary.get("sweep"):
            return print_sweep(summary, out)
        if "per_replication" in summary:
            return print_replications(summary, out)
        print_tables(summary, f"Table 5 ({out})")
    print(f"results in {out}")
    return 0


def print_tables(summary: dict[str, Any], title: str = "Table 5") -> None:
    """Tables 5 and 6 of an experiment's summary, as Markdown, after a note of the runs
    missing where the results are partial."""
    partial = partial_lines(summary.get("runs_planned") or [])
    if partial:
        print("\n".join(partial))
    print(f"{title}\n")
    print(table5_markdown(summary["table5"], summary.get("figure_headings")))
    print(f"Table 6: {summary['ttest']}\n")
    print(table6_markdown(summary["table6"]))


def print_replications(summary: dict[str, Any], out: Path) -> int:
    """A replications run: the rank distribution and Tables 5 and 6 pooled over the replications."""
    print(f"{len(summary['replications_run'])} replications ({out / 'report.md'}: the rank distribution, "
          f"the power of the design, each replication's tables)\n")
    for r in summary["ranks"]:
        print(f"  {r['stage']} {r['system']}: best in {r['best']} of {r['replications']}, "
              f"median rank {r['median_rank']:g}")
    pooled5 = table5_markdown(summary["table5"], summary.get("figure_headings"))
    print(f"\nTable 5 pooled over the replications\n\n{pooled5}")
    print(f"Table 6 pooled over the replications\n\n{table6_markdown(summary['table6'])}")
    print(f"results in {out}")
    return 0


def print_sweep(summary: dict[str, Any], out: Path) -> int:
    """A sweep's table (when it is short enough) and where its results are."""
    axes = [a["name"] for a in summary["sweep"]]
    print(f"Sweep of {len(summary['cells'])} cells ({out / 'sweep.csv'})\n")
    if len(summary["rows"]) <= MAX_TABLE_ROWS:
        print(sweep_markdown(axes, summary["rows"], summary["columns"], summary["headings"]))
    print(f"results in {out}")
    return 0
