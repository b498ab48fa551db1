"""``arbiter replay DIR RUN_ID -o run.gif``: animate one run from its trace."""
from __future__ import annotations

import argparse
import time
from pathlib import Path

from arbiter_core.cli.options import add_out, positive_float, positive_int
from arbiter_core.views.plotting import safe_name
from arbiter_core.views.replay import write_replay
from arbiter_core.views.scene import load_run

NAME = "replay"
HELP = "animate one run from its trace: maze, doors, robot, rays, caption, strip"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dir", help="an output directory of 'arbiter run'")
    parser.add_argument("run_id", help="the run's id, or a unique prefix or substring of it")
    add_out(parser, "animation file, .gif or .mp4", "DIR/replays/RUN_ID.gif, beside the run's results")
    parser.add_argument("--speed", type=positive_float, default=20.0,
                        help="simulated seconds per second of animation (default 20)")
    parser.add_argument("--fps", type=positive_float, default=10.0, help="frames per second (default 10)")
    parser.add_argument("--dpi", type=positive_int, default=80, help="resolution (default 80: 640 px wide)")


def run(args: argparse.Namespace) -> int:
    """Rebuild the run's scene from its trace and world, and write the animation."""
    scene = load_run(args.dir, args.run_id)
    if args.out:
        out = args.out
    else:
        folder = Path(args.dir) / "replays"
        folder.mkdir(exist_ok=True)
        out = str(folder / f"{safe_name(scene.record['run_id'])}.gif")
    t0 = time.perf_counter()
    n = write_replay(scene, out, speed=args.speed, fps=args.fps, dpi=args.dpi)
    print(f"{out}: {n} frames at {args.fps:g} fps ({args.speed:g}x) of run {scene.record['run_id']} "
          f"in {time.perf_counter() - t0:.1f} s")
    return 0
