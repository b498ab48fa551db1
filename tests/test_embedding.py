"""docs/embedding.md's tested example: examples/embed_callback.py, an arbiter fed by a
non-simulated stream of readings through the registered Pioneer components."""
from __future__ import annotations

import importlib.util
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import arbiter_core as ac

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "embed_callback.py"


@pytest.fixture(scope="module")
def example():
    spec = importlib.util.spec_from_file_location("embed_callback", EXAMPLE)
    module = importlib.util.module_from_spec(spec)
    sys.modules["embed_callback"] = module          # dataclasses look their module up
    spec.loader.exec_module(module)
    yield module
    sys.modules.pop("embed_callback", None)


def test_script_runs_and_prints_one_line_per_decision():
    out = subprocess.run([sys.executable, str(EXAMPLE)], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    lines = out.stdout.strip().splitlines()
    assert lines[0].split()[:2] == ["t", "(s)"]
    assert len(lines) == 1 + 24 + 1
    assert lines[-1].startswith("24 decisions")
    for line in lines[1:-1]:
        fields = line.split()
        assert 0 <= int(fields[4]) < 16              # the chosen antibody
        assert fields[5] in ac.get_registry().get("robot", "pioneer3dx").antibodies


def test_decisions_follow_the_recorded_situations(example):
    decisions = example.main(quiet=True)
    assert len(decisions) == 24
    for k, d in enumerate(decisions):
        assert d.stamp == pytest.approx(k * example.PERIOD)
        assert d.dominant in d.presenting
        assert 0 <= d.alpha < 16 and 0 <= d.chosen < 16
        assert all(math.isfinite(c) for c in d.command)
        assert (d.tau is None) == (k == 0)
        assert (7 in d.presenting) == (4 <= k <= 9)         # the door marker is in view
        assert (5 in d.presenting) == (k >= 16)             # the odometer stopped
        assert (6 in d.presenting) == (k >= 16)             # ... with a wall 0.25 m behind
        assert (1 in d.presenting) == (k >= 15)             # the end wall within 0.55 m, ahead
    assert {d.dominant for d in decisions[16:]} == {6}
    # the bumper was pressed while stuck: those actions are failures, doubled
    assert all(d.tau == pytest.approx(-0.2) for d in decisions[17:])


def test_same_seed_same_choices_and_the_arbiter_is_idiotypic(example):
    a = [(d.alpha, d.chosen, d.tau) for d in example.main(quiet=True)]
    b = [(d.alpha, d.chosen, d.tau) for d in example.main(quiet=True)]
    assert a == b
    assert any(alpha != chosen for alpha, chosen, _ in a)   # the network overrides alpha sometimes


def test_the_node_reinforces_its_paratope(example):
    P = np.full((16, 8), 0.6)
    node = example.ArbiterNode(paratope=P)
    stream = example.recording(6)
    first = node.on_sensors(stream[0])
    before = node.net.paratope[first.chosen, first.dominant]
    second = node.on_sensors(stream[1])
    assert second.tau is not None
    assert node.net.paratope[first.chosen, first.dominant] == pytest.approx(
        min(1.0, max(0.0, before + second.tau)))
    assert P[first.chosen, first.dominant] == 0.6         # the caller's matrix is not touched


def test_scan_adapter_reads_the_nearest_recorded_bearing(example):
    src = example.ScanSource(np.radians([-90.0, 0.0, 90.0]), np.array([1.0, 2.0, 3.0]))
    got = src.range_scan(np.radians([-80.0, 10.0, 60.0, 179.0]), 2.5)
    assert got.tolist() == [1.0, 2.0, 2.5, 2.5]              # capped at max_range
