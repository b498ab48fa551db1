"""``arbiter report DIR``: rebuild tables, summary and plots from DIR/runs.jsonl (and the HTML page)."""
from __future__ import annotations

import argparse
from pathlib import Path

from arbiter_core.cli.options import add_no_plots, non_negative_int
from arbiter_core.cli.run import print_sweep, print_tables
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


def run(args: argparse.Namespace) -> int:
    """Recompute the report from the directory alone; print Tables 5 and 6 (or the sweep's table)."""
    summary = build_report(args.dir, plots=False if args.no_plots else None)
    if summary.get("sweep"):
        print_sweep(summary, Path(args.dir))
    else:
        print_tables(summary)
        print(f"report in {Path(args.dir) / 'report.md'}")
    if args.html:
        print(f"html report in {write_html_report(args.dir, summary, runs_per_system=args.html_runs)}")
    return 0
