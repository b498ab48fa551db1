"""``arbiter render WORLD -o map.png``: draw a world."""
from __future__ import annotations

import argparse
from pathlib import Path

from arbiter_core.cli.options import add_out, positive_int
from arbiter_core.registry import get_registry
from arbiter_core.views.plotting import render_world

NAME = "render"
HELP = "draw a world (a registered name or a world file) to an image"
#: render's default resolution (dots per inch; the figure is 8 inches wide).
DPI = 120


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("world", help="a registered world (arbiter plugins) or a world file (.yaml, .world)")
    add_out(parser, "image file, .png, .svg or .pdf", "WORLD.png")
    parser.add_argument("--dpi", type=positive_int, default=DPI,
                        help=f"resolution in dots per inch (default {DPI}: 960 px wide)")


def run(args: argparse.Namespace) -> int:
    """Open the world through the registry and draw its map; print the file written."""
    wm = get_registry().open_world(args.world).world_map()
    out = args.out or f"{Path(args.world).stem}.png"
    render_world(wm, out, dpi=args.dpi)
    print(out)
    return 0
