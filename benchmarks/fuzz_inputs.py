"""The input fuzzer's long mode: tests/test_fuzz_inputs.py with ``--fuzz N`` (default 12,000 inputs).

Mutated experiment YAML (validated; a reduced copy run), ``--set`` strings, YAML and Stage
worlds, paratope and idiotope CSVs, ROS 2 bags driven by ``arbiter drive``, each through the ``arbiter`` CLI (in-process, one in 200
also as a subprocess). Prints one JSON object: inputs tried per family, outcomes (exit codes),
tracebacks, half-written outputs, inputs that broke the contract (exit 0, or exit 2 with one
line on stderr) with their reproducers, the wall time and the machine's load. The test process
runs under an 8 GiB address-space limit, so an input that makes the CLI allocate without bound
fails instead of exhausting the machine.

    python benchmarks/fuzz_inputs.py [--inputs 12000] [--families bag,csv]

``--families`` runs some families only, each with the inputs it gets in a run of all of them
(so that a long run can be split into chunks whose figures add up).
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
#: The address space the fuzzing process may take (bytes).
MEMORY_LIMIT = 8 << 30


def limit_memory() -> None:
    resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--inputs", type=int, default=int(os.environ.get("ARBITER_FUZZ_INPUTS", 12_000)))
    p.add_argument("--families", default="", help="comma-separated families to run (default: all)")
    a = p.parse_args()
    test = str(ROOT / "tests" / "test_fuzz_inputs.py")
    targets = [f"{test}::test_every_input_gets_exit_0_or_one_line_exit_2[{f}]" for f in a.families.split(",") if f] or [test]
    with tempfile.TemporaryDirectory() as tmp:
        report = Path(tmp) / "fuzz.json"
        env = {**os.environ, "ARBITER_FUZZ_REPORT": str(report), "MPLBACKEND": "Agg"}
        load_before = os.getloadavg()
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *targets,
                               f"--fuzz={a.inputs}"],
                              cwd=ROOT, env=env, capture_output=True, text=True, preexec_fn=limit_memory)
        wall = time.perf_counter() - t0
        if not report.is_file():
            tail = (proc.stdout + proc.stderr).strip().splitlines()[-3:]
            raise SystemExit(f"the fuzzer wrote no report (exit {proc.returncode}): {' | '.join(tail)}")
        result = json.loads(report.read_text())
    failures = result.pop("failures")
    print(json.dumps({"benchmark": "fuzz_inputs", "requested": a.inputs, "families": a.families or "all", **result, "wall_s": round(wall, 1),
                      "load_before": [round(x, 2) for x in load_before],
                      "load_after": [round(x, 2) for x in os.getloadavg()],
                      "pytest_exit": proc.returncode, "first_failures": failures[:10]}))


if __name__ == "__main__":
    main()
