"""Wall time of ``arbiter replay`` on a 1500 s run (3000 iterations) at the defaults (20x, 10 fps).

Runs one R1 episode in M1 for the full time limit through the experiment engine (into a
temporary directory), then renders it as a GIF (and as an MP4 where ffmpeg is on PATH).
Prints one JSON line; exits 1 if a render takes longer than ``--limit`` seconds (default 60)::

    python benchmarks/bench_replay.py [--limit 60] [--dpi 80]
"""
from __future__ import annotations

import argparse
import json
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

import matplotlib

from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.experiments import load_experiment, run_experiment
from arbiter_core.views.replay import write_replay
from arbiter_core.views.scene import load_run

CONFIG = """\
name: bench-replay
seed: 7
time_limit: 1500
systems: {R1: {arbiter: R1}}
stages: [{name: m1, world: M1, systems: [R1], runs: {D1: 1}}]
report: {plots: false}
"""


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--limit", type=float, default=60.0, help="limit on each render, seconds (default 60)")
    ap.add_argument("--dpi", type=int, default=80)
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        cfg = Path(tmp) / "bench.yaml"
        cfg.write_text(CONFIG, encoding="utf-8")
        run_experiment(load_experiment(cfg), Path(tmp) / "out", executor=ExecutorSettings(workers=1), progress=False,
                       log=lambda m: None)
        scene = load_run(Path(tmp) / "out", "R1")
        results = {}
        for suffix in (".gif", ".mp4") if shutil.which("ffmpeg") else (".gif",):
            t0 = time.perf_counter()
            frames = write_replay(scene, Path(tmp) / f"run{suffix}", dpi=args.dpi)
            results[suffix[1:]] = {"seconds": round(time.perf_counter() - t0, 2), "frames": frames,
                                   "bytes": (Path(tmp) / f"run{suffix}").stat().st_size}
    worst = max(r["seconds"] for r in results.values())
    out = {"benchmark": "replay", "iterations": scene.n, "T": scene.end_time, "speed": 20, "fps": 10,
           "dpi": args.dpi, "limit_s": args.limit, "ok": worst <= args.limit, "renders": results,
           "python": platform.python_version(), "matplotlib": matplotlib.__version__}
    print(json.dumps(out))
    return 0 if out["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
