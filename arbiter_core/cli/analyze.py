"""``arbiter analyze DIR``: how alternatives to alpha rank, succeed, resemble alpha and relate to past use."""
from __future__ import annotations

import argparse
from pathlib import Path

from arbiter_core.cli.options import add_no_plots
from arbiter_core.views.analysis import JSON_FILE, LOCKINS_JSON, LOCKINS_MD, MD_FILE, analyze

NAME = "analyze"
HELP = ("analyze DIR's traces: how alternatives to alpha rank, succeed, resemble alpha and relate to "
        "past use (analysis.json, analysis.md, plots)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dir", help="an output directory of 'arbiter run'")
    add_no_plots(parser)
    parser.add_argument("--lockins-only", action="store_true",
                        help="only the lock-ins of each group, into lockins.json and lockins.md (fast)")


def run(args: argparse.Namespace) -> int:
    """Analyze every group (world, system, cell) of DIR's traces; print each group's difference rates."""
    if args.lockins_only:
        result = analyze(args.dir, lockins_only=True)
        for g in result["groups"]:
            lk = g["lockins"]
            cell = f" [{g['cell']}]" if g.get("cell") else ""
            print(f"{g['world']} {g['system']}{cell}: {lk['runs']} runs, {lk['count']} lock-ins, "
                  f"{lk['iterations']} iterations in them")
        print(f"lock-ins in {Path(args.dir) / LOCKINS_JSON} and {Path(args.dir) / LOCKINS_MD}")
        return 0
    result = analyze(args.dir, plots=not args.no_plots)
    for g in result["groups"]:
        r = g["difference_rates"]
        cell = f" [{g['cell']}]" if g.get("cell") else ""
        print(f"{g['world']} {g['system']}{cell}: {g['runs']} runs, difference rate stall "
              f"{r['stall']['rate'] if r['stall']['rate'] is not None else float('nan'):.3f}, free "
              f"{r['free']['rate'] if r['free']['rate'] is not None else float('nan'):.3f}")
    print(f"analysis in {Path(args.dir) / JSON_FILE} and {Path(args.dir) / MD_FILE}")
    return 0
