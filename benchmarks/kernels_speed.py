"""The speed table: the fused path beside the plugin path and the numpy oracle, in one sitting.

Each figure is measured in child processes, one per path, right after one another:
``fused`` (ARBITER_KERNELS=numba, ARBITER_FUSED=1: the default), ``plugin`` (numba kernels,
ARBITER_FUSED=0) and ``numpy`` (ARBITER_KERNELS=numpy, the oracles). Each child's peak RSS is
reported too (its own or that of the largest worker it waited for). Figures:

* ``loop``: closed loop, I_D in M1 from D1 and D2 (closed_loop.py, the world's 1500 s
  limit), median simulated seconds per wall second, one core; the fused/plugin ratio;
* ``paper``: ``arbiter run examples/paper.yaml`` on ``--workers`` processes, warm (numba's
  cache filled by an untimed run first), wall seconds;
* ``first``: one 30 s I_D episode in a fresh process with an empty numba cache (compile
  included), and again with the cache it left, per path. On the fused path the first run
  is the default (``ARBITER_COMPILE=background``: the numpy oracles run while a background
  warm-up compiles), then how long the warm-up took to end, then the run on the cache it left;
  ``foreground`` is the fused path compiling in the process itself, as before the warm-up;
* ``paper-first``: ``arbiter run examples/paper.yaml`` on ``--workers`` processes and an
  empty numba cache (fused path, background warm-up), and when the warm-up ended;
* ``scan``: one 181-beam 8 m scan in M1 (scan_bench.py): through the simulator's
  ``range_scan`` (what the plugin path pays) and the kernel alone (what the fused loop pays);
* ``replications``: ``examples/paper-replications.yaml`` on ``--workers`` processes (fused
  path only; skipped when the file is absent);
* ``peer``: the IR-SIM peer scenario (peer_scenario.py: the plugin path, and the fused
  world's compiled step and scan), IR-SIM 2.12 in between, the ratios (skipped without ir-sim).

Prints one JSON line per figure, after a header with the date and the load. Take the CPU
lock for a sitting and quote the load (``uptime``) before and after::

    python benchmarks/kernels_speed.py [--figures loop,paper,first,paper-first,scan,replications,peer]
                                       [--workers 2] [--quick]
"""
from __future__ import annotations

import argparse
import datetime
import importlib.util
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
#: The paths: their ARBITER_KERNELS and ARBITER_FUSED.
PATHS = {"fused": ("numba", "1"), "plugin": ("numba", "0"), "numpy": ("numpy", "0")}
#: The targets of the speed table, by figure (None: none set).
TARGETS = {"loop": 10_000, "ratio": 4, "paper": 4, "first": 2, "scan": 5, "replications": 90, "rss": 150}
#: The first-run probe: one short I_D episode, then the compiled kernels' cache statistics.
PROBE = """
import json, time
t = time.perf_counter()
import arbiter_core as ac
from arbiter_core import kernels
from arbiter_core.experiments import load_builtin_paratope
ac.run_episode("M1", "idiotypic", load_builtin_paratope("D1"), 1, robot="pioneer3dx", time_limit=30.0,
               record_trace=False)
wall = time.perf_counter() - t
ks = kernels.compiled_kernels()
print(json.dumps({"wall_s": wall, "compiled_here": sum(sum(k.stats.cache_misses.values()) for k in ks),
                  "loaded": sum(sum(k.stats.cache_hits.values()) for k in ks), "fused": kernels.fused_path(),
                  "oracles_standing_in": kernels.oracles_standing_in()}))
"""
CLI = [sys.executable, "-c", "import sys; from arbiter_core.cli import main; sys.exit(main())"]


def wait_warm(cache: str, since: float, timeout: float = 900.0) -> float:
    """Wait for the background warm-up of ``cache`` to end; seconds from ``since`` until it did."""
    from arbiter_core import firstrun
    while firstrun.state(Path(cache)) in ("cold", "warming"):
        if time.perf_counter() - since > timeout:
            raise SystemExit(f"the warm-up of {cache} did not end within {timeout:g} s")
        time.sleep(0.2)
    if firstrun.state(Path(cache)) == "failed":
        raise SystemExit(f"the warm-up of {cache} failed: see {Path(cache) / firstrun.LOG}")
    return time.perf_counter() - since


