"""The input fuzzer's engine (tests/test_fuzz_inputs.py drives it with hypothesis).

Mutations of the inputs a user hands the ``arbiter`` command line: experiment YAML (keys dropped,
renamed and duplicated; values of the wrong type; NaN, inf, negatives, huge, empty), ``--set``
strings, world files (YAML and Stage), paratope CSVs and ROS 2 bags. Each input is run through
the CLI's in-process entry point (:func:`arbiter_core.cli.app.main`) and judged by the contract:
exit 0, or exit 2 with exactly one line on stderr; never a traceback; nothing half-written where
the command writes. A sample also runs as a subprocess, which must answer the same.
"""
from __future__ import annotations

import contextlib
import copy
import io
import json
import math
import os
import random
import resource
import subprocess
import sys
import traceback
import warnings
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from arbiter_core.cli import app as cli

ROOT = Path(__file__).resolve().parents[1]

#: Values of the wrong type or out of range that replace a value.
ODD_VALUES: tuple[Any, ...] = (
    None, True, False, 0, -1, -0.5, 1, 2.5, 10 ** 12, 10 ** 30, 2 ** 63, 1e308, -1e308, float("nan"),
    float("inf"), float("-inf"), "", " ", "x", "nan", "1e9", "-", "D1", "M1", "idiotypic", "tcp://", "é✓",
    "a" * 300, [], [1], [None], [[]], ["x", 2], {}, {"a": 1}, {"": None}, {1: 2},
)


def numbers_in(value: Any) -> list[float]:
    return [value] if isinstance(value, (int, float)) and not isinstance(value, bool) else []


def paths(data: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path into ``data`` (mapping keys and list indices), the root included."""
    out = [prefix]
    if isinstance(data, dict):
        for k, v in data.items():
            out += paths(v, prefix + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            out += paths(v, prefix + (i,))
    return out


def get(data: Any, path: tuple) -> Any:
    for p in path:
        data = data[p]
    return data


def typo(key: Any, rng: random.Random) -> Any:
    """A misspelt, recased or retyped key."""
    text = str(key)
    choice = rng.randrange(7)
    if choice == 0 and text:
        i = rng.randrange(len(text))
        return text[:i] + text[i + 1:]
    if choice == 1:
        i = rng.randrange(len(text) + 1)
        return text[:i] + rng.choice("aezs_1 ") + text[i:]
    if choice == 2:
        return text.upper()
    if choice == 3:
        return text + "s"
    if choice == 4:
        return rng.choice([1, None, True, 2.5])
    if choice == 5:
        return ""
    return text[::-1]


def mutate_data(data: Any, rng: random.Random) -> tuple[Any, str]:
    """One structural mutation of parsed YAML: drop, rename, retype or push a number to an
    extreme; returns the new data and what was done."""
    data = copy.deepcopy(data)
    ps = paths(data)
    path = rng.choice(ps)
    op = rng.choice(("drop", "rename", "value", "value", "number", "number"))
    parent = get(data, path[:-1]) if path else None
    if op == "drop" and path:
        del parent[path[-1]]
        return data, f"drop {path}"
    if op == "rename" and path and isinstance(parent, dict):
        new = typo(path[-1], rng)
        if new not in parent:
            parent[new] = parent.pop(path[-1])
            return data, f"rename {path} -> {new!r}"
    if op == "number":
        nums = [p for p in ps if p and numbers_in(get(data, p))]
        if nums:
            path = rng.choice(nums)
            old = get(data, path)
            new = rng.choice((-old, old * 1e6, old + 0.5, float("nan"), float("inf"), -float("inf"), 0,
                              10 ** 9, -1, 1e-300, old * 10 ** 15))
            get(data, path[:-1])[path[-1]] = new
            return data, f"number {path}: {old!r} -> {new!r}"
    value = copy.deepcopy(rng.choice(ODD_VALUES))
    if not path:
        return value, f"root -> {value!r}"
    parent[path[-1]] = value
    return data, f"value {path} -> {value!r}"


def dump(data: Any) -> str:
    """YAML text of ``data`` (NaN and inf as YAML spells them; keys kept in order)."""
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True, width=10 ** 6)


def mutate_text(text: str, rng: random.Random) -> tuple[str, str]:
    """A line-level mutation of any text input: a key line duplicated, a line dropped or cut,
    the file truncated, emptied, or given bytes it cannot decode."""
    lines = text.splitlines(keepends=True)
    op = rng.choice(("duplicate", "duplicate", "drop-line", "truncate", "cut-line", "empty", "garbage"))
    if op == "duplicate" and lines:
        keyed = [i for i, ln in enumerate(lines) if ":" in ln and not ln.lstrip().startswith("#")] or \
            list(range(len(lines)))
        i = rng.choice(keyed)
        return "".join(lines[:i + 1] + [lines[i]] + lines[i + 1:]), f"duplicate line {i + 1}"
    if op == "drop-line" and lines:
        i = rng.randrange(len(lines))
        return "".join(lines[:i] + lines[i + 1:]), f"drop line {i + 1}"
    if op == "cut-line" and lines:
        i = rng.randrange(len(lines))
        cut = lines[i][:rng.randrange(len(lines[i]) + 1)]
        return "".join(lines[:i] + [cut + "\n"] + lines[i + 1:]), f"cut line {i + 1}"
    if op == "truncate":
        n = rng.randrange(len(text) + 1)
        return text[:n], f"truncate at {n}"
    if op == "empty":
        return rng.choice(("", "\n", "# nothing\n", "[]\n", "42\n", "~\n")), "empty"
    return text[:rng.randrange(len(text) + 1)] + "\udcff\x00\x01", "garbage bytes"


def write_input(path: Path, text: str) -> Path:
    """Write ``text`` (lone surrogates as the undecodable bytes they stand for)."""
    path.write_bytes(text.encode("utf-8", "surrogateescape"))
    return path


# -- running an input and judging the outcome --------------------------------------------------

@dataclass
class Outcome:
    """What one CLI call did."""

    argv: list[str]
    code: Any
    stdout: str
    stderr: str
    problem: str | None = None          # why it breaks the contract, or None

    @property
    def kind(self) -> str:
        return "exit 0" if self.code == 0 else "exit 2" if self.code == 2 else f"exit {self.code}"


#: Address space an input may add to the process before it gets a MemoryError (bytes): an input
#: that makes the CLI allocate without bound fails alone instead of exhausting the machine.
MEMORY_HEADROOM = 4 << 30


@contextlib.contextmanager
def memory_cap(headroom: int = MEMORY_HEADROOM):
    """Lower this process's soft address-space limit to its current size plus ``headroom`` for a while."""
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    with open("/proc/self/statm") as fh:
        size = int(fh.read().split()[0]) * resource.getpagesize()
    cap = size + headroom if hard == resource.RLIM_INFINITY else min(size + headroom, hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def call(argv: list[str], cwd: Path) -> Outcome:
    """``arbiter ARGV`` in this process, its stdout and stderr captured, as a fresh process would
    see its warnings (each shown once per call)."""
    out, err = io.StringIO(), io.StringIO()
    old = Path.cwd()
    os.chdir(cwd)
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), warnings.catch_warnings(), memory_cap():
            warnings.simplefilter("default")
            try:
                code: Any = cli.main(argv)
            except SystemExit as exc:          # argparse's own errors
                code = exc.code
            except BaseException:              # noqa: BLE001 - what escaped main is the finding
                code = "raised"
                err.write(traceback.format_exc())
    finally:
        os.chdir(old)
    return judge(Outcome(argv, code, out.getvalue(), err.getvalue()))


def judge(o: Outcome) -> Outcome:
    """The contract: exit 0, or exit 2 with one line on stderr; no traceback."""
    lines = o.stderr.splitlines()
    if "Traceback (most recent call last)" in o.stderr:
        o.problem = "traceback"
    elif o.code == 2 and len(lines) != 1:
        o.problem = f"exit 2 with {len(lines)} lines on stderr"
    elif o.code not in (0, 2):
        o.problem = f"exit {o.code}: {lines[-1] if lines else ''}"
    return o


def subprocess_call(argv: list[str], cwd: Path) -> Outcome:
    """``python -m arbiter_core.cli ARGV`` as a user runs it."""
    env = {k: v for k, v in os.environ.items() if k not in ("ARBITER_DEBUG",)}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(ROOT / "tests"), env.get("PYTHONPATH")]))
    env.setdefault("MPLBACKEND", "Agg")
    def limit() -> None:
        hard = resource.getrlimit(resource.RLIMIT_AS)[1]
        cap = MEMORY_HEADROOM + (2 << 30)
        resource.setrlimit(resource.RLIMIT_AS, (cap if hard == resource.RLIM_INFINITY else min(cap, hard), hard))

    proc = subprocess.run([sys.executable, "-m", "arbiter_core.cli", *argv], cwd=cwd, capture_output=True,
                          text=True, env=env, timeout=600, preexec_fn=limit)
    return judge(Outcome(argv, proc.returncode, proc.stdout, proc.stderr))


