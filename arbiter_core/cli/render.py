"""``arbiter render WORLD -o map.png``: check a world for a robot, then draw it."""
from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

from arbiter_core.cli.options import add_out, notes_unless_refused, positive_int
from arbiter_core.errors import ArbiterInputError
from arbiter_core.registry import get_registry
from arbiter_core.views.plotting import render_world, safe_name
from arbiter_core.worldcheck import check_world

NAME = "render"
HELP = "check a world for a robot (start free, doors reachable in order) and draw it to an image"
#: render's default resolution (dots per inch; the figure is 8 inches wide).
DPI = 120
#: Where render writes without -o: a folder that results go to (git-ignored in this repository).
DEFAULT_DIR = Path("results") / "worlds"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("world", help="a registered world (arbiter plugins) or a world file (.yaml, .world)")
    add_out(parser, "image file, .png, .svg or .pdf", f"{DEFAULT_DIR}/WORLD.png")
    parser.add_argument("--dpi", type=positive_int, default=DPI,
                        help=f"resolution in dots per inch (default {DPI}: 960 px wide)")
    parser.add_argument("--robot", default=None, metavar="NAME",
                        help="the registered robot the world is checked for, by its radius (default: none; "
                             "the world's own robot_radius)")
    parser.add_argument("--no-check", action="store_true",
                        help="draw the world without checking that the robot can do its task")


def default_output(world: str) -> Path:
    """``results/worlds/<world's stem>.png`` (a scheme such as ``irsim:`` kept in the name)."""
    return DEFAULT_DIR / f"{safe_name(Path(world).stem) or 'world'}.png"


def write_image(wm, out: Path, dpi: int) -> None:
    """Draw ``wm`` to ``out`` through a temporary file in its folder: the image appears whole or not at all."""
    if not out.parent.is_dir():
        raise ArbiterInputError(f"{out}: no such directory {out.parent}")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=out.suffix, dir=out.parent)
    except OSError as exc:
        raise ArbiterInputError(f"{out}: cannot write here: {exc.strerror or exc}") from None
    os.close(fd)
    try:
        render_world(wm, tmp, dpi=dpi)
        os.replace(tmp, out)
    except ArbiterInputError as exc:
        raise ArbiterInputError(str(exc).replace(tmp, str(out))) from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def checked_world(args: argparse.Namespace):
    """The world's map, opened for the robot's radius and checked (unless ``--no-check``)."""
    registry = get_registry()
    if args.robot is None:
        wm = registry.open_world(args.world).world_map()
        radius, whom = wm.robot_radius, f"for a robot of radius {wm.robot_radius:g} m (no --robot)"
    else:
        radius, whom = registry.get("robot", args.robot).radius, f"for robot {args.robot!r}"
        wm = registry.open_world(args.world, robot_radius=radius).world_map()
    if not args.no_check:
        try:
            check_world(wm, radius, where=f"{args.world}: {whom}: ")
        except ArbiterInputError as exc:
            raise ArbiterInputError(f"{exc} (--no-check draws it anyway)") from None
    return wm


def run(args: argparse.Namespace) -> int:
    """Open the world through the registry for the robot's radius, check that the robot can do
    its task there (the start free, every door reachable in order), and draw its map; print the
    file written."""
    with notes_unless_refused():
        wm = checked_world(args)
    if args.out:
        out = Path(args.out)
    else:
        out = default_output(args.world)
        out.parent.mkdir(parents=True, exist_ok=True)
    write_image(wm, out, args.dpi)
    print(out)
    return 0
