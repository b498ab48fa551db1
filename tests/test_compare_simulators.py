"""examples/compare_simulators.py: two results directories' Tables 5/6 side by side."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from arbiter_core.experiments.execution import ExecutorSettings
from arbiter_core.experiments import load_experiment, run_experiment

ROOT = Path(__file__).resolve().parents[1]
CONFIG = """\
name: two
seed: {seed}
robot: pioneer3dx
time_limit: 10
systems:
  I_D: {{arbiter: idiotypic, params: {{b: 80, k1: 0.65, k2: 0.05}}}}
  R1: {{arbiter: R1}}
  R9: {{arbiter: R9}}
stages:
  - {{name: m1, world: M1, systems: [I_D, R1, R9], runs: {{D1: 2, D2: 1}}}}
report: {{trajectories: 0, plots: false}}
"""


def test_compare_prints_both_tables_and_rankings(tmp_path):
    dirs = []
    for seed in (1, 2):
        cfg = tmp_path / f"c{seed}.yaml"
        cfg.write_text(CONFIG.format(seed=seed))
        out = tmp_path / f"out{seed}"
        run_experiment(load_experiment(cfg), out, executor=ExecutorSettings(workers=1), progress=False, log=lambda m: None)
        dirs.append(str(out))
    proc = subprocess.run([sys.executable, str(ROOT / "examples" / "compare_simulators.py"), *dirs,
                           "--names", "one,two"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    rows = [ln for ln in lines if ln.startswith("| m1 |")]
    assert len(rows) == 3 + 2                       # Table 5: 3 systems; Table 6: 2 against I_D
    assert "| T one | T two |" in lines[0]
    assert any(ln.startswith("Stage m1, by mean F (best first): one: ") and "Spearman rho" in ln for ln in lines)
    t5 = rows[0].split("|")
    assert float(t5[3]) == 10.0 and float(t5[4]) == 10.0   # no run finishes in 10 s: T = the limit
