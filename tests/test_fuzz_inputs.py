"""A fuzzer over every input the command line takes (engine: tests/fuzzing.py).

Mutations of every shipped example YAML (validated, and a reduced copy run), of ``--set``
strings, of world files (YAML and Stage), of paratope and idiotope CSVs, and of ROS 2 bags
driven by ``arbiter drive`` (tests/fuzz_bags.py); each input through ``arbiter`` in-process, a
sample also as a subprocess. Every outcome must be exit 0, or exit 2
with exactly one line on stderr; no traceback; nothing half-written where the command writes,
and nothing at all in the working directory. Hypothesis drives it with a fixed seed and a
bounded budget here; ``pytest tests/test_fuzz_inputs.py --fuzz[=N]`` runs N inputs (default
12,000) and ``benchmarks/fuzz_inputs.py`` reports that run's figures.
"""
from __future__ import annotations

import copy
import os
import random
import re
import shutil
from collections import Counter
from pathlib import Path
from typing import Any, Callable

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, Phase, given, settings
from hypothesis import strategies as st

import arbiter_core as ac
from arbiter_core.experiments import load_experiment
import fuzz_bags
from fuzzing import (ODD_VALUES, Outcome, Tally, call, dump, finite, leftovers, memory_cap, mutate_data, mutate_text,
                     paths, save_report, subprocess_call, typo, write_input)

ROOT = Path(__file__).resolve().parents[1]
STAGE = ROOT.parent / "shared" / "stage"
EXAMPLES = sorted(ROOT.glob("examples/*.yaml")) + sorted(ROOT.glob("examples/*/*.yaml"))
WORLDS = sorted((ROOT / "sims" / "arbiter_maze" / "worlds").glob("*.yaml")) + [ROOT / "tests" / "fixtures" / "worlds" / "one_door.yaml"]
#: Inputs per family in the suite (about 40 s here), and their shares of a --fuzz run.
BUDGET = {"example-yaml": 220, "run": 14, "set": 150, "world": 50, "stage-world": 30, "csv": 110, "bag": 60}
LONG_DEFAULT = 12_000
#: One input in this many also runs as a subprocess (the first of each family always does).
SUBPROCESS_EVERY = {"suite": 10 ** 9, "long": 200}

TINY = """\
name: fuzz
systems:
  I_D: {{arbiter: idiotypic, params: {{b: 80, k1: 0.65, k2: 0.05}}}}
  R8: {{arbiter: R8}}
{extra}stages:
  - {{name: s1, world: {world}, systems: [I_D, R8], runs: {runs}}}
"""


class Family:
    """One kind of input: the scratch folder, a counter for unique file names, the tally."""

    def __init__(self, name: str, scratch: Path, tally: Tally, mode: str):
        self.name, self.scratch, self.tally, self.mode = name, scratch, tally, mode
        self.n = 0                      # input files written
        self.calls = 0                  # commands run
        self.cwd = scratch / "cwd"
        self.cwd.mkdir()

    def path(self, suffix: str) -> Path:
        self.n += 1
        return self.scratch / f"in{self.n}{suffix}"

    def check(self, argv: list[str], what: str, files: dict[str, str], writes: Path | None = None,
              expect: Callable[[Outcome], str | None] | None = None) -> Outcome:
        """Run ``argv`` in-process (and as a subprocess for a sample), judge it, tally it."""
        self.calls += 1
        outcome = call(argv, self.cwd)
        extra = expect(outcome) if expect else None
        stray = sorted(p.name for p in self.cwd.iterdir())
        if stray:
            extra = extra or f"wrote into the working directory: {stray}"
            shutil.rmtree(self.cwd)
            self.cwd.mkdir()
        if writes is not None and leftovers(writes):
            extra = extra or f"half-written: {leftovers(writes)}"
        if self.calls == 1 or self.calls % SUBPROCESS_EVERY[self.mode] == 0:
            extra = extra or self.same_as_subprocess(outcome, writes)
        self.tally.add(self.name, outcome, what, files, extra)
        return outcome

    def same_as_subprocess(self, outcome: Outcome, writes: Path | None) -> str | None:
        if writes is not None and writes.exists() and (writes.is_file() or any(writes.iterdir())):
            return None                                   # it has written: a rerun would answer otherwise
        self.tally.subprocess_checked += 1
        other = subprocess_call(outcome.argv, self.cwd)
        if (other.code, other.stderr.strip()) != (outcome.code, outcome.stderr.strip()):
            return (f"in-process and subprocess differ: {outcome.kind} {outcome.stderr.strip()!r} against "
                    f"{other.kind} {other.stderr.strip()!r}")
        return other.problem


