"""The ``arbiter`` command line.

    arbiter plugins                         every registered component, by kind, with its plugin
    arbiter render WORLD -o map.png         draw a world
    arbiter validate CONFIG                 check an experiment file, run nothing
    arbiter analyze DIR [--no-plots]        rank, success, similarity and memory of alternatives
    arbiter run CONFIG [--out DIR] [--executor local|dask] [--scheduler ADDRESS]
                       [--connect-timeout S] [--workers N] [--force] [--progress-interval S]
    arbiter report DIR [--html]             rebuild tables, summary and plots from DIR/runs.jsonl
    arbiter replay DIR RUN_ID [-o run.gif]  animate one run from its trace (.gif, or .mp4 with ffmpeg)
    arbiter bench [--peer] [--dir DIR] [--timeout S]   run the benchmarks in benchmarks/ (JSON lines)
    arbiter export DIR RUN_ID [-o run.mcap] one run as ROS 2 messages in MCAP (see cli_ros2)
    arbiter drive BAG -o decisions.mcap     the arbiter on a recorded bag (see cli_ros2)

Exit codes: 0 success, 2 bad input (a bad config, name, value or file), 1 anything
else; errors are one line on stderr (``ARBITER_DEBUG=1`` shows the traceback).
``ARBITER_DISABLE_PLUGIN_AUTOLOAD=1`` loads no third-party plugin.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import warnings
from pathlib import Path
from typing import Any

from .errors import ArbiterInputError, RunError, one_line

PROG = "arbiter"
#: Seconds a benchmark script may run before ``arbiter bench`` stops it (``--timeout``).
BENCH_TIMEOUT = 1800.0


def _number_type(kind: type, what: str, *, minimum: float, strict: bool) -> Any:
    """An argparse ``type``: ``kind(text)``, finite and above ``minimum`` (``strict``)
    or at least it; otherwise a one-line error saying ``what`` was expected."""
    def parse(text: str) -> Any:
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {what}, got {text!r}") from None
        if not (value > minimum if strict else value >= minimum) or value == float("inf"):
            raise argparse.ArgumentTypeError(f"expected {what}, got {text}")
        return value
    return parse


_seconds = _number_type(float, "a number of seconds >= 0", minimum=0, strict=False)
_positive_seconds = _number_type(float, "a number of seconds > 0", minimum=0, strict=True)
_positive_int = _number_type(int, "a positive integer", minimum=1, strict=False)
_non_negative_int = _number_type(int, "an integer >= 0", minimum=0, strict=False)
_positive_float = _number_type(float, "a positive number", minimum=0, strict=True)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, exit 2
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="Idiotypic and probabilistic behaviour arbitration: "
                "plugins, worlds and the paper's experiments.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)

    s = sub.add_parser("plugins", help="list every registered component by kind, with the plugin providing it")
    s.add_argument("--json", action="store_true", help="print JSON instead of a table")
    s.set_defaults(func=cmd_plugins)

    s = sub.add_parser("render", help="draw a world (a registered name or a world file) to a PNG")
    s.add_argument("world")
    s.add_argument("-o", "--output", default=None, help="image file (default: WORLD.png)")
    s.add_argument("--dpi", type=_positive_int, default=None)
    s.set_defaults(func=cmd_render)

    s = sub.add_parser("validate", help="check an experiment config the way 'run' would, run nothing")
    s.add_argument("config")
    _add_set(s)
    s.set_defaults(func=cmd_validate)

    s = sub.add_parser("analyze", help="analyze DIR's traces: how alternatives to alpha rank, succeed, "
                       "resemble alpha and relate to past use (analysis.json, analysis.md, plots)")
    s.add_argument("dir")
    s.add_argument("--no-plots", action="store_true")
    s.set_defaults(func=cmd_analyze)

    s = sub.add_parser("run", help="run an experiment (resumes an existing output directory)")
    s.add_argument("config")
    _add_set(s)
    s.add_argument("--out", default=None, help="output directory (default: results/<config name>)")
    s.add_argument("--executor", default=None, help="executor kind: local (default) or dask")
    s.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="dask scheduler address, e.g. tcp://HOST:8786 (implies --executor dask)")
    s.add_argument("--connect-timeout", type=_positive_seconds, default=None, metavar="SECONDS",
                   help="how long to wait for the dask scheduler (default: executor.timeout, else 10)")
    s.add_argument("--workers", type=_positive_int, default=None,
                   help="local worker processes (default: all cores; 1 runs in-process)")
    s.add_argument("--force", action="store_true",
                   help="discard results in DIR recorded with a different configuration")
    s.add_argument("--no-report", action="store_true", help="skip tables and plots (run 'arbiter report' later)")
    s.add_argument("--progress-interval", type=_seconds, default=5.0, metavar="SECONDS",
                   help="when stderr is not a terminal: a progress line at most every SECONDS (default 5; "
                        "0: one per run)")
    s.set_defaults(func=cmd_run)

    s = sub.add_parser("report", help="rebuild tables, summary.json and plots from DIR/runs.jsonl")
    s.add_argument("dir")
    s.add_argument("--no-plots", action="store_true")
    s.add_argument("--html", action="store_true",
                   help="also write DIR/report.html: self-contained, sortable tables, plots, run players")
    s.add_argument("--html-runs", type=_non_negative_int, default=1, metavar="K",
                   help="players in report.html: the K best and K worst runs (F) per system of the first "
                        "stage (default 1; 0: none)")
    s.set_defaults(func=cmd_report)

    s = sub.add_parser("replay", help="animate one run from its trace: maze, doors, robot, rays, caption, strip")
    s.add_argument("dir", help="an output directory of 'arbiter run'")
    s.add_argument("run_id", help="the run's id, or a unique prefix or substring of it")
    s.add_argument("-o", "--output", default=None, help="animation file, .gif or .mp4 (default: run.gif)")
    s.add_argument("--speed", type=_positive_float, default=20.0,
                   help="simulated seconds per second of animation (default 20)")
    s.add_argument("--fps", type=_positive_float, default=10.0, help="frames per second (default 10)")
    s.add_argument("--dpi", type=_positive_int, default=80, help="resolution (default 80: 640 px wide)")
    s.set_defaults(func=cmd_replay)

    s = sub.add_parser("bench", help="run the benchmarks in benchmarks/ and print their results as JSON lines")
    s.add_argument("--peer", action="store_true",
                   help="also run the peer benchmark (../shared/bench; needs 'pip install ir-sim')")
    s.add_argument("--dir", default=None, metavar="DIR",
                   help="run the *.py benchmarks in DIR (default: ./benchmarks, else the project's)")
    s.add_argument("--timeout", type=_positive_seconds, default=BENCH_TIMEOUT, metavar="SECONDS",
                   help=f"stop a benchmark script that runs longer than SECONDS and report it as failed "
                        f"(default {BENCH_TIMEOUT:g})")
    s.set_defaults(func=cmd_bench)
    from .cli_ros2 import add_commands
    add_commands(sub)
    return p


def _add_set(s: argparse.ArgumentParser) -> None:
    s.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", dest="overrides",
                   help="override one value of the file before validation (repeatable); PATH as a sweep "
                        "axis's (e.g. stages.0.runs), VALUE as YAML (e.g. --set 'stages.0.runs={D1: 1}')")


# -- commands -----------------------------------------------------------------------------

def cmd_plugins(args: argparse.Namespace) -> int:
    from .registry import get_registry
    reg = get_registry()
    rows = reg.as_table()
    failures = reg.failures
    if args.json:
        out = [dict(zip(("kind", "name", "plugin", "description"), r)) for r in rows]
        out += [{"kind": "failed-plugin", "name": f.plugin, "plugin": f.plugin, "description": f.dist,
                 "error": f.error} for f in failures]
        print(json.dumps(out, indent=2))
        return 0
    wn = max([len(r[1]) for r in rows] + [4])
    wp = max([len(r[2]) for r in rows] + [6])
    kind = None
    for k, name, plugin, desc in rows:
        if k != kind:
            print(f"{k}:")
            kind = k
        print(f"  {name:<{wn}}  {plugin:<{wp}}  {desc}".rstrip())
    if not rows:
        print("no components registered")
    if failures:
        print("failed plugins (skipped; ARBITER_DISABLE_PLUGIN_AUTOLOAD=1 loads no third-party plugin):")
        for f in failures:
            print(f"  {f.plugin}  {f.dist}  {f.error}")
    return 0


def cmd_render(args: argparse.Namespace) -> int:
    from .registry import get_registry
    from .plotting import render_world
    wm = get_registry().open_world(args.world).world_map()
    out = args.output or f"{Path(args.world).stem}.png"
    kwargs: dict[str, Any] = {}
    if args.dpi:
        kwargs["dpi"] = args.dpi
    render_world(wm, out, **kwargs)
    print(out)
    return 0


def _load(config: str, overrides: list[str] | None = None) -> Any:
    from .config import load_experiment
    return load_experiment(config, overrides=overrides or ())


def _validate_sweep(args: argparse.Namespace, sweep: Any) -> int:
    axes = ", ".join(f"{a.name} ({a.path}: {len(a.values)} values)" for a in sweep.axes)
    print(f"{args.config}: ok: sweep {sweep.name!r}, {len(sweep.cells)} cells, {sweep.total_runs} runs; axes {axes}")
    for st in sweep.base.stages:
        runs = ", ".join(f"{n} from {p}" for p, n in st.runs.items())
        print(f"  {st.name} in {st.world}: {len(st.systems)} systems; {runs} each (in the first cell)")
    from .sweep import cell_id
    ids = [cell_id(c.cell) for c in sweep.cells]
    print(f"  cells: {'; '.join(ids[:12])}{f'; ... ({len(ids) - 12} more)' if len(ids) > 12 else ''}")
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    from .sweep import Sweep
    exp = _load(args.config, args.overrides)
    if isinstance(exp, Sweep):
        return _validate_sweep(args, exp)
    print(f"{args.config}: ok: experiment {exp.name!r}, {exp.total_runs} runs in {len(exp.stages)} stages")
    for st in exp.stages:
        systems = ", ".join(e if isinstance(e, str) else f"best of {{{', '.join(e.among)}}} in {e.stage} by {e.by}"
                            for e in st.systems)
        runs = ", ".join(f"{n} from {p}" for p, n in st.runs.items())
        print(f"  {st.name} in {st.world}: {systems}; {runs} each; time limit "
              f"{'world default' if st.time_limit is None else f'{st.time_limit:g} s'}")
    return 0


def cmd_analyze(args: argparse.Namespace) -> int:
    from .analysis import JSON_FILE, MD_FILE, analyze
    result = analyze(args.dir, plots=not args.no_plots)
    for g in result["groups"]:
        r = g["difference_rates"]
        cell = f" [{g['cell']}]" if g.get("cell") else ""
        print(f"{g['world']} {g['system']}{cell}: {g['runs']} runs, difference rate stall "
              f"{r['stall']['rate'] if r['stall']['rate'] is not None else float('nan'):.3f}, free "
              f"{r['free']['rate'] if r['free']['rate'] is not None else float('nan'):.3f}")
    print(f"analysis in {Path(args.dir) / JSON_FILE} and {Path(args.dir) / MD_FILE}")
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    from .experiment import run_experiment
    from .report import table5_markdown, table6_markdown
    exp = _load(args.config, args.overrides)
    out = Path(args.out) if args.out else Path("results") / Path(args.config).stem
    summary = run_experiment(exp, out, executor_kind=args.executor, workers=args.workers,
                             address=args.scheduler, force=args.force, report=not args.no_report,
                             timeout=args.connect_timeout, progress_interval=args.progress_interval)
    if summary:
        if summary.get("sweep"):
            return _print_sweep(summary, out)
        print(f"Table 5 ({out})\n")
        print(table5_markdown(summary["table5"]))
        print(f"Table 6: {summary['ttest']}\n")
        print(table6_markdown(summary["table6"]))
    print(f"results in {out}")
    return 0


def cmd_report(args: argparse.Namespace) -> int:
    from .report import build_report, table5_markdown, table6_markdown
    summary = build_report(args.dir, plots=False if args.no_plots else None)
    if summary.get("sweep"):
        _print_sweep(summary, Path(args.dir))
    else:
        print("Table 5\n")
        print(table5_markdown(summary["table5"]))
        print(f"Table 6: {summary['ttest']}\n")
        print(table6_markdown(summary["table6"]))
        print(f"report in {Path(args.dir) / 'report.md'}")
    if args.html:
        from .html_report import write_html_report
        print(f"html report in {write_html_report(args.dir, summary, runs_per_system=args.html_runs)}")
    return 0


def cmd_replay(args: argparse.Namespace) -> int:
    import time
    from .replay import write_replay
    from .scene import load_run
    scene = load_run(args.dir, args.run_id)
    out = args.output or "run.gif"
    t0 = time.perf_counter()
    n = write_replay(scene, out, speed=args.speed, fps=args.fps, dpi=args.dpi)
    print(f"{out}: {n} frames at {args.fps:g} fps ({args.speed:g}x) of run {scene.record['run_id']} "
          f"in {time.perf_counter() - t0:.1f} s")
    return 0


def _print_sweep(summary: dict[str, Any], out: Path) -> int:
    from .sweep_report import MAX_TABLE_ROWS, sweep_markdown
    axes = [a["name"] for a in summary["sweep"]]
    print(f"Sweep of {len(summary['cells'])} cells ({out / 'sweep.csv'})\n")
    if len(summary["rows"]) <= MAX_TABLE_ROWS:
        print(sweep_markdown(axes, summary["rows"]))
    print(f"results in {out}")
    return 0


def _bench_dir() -> Path | None:
    for cand in (Path.cwd() / "benchmarks", Path(__file__).resolve().parents[1] / "benchmarks"):
        if cand.is_dir() and any(cand.glob("*.py")):
            return cand
    return None


def _peer_script() -> Path:
    """The peer benchmark; ``--peer`` checks for it and for IR-SIM before running anything."""
    import importlib.util
    if importlib.util.find_spec("irsim") is None:
        raise ArbiterInputError("bench --peer needs IR-SIM, which is not installed: pip install ir-sim")
    peer = Path(__file__).resolve().parents[2] / "shared" / "bench" / "irsim_peer.py"
    if not peer.is_file():
        raise ArbiterInputError(f"bench --peer: no peer benchmark at {peer}")
    return peer


def _json_records(name: str, text: str) -> list[dict[str, Any]]:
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


def cmd_bench(args: argparse.Namespace) -> int:
    """Run each benchmark script and print its results as JSON lines (one object per line)."""
    peer = _peer_script() if args.peer else None
    if args.dir is not None:
        bdir: Path | None = Path(args.dir)
        if not bdir.is_dir():
            raise ArbiterInputError(f"bench --dir {args.dir}: not a directory")
    else:
        bdir = _bench_dir()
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
            records = _json_records(script.name, proc.stdout)
        except ValueError as exc:
            failed += 1
            records = [{"benchmark": script.name, "error": str(exc)}]
        for record in records:
            print(json.dumps(record), flush=True)
    return 1 if failed else 0


# -- entry point ----------------------------------------------------------------------------

def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings (e.g. notes from a Stage import) as one line each, without source lines."""
    print(f"{PROG}: warning: {one_line(message)}", file=sys.stderr if file is None else file)


def main(argv: list[str] | None = None) -> int:
    """Run the command line; returns the exit code."""
    import yaml
    parser = build_parser()
    args = parser.parse_args(argv)
    debug = os.environ.get("ARBITER_DEBUG", "") not in ("", "0")
    if not debug:
        warnings.showwarning = _show_warning
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print(f"{PROG}: interrupted", file=sys.stderr)
        return 130
    except (ArbiterInputError, yaml.YAMLError) as exc:
        if debug:
            raise
        print(f"{PROG}: error: {one_line(exc)}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 1
    except RunError as exc:
        if debug:
            raise
        print(f"{PROG}: error: {one_line(exc)}", file=sys.stderr)
        return 1
    except Exception as exc:  # noqa: BLE001 - one line unless ARBITER_DEBUG
        if debug:
            raise
        print(f"{PROG}: error: {type(exc).__name__}: {one_line(exc)}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
