"""The Gymnasium environment ``arbiter/Maze-v0`` (plugins/arbiter_gym)."""
from __future__ import annotations

import ast
import importlib.util
import math
import warnings
from pathlib import Path

import numpy as np
import pytest

import gymnasium as gym

import arbiter_core as ac
from arbiter_core.protocols import Door, MarkerSighting, WorldMap
from arbiter_core.testing import FakeWorld

ENV_ID = "arbiter_gym:arbiter/Maze-v0"
ROOT = Path(__file__).resolve().parents[1]


class OneDoorRoom:
    """A 6 m x 4 m room halved by a wall at x = 4 with a 1 m door; crossing it completes.

    A deterministic Simulation small enough to script episodes against.
    """

    name = "one-door-room"
    dt = 0.05

    def __init__(self, start=(1.0, 2.0, 0.0), time_limit=30.0, robot_radius=0.25):
        self.start, self.time_limit, self.r = tuple(start), float(time_limit), robot_radius
        self.walls = np.array([((0, 0), (6, 0)), ((6, 0), (6, 4)), ((6, 4), (0, 4)), ((0, 4), (0, 0)),
                               ((4, 0), (4, 1.5)), ((4, 2.5), (4, 4))], dtype=float)
        self.door = Door(np.array([(4.0, 1.5), (4.0, 2.5)]),
                         np.array([(4.0, 1.9), (4.1, 1.9), (4.1, 2.1), (4.0, 2.1)]))
        self.reset()

    def reset(self, seed=None):
        self._pose, self._t, self._odo, self._doors, self._hit = list(self.start), 0.0, 0.0, 0, False

    time = property(lambda s: s._t)
    pose = property(lambda s: tuple(s._pose))
    odometer = property(lambda s: s._odo)
    collided = property(lambda s: s._hit)
    doors_crossed = property(lambda s: s._doors)
    n_doors = 1
    completed = property(lambda s: s._doors >= 1)
    done = property(lambda s: s.completed or s._t >= s.time_limit - 1e-9)

    def _origin(self, offset):
        x, y, th = self._pose
        return (x + offset[0] * math.cos(th) - offset[1] * math.sin(th),
                y + offset[0] * math.sin(th) + offset[1] * math.cos(th))

    def range_scan(self, bearings, max_range, *, offset=(0.0, 0.0)):
        o = np.array(self._origin(offset))
        a = self._pose[2] + np.asarray(bearings, dtype=float)
        d = np.stack([np.cos(a), np.sin(a)], -1)[..., None, :]
        p, e = self.walls[:, 0], self.walls[:, 1] - self.walls[:, 0]
        q = p - o
        den = d[..., 0] * e[:, 1] - d[..., 1] * e[:, 0]
        with np.errstate(divide="ignore", invalid="ignore"):
            t = (q[:, 0] * e[:, 1] - q[:, 1] * e[:, 0]) / den
            u = (q[:, 0] * d[..., 1] - q[:, 1] * d[..., 0]) / den
        hit = (np.abs(den) > 1e-12) & (t >= 0) & (u >= 0) & (u <= 1)
        return np.minimum(np.where(hit, t, np.inf).min(axis=-1), max_range)

    def range_rays(self, origins, bearings, max_range):
        return np.array([self.range_scan([b], max_range, offset=tuple(o))[0] for o, b in zip(origins, bearings)])

    def visible_markers(self, fov, max_range, *, offset=(0.0, 0.0)):
        ox, oy = self._origin(offset)
        cx, cy = self.door.marker.mean(axis=0)
        dist = math.hypot(cx - ox, cy - oy)
        b = (math.atan2(cy - oy, cx - ox) - self._pose[2] + math.pi) % (2 * math.pi) - math.pi
        if self._doors or dist > max_range or abs(b) > fov / 2:
            return []
        return [MarkerSighting(0, b, dist, 2 * math.atan(0.1 / dist), 2 * math.atan(0.1 / dist))]

    def _clear(self, x, y):
        p, e = self.walls[:, 0], self.walls[:, 1] - self.walls[:, 0]
        t = np.clip(((np.array([x, y]) - p) * e).sum(1) / (e * e).sum(1), 0.0, 1.0)
        return bool((np.hypot(*(p + t[:, None] * e - (x, y)).T) >= self.r).all())

    def step(self, v, omega):
        x, y, th = self._pose
        nx, ny = x + v * math.cos(th) * self.dt, y + v * math.sin(th) * self.dt
        self._t = round(self._t + self.dt, 9)
        th = (th + omega * self.dt + math.pi) % (2 * math.pi) - math.pi
        self._hit = not self._clear(nx, ny)
        if self._hit:
            self._pose = [x, y, th]
            return True
        if x < 4.0 <= nx and 1.5 <= ny <= 2.5:
            self._doors += 1
        self._odo += math.hypot(nx - x, ny - y)
        self._pose = [nx, ny, th]
        return False

    def world_map(self):
        return WorldMap(self.name, (0.0, 0.0, 6.0, 4.0), self.walls, [], [self.door], self.start, self.r)


