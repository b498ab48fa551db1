"""The ``arbiter`` command line.

    arbiter plugins                         every registered component, by kind, with its plugin
    arbiter render WORLD -o map.png         draw a world
    arbiter validate CONFIG                 check an experiment file, run nothing
    arbiter run CONFIG [--out DIR] [--executor local|dask] [--scheduler ADDRESS]
                       [--workers N] [--force]
    arbiter report DIR                      rebuild tables, summary and plots from DIR/runs.jsonl
    arbiter bench [--peer]                  run the benchmarks in benchmarks/

Exit codes: 0 success, 2 bad input (a bad config, name, value or file), 1 anything
else; errors are one line on stderr (``ARBITER_DEBUG=1`` shows the traceback).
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

from .errors import ArbiterInputError

PROG = "arbiter"


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {value}")
    return value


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

    s = sub.add_parser("run", help="run an experiment (resumes an existing output directory)")
    s.add_argument("config")
    _add_set(s)
    s.add_argument("--out", default=None, help="output directory (default: results/<config name>)")
    s.add_argument("--executor", default=None, help="executor kind: local (default) or dask")
    s.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="dask scheduler address, e.g. tcp://HOST:8786 (implies --executor dask)")
    s.add_argument("--workers", type=_positive_int, default=None,
                   help="local worker processes (default: all cores; 1 runs in-process)")
    s.add_argument("--force", action="store_true",
                   help="discard results in DIR recorded with a different configuration")
    s.add_argument("--no-report", action="store_true", help="skip tables and plots (run 'arbiter report' later)")
    s.set_defaults(func=cmd_run)

    s = sub.add_parser("report", help="rebuild tables, summary.json and plots from DIR/runs.jsonl")
    s.add_argument("dir")
    s.add_argument("--no-plots", action="store_true")
    s.set_defaults(func=cmd_report)

    s = sub.add_parser("bench", help="run the benchmarks in benchmarks/ and print their JSON")
    s.add_argument("--peer", action="store_true", help="also run the peer benchmark (../shared/bench)")
    s.set_defaults(func=cmd_bench)
    return p


def _add_set(s: argparse.ArgumentParser) -> None:
    s.add_argument("--set", action="append", default=[], metavar="PATH=VALUE", dest="overrides",
                   help="override one value of the file before validation (repeatable); PATH as a sweep "
                        "axis's (e.g. stages.0.runs), VALUE as YAML (e.g. --set 'stages.0.runs={D1: 1}')")


# -- commands -----------------------------------------------------------------------------

def cmd_plugins(args: argparse.Namespace) -> int:
    from .registry import get_registry
    rows = get_registry().as_table()
    if args.json:
        print(json.dumps([dict(zip(("kind", "name", "plugin", "description"), r)) for r in rows], indent=2))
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


def cmd_run(args: argparse.Namespace) -> int:
    from .experiment import run_experiment
    from .report import table5_markdown, table6_markdown
    exp = _load(args.config, args.overrides)
    out = Path(args.out) if args.out else Path("results") / Path(args.config).stem
    summary = run_experiment(exp, out, executor_kind=args.executor, workers=args.workers,
                             address=args.scheduler, force=args.force, report=not args.no_report)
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
        return _print_sweep(summary, Path(args.dir))
    print("Table 5\n")
    print(table5_markdown(summary["table5"]))
    print(f"Table 6: {summary['ttest']}\n")
    print(table6_markdown(summary["table6"]))
    print(f"report in {Path(args.dir) / 'report.md'}")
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


def cmd_bench(args: argparse.Namespace) -> int:
    scripts: list[Path] = []
    bdir = _bench_dir()
    if bdir is not None:
        scripts = sorted(p for p in bdir.glob("*.py") if not p.name.startswith("_"))
    if args.peer:
        root = Path(__file__).resolve().parents[1]
        peer = root.parent / "shared" / "bench" / "irsim_peer.py"
        if peer.exists():
            scripts.append(peer)
        else:
            print(f"{PROG}: note: no peer benchmark at {peer}", file=sys.stderr)
    if not scripts:
        raise ArbiterInputError("no benchmarks found (expected benchmarks/*.py)")
    failed = 0
    for script in scripts:
        proc = subprocess.run([sys.executable, str(script)], capture_output=True, text=True)
        out = proc.stdout.strip()
        if proc.returncode != 0:
            failed += 1
            last = (proc.stderr.strip().splitlines() or ["failed"])[-1]
            print(json.dumps({"benchmark": script.name, "error": last}))
        elif out:
            print(out)
    return 1 if failed else 0


# -- entry point ----------------------------------------------------------------------------

def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """Warnings (e.g. notes from a Stage import) as one line each, without source lines."""
    print(f"{PROG}: warning: {_one_line(message)}", file=sys.stderr if file is None else file)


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
        print(f"{PROG}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        return 1
    except Exception as exc:  # noqa: BLE001 - one line unless ARBITER_DEBUG
        if debug:
            raise
        print(f"{PROG}: error: {type(exc).__name__}: {_one_line(exc)}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