# -- experiment YAML ----------------------------------------------------------------------------

def texts(files: list[Path]) -> dict[Path, str]:
    return {p: p.read_text(encoding="utf-8") for p in files}


EXAMPLE_TEXT = texts(EXAMPLES)


def mutant(text: str, rng: random.Random, rounds: int = 3) -> tuple[str, str]:
    """1 to ``rounds`` mutations of a YAML text, structural or line-level; and what they were."""
    done = []
    for _ in range(rng.randint(1, rounds)):
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError:
            data = None
        if data is not None and rng.random() < 0.7:
            data, what = mutate_data(data, rng)
            text = dump(data)
        else:
            text, what = mutate_text(text, rng)
        done.append(what)
    return text, "; ".join(done)


def fuzz_example_yaml(fam: Family, rng: random.Random) -> None:
    base = rng.choice(EXAMPLES)
    text, what = mutant(EXAMPLE_TEXT[base], rng)
    cfg = write_input(fam.path(".yaml"), text)
    fam.check(["validate", str(cfg)], f"{base.name}: {what}", {cfg.name: text})


def reduced(data: dict) -> dict:
    """An example cut down to seconds: one run per stage and paratope, a 2 s time limit, two
    values per sweep axis, no plots, one worker."""
    d = copy.deepcopy(data)
    d["time_limit"] = 2
    for st_ in d.get("stages") or []:
        if isinstance(st_, dict):
            st_.pop("time_limit", None)
            runs = st_.get("runs")
            if isinstance(runs, dict) and runs:
                st_["runs"] = {next(iter(runs)): 1}
    for axis in (d.get("sweep") or {}).values():
        if isinstance(axis, dict) and isinstance(axis.get("values"), list):
            axis["values"] = axis["values"][:2]
    report = d.get("report") if isinstance(d.get("report"), dict) else {}
    d["report"] = {**report, "plots": False, "trajectories": 0}
    d["executor"] = {"kind": "local", "workers": 1}
    return d


REDUCED = {p: dump(reduced(yaml.safe_load(t))) for p, t in EXAMPLE_TEXT.items()}


def affordable(cfg: Path) -> str | None:
    """Why a run of ``cfg`` would take too long for the fuzzer (None: it is affordable or invalid)."""
    try:
        with memory_cap():
            exp = load_experiment(cfg)
    except Exception:  # noqa: BLE001 - invalid: the run must refuse it, which is quick
        return None
    base = getattr(exp, "base", exp)
    limits = [s.time_limit for s in base.stages] + [base.config.get("time_limit")]
    if exp.total_runs > 60:
        return f"plan of {exp.total_runs} runs"
    if any(t is not None and not (finite(t) and t <= 30) for t in limits):
        return "time limit over 30 s"
    if base.executor.kind not in (None, "local"):
        return "not the local executor"
    return None


def fuzz_run(fam: Family, rng: random.Random) -> None:
    base = rng.choice(EXAMPLES)
    text, what = mutant(REDUCED[base], rng, rounds=1)
    cfg = write_input(fam.path(".yaml"), text)
    why = affordable(cfg)
    if why is not None:
        fam.tally.skipped[f"run: {why}"] += 1
        return
    out = fam.path("-out")

    def expect(o: Outcome) -> str | None:
        if o.code == 2 and out.exists() and any(out.iterdir()):
            return f"half-written: a refused run left {sorted(p.name for p in out.iterdir())}"
        if o.code == 0:
            missing = [n for n in ("experiment.json", "runs.jsonl", "summary.json", "report.md") if not (out / n).is_file()]
            return f"half-written: a finished run lacks {missing}" if missing else None
        return None

    fam.check(["run", str(cfg), "--out", str(out), "--workers", "1", "--progress-interval", "1000"],
              f"{base.name} (reduced): {what}", {cfg.name: text}, writes=out, expect=expect)


# -- --set strings ------------------------------------------------------------------------------

SET_BASES = [ROOT / "examples" / n for n in ("paper.yaml", "sweep-small.yaml", "future-work.yaml", "rl-readings.yaml")]
#: YAML snippets a user types after '=' (right and wrong).
SET_VALUES = ("{D1: 1}", "{D1:1}", "{D1: 1, D2: 0}", "[", "]", "{", "'", '"', "!!python/object:os.system", "&a [*a]",
              "*nothing", "- x", "a: b: c", "1e400", ".nan", "-.inf", "~", "null", "yes", "0x10", "1_000", "[1, [2, [3]]]",
              "M2", "irsim:M1", "nowhere.yaml", "R9", "idiotypic", "{arbiter: R1}", "{b: 80}", "-5", "0", "1e9",
              "", " ", "\t", "é", "x" * 500, "{random: {count: 3}}", "[I_D]", "{best: all, in: m1}", "1500", "0.5")