def _check_env_strict(env):
    from gymnasium.utils.env_checker import check_env
    with warnings.catch_warnings():
        warnings.simplefilter("error")               # any checker warning fails the test
        check_env(env.unwrapped)


# -- registration and the decoupling rule -------------------------------------------

def test_importing_the_package_registers_the_environment():
    import arbiter_gym
    assert arbiter_gym.ENV_ID in gym.registry
    assert gym.registry[arbiter_gym.ENV_ID].entry_point == "arbiter_gym.env:MazeEnv"


def test_the_environment_imports_neither_the_simulator_nor_the_robot_plugin():
    spec = importlib.util.find_spec("arbiter_gym")
    for path in Path(spec.origin).parent.glob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                     else [node.module or ""] if isinstance(node, ast.ImportFrom) else [])
            for name in names:
                assert not name.startswith(("arbiter_maze", "arbiter_pioneer")), f"{path.name} imports {name}"


# -- with a world that needs no simulator plugin ----------------------------------

def test_check_env_passes_without_warnings():
    env = gym.make(ENV_ID, world=FakeWorld(time_limit=5.0), render_mode="rgb_array")
    _check_env_strict(env)
    env.close()


def test_spaces_of_the_pioneer():
    env = gym.make(ENV_ID, world=FakeWorld(time_limit=5.0))
    assert env.action_space == gym.spaces.Discrete(16)
    space = env.observation_space
    assert set(space.spaces) == {"laser", "sonar", "camera", "antigens"}
    assert space["laser"].shape == (181,) and space["laser"].high.max() == pytest.approx(8.0)
    assert space["sonar"].shape == (8,)
    assert space["sonar"].low.min() == pytest.approx(0.1) and space["sonar"].high.max() == pytest.approx(5.0)
    assert space["camera"].shape == (3,)
    assert space["antigens"] == gym.spaces.MultiBinary(8)
    obs, info = env.reset(seed=0)
    assert obs in space
    assert obs["antigens"][info["dominant"]] == 1
    env.close()


def test_reaching_the_door_terminates_with_the_documented_reward():
    env = gym.make(ENV_ID, world=OneDoorRoom(), components={"laser": {"noise": 0.0}})
    obs, info = env.reset(seed=1)
    assert obs["camera"][0] == 1.0 and abs(obs["camera"][1]) < 0.01      # the marker dead ahead
    assert info["n_doors"] == 1 and info["doors_crossed"] == 0
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(3)             # fast centre: 1 m/s ahead
        total, steps = total + reward, steps + 1
        if terminated or truncated:
            break
    assert terminated and not truncated
    assert info["doors_crossed"] == 1 and info["time"] < 5.0
    assert total == pytest.approx(1.0 + 10.0 - 0.01 * steps)              # door + completion - time
    with pytest.raises(gym.error.ResetNeeded):
        env.step(3)
    env.close()


def test_a_new_stall_and_collisions_are_penalised():
    env = gym.make(ENV_ID, world=OneDoorRoom(start=(0.3, 2.0, 0.0)), collision_penalty=0.5)
    env.reset(seed=0)
    rewards, stalled = [], []
    for _ in range(3):                                # reverse 1 into the wall behind
        obs, reward, terminated, truncated, info = env.step(14)
        rewards.append(reward)
        stalled.append(bool(obs["antigens"][5]))
        assert info["collided"]
    assert stalled == [False, True, True]
    assert rewards == pytest.approx([-0.51, -0.61, -0.51])   # the stall is charged once, when it starts
    assert info["stalls"] == 1
    env.close()


