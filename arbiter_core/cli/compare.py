"""``arbiter compare A B [C ...]``: several results directories side by side."""
from __future__ import annotations

import argparse

from arbiter_core.cli.options import add_no_plots, add_out
from arbiter_core.errors import ArbiterInputError
from arbiter_core.views.compare import write_comparison

NAME = "compare"
#: Where the comparison goes without ``-o``: under ``results/``, beside the runs, not in the working tree.
DEFAULT_OUT = "results/compare"
HELP = "compare results directories per (cell, stage, world, system): means, intervals, Welch and Mann-Whitney"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dirs", nargs="+", metavar="DIR",
                        help="two or more output directories of 'arbiter run' (the first is the baseline)")
    add_out(parser, "directory for compare.md, compare.csv and compare.png", "results/compare, which git ignores")
    add_no_plots(parser)
    parser.add_argument("--world", action="append", default=[], metavar="NAME=AS", dest="worlds",
                        help="match world NAME as AS, e.g. --world irsim:M1=M1 to compare the same maze on "
                             "two simulators (repeatable; default: worlds match by their own names)")


def world_aliases(items: list[str]) -> dict[str, str]:
    """``["irsim:M1=M1"]`` -> ``{"irsim:M1": "M1"}``; anything else is a one-line input error."""
    out: dict[str, str] = {}
    for item in items:
        name, sep, alias = item.partition("=")
        if not sep or not name.strip() or not alias.strip():
            raise ArbiterInputError(f"--world {item}: expected NAME=AS, e.g. --world irsim:M1=M1")
        out[name.strip()] = alias.strip()
    return out


def run(args: argparse.Namespace) -> int:
    """Match the directories on the (cell, stage, world, system) they share and write compare.md,
    compare.csv and compare.png: each one's means of T and sigma with 95 % bootstrap intervals,
    and each later one's difference from the first with two-sided Welch t and Mann-Whitney U
    tests, Holm-adjusted over the rows; the keys not in every directory are listed."""
    result = write_comparison(args.dirs, args.out or DEFAULT_OUT, plot=not args.no_plots,
                              worlds=world_aliases(args.worlds))
    print(f"{len(result['shared'])} (cell, stage, world, system) shared by {len(result['labels'])} directories"
          + (f", {len(result['unmatched'])} not in all (listed in compare.md)" if result["unmatched"] else ""))
    for path in result["files"]:
        print(f"  {path}")
    return 0