def set_string(data: Any, rng: random.Random) -> str:
    """A --set argument: a path into the file (often right, sometimes misspelt or made up) and a value."""
    ps = [p for p in paths(data) if p]
    path = list(rng.choice(ps)) if ps else ["x"]
    r = rng.random()
    if r < 0.15:
        path[rng.randrange(len(path))] = typo(path[rng.randrange(len(path))], rng)
    elif r < 0.25:
        path.append(rng.choice(["x", "0", "99", "-1", ""]))
    elif r < 0.3:
        path = [rng.choice(["", ".", "..", "0", "stages.-1", "stages.1e3"])]
    value = rng.choice(SET_VALUES) if rng.random() < 0.7 else dump(rng.choice(ODD_VALUES)).strip().split("\n")[0]
    text = ".".join(str(p) for p in path)
    form = rng.randrange(10)
    return {0: text, 1: f"={value}", 2: f"{text}=={value}", 3: f" {text} = {value}"}.get(form, f"{text}={value}")


def fuzz_set(fam: Family, rng: random.Random) -> None:
    base = rng.choice(SET_BASES)
    data = yaml.safe_load(EXAMPLE_TEXT[base])
    sets = [set_string(data, rng) for _ in range(rng.randint(1, 3))]
    argv = ["validate", str(base)] + [a for s in sets for a in ("--set", s)]
    fam.check(argv, f"{base.name} --set {sets}", {})


# -- world files --------------------------------------------------------------------------------

def docs_world() -> str:
    text = (ROOT / "docs" / "worlds.md").read_text(encoding="utf-8")
    section = text[text.index("## The YAML format"):]
    start = section.index("```yaml\n") + 8
    return section[start:section.index("\n```", start)] + "\n"


WORLD_TEXT = {**{p.name: p.read_text(encoding="utf-8") for p in WORLDS}, "docs-example.yaml": docs_world()}


def move_geometry(data: Any, rng: random.Random) -> tuple[Any, str]:
    """A geometric mutation: a coordinate moved, a wall or door dropped, two doors swapped, the start moved."""
    data = copy.deepcopy(data)
    op = rng.choice(("nudge", "nudge", "drop-wall", "swap-doors", "start"))
    if op == "drop-wall" and data.get("walls"):
        i = rng.randrange(len(data["walls"]))
        del data["walls"][i]
        return data, f"drop walls[{i}]"
    if op == "swap-doors" and len(data.get("doors") or []) > 1:
        i, j = rng.sample(range(len(data["doors"])), 2)
        data["doors"][i], data["doors"][j] = data["doors"][j], data["doors"][i]
        return data, f"swap doors[{i}] and doors[{j}]"
    if op == "start" and isinstance(data.get("start"), list):
        data["start"] = [rng.uniform(-2, 25), rng.uniform(-2, 12), rng.uniform(-360, 360)]
        return data, f"start -> {data['start']}"
    nums = [p for p in paths(data) if p and isinstance(get_(data, p), (int, float)) and not isinstance(get_(data, p), bool)]
    if not nums:
        return data, "nothing to nudge"
    p = rng.choice(nums)
    old = get_(data, p)
    get_(data, p[:-1])[p[-1]] = round(old + rng.choice((-1, 1)) * rng.choice((0.05, 0.3, 1.0, 4.0)), 3)
    return data, f"nudge {p}: {old}"


def get_(data: Any, path: tuple) -> Any:
    for k in path:
        data = data[k]
    return data


def world_experiment(fam: Family, world: Path) -> Path:
    cfg = fam.path(".yaml")
    cfg.write_text(TINY.format(world=str(world), runs="{D1: 1}", extra=""), encoding="utf-8")
    return cfg


def check_world_input(fam: Family, world: Path, text: str, what: str, rng: random.Random) -> None:
    """Validate an experiment on the world; one in six, also render it."""
    cfg = world_experiment(fam, world)
    fam.check(["validate", str(cfg)], what, {world.name: text})
    if rng.random() < 1 / 6:
        folder = fam.path("-img")
        folder.mkdir()
        image = folder / "w.png"

        def expect(o: Outcome) -> str | None:
            if o.code == 0 and not (image.is_file() and image.stat().st_size > 0):
                return "half-written: render said ok and wrote no image"
            if o.code == 2 and any(folder.iterdir()):
                return f"half-written: a refused render left {sorted(p.name for p in folder.iterdir())}"
            return None

        fam.check(["render", str(world), "-o", str(image), "--dpi", "30"], what, {world.name: text}, writes=folder,
                  expect=expect)


