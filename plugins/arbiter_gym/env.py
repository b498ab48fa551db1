"""``arbiter/Maze-v0``: the maze task as a Gymnasium environment.

The agent plays the arbiter: every step it picks the antibody (behaviour) that runs
for one iteration (``delta`` = 0.5 s for the Pioneer). The world and the robot are
composed through the arbiter registry only, by name, exactly as an experiment
composes them; this module imports neither the simulator nor the robot plugin.

Spaces (for the ``pioneer3dx`` robot: N = 16 antibodies, L = 8 antigens)
    action: ``Discrete(N)``, the index of the antibody to run (Table 2 order).
    observation: ``Dict`` with one float32 ``Box`` per sensor whose reading has an
    array form (see :mod:`arbiter_gym.observations`), keyed by the sensor's name, and
    ``"antigens"``, a ``MultiBinary(L)`` of the antigens presenting (Table 1). For the
    Pioneer: ``"laser"`` (181 ranges, 0..8 m, right to left), ``"sonar"`` (the 8 rear
    ranges, 0.1..5 m, in the ring's order), ``"camera"`` (``[seen, bearing (rad,
    positive to the left), apparent size (px)]`` of the tracked marker, zeros when
    none is in view) and ``"antigens"``. The odometer total is not observed (the
    stall antigen carries what matters of it).

Reward (every weight is a constructor parameter)
    ``+door_reward`` (1.0) per door crossed during the step,
    ``+completion_reward`` (10.0) when the step crosses the last door,
    ``-stall_penalty`` (0.1) when the step ends in a new stall (the observation it
    returns presents a stall antigen and the previous one did not; summed over an
    episode this counts the stall episodes sigma, bar one present at reset),
    ``-collision_penalty`` (0.0) when the robot hit something during the step,
    ``-time_penalty`` (0.01) on every step.

Episode end
    ``terminated`` when the last door is crossed (the task is complete);
    ``truncated`` when the world's time limit is reached first (``time_limit``
    overrides the world's). Stepping after either needs a ``reset``.

Seeding
    ``reset(seed=s)`` seeds the environment's generator, from which every reset draws
    the episode seed; the episode seed fixes all the noise (sensors, actuation), so the
    same seed and actions give the same observations and rewards.

``info`` carries ``time`` (simulated s), ``doors_crossed``, ``n_doors``, ``stalls``
(sigma so far, as the experiments count it), ``collided``, ``dominant`` (the
dominant antigen of the observation), ``tau`` (the robot reinforcer's score of the
step, as the paper's RL would give it) and ``episode_seed``; with a ``paratope`` the
paper's RL also updates P every step and ``info["alpha"]`` is the antibody of best
match (Eq. 6) for the observation, what the greedy RL-only controller would run.
"""
from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from arbiter_core import ArbiterInputError, get_registry, strength_of_match
from arbiter_core.episode import Episode
from arbiter_core.protocols import Simulation
from arbiter_core.validation import check_number

from .observations import ReadingAdapter, adapters
from .render import Renderer

ANTIGENS_KEY = "antigens"