def test_time_limit_truncates():
    env = gym.make(ENV_ID, world=OneDoorRoom(), time_limit=2.0)
    env.reset(seed=0)
    results = [env.step(0)[2:4] for _ in range(4)]   # reverse spin: never reaches the door
    assert results == [(False, False)] * 3 + [(False, True)]
    env.close()


def test_reset_with_a_seed_is_reproducible():
    def rollout(seed):
        env = gym.make(ENV_ID, world=FakeWorld(time_limit=10.0))
        obs, _ = env.reset(seed=seed)
        out = [obs["laser"].copy()]
        for a in (3, 11, 12, 13, 0, 5):
            obs, reward, *_ = env.step(a)
            out += [obs["laser"].copy(), obs["sonar"].copy(), np.array([reward])]
        env.close()
        return out

    a, b, c = rollout(7), rollout(7), rollout(8)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))
    assert not all(np.array_equal(x, y) for x, y in zip(a, c))   # another seed, other laser noise


def test_paratope_option_keeps_the_papers_rl_running():
    P = np.full((16, 8), 0.6)
    env = gym.make(ENV_ID, world=OneDoorRoom(), paratope=P)
    obs, info = env.reset(seed=0)
    assert 0 <= info["alpha"] < 16
    _, _, _, _, info = env.step(3)
    net = env.unwrapped._episode.network
    assert not np.array_equal(net.paratope, P) and info["tau"] != 0.0
    assert np.all(P == 0.6)                          # the caller's matrix is not modified
    env.close()


def test_render_rgb_array_draws_the_world():
    env = gym.make(ENV_ID, world=OneDoorRoom(), render_mode="rgb_array")
    env.reset(seed=0)
    env.step(3)
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert (frame == 0).all(axis=2).any()            # walls in black
    env.close()


def test_bad_input_is_reported():
    env = gym.make(ENV_ID, world=FakeWorld())
    env.reset(seed=0)
    with pytest.raises(ac.ArbiterInputError, match="action"):
        env.unwrapped.step(16)
    from arbiter_gym.env import MazeEnv
    with pytest.raises(ac.ArbiterInputError, match="render_mode"):
        MazeEnv(world=FakeWorld(), render_mode="human")
    with pytest.raises(ac.ArbiterInputError, match="unknown world"):
        gym.make(ENV_ID, world="no-such-world")
    with pytest.raises(ac.ArbiterInputError, match="sensors"):
        gym.make(ENV_ID, world=FakeWorld(), sensors=["odometry"])     # no array form
    with pytest.raises(ac.ArbiterInputError, match="options"):
        env.unwrapped.reset(options={"nope": 1})
    env.close()


# -- the real maze ---------------------------------------------------------------------

def test_check_env_in_m1():
    env = gym.make(ENV_ID, world="M1", time_limit=10.0, render_mode="rgb_array")
    _check_env_strict(env)
    env.close()


def test_make_vec_sync_in_m1():
    envs = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="sync", world="M1", time_limit=3.0)
    obs, infos = envs.reset(seed=[1, 2])
    assert obs["laser"].shape == (2, 181) and obs["antigens"].shape == (2, 8)
    assert not np.array_equal(obs["laser"][0], obs["laser"][1])    # two seeds, two noise draws
    envs.action_space.seed(0)
    truncated_seen = False
    for _ in range(8):                                  # 3 s = 6 iterations, then an autoreset
        obs, rewards, terminated, truncated, infos = envs.step(envs.action_space.sample())
        assert rewards.shape == (2,) and obs in envs.observation_space
        truncated_seen |= bool(truncated.any())
    assert truncated_seen
    envs.close()


def test_world_by_file_path():
    spec = importlib.util.find_spec("arbiter_maze")
    files = sorted(Path(spec.origin).parent.glob("worlds/*.yaml"))
    assert files, "the maze plugin ships its world files"
    env = gym.make(ENV_ID, world=str(files[0]), time_limit=2.0)
    obs, _ = env.reset(seed=0)
    assert obs in env.observation_space
    env.close()
