"""The compiled kernels beside their numpy oracle: both paths in one sitting.

Each figure is measured twice, in child processes with ``ARBITER_KERNELS=numpy`` and
``ARBITER_KERNELS=numba``, one right after the other, by the existing benchmark
scripts (or ``arbiter run``); each child's peak RSS is reported too. Figures:

* ``loop``: closed loop, I_D in M1 from D1 and D2 (closed_loop.py, the world's 1500 s
  limit), median simulated seconds per wall second, one core;
* ``scan``: one 181-beam 8 m scan in M1 (scan_bench.py), median microseconds;
* ``idiotypic``: select + reinforce, N = 16, L = 8 (bench_idiotypic.py), microseconds;
* ``peer``: the IR-SIM peer scenario (peer_scenario.py, then IR-SIM between the two paths), the ratio;
  skipped when ir-sim is not installed (``pip install ir-sim==2.12.0``, the ``irsim`` extra);
* ``paper``: ``arbiter run examples/paper.yaml`` on ``--workers`` processes, warm (the
  numba cache already filled), wall seconds;
* ``sweep``: the I_D-only sweep, 40 cells x 12 runs, local executor (sweep_throughput.py),
  runs per second;
* ``compile``: a 30 s I_D episode in a fresh process with an empty numba cache, and again
  with the cache it left: the first-run compile cost apart from the warm time, and
  whether the second process loaded every kernel from the cache (a worker compiles once).

Prints one JSON line per figure. Run it under ``flock /work/cpu.lock`` on a shared machine::

    python benchmarks/kernels_speed.py [--figures loop,scan,idiotypic,peer,paper,sweep,compile]
                                       [--workers 2] [--cells 40] [--quick]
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
PATHS = ("numpy", "numba")
#: (script and arguments, how to read the figure from its JSON, unit, better, target)
FIGURES = {
    "loop": (["closed_loop.py", "--seeds", "5"], lambda d: d["realtime_factor"],
             "simulated s per wall s (1 core)", "higher", 10_000),
    "scan": (["scan_bench.py", "--worlds", "M1", "--poses", "30"], lambda d: d["results"][0]["scan_median_us"],
             "us per 181-beam scan in M1", "lower", 5),
    "idiotypic": (["bench_idiotypic.py", "--repeat", "31"], lambda d: d["median_us"],
                  "us per select + reinforce, N=16, L=8", "lower", 8),
}
#: The first-run probe: one short I_D episode, then the kernels' cache statistics.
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
print(json.dumps({"wall_s": wall, "kernels": kernels.KERNELS,
                  "cache_hits": sum(sum(k.stats.cache_hits.values()) for k in ks),
                  "compiled_here": sum(sum(k.stats.cache_misses.values()) for k in ks)}))
"""


def child(cmd: list[str], path: str, env: dict | None = None) -> tuple[str, float, float]:
    """Run ``cmd`` with ARBITER_KERNELS=path: (stdout, wall s, peak RSS in MiB of its largest
    process, the child or a worker it waited for)."""
    env = {**os.environ, **(env or {}), "ARBITER_KERNELS": path, "MPLBACKEND": "Agg"}
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        start = time.perf_counter()
        proc = subprocess.Popen(cmd, stdout=out, stderr=err, text=True, env=env, cwd=ROOT)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - start
        proc.returncode = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        if proc.returncode:
            raise SystemExit(f"{' '.join(cmd[1:3])} failed under ARBITER_KERNELS={path}: {err.read().strip()[-500:]}")
        return out.read(), wall, round(usage.ru_maxrss / 1024.0, 1)


def last_json(text: str) -> dict:
    return json.loads(text.strip().splitlines()[-1])


def line(name: str, unit: str, values: dict, better: str, target: float | None, **extra) -> dict:
    num, fast = values["numpy"], values["numba"]
    ratio = (fast / num if better == "higher" else num / fast) if num and fast else None
    met = None if target is None else (fast >= target if better == "higher" else fast <= target)
    return {"benchmark": f"kernels: {name}", "unit": unit, "numpy": round(num, 3), "numba": round(fast, 3),
            "speedup": None if ratio is None else round(ratio, 2), "target": target, "meets_target": met, **extra}


def peer_script() -> Path | None:
    """IR-SIM's side of the peer scenario, in the shared folder beside the project (or beside
    the folder of work trees that holds it)."""
    for base in (ROOT.parent, ROOT.parent.parent):
        script = base / "shared" / "bench" / "irsim_peer.py"
        if script.is_file():
            return script
    return None


