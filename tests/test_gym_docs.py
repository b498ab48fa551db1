"""docs/gym.md's table of spaces states the bounds the environment really has."""
from __future__ import annotations

import ast
import math
import re
from pathlib import Path

import numpy as np
import pytest

import gymnasium as gym

DOC = Path(__file__).resolve().parents[1] / "docs" / "gym.md"
ROW = re.compile(r"^\| `(\w+)` \| `Box\((.*)\)` \|", re.M)


def documented_boxes() -> dict[str, tuple[np.ndarray, np.ndarray, tuple[int, ...]]]:
    boxes = {}
    for key, args in ROW.findall(DOC.read_text(encoding="utf-8")):
        text = re.sub(r"\bpi\b", repr(math.pi), args.replace("float32", "None"))
        low, high, shape, _dtype = ast.literal_eval(f"({text})")
        boxes[key] = (np.broadcast_to(low, shape), np.broadcast_to(high, shape), shape)
    return boxes


def test_documented_box_bounds_match_the_spaces():
    boxes = documented_boxes()
    assert set(boxes) == {"laser", "sonar", "camera"}
    env = gym.make("arbiter_gym:arbiter/Maze-v0", world="M1")
    for key, (low, high, shape) in boxes.items():
        space = env.observation_space[key]
        assert space.shape == shape, key
        np.testing.assert_allclose(space.low, low, atol=5e-5, err_msg=key)
        np.testing.assert_allclose(space.high, high, atol=5e-5, err_msg=key)
    assert boxes["camera"][1][1] == pytest.approx(np.radians(30), abs=5e-5)
    env.close()