def child(cmd: list[str], path: str, env: dict | None = None) -> tuple[str, float, float]:
    """Run ``cmd`` on ``path``: (stdout, wall s, peak RSS in MiB of its largest process)."""
    kernels_, fused_ = PATHS[path]
    env = {**os.environ, **(env or {}), "ARBITER_KERNELS": kernels_, "ARBITER_FUSED": fused_, "MPLBACKEND": "Agg"}
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        start = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=out, stderr=err, text=True, env=env, cwd=ROOT)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - start
        out.seek(0)
        err.seek(0)
        if os.waitstatus_to_exitcode(status):
            raise SystemExit(f"{' '.join(cmd[1:4])} failed on the {path} path: {err.read().strip()[-800:]}")
        return out.read(), wall, round(usage.ru_maxrss / 1024.0, 1)


def last_json(text: str) -> dict:
    return json.loads(text.strip().splitlines()[-1])


def row(name: str, unit: str, values: dict, target: float | None, better: str, **extra) -> dict:
    fast = values.get("fused")
    met = None if target is None or fast is None else (fast >= target if better == "higher" else fast <= target)
    return {"benchmark": f"speed: {name}", "unit": unit, **{k: round(v, 3) for k, v in values.items()},
            "target": target, "meets_target": met, **extra}


def loop_figure(quick: bool) -> list[dict]:
    values, per_it, rss = {}, {}, {}
    args = ["--seeds", "2" if quick else "5"] + (["--time-limit", "300"] if quick else [])
    for path in PATHS:
        out, _, rss[path] = child([sys.executable, str(HERE / "closed_loop.py"), *args], path)
        data = last_json(out)
        values[path], per_it[path] = data["realtime_factor"], data["median_us_per_iteration"]
    ratio = values["fused"] / values["plugin"]
    return [row("closed loop, I_D in M1, one core", "simulated s per wall s", values, TARGETS["loop"], "higher",
                us_per_iteration=per_it, peak_rss_mib=rss),
            {"benchmark": "speed: fused path against the plugin path", "unit": "ratio of realtime factors",
             "fused_over_plugin": round(ratio, 2), "fused_over_numpy": round(values["fused"] / values["numpy"], 2),
             "target": TARGETS["ratio"], "meets_target": ratio >= TARGETS["ratio"]}]


def paper_figure(workers: int, quick: bool) -> dict:
    values, rss = {}, {}
    extra = ["--set", "time_limit=100"] if quick else []
    from arbiter_core import kernels
    for path in PATHS:
        with tempfile.TemporaryDirectory() as tmp:
            cmd = [*CLI, "run", str(ROOT / "examples" / "paper.yaml"), "--workers", str(workers), "--no-report",
                   *extra]
            child([*cmd, "--out", str(Path(tmp) / "warm")], path)            # fills numba's cache
            if path == "fused":
                wait_warm(str(kernels.cache_dir()), time.perf_counter())
            _, values[path], rss[path] = child([*cmd, "--out", str(Path(tmp) / "out")], path)
    return row(f"arbiter run examples/paper.yaml, {workers} workers, warm", "wall s", values,
               None if quick else TARGETS["paper"], "lower", peak_rss_mib=rss,
               meets_rss_target={p: v <= TARGETS["rss"] for p, v in rss.items()})


def first_figure() -> dict:
    cold, warm, detail, rss, warm_up = {}, {}, {}, {}, None
    for path in ("fused", "foreground", "plugin", "numpy"):
        with tempfile.TemporaryDirectory() as cache:
            env = {"NUMBA_CACHE_DIR": cache, "ARBITER_COMPILE": "foreground" if path == "foreground" else "background"}
            run_on = "fused" if path == "foreground" else path
            start = time.perf_counter()
            out, _, rss[path] = child([sys.executable, "-c", PROBE], run_on, env)
            a = last_json(out)
            if path == "fused":
                warm_up = wait_warm(cache, start)
            b = last_json(child([sys.executable, "-c", PROBE], run_on, env)[0])
        cold[path], warm[path] = a["wall_s"], b["wall_s"]
        detail[path] = {"compiled_first": a["compiled_here"], "compiled_second": b["compiled_here"],
                        "loaded_second": b["loaded"], "first_fused": a["fused"], "second_fused": b["fused"]}
    return row("first run (an empty numba cache, compile included)", "s for a fresh process running one 30 s "
               "I_D episode", cold, TARGETS["first"], "lower", warm_cache={k: round(v, 3) for k, v in warm.items()},
               background_warm_up_s=round(warm_up, 1), kernels=detail, peak_rss_mib=rss)


