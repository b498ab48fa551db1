"""``arbiter report DIR``: rebuild tables, summary and plots from DIR/runs.jsonl (and the HTML page)."""
from __future__ import annotations

import argparse
import os
from pathlib import Path

from arbiter_core.cli.options import add_no_plots, non_negative_int
from arbiter_core.cli.run import print_replications, print_sweep, print_tables
from arbiter_core.errors import ArbiterInputError
from arbiter_core.experiments.output import LOCK_FILE, META_FILE, RUNS_FILE, OutputLock
from arbiter_core.views.html_report import write_html_report
from arbiter_core.views.report import build_report

NAME = "report"
HELP = "rebuild tables, summary.json and plots from DIR/runs.jsonl"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dir", help="an output directory of 'arbiter run'")
    add_no_plots(parser)
    parser.add_argument("--html", action="store_true",
                        help="also write DIR/report.html: self-contained, sortable tables, plots, run players")
    parser.add_argument("--html-runs", type=non_negative_int, default=1, metavar="K",
                        help="players in report.html: the K best and K worst runs (F) per system of the first "
                             "stage (default 1; 0: none)")


def check_results_dir(out: Path) -> None:
    """Refuse, before anything is written, a directory the report cannot rebuild faithfully:
    none, no ``runs.jsonl``, no ``experiment.json`` (without it the reference system, the
    baselines and the stages would be guessed, and the numbers would change), or one
    that cannot be written."""
    if not out.is_dir():
        raise ArbiterInputError(f"{out}: no such directory")
    if not (out / RUNS_FILE).exists():
        raise ArbiterInputError(f"{out}: no {RUNS_FILE}; expected the output directory of 'arbiter run'")
    if not (out / META_FILE).is_file():
        raise ArbiterInputError(
            f"{out}: no {META_FILE} beside {RUNS_FILE}; the report needs the experiment's recorded "
            f"configuration (reference system, baselines, stages) and does not guess it: restore the file, "
            f"or rerun the experiment")
    if not os.access(out, os.W_OK | os.X_OK):
        raise ArbiterInputError(f"{out}: cannot write the report there: permission denied")


def take_lock(out: Path) -> OutputLock:
    """The directory's output lock, or a one-line refusal while an ``arbiter run`` holds it."""
    lock = OutputLock(out)
    try:
        return lock.acquire()
    except ArbiterInputError:
        try:
            holder = (out / LOCK_FILE).read_text(encoding="ascii", errors="replace").strip() or "unknown"
        except OSError:
            holder = "unknown"
        raise ArbiterInputError(f"{out}: an arbiter run (pid {holder}) is writing this directory; "
                                f"report it when that run has ended") from None


def run(args: argparse.Namespace) -> int:
    """Recompute the report from the directory alone; print Tables 5 and 6 (or the sweep's table)."""
    out = Path(args.dir)
    check_results_dir(out)
    lock = take_lock(out)
    try:
        summary = build_report(out, plots=False if args.no_plots else None)
        if summary.get("sweep"):
            print_sweep(summary, out)
        elif "per_replication" in summary:
            print_replications(summary, out)
        else:
            print_tables(summary)
            print(f"report in {out / 'report.md'}")
        if args.html:
            print(f"html report in {write_html_report(out, summary, runs_per_system=args.html_runs)}")
    finally:
        lock.release()
    return 0
