"""Generate the shipped initial paratope matrices D1, D2 and D3.

The paper (Section 3) uses three random paratope matrices, each 16 antibodies x
8 antigens with initial values between 0.50 and 0.75. They were generated once
with this script and are shipped as ``arbiter_core/data/paratopes/D1.csv`` etc.;
rerunning it rewrites the same files byte for byte.

Each matrix is ``numpy.random.default_rng(seed).uniform(0.50, 0.75, (16, 8))``
rounded to 6 decimals, with the fixed seeds below.

Usage: python examples/make_paratopes.py [OUTDIR]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

#: The fixed seeds, one per matrix.
SEEDS = {"D1": 20100101, "D2": 20100102, "D3": 20100103}
SHAPE = (16, 8)
LOW, HIGH = 0.50, 0.75


def make(seed: int) -> np.ndarray:
    """One paratope matrix: uniform in [LOW, HIGH), rounded to 6 decimals."""
    values = np.random.default_rng(seed).uniform(LOW, HIGH, SHAPE)
    return np.clip(np.round(values, 6), LOW, HIGH)


def parse_args(argv: list[str]) -> argparse.Namespace:
    """``[OUTDIR]``; ``--help`` prints the usage and writes nothing."""
    default = Path(__file__).resolve().parents[1] / "arbiter_core" / "data" / "paratopes"
    parser = argparse.ArgumentParser(prog="make_paratopes.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("outdir", nargs="?", type=Path, default=default,
                        help="where to write D1.csv, D2.csv and D3.csv (default: the shipped arbiter_core/data/paratopes)")
    return parser.parse_args(argv[1:])


def main(argv: list[str]) -> None:
    out = parse_args(argv).outdir
    out.mkdir(parents=True, exist_ok=True)
    for name, seed in SEEDS.items():
        path = out / f"{name}.csv"
        lines = [f"# {name}: initial paratope, 16 antibodies (rows) x 8 antigens (columns), "
                 f"uniform in [{LOW:.2f}, {HIGH:.2f}], numpy default_rng({seed}); see examples/make_paratopes.py"]
        lines += [",".join(f"{v:.6f}" for v in row) for row in make(seed)]
        path.write_text("\n".join(lines) + "\n", encoding="utf-8")
        print(path)


if __name__ == "__main__":
    main(sys.argv)