def fuzz_world(fam: Family, rng: random.Random) -> None:
    name = rng.choice(sorted(WORLD_TEXT))
    text, done = WORLD_TEXT[name], []
    for _ in range(rng.randint(1, 2)):
        try:
            data = yaml.safe_load(text) if rng.random() < 0.8 else None
        except yaml.YAMLError:          # an earlier round made it unreadable: mutate the text
            data = None
        if isinstance(data, dict) and rng.random() < 0.5:
            data, what = move_geometry(data, rng)
            text = dump(data)
        else:
            text, what = mutant(text, rng, rounds=1)
        done.append(what)
    world = write_input(fam.path(".yaml"), text)
    check_world_input(fam, world, text, f"{name}: {'; '.join(done)}", rng)


STAGE_NUMBER = re.compile(r"(?<![\w.])-?\d+(\.\d+)?")


def mutate_stage(text: str, rng: random.Random) -> tuple[str, str]:
    """A Stage world changed: a number replaced, a bitmap or include pointed elsewhere, or a line-level cut."""
    r = rng.random()
    if r < 0.45:
        hits = list(STAGE_NUMBER.finditer(text))
        if hits:
            m = rng.choice(hits)
            new = rng.choice(("nan", "-1", "0", "1e9", "-1e9", "inf", "", "x", "1.5.5", "(", ")", '"'))
            return text[:m.start()] + new + text[m.end():], f"number {m.group()!r} at {m.start()} -> {new!r}"
    if r < 0.6 and "bitmap" in text:
        new = rng.choice(('"bitmaps/broken.png"', '"bitmaps/empty.png"', '"bitmaps/none.png"', '"/"', '""'))
        return re.sub(r'bitmap\s+"[^"]*"', f"bitmap {new}", text, count=1), f"bitmap -> {new}"
    if r < 0.7 and "include" in text:
        new = rng.choice(('"none.inc"', '"simple.world"', '""', '"bitmaps"'))
        return re.sub(r'include\s+"[^"]*"', f"include {new}", text, count=1), f"include -> {new}"
    return mutate_text(text, rng)