def paper_first_figure(workers: int) -> dict:
    """The protocol on an empty cache: the command's wall time, and when its warm-up ended."""
    with tempfile.TemporaryDirectory() as tmp:
        cache = str(Path(tmp) / "cache")
        start = time.perf_counter()
        _, wall, rss = child([*CLI, "run", str(ROOT / "examples" / "paper.yaml"), "--workers", str(workers),
                              "--no-report", "--out", str(Path(tmp) / "out")], "fused",
                             {"NUMBA_CACHE_DIR": cache, "ARBITER_COMPILE": "background"})
        warm_up = wait_warm(cache, start)
    return row(f"arbiter run examples/paper.yaml, {workers} workers, empty numba cache", "wall s",
               {"fused": wall}, None, "lower", warm_up_ended_s=round(warm_up, 1), peak_rss_mib={"fused": rss})


def scan_figure() -> dict:
    values, kernel = {}, {}
    for path in PATHS:
        out, _, _ = child([sys.executable, str(HERE / "scan_bench.py"), "--worlds", "M1", "--poses", "30"], path)
        data = last_json(out)["results"][0]
        values[path], kernel[path] = data["scan_median_us"], data["kernel_median_us"]
    values["fused"] = kernel["fused"]                 # the fused loop calls the kernel, not range_scan
    return row("181-beam scan in M1", "us per scan (fused: the kernel alone; plugin, numpy: range_scan)",
               values, TARGETS["scan"], "lower", kernel_alone=kernel,
               range_scan={p: v for p, v in values.items() if p != "fused"})


def replications_figure(workers: int) -> dict | None:
    study = ROOT / "examples" / "paper-replications.yaml"
    if not study.is_file():
        return None
    with tempfile.TemporaryDirectory() as tmp:
        _, wall, rss = child([*CLI, "run", str(study), "--workers", str(workers), "--no-report", "--out",
                              str(Path(tmp) / "out")], "fused")
    return row(f"examples/paper-replications.yaml, {workers} workers", "wall s", {"fused": wall},
               TARGETS["replications"], "lower", peak_rss_mib={"fused": rss})


def peer_figure() -> dict | None:
    peer = ROOT.parent / "shared" / "bench" / "irsim_peer.py"
    if not peer.is_file() or importlib.util.find_spec("irsim") is None:
        return None
    ours = {}
    for path, flag in (("plugin", []), ("fused", ["--fused"])):
        ours[path] = last_json(child([sys.executable, str(HERE / "peer_scenario.py"), "2000", "5", *flag],
                                     "fused" if flag else "plugin")[0])["steps_per_s"]
        if path == "plugin":
            irsim = last_json(child([sys.executable, str(peer), "2000", "5"], "plugin")[0])["steps_per_s"]
    ratios = {k: v / irsim for k, v in ours.items()}
    return row("IR-SIM peer scenario", "steps/s ratio to IR-SIM 2.12", ratios, None, "higher",
               irsim_steps_per_s=round(irsim), steps_per_s={k: round(v) for k, v in ours.items()})


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figures", default="first,paper-first,loop,scan,paper,replications,peer")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--quick", action="store_true", help="short episodes (not the table's figures)")
    args = ap.parse_args(argv)
    print(json.dumps({"benchmark": "speed: sitting", "date": datetime.datetime.now(datetime.timezone.utc).isoformat(
        timespec="minutes"), "machine": platform.machine(), "cpu_count": os.cpu_count(),
        "python": platform.python_version(), "load_average_1min": round(os.getloadavg()[0], 2)}), flush=True)
    for name in [f.strip() for f in args.figures.split(",") if f.strip()]:
        if name == "loop":
            rows = loop_figure(args.quick)
        elif name == "paper":
            rows = [paper_figure(args.workers, args.quick)]
        elif name == "first":
            rows = [first_figure()]
        elif name == "paper-first":
            rows = [paper_first_figure(args.workers)]
        elif name == "scan":
            rows = [scan_figure()]
        elif name == "replications":
            rows = [replications_figure(args.workers)]
        elif name == "peer":
            rows = [peer_figure()]
        else:
            ap.error(f"--figures: unknown figure {name!r}")
        for r in rows:
            if r is not None:
                print(json.dumps(r), flush=True)
    print(json.dumps({"benchmark": "speed: sitting end", "load_average_1min": round(os.getloadavg()[0], 2)}),
          flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
