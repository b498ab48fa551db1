"""``arbiter bench``: run the benchmark scripts and print their results as JSON lines."""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path
from typing import Any

from arbiter_core.cli.options import positive_seconds
from arbiter_core.errors import ArbiterInputError

NAME = "bench"
HELP = "run the benchmarks in benchmarks/ and print their results as JSON lines"
#: Seconds a benchmark script may run before ``arbiter bench`` stops it (``--timeout``).
BENCH_TIMEOUT = 1800.0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--peer", action="store_true",
                        help="also run the peer benchmark (../shared/bench; needs 'pip install ir-sim==2.12.0')")
    parser.add_argument("--dir", default=None, metavar="DIR",
                        help="run the *.py benchmarks in DIR (default: ./benchmarks, else the project's)")
    parser.add_argument("--timeout", type=positive_seconds, default=BENCH_TIMEOUT, metavar="SECONDS",
                        help=f"stop a benchmark script that runs longer than SECONDS and report it as failed "
                             f"(default {BENCH_TIMEOUT:g})")


def bench_dir() -> Path | None:
    """./benchmarks when it holds scripts, else the project's own benchmarks/ folder."""
    for cand in (Path.cwd() / "benchmarks", Path(__file__).resolve().parents[2] / "benchmarks"):
        if cand.is_dir() and any(cand.glob("*.py")):
            return cand
    return None


def peer_script() -> Path:
    """The peer benchmark; ``--peer`` checks for it and for IR-SIM before running anything."""
    import importlib.util
    if importlib.util.find_spec("irsim") is None:
        raise ArbiterInputError("bench --peer needs IR-SIM, which is not installed: pip install ir-sim==2.12.0")
    peer = Path(__file__).resolve().parents[3] / "shared" / "bench" / "irsim_peer.py"
    if not peer.is_file():
        raise ArbiterInputError(f"bench --peer: no peer benchmark at {peer}")
    return peer


def json_records(name: str, text: str) -> list[dict[str, Any]]:
    """Every JSON value a benchmark printed (one per line or pretty-printed), as one-line records."""
    decoder = json.JSONDecoder()
    records: list[dict[str, Any]] = []
    pos = 0
    while True:
        while pos < len(text) and text[pos].isspace():
            pos += 1
        if pos == len(text):
            return records
        try:
            value, pos = decoder.raw_decode(text, pos)
        except json.JSONDecodeError:
            bad = text[pos:].splitlines()[0][:200]
            raise ValueError(f"printed something that is not JSON: {bad!r}") from None
        record = value if isinstance(value, dict) else {"result": value}
        records.append(record if "benchmark" in record else {"benchmark": name, **record})


def run(args: argparse.Namespace) -> int:
    """Run each benchmark script and print its results as JSON lines (one object per line)."""
    peer = peer_script() if args.peer else None
    if args.dir is not None:
        bdir: Path | None = Path(args.dir)
        if not bdir.is_dir():
            raise ArbiterInputError(f"bench --dir {args.dir}: not a directory")
    else:
        bdir = bench_dir()
    scripts: list[Path] = []
    if bdir is not None:
        scripts = sorted(p for p in bdir.glob("*.py") if not p.name.startswith("_"))
    if peer is not None:
        scripts.append(peer)
    if not scripts:
        raise ArbiterInputError(f"no benchmarks found (expected {bdir or 'benchmarks'}/*.py)")
    failed = 0
    for script in scripts:
        try:
            proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                                  timeout=args.timeout)
        except subprocess.TimeoutExpired:
            failed += 1
            print(json.dumps({"benchmark": script.name, "error": f"stopped after --timeout {args.timeout:g} s"}),
                  flush=True)
            continue
        if proc.returncode != 0:
            failed += 1
            last = (proc.stderr.strip().splitlines() or ["failed"])[-1]
            print(json.dumps({"benchmark": script.name, "error": last}), flush=True)
            continue
        try:
            records = json_records(script.name, proc.stdout)
        except ValueError as exc:
            failed += 1
            records = [{"benchmark": script.name, "error": str(exc)}]
        for record in records:
            print(json.dumps(record), flush=True)
    return 1 if failed else 0