def leftovers(folder: Path) -> list[str]:
    """Temporary files a writer left behind (``*.tmp``, ``.NAME.*`` partial images)."""
    if not folder.exists():
        return []
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*")
                  if p.is_file() and (p.suffix == ".tmp" or p.name.startswith(".") and p.name != ".arbiter.lock"))


@dataclass
class Tally:
    """Inputs tried per family and their outcomes; every broken contract with its reproducer."""

    inputs: Counter = field(default_factory=Counter)
    outcomes: Counter = field(default_factory=Counter)
    subprocess_checked: int = 0
    skipped: Counter = field(default_factory=Counter)
    failures: list[dict[str, Any]] = field(default_factory=list)

    def add(self, family: str, outcome: Outcome, what: str, files: dict[str, str], extra: str | None = None) -> None:
        self.inputs[family] += 1
        self.outcomes[f"{family}: {outcome.kind}"] += 1
        problem = outcome.problem or extra
        if problem:
            self.failures.append({"family": family, "problem": problem, "mutation": what, "argv": outcome.argv,
                                  "stderr": outcome.stderr[-2000:], "files": files})

    def as_json(self) -> dict[str, Any]:
        kinds = Counter(f["problem"].split(":")[0] for f in self.failures)
        by_family = Counter(f"{f['family']}: {f['problem'].split(':')[0]}" for f in self.failures)
        return {"inputs_tried": sum(self.inputs.values()), "inputs": dict(self.inputs),
                "outcomes": dict(sorted(self.outcomes.items())), "subprocess_checked": self.subprocess_checked,
                "skipped": dict(self.skipped), "tracebacks": kinds.get("traceback", 0),
                "half_written": sum(1 for f in self.failures if f["problem"].startswith("half-written")),
                "contract_broken": len(self.failures), "problems": dict(kinds),
                "problems_by_family": dict(sorted(by_family.items()))}


def finite(x: float) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x)


def save_report(tally: Tally, path: str | os.PathLike) -> None:
    """The tallies as JSON (and the first failures' reproducers) for the benchmark."""
    report = {**tally.as_json(), "failures": tally.failures[:500]}
    Path(path).write_text(json.dumps(report, indent=1, default=str) + "\n", encoding="utf-8")
