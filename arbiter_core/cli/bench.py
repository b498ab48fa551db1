"""``arbiter bench``: run the project's benchmarks and print their results as JSON lines.

The benchmarks are the scripts of the project's ``benchmarks/`` folder (a source checkout's;
a name starting with ``_`` is a helper, not a benchmark): :func:`project_benchmarks` finds
them, :func:`run_benchmark` runs one in a subprocess and turns what it printed into records.
A new benchmark is a new script there; ``arbiter bench NAME`` runs it alone. Nothing outside
the project runs: not the working directory's scripts, not a peer's (a benchmark that compares
with a peer, such as ``peer_scenario --compare``, runs the peer itself).
"""
from __future__ import annotations

import argparse
import ast
import json
import shlex
import signal
import subprocess
import sys
from pathlib import Path
from typing import Any

from arbiter_core.catalog import first_sentence
from arbiter_core.cli.options import positive_seconds
from arbiter_core.errors import ArbiterInputError, unknown

NAME = "bench"
HELP = "run the project's benchmarks (benchmarks/) and print their results as JSON lines"
#: Seconds a benchmark script may run before ``arbiter bench`` stops it (``--timeout``).
BENCH_TIMEOUT = 1800.0
#: The project's benchmarks folder (in a source checkout, beside the packages).
BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("names", nargs="*", metavar="NAME",
                        help="the benchmarks to run, by script name (e.g. kernels_speed); default: all")
    parser.add_argument("--list", action="store_true", help="list the benchmarks with what each measures, and exit")
    parser.add_argument("--args", default="", metavar="ARGS",
                        help="arguments for the benchmark scripts, as one quoted string "
                             "(e.g. --args '--worlds M1 --seeds 1'; default: none, each script's defaults)")
    parser.add_argument("--timeout", type=positive_seconds, default=BENCH_TIMEOUT, metavar="SECONDS",
                        help=f"stop a benchmark script that runs longer than SECONDS and report it as failed "
                             f"(default {BENCH_TIMEOUT:g})")


def project_benchmarks(folder: Path | None = None) -> dict[str, Path]:
    """The benchmark scripts of ``folder`` (default :data:`BENCHMARKS`) by name (the file name
    without ``.py``), sorted."""
    folder = BENCHMARKS if folder is None else folder
    if not folder.is_dir():
        raise ArbiterInputError(f"no benchmarks: {folder} is not there (the benchmarks ship with a source "
                                f"checkout of the project, not with an installed package)")
    return {p.stem: p for p in sorted(folder.glob("*.py")) if not p.name.startswith("_")}


def choose(names: list[str], available: dict[str, Path]) -> list[Path]:
    """The scripts ``names`` ask for (``kernels_speed`` or ``kernels_speed.py``), or all of them."""
    if not names:
        return list(available.values())
    chosen = []
    for name in names:
        stem = name[:-3] if name.endswith(".py") else name
        if stem not in available:
            raise ArbiterInputError(unknown("benchmark", stem, available))
        chosen.append(available[stem])
    return chosen


def describe(script: Path) -> str:
    """What a benchmark measures: the first sentence of its module docstring."""
    try:
        return first_sentence(ast.get_docstring(ast.parse(script.read_text(encoding="utf-8"))))
    except (OSError, SyntaxError, UnicodeDecodeError):
        return ""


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


def failure_reason(proc: subprocess.CompletedProcess) -> str:
    """Why a benchmark script failed: the last line it wrote on stderr, else how it ended
    (its exit code, or the signal that killed it) and the last line it printed."""
    lines = proc.stderr.strip().splitlines()
    if lines:
        return lines[-1]
    code = proc.returncode
    if code < 0:
        try:
            how = f"killed by {signal.Signals(-code).name}"
        except ValueError:
            how = f"killed by signal {-code}"
    else:
        how = f"exit code {code}"
    printed = proc.stdout.strip().splitlines()
    return f"{how}, nothing on stderr" + (f"; its last output: {printed[-1][:200]!r}" if printed else "")


def run_benchmark(script: Path, argv: list[str], timeout: float) -> list[dict[str, Any]]:
    """Run one benchmark script and return its records; a failure is one record with an
    ``error`` saying why (:func:`failure_reason`)."""
    name = script.name
    try:
        proc = subprocess.run([sys.executable, str(script), *argv], capture_output=True, text=True,
                              timeout=timeout)
    except subprocess.TimeoutExpired:
        return [{"benchmark": name, "error": f"stopped after --timeout {timeout:g} s"}]
    if proc.returncode != 0:
        return [{"benchmark": name, "error": failure_reason(proc)}]
    try:
        return json_records(name, proc.stdout)
    except ValueError as exc:
        return [{"benchmark": name, "error": str(exc)}]


def run(args: argparse.Namespace) -> int:
    """Run the chosen benchmarks (default: all), one after another, and print their results
    as JSON lines (one object per line, each with a ``benchmark`` key); exit 1 if one failed."""
    available = project_benchmarks()
    if args.list:
        width = max([len(n) for n in available] + [4])
        for name, script in available.items():
            print(f"{name:<{width}}  {describe(script)}".rstrip())
        return 0
    scripts = choose(args.names, available)
    if not scripts:
        raise ArbiterInputError(f"no benchmarks in {BENCHMARKS}")
    try:
        argv = shlex.split(args.args)
    except ValueError as exc:
        raise ArbiterInputError(f"--args {args.args!r}: {exc}") from None
    failed = 0
    for script in scripts:
        records = run_benchmark(script, argv, args.timeout)
        failed += any("error" in r for r in records)
        for record in records:
            print(json.dumps(record), flush=True)
    return 1 if failed else 0