def peer_figure() -> dict | None:
    """Steps/s of the peer scenario under both paths with IR-SIM's between them, and the ratios."""
    peer = peer_script()
    if peer is None or importlib.util.find_spec("irsim") is None:
        return None
    ours, rss = {}, {}
    out, _, rss["numpy"] = child([sys.executable, str(HERE / "peer_scenario.py"), "2000", "5"], "numpy")
    ours["numpy"] = last_json(out)["steps_per_s"]
    irsim = last_json(child([sys.executable, str(peer), "2000", "5"], "numpy")[0])["steps_per_s"]
    out, _, rss["numba"] = child([sys.executable, str(HERE / "peer_scenario.py"), "2000", "5"], "numba")
    ours["numba"] = last_json(out)["steps_per_s"]
    ratios = {k: v / irsim for k, v in ours.items()}
    return line("peer scenario", "steps/s ratio to IR-SIM 2.12", ratios, "higher", 100, irsim_steps_per_s=irsim,
                steps_per_s={k: round(v) for k, v in ours.items()}, peak_rss_mib=rss)


def script_figure(name: str) -> dict | None:
    args, read, unit, better, target = FIGURES[name]
    values, rss = {}, {}
    for path in PATHS:
        out, _, rss[path] = child([sys.executable, str(HERE / args[0]), *args[1:]], path)
        values[path] = float(read(last_json(out)))
    return line(name, unit, values, better, target, peak_rss_mib=rss)


def paper_figure(workers: int, quick: bool) -> dict:
    values, rss = {}, {}
    extra = ["--set", "time_limit=100"] if quick else []
    for path in PATHS:
        with tempfile.TemporaryDirectory() as tmp:
            cmd = [sys.executable, "-c", "import sys; from arbiter_core.cli import main; sys.exit(main())",
                   "run", str(ROOT / "examples" / "paper.yaml"), "--workers", str(workers), "--no-report",
                   "--out", str(Path(tmp) / "out"), *extra]
            _, values[path], rss[path] = child(cmd, path)
    return line(f"arbiter run examples/paper.yaml, {workers} workers, warm", "wall s", values, "lower",
                None if quick else 8, peak_rss_mib=rss, time_limit=100 if quick else 1500)


def sweep_figure(workers: int, cells: int, quick: bool) -> dict:
    values, rss = {}, {}
    extra = ["--time-limit", "100"] if quick else []
    for path in PATHS:
        out, _, rss[path] = child([sys.executable, str(HERE / "sweep_throughput.py"), "--cells", str(cells),
                                   "--workers", str(workers), "--executors", "local", *extra], path)
        values[path] = float(last_json(out)["runs_per_s"])
    return line(f"I_D-only sweep, {cells} cells x 12 runs, {workers} workers", "runs per s", values, "higher",
                12 if cells == 40 and not quick else None, peak_rss_mib=rss)


def compile_figure() -> dict:
    with tempfile.TemporaryDirectory() as cache:
        env = {"NUMBA_CACHE_DIR": cache}
        cold = last_json(child([sys.executable, "-c", PROBE], "numba", env)[0])
        warm = last_json(child([sys.executable, "-c", PROBE], "numba", env)[0])
    plain = last_json(child([sys.executable, "-c", PROBE], "numpy")[0])
    return {"benchmark": "kernels: first run", "unit": "s for a fresh process running one 30 s I_D episode",
            "numpy": round(plain["wall_s"], 3), "numba_cold_cache": round(cold["wall_s"], 3),
            "numba_warm_cache": round(warm["wall_s"], 3),
            "compile_s": round(cold["wall_s"] - warm["wall_s"], 3),
            "kernels_compiled_first": cold["compiled_here"], "kernels_compiled_second": warm["compiled_here"],
            "loaded_from_cache_second": warm["cache_hits"]}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--figures", default="compile,loop,scan,idiotypic,peer,paper,sweep")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--cells", type=int, default=40)
    ap.add_argument("--quick", action="store_true", help="100 s time limits for paper and sweep (not the table)")
    args = ap.parse_args(argv)
    header = {"benchmark": "kernels: sitting", "date": datetime.datetime.now(datetime.timezone.utc).isoformat(
        timespec="minutes"), "machine": platform.machine(), "cpu_count": os.cpu_count(),
        "python": platform.python_version(), "load_average_1min": round(os.getloadavg()[0], 2)}
    print(json.dumps(header), flush=True)
    for name in [f.strip() for f in args.figures.split(",") if f.strip()]:
        if name == "compile":
            out = compile_figure()
        elif name == "paper":
            out = paper_figure(args.workers, args.quick)
        elif name == "peer":
            out = peer_figure()
        elif name == "sweep":
            out = sweep_figure(args.workers, args.cells, args.quick)
        elif name in FIGURES:
            out = script_figure(name)
        else:
            ap.error(f"--figures: unknown figure {name!r}")
        if out is not None:
            print(json.dumps(out), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
