"""examples/embed_minimal.py run as a user would, and the benchmark's JSON."""
from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import numpy as np


ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "embed_minimal.py"
BENCH = ROOT / "benchmarks" / "bench_idiotypic.py"
PRIORITIES = (2, 2, 2, 0, 3, 4, 5, 1)
ROW = re.compile(r"^\s*(\d+)\s+([\d,]+)\s+(\d) .+?\s+(\d+)\s+(\d+)([* ])\s([+-]\d\.\d)\s+(\S.*)$")


def run(*args):
    done = subprocess.run([sys.executable, str(EXAMPLE), *args], capture_output=True, text=True,
                          timeout=60, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    return done.stdout


def parse(out):
    lines = out.strip().splitlines()
    assert lines[0].split()[:5] == ["it", "presenting", "dominant", "alpha", "chosen"]
    rows = []
    for line in lines[1:-1]:
        m = ROW.match(line)
        assert m, f"unexpected line {line!r}"
        i, pres, dom, alpha, chosen, mark, tau, behaviour = m.groups()
        rows.append(dict(i=int(i), presenting={int(j) for j in pres.split(",")}, dominant=int(dom),
                         alpha=int(alpha), chosen=int(chosen), differs=mark == "*", tau=float(tau),
                         behaviour=behaviour))
    return rows, lines[-1]


def test_embed_minimal_prints_the_chosen_antibodies():
    out = run()
    rows, summary = parse(out)
    assert len(rows) == 17 and [r["i"] for r in rows] == list(range(17))
    for r in rows:
        assert 0 <= r["alpha"] < 16 and 0 <= r["chosen"] < 16
        assert r["differs"] == (r["alpha"] != r["chosen"])
        assert r["dominant"] in r["presenting"]
        assert PRIORITIES[r["dominant"]] == max(PRIORITIES[j] for j in r["presenting"])
        assert r["tau"] == (-0.1 if r["presenting"] & {5, 6} else 0.1)  # the scripted reinforcer
    differences = sum(r["differs"] for r in rows)
    assert summary == f"17 iterations with idiotypic: {differences} chose an antibody other than alpha"
    assert differences > 0  # the idiotypic network does more than pick alpha here
    assert run() == out     # deterministic


def test_embed_minimal_alpha_and_reinforcement_replayed_independently():
    """Replay the printed run: P as the example draws it, Eq. 14 applied to the printed chosen
    antibodies and taus; every printed alpha must be the argmax of S1 (plain loops)."""
    rows, _ = parse(run())
    P = np.random.default_rng(0).uniform(0.50, 0.75, size=(16, 8)).tolist()
    for r in rows:
        S1 = []
        for i in range(16):
            s = 0.0
            for j in r["presenting"]:
                s += P[i][j] * ((2.0 if P[i][j] > 0 else 0.0) if j == r["dominant"] else 0.25)
            S1.append(s)
        assert r["alpha"] == S1.index(max(S1))
        c, d = r["chosen"], r["dominant"]
        P[c][d] = min(1.0, max(0.0, P[c][d] + r["tau"]))


def test_embed_minimal_with_another_arbiter():
    rows, summary = parse(run("--arbiter", "R8", "--seed", "3"))
    assert len(rows) == 17 and summary.startswith("17 iterations with R8: ")


def test_embed_minimal_unknown_arbiter_fails_clearly():
    done = subprocess.run([sys.executable, str(EXAMPLE), "--arbiter", "idiotipic"], capture_output=True,
                          text=True, timeout=60, cwd=ROOT)
    assert done.returncode != 0
    assert "unknown arbiter 'idiotipic'; did you mean 'idiotypic'?" in done.stderr


def test_benchmark_prints_json():
    done = subprocess.run([sys.executable, str(BENCH), "--repeat", "3", "--number", "5"], capture_output=True,
                          text=True, timeout=60, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    out = json.loads(done.stdout)
    assert out["benchmark"] == "idiotypic select + reinforce" and (out["N"], out["L"]) == (16, 8)
    assert out["repeat"] == 3 and out["calls_per_sample"] == 40
    assert 0 < out["min_us"] <= out["median_us"] <= out["max_us"]
    assert out["target_us"] == 25.0 and out["meets_target"] == (out["median_us"] <= 25.0)