def stage_copy(scratch: Path) -> Path:
    """The shared Stage folder copied once, with two broken bitmaps beside the real ones."""
    folder = scratch / "stage"
    if not folder.exists():
        shutil.copytree(STAGE, folder)
        png = (folder / "bitmaps" / "cave.png").read_bytes()
        (folder / "bitmaps" / "broken.png").write_bytes(png[:len(png) // 3])
        (folder / "bitmaps" / "empty.png").write_bytes(b"")
    return folder


def fuzz_stage_world(fam: Family, rng: random.Random) -> None:
    folder = stage_copy(fam.scratch)
    name = rng.choice(sorted(p.name for p in STAGE.glob("*.world")))
    text, done = (STAGE / name).read_text(encoding="utf-8"), []
    for _ in range(rng.randint(1, 3)):
        text, what = mutate_stage(text, rng)
        done.append(what)
    fam.n += 1
    world = write_input(folder / f"in{fam.n}.world", text)
    check_world_input(fam, world, text, f"{name}: {'; '.join(done)}", rng)


# -- paratope and idiotope CSVs -----------------------------------------------------------------

PARATOPE_CSV = (ROOT / "arbiter_core" / "data" / "paratopes" / "D1.csv").read_text(encoding="utf-8")
IDIOTOPE_CSV = "\n".join(",".join(f"{v:.2f}" for v in row) for row in np.asarray(ac.TABLE3_IDIOTOPE)) + "\n"
CELLS = ("nan", "NaN", "inf", "-inf", "-1", "-0.0", "1e309", "1e-320", "", " ", "abc", "0x1", " 0.5 ", "1,2", "2",
         "1e3", "0.6.1", "∞", '"0.6"', "True")


def mutate_csv(text: str, rng: random.Random) -> tuple[str, str]:
    """A CSV changed: a cell replaced, a row or a cell dropped or added, another separator or
    line ending, a byte-order mark, or a line-level cut."""
    lines = text.splitlines()
    body = [i for i, ln in enumerate(lines) if ln and not ln.startswith("#")]
    op = rng.choice(("cell", "cell", "cell", "drop-row", "add-row", "drop-cell", "add-cell", "sep", "crlf", "bom", "text"))
    if op == "text" or not body:
        return mutate_text(text, rng)
    i = rng.choice(body)
    cells = lines[i].split(",")
    if op == "cell":
        j = rng.randrange(len(cells))
        cells[j] = rng.choice(CELLS)
        lines[i] = ",".join(cells)
        return "\n".join(lines) + "\n", f"row {i + 1} cell {j + 1} -> {cells[j]!r}"
    if op == "drop-row":
        del lines[i]
        return "\n".join(lines) + "\n", f"drop row {i + 1}"
    if op == "add-row":
        lines.insert(i, lines[i])
        return "\n".join(lines) + "\n", f"repeat row {i + 1}"
    if op in ("drop-cell", "add-cell"):
        lines[i] = ",".join(cells[:-1] if op == "drop-cell" else cells + ["0.6"])
        return "\n".join(lines) + "\n", f"{op} in row {i + 1}"
    if op == "sep":
        sep = rng.choice(("\t", ";", " ", ", "))
        return text.replace(",", sep), f"separator {sep!r}"
    if op == "crlf":
        return text.replace("\n", "\r\n"), "CRLF line ends"
    return "\ufeff" + text, "byte-order mark"


def fuzz_csv(fam: Family, rng: random.Random) -> None:
    idiotope = rng.random() < 0.3
    text, done = IDIOTOPE_CSV if idiotope else PARATOPE_CSV, []
    for _ in range(rng.randint(1, 2)):
        text, what = mutate_csv(text, rng)
        done.append(what)
    csv_file = write_input(fam.path(".csv"), text)
    cfg = fam.path(".yaml")
    extra = f"idiotope: {csv_file}\n" if idiotope else f"paratopes:\n  P: {csv_file}\n"
    cfg.write_text(TINY.format(world="M1", runs="{D1: 1}" if idiotope else "{P: 1}", extra=extra), encoding="utf-8")
    fam.check(["validate", str(cfg)], f"{'idiotope' if idiotope else 'paratope'} CSV: {'; '.join(done)}",
              {csv_file.name: text})


# -- ROS 2 bags (engine: tests/fuzz_bags.py) ----------------------------------------------------

#: The seed recordings, made once per process.
BAG_LOGS: dict[str, dict] = {}


def fuzz_bag(fam: Family, rng: random.Random) -> None:
    if not BAG_LOGS:
        BAG_LOGS["logs"] = fuzz_bags.seed_logs()
    fam.n += 1
    fuzz_bags.drive_case(BAG_LOGS["logs"], fam.scratch / f"bag{fam.n}", rng, fam)


# -- the driver ---------------------------------------------------------------------------------

FAMILIES: dict[str, Callable[[Family, random.Random], None]] = {
    "example-yaml": fuzz_example_yaml, "run": fuzz_run, "set": fuzz_set, "world": fuzz_world,
    "stage-world": fuzz_stage_world, "csv": fuzz_csv, "bag": fuzz_bag}


@pytest.fixture(scope="module")
def tally(request):
    t = Tally()
    yield t
    report = os.environ.get("ARBITER_FUZZ_REPORT")
    if report:
        save_report(t, report)


def budget(config: pytest.Config, family: str) -> tuple[int, str]:
    """Inputs for ``family``: the suite's bounded budget, or its share of ``--fuzz N``."""
    long = config.getoption("fuzz", default=0) or 0
    if not long:
        return BUDGET[family], "suite"
    return max(1, round(long * BUDGET[family] / sum(BUDGET.values()))), "long"


@pytest.mark.parametrize("family", list(FAMILIES))
def test_every_input_gets_exit_0_or_one_line_exit_2(family, tally, tmp_path_factory, request):
    if family == "stage-world" and not STAGE.is_dir():
        pytest.skip(f"no Stage worlds at {STAGE} (the shared folder is absent)")
    if family == "bag":
        pytest.importorskip("rosbags")
        pytest.importorskip("mcap_ros2")
    n, mode = budget(request.config, family)
    fam = Family(family, tmp_path_factory.mktemp(f"fuzz-{family}"), tally, mode)
    run_one = FAMILIES[family]

    @settings(max_examples=n, derandomize=True, database=None, deadline=None, phases=[Phase.generate],
              suppress_health_check=list(HealthCheck))
    @given(st.randoms(use_true_random=False))
    def one(rng):
        run_one(fam, rng)

    one()
    failures = [f for f in tally.failures if f["family"] == family]
    assert tally.inputs[family] + sum(v for k, v in tally.skipped.items() if k.startswith(family)) >= min(n, 10)
    assert not failures, "\n\n".join(f"{f['problem']}\n  mutation: {f['mutation']}\n  argv: {f['argv']}\n"
                                     f"  stderr: {f['stderr'][-600:]}" for f in failures[:5])