class MazeEnv(gym.Env):
    """A robot in a maze; each step runs the chosen antibody for one iteration.

    Parameters: ``world`` (a registered world name such as "M1", or a world file
    path; or a ready :class:`~arbiter_core.protocols.Simulation`, used as it is, so
    one per environment), ``robot`` (a registered robot, default "pioneer3dx"), ``time_limit`` (s,
    default the world's), ``render_mode`` (None or "rgb_array"), ``sensors`` (names
    of the sensors to observe; default every one with an array form), ``components``
    (constructor parameters per component name, e.g. ``{"laser": {"noise": 0.0}}``),
    ``world_options`` (passed to the world's factory), ``paratope`` (an N x L initial
    P: keeps the paper's RL running beside the agent; see the module docstring), the
    reward weights ``door_reward``, ``completion_reward``, ``stall_penalty``,
    ``collision_penalty`` and ``time_penalty``, and ``notify`` (call the arbiter
    observer hooks, default False).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(self, world: Any = "M1", robot: str = "pioneer3dx", *, time_limit: float | None = None,
                 render_mode: str | None = None, sensors: Sequence[str] | None = None,
                 components: Mapping[str, Mapping[str, Any]] | None = None,
                 world_options: Mapping[str, Any] | None = None, paratope: Any | None = None,
                 door_reward: float = 1.0, completion_reward: float = 10.0, stall_penalty: float = 0.1,
                 collision_penalty: float = 0.0, time_penalty: float = 0.01, notify: bool = False):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ArbiterInputError(
                f"render_mode: expected None or one of {self.metadata['render_modes']}, got {render_mode!r}")
        self.render_mode = render_mode
        self.weights = {k: check_number(k, v) for k, v in dict(
            door_reward=door_reward, completion_reward=completion_reward, stall_penalty=stall_penalty,
            collision_penalty=collision_penalty, time_penalty=time_penalty).items()}
        reg = get_registry()
        self.spec_robot = reg.get("robot", robot)
        self.robot = robot
        if isinstance(world, (str, os.PathLike)):
            opts = dict(world_options or {})
            opts.setdefault("robot_radius", self.spec_robot.radius)
            if time_limit is not None:
                opts["time_limit"] = time_limit
            self._sim = reg.open_world(world, **opts)   # opened once, reset by every episode
            self.world = os.fspath(world)
        elif isinstance(world, Simulation):
            if world_options:
                raise ArbiterInputError("world_options: only for a world given by name or file")
            self._sim = world                          # used as it is: one environment per instance
            self.world = getattr(world, "name", type(world).__name__)
        else:
            raise ArbiterInputError(
                f"world: expected a registered world name, a world file path or a Simulation, got {world!r}")
        self._time_limit = time_limit
        self._components = {k: dict(v) for k, v in (components or {}).items()}
        try:   # a copy, so that later changes to the caller's matrix do not leak in
            self._paratope = None if paratope is None else np.array(paratope, dtype=float)
        except (TypeError, ValueError):
            raise ArbiterInputError(f"paratope: expected a numeric N x L matrix, got {paratope!r}") from None
        self._notify = bool(notify)

        probe = self._new_episode(0, notify=False)   # validates everything, gives the shapes
        self._adapters: dict[str, ReadingAdapter] = adapters(probe.sensors, probe.readings, sensors)
        self.antibodies = tuple(self.spec_robot.antibodies)
        self.antigens = tuple(probe.detector.antigens)
        self._stall_antigens = frozenset(probe.detector.stall_antigens)
        obs_spaces: dict[str, spaces.Space] = {
            name: spaces.Box(ad.low, ad.high, dtype=np.float32) for name, ad in self._adapters.items()}
        obs_spaces[ANTIGENS_KEY] = spaces.MultiBinary(len(self.antigens))
        self.observation_space = spaces.Dict(obs_spaces)
        self.action_space = spaces.Discrete(len(self.antibodies))
        self._episode: Episode | None = None
        self._over = False
        self._renderer: Renderer | None = None
        self._trail: list[tuple[float, float]] = []

    # -- episode plumbing -----------------------------------------------------------
    def _new_episode(self, seed: int, notify: bool | None = None) -> Episode:
        return Episode(self._sim, None, self._paratope, seed, robot=self.robot,
                       components=self._components, time_limit=self._time_limit,
                       record_trace=False, notify=self._notify if notify is None else notify)

    def _presentation(self):
        ep = self._episode
        if ep.sim.done:   # the episode loop stops detecting at the end; the final observation still shows it
            return ep.detector.detect(ep.readings)
        return ep.presentation

    def _observation(self, presentation) -> dict[str, np.ndarray]:
        readings = self._episode.readings
        obs = {name: ad(readings[name]) for name, ad in self._adapters.items()}
        antigens = np.zeros(len(self.antigens), dtype=np.int8)
        antigens[list(presentation.presenting)] = 1
        obs[ANTIGENS_KEY] = antigens
        return obs

    def _info(self, presentation, **extra: Any) -> dict[str, Any]:
        ep, sim = self._episode, self._episode.sim
        info = {"time": float(sim.time), "doors_crossed": int(sim.doors_crossed), "n_doors": int(sim.n_doors),
                "stalls": int(ep.stalls), "dominant": int(presentation.dominant),
                "episode_seed": int(ep.seed)}
        if ep.network is not None:
            info["alpha"] = int(np.argmax(strength_of_match(ep.network.paratope, presentation)))
        info.update(extra)
        return info

    # -- the Gymnasium API ----------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        if options:
            raise ArbiterInputError(f"options: unknown option {sorted(options)[0]!r} (this environment takes none)")
        episode_seed = int(self.np_random.integers(0, 2**31 - 1))
        self._episode = self._new_episode(episode_seed)
        self._over = False
        pres = self._episode.presentation
        self._stalled = not self._stall_antigens.isdisjoint(pres.presenting)
        x, y, _ = self._episode.sim.pose
        self._trail = [(x, y)]
        return self._observation(pres), self._info(pres, collided=False, tau=0.0)

    def step(self, action: Any):
        if self._episode is None or self._over:
            raise gym.error.ResetNeeded("call reset() before step(): the episode has not started or is over")
        try:
            a = int(action)
        except (TypeError, ValueError):
            raise ArbiterInputError(f"action: expected an antibody index, got {action!r}") from None
        if not self.action_space.contains(a):
            raise ArbiterInputError(f"action: expected an antibody index 0..{self.action_space.n - 1}, got {action!r}")
        ep, sim = self._episode, self._episode.sim
        doors0 = sim.doors_crossed
        record = ep.step(chosen=a)
        pres = self._presentation()
        stalled = not self._stall_antigens.isdisjoint(pres.presenting)
        new_stall = stalled and not self._stalled
        self._stalled = stalled
        terminated = bool(sim.completed)
        truncated = bool(sim.done and not terminated)
        self._over = terminated or truncated
        w = self.weights
        reward = (w["door_reward"] * (sim.doors_crossed - doors0)
                  + w["completion_reward"] * terminated
                  - w["stall_penalty"] * new_stall
                  - w["collision_penalty"] * record.collided
                  - w["time_penalty"])
        x, y, _ = sim.pose
        self._trail.append((x, y))
        info = self._info(pres, collided=bool(record.collided), tau=float(record.tau))
        return self._observation(pres), float(reward), terminated, truncated, info

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = Renderer(self._sim.world_map())
        sim = self._sim
        return self._renderer.frame(sim.pose, self._trail, int(sim.doors_crossed) if self._episode else 0)

    def close(self):
        self._episode = None
        self._renderer = None
