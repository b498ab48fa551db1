"""Meta-tests: every hook of arbiter_core.hookspecs is exercised by a test here and documented,
with its signature, in docs/plugins.md.

The observer hooks are exercised through arbiter_core.episode.run_episode with a tiny
in-test world (a 1-D corridor with one door, a complete Simulation) and a tiny robot
(two sensors, a three-antigen detector, three antibodies, a reinforcer), registered
through registry_from_plugins: no simulator or Pioneer plugin needed.
"""
from __future__ import annotations

import inspect
import math
import re
import types
from pathlib import Path

import numpy as np
import pytest

import arbiter_core as ac
import arbiter_idiotypic.plugin as idiotypic_plugin
from arbiter_core import hookimpl, hookspecs
from arbiter_core.episode import EpisodeInfo, EpisodeResult, IterationRecord, run_episode
from arbiter_core.protocols import Door, Odometer, RangeScanner, Simulation, WorldMap
from arbiter_core.registry import Registry, registry_from_plugins
from arbiter_core.testing import (FakeWorld, ScriptedReinforcer, check_antibody, check_detector,
                                  check_reinforcer, check_sensor)

DOCS = Path(__file__).resolve().parents[1] / "docs" / "plugins.md"


# -- a tiny world: a corridor along x with one door ---------------------------------------------

class Corridor:
    """A corridor from x = 0 to ``length``; crossing x = ``door`` completes the episode."""

    name = "corridor"

    def __init__(self, *, length: float = 4.0, door: float = 3.0, dt: float = 0.1,
                 time_limit: float = 20.0, robot_radius: float = 0.2):
        self.length, self.door, self.dt = length, door, dt
        self.time_limit, self.robot_radius = time_limit, robot_radius
        self.reset()

    def reset(self, seed=None):
        self._x, self._theta, self._time, self._odo = 0.5, 0.0, 0.0, 0.0
        self._doors, self._collided = 0, False

    def step(self, v, omega):
        self._time += self.dt
        self._theta = math.remainder(self._theta + omega * self.dt, 2 * math.pi)
        nx = self._x + v * math.cos(self._theta) * self.dt
        if nx - self.robot_radius < 0 or nx + self.robot_radius > self.length:
            self._collided = True
            return True
        if self._x < self.door <= nx:
            self._doors = 1
        self._odo += abs(nx - self._x)
        self._x, self._collided = nx, False
        return False

    def range_scan(self, bearings, max_range, *, offset=(0.0, 0.0)):
        ox = self._x + offset[0] * math.cos(self._theta)
        c = np.cos(self._theta + np.asarray(bearings, dtype=float))
        with np.errstate(divide="ignore"):
            d = np.where(c > 1e-9, (self.length - ox) / c, np.where(c < -1e-9, ox / -c, max_range))
        return np.minimum(d, max_range)

    def visible_markers(self, fov, max_range, *, offset=(0.0, 0.0)):
        return []

    odometer = property(lambda self: self._odo)
    collided = property(lambda self: self._collided)
    time = property(lambda self: self._time)
    pose = property(lambda self: (self._x, 0.0, self._theta))
    doors_crossed = property(lambda self: self._doors)
    n_doors = 1
    completed = property(lambda self: self._doors >= 1)
    done = property(lambda self: self.completed or self._time >= self.time_limit - 1e-9)

    def world_map(self):
        walls = np.array([[[0, -0.5], [self.length, -0.5]], [[0, 0.5], [self.length, 0.5]],
                          [[0, -0.5], [0, 0.5]], [[self.length, -0.5], [self.length, 0.5]]], dtype=float)
        door = Door(np.array([[self.door, -0.5], [self.door, 0.5]]),
                    np.array([[self.door, 0.4], [self.door + 0.1, 0.4], [self.door + 0.1, 0.5], [self.door, 0.5]]))
        return WorldMap("corridor", (0.0, -0.5, self.length, 0.5), walls, doors=[door], start=(0.5, 0.0, 0.0),
                        robot_radius=self.robot_radius)


# -- a tiny robot -------------------------------------------------------------------------------

class Odo(ac.Sensor):
    """Distance travelled."""
    name = "odo"
    requires = (Odometer,)

    def read(self, world):
        return float(world.odometer)


class Front(ac.Sensor):
    """Range straight ahead, with optional Gaussian noise."""
    name = "front"
    requires = (RangeScanner,)

    def __init__(self, noise: float = 0.0):
        self.noise = noise
        self.rng = np.random.default_rng(0)

    def reset(self, rng):
        self.rng = rng

    def read(self, world):
        value = float(world.range_scan(np.array([0.0]), 5.0)[0])
        return value + (self.rng.normal(0.0, self.noise) if self.noise else 0.0)


class CorridorDetector(ac.AntigenDetector):
    """free / blocked ahead / stalled."""
    name = "corridor"
    antigens = ("free", "blocked", "stalled")
    priorities = (0, 1, 2)
    stall_antigens = frozenset({2})

    def reset(self):
        self.last = None

    def detect(self, readings):
        pres = {1 if readings["front"] < 0.5 else 0}
        if self.last is not None and readings["odo"] - self.last < 1e-6:
            pres.add(2)
        self.last = readings["odo"]
        return ac.Presentation.by_priority(pres, self.priorities)


class Forward(ac.Antibody):
    """Ahead at 0.5 m/s."""
    name = "forward"

    def command(self, readings):
        return (0.5, 0.0)


class Backward(ac.Antibody):
    """Back at 0.5 m/s."""
    name = "backward"

    def command(self, readings):
        return (-0.5, 0.0)


class Cautious(ac.Antibody):
    """Ahead, slowing down near the wall (re-reads the front range every step)."""
    name = "cautious"
    needs = ("front",)

    def command(self, readings):
        return (max(0.0, min(0.5, readings["front"] - 0.4)), 0.0)


class Progress(ac.Reinforcer):
    """+0.1 for moving, -0.1 for not, -0.2 for a collision."""
    name = "progress"

    def score(self, before, after, presentation, outcome):
        if outcome.collided:
            return -0.2
        return 0.1 if outcome.distance > 0.01 else -0.1


ROBOT = ac.RobotSpec("corridor-bot", sensors=("odo", "front"), detector="corridor",
                     antibodies=("forward", "backward", "cautious"), reinforcer="progress", radius=0.2)
P0 = np.array([[0.9, 0.1, 0.1], [0.1, 0.5, 0.6], [0.5, 0.5, 0.5]])


def register_corridor(register):
    register.add_world("corridor", Corridor, "a 1-D corridor with one door")
    for cls in (Odo, Front):
        register.add_sensor(cls)
    register.add_detector(CorridorDetector)
    for cls in (Forward, Backward, Cautious):
        register.add_antibody(cls)
    register.add_reinforcer(Progress)
    register.add_robot(ROBOT)


corridor_plugin = types.ModuleType("corridor_plugin")
corridor_plugin.arbiter_register = hookimpl(register_corridor)


class Observer:
    """An observer plugin: records every event it is shown."""

    def __init__(self):
        self.events = []

    @hookimpl
    def arbiter_episode_start(self, episode):
        self.events.append(("start", episode))

    @hookimpl
    def arbiter_iteration(self, episode, record):
        self.events.append(("iteration", episode, record))

    @hookimpl
    def arbiter_episode_end(self, episode, result):
        self.events.append(("end", episode, result))


def corridor_registry(*extra):
    return registry_from_plugins([corridor_plugin, idiotypic_plugin, *extra])


# -- the hooks, one test (at least) each --------------------------------------------------------

def test_register_hook_adds_components():
    reg = corridor_registry()
    assert reg.names("world") == ["corridor"]
    assert reg.names("sensor") == ["front", "odo"]
    assert reg.names("antibody") == ["backward", "cautious", "forward"]
    assert reg.get("robot", "corridor-bot") is ROBOT
    assert {e.plugin for k in ("world", "sensor", "robot") for e in reg.entries(k)} == {"corridor_plugin"}
    assert reg.entry("arbiter", "idiotypic").plugin == "arbiter_idiotypic.plugin"
    assert isinstance(reg.open_world("corridor", robot_radius=0.2), Simulation)


def test_episode_hooks_see_every_iteration():
    observer = Observer()
    reg = corridor_registry(observer)
    result = run_episode("corridor", "idiotypic", P0, seed=3, robot="corridor-bot", registry=reg, run_id="r-1")
    assert result.completed and result.doors_crossed == 1 and result.iterations > 0
    kinds = [e[0] for e in observer.events]
    assert kinds == ["start"] + ["iteration"] * result.iterations + ["end"]
    info = observer.events[0][1]
    assert isinstance(info, EpisodeInfo)
    assert (info.world, info.arbiter, info.robot, info.seed, info.run_id) == ("corridor", "idiotypic", "corridor-bot", 3, "r-1")
    assert info.antibodies == ROBOT.antibodies and info.antigens == CorridorDetector.antigens
    assert all(e[1] is info for e in observer.events)
    records = [e[2] for e in observer.events[1:-1]]
    assert all(isinstance(r, IterationRecord) for r in records)
    assert records == result.trace
    assert [r.index for r in records] == list(range(result.iterations))
    assert all(r.concentrations is not None and math.isclose(sum(r.concentrations), 3.0) for r in records)
    end = observer.events[-1][2]
    assert isinstance(end, EpisodeResult) and end is result


def test_iteration_hook_sees_iterations_without_a_recorded_trace():
    observer = Observer()
    result = run_episode("corridor", "idiotypic", P0, seed=0, robot="corridor-bot",
                         registry=corridor_registry(observer), record_trace=False)
    assert result.trace == []
    assert sum(e[0] == "iteration" for e in observer.events) == result.iterations


def test_notify_false_calls_no_hook():
    observer = Observer()
    run_episode("corridor", "idiotypic", P0, seed=0, robot="corridor-bot",
                registry=corridor_registry(observer), notify=False)
    assert observer.events == []


def test_episode_with_the_tiny_robot_is_deterministic_and_uses_the_network():
    reg = corridor_registry()
    a = run_episode("corridor", "idiotypic", P0, seed=5, robot="corridor-bot", registry=reg,
                    components={"front": {"noise": 0.02}})
    b = run_episode("corridor", "idiotypic", P0, seed=5, robot="corridor-bot", registry=reg,
                    components={"front": {"noise": 0.02}})
    assert a.trace == b.trace and np.array_equal(a.final_paratope, b.final_paratope)
    assert not np.array_equal(a.final_paratope, P0)  # reinforcement happened
    assert sum(a.antibody_usage) == a.iterations


def test_observer_hook_that_raises_is_reported_by_name():
    class Faulty:
        __name__ = "faulty_logger"

        @hookimpl
        def arbiter_iteration(self, episode, record):
            raise RuntimeError("disk full")

    with pytest.raises(ac.PluginError, match="faulty_logger"):
        run_episode("corridor", "idiotypic", P0, seed=0, robot="corridor-bot", registry=corridor_registry(Faulty()))


def test_experiment_hooks(tmp_path):
    from arbiter_core.executor import Executor
    from arbiter_core.experiments import parse_experiment, run_experiment

    class Inline(Executor):
        """Runs tasks one by one in this process."""
        name = "inline"
        in_process = True

        def map_unordered(self, fn, tasks, keys=None):
            for task in tasks:
                yield fn(task)

    class ExperimentObserver(Observer):
        @hookimpl
        def arbiter_experiment_start(self, experiment):
            self.events.append(("experiment_start", experiment))

        @hookimpl
        def arbiter_experiment_end(self, experiment, summary):
            self.events.append(("experiment_end", experiment, summary))

    observer = ExperimentObserver()
    executor_plugin = types.ModuleType("inline_executor_plugin")
    executor_plugin.arbiter_register = hookimpl(lambda register: register.add_executor(Inline))
    reg = corridor_registry(executor_plugin, observer)
    (tmp_path / "C1.csv").write_text("\n".join(",".join(str(v) for v in row) for row in P0))
    exp = parse_experiment(
        "name: tiny\nseed: 1\nrobot: corridor-bot\ntime_limit: 20\nparatopes: {C1: C1.csv}\n"
        "systems: {I_D: {arbiter: idiotypic}}\n"
        "stages: [{name: s1, world: corridor, systems: [I_D], runs: {C1: 2}}]\n"
        "executor: {kind: inline}\nreport: {plots: false, traces: false}\n",
        filename="tiny.yaml", base_dir=tmp_path, registry=reg)
    summary = run_experiment(exp, tmp_path / "out", registry=reg, progress=False,
                             log=lambda msg: None)
    kinds = [e[0] for e in observer.events]
    assert kinds[0] == "experiment_start" and kinds[-1] == "experiment_end"
    assert kinds.count("start") == kinds.count("end") == 2
    assert observer.events[0][1] is exp and observer.events[-1][1] is exp
    assert observer.events[-1][2] == summary


def _command(name, body):
    cmd = types.ModuleType(f"{name}_command")
    cmd.NAME, cmd.HELP = name, f"the {name} command of a test plugin"
    cmd.add_arguments = lambda parser: parser.add_argument("value", help="a value")

    def run(args, host):
        """Echo the value (a test command)."""
        return body(args, host)
    cmd.run = run
    return cmd


def _commands_plugin(*added):
    plugin = types.ModuleType("commands_plugin")

    def arbiter_add_commands(commands):
        for command in added:
            commands.add(command)
    plugin.arbiter_add_commands = hookimpl(arbiter_add_commands)
    return plugin


def test_add_commands_hook_reaches_the_command_line(capsys):
    from arbiter_core.cli import app, main

    def echo(args, host):
        print(f"echo {args.value} {host.paratope('D1').shape}")
        return 0

    def refuse(args, host):
        raise ac.ArbiterInputError(f"--value: expected a number, got {args.value!r}")

    reg = corridor_registry(_commands_plugin(_command("echo", echo), _command("refuse", refuse)))
    ac.set_registry(reg)
    try:
        assert main(["echo", "hello"]) == 0
        assert capsys.readouterr().out.strip() == "echo hello (16, 8)"
        assert main(["refuse", "x"]) == 2
        assert capsys.readouterr().err.strip() == "arbiter refuse: error: --value: expected a number, got 'x'"
        assert "the echo command of a test plugin" in app.usage()
        for clash, why in ((_command("run", echo), "duplicate command 'run': from the built-in commands"),
                           (types.ModuleType("nameless"), "expected a NAME")):
            ac.set_registry(corridor_registry(_commands_plugin(clash)))
            assert main(["plugins"]) == 1
            err = capsys.readouterr().err.strip().splitlines()
            assert len(err) == 1 and why in err[0] and "commands_plugin" in err[0], err
    finally:
        ac.set_registry(None)
    # the built-in ROS 2 plugin adds its commands the same way, through its entry point
    names = [c.NAME for c in app.all_commands()]
    assert names[:len(app.COMMANDS)] == [c.NAME for c in app.COMMANDS] and {"export", "drive"} <= set(names)
    assert not {"export", "drive"} & {c.NAME for c in app.COMMANDS}


#: hook name -> the test above that exercises it
HOOK_TESTS = {
    "arbiter_register": "test_register_hook_adds_components",
    "arbiter_add_commands": "test_add_commands_hook_reaches_the_command_line",
    "arbiter_episode_start": "test_episode_hooks_see_every_iteration",
    "arbiter_iteration": "test_episode_hooks_see_every_iteration",
    "arbiter_episode_end": "test_episode_hooks_see_every_iteration",
    "arbiter_experiment_start": "test_experiment_hooks",
    "arbiter_experiment_end": "test_experiment_hooks",
}


def hookspec_functions():
    marker = f"{hookspecs.PROJECT}_spec"
    return {name: fn for name, fn in vars(hookspecs).items() if callable(fn) and hasattr(fn, marker)}


def test_every_hook_has_a_test():
    hooks = hookspec_functions()
    assert hooks, "no hookspecs found"
    assert set(HOOK_TESTS) == set(hooks), (
        f"hooks without a test: {sorted(set(hooks) - set(HOOK_TESTS))}; "
        f"tests for hooks that no longer exist: {sorted(set(HOOK_TESTS) - set(hooks))}")
    for test_name in HOOK_TESTS.values():
        assert callable(globals().get(test_name)), f"{test_name} is missing"
    # and the plugin manager knows exactly these hooks
    pm = ac.registry.make_plugin_manager()
    assert {name for name in vars(pm.hook) if name.startswith("arbiter_")} == set(hooks)


def signature_text(name, fn):
    return f"{name}({', '.join(inspect.signature(fn).parameters)})"


@pytest.mark.parametrize("name", sorted(hookspec_functions()))
def test_every_hook_is_documented_with_its_signature(name):
    assert DOCS.is_file(), f"{DOCS} is missing"
    text = DOCS.read_text(encoding="utf-8")
    sig = signature_text(name, hookspec_functions()[name])
    assert sig in text, f"docs/plugins.md does not document `{sig}`"
    # ... as a heading of its own section
    assert re.search(rf"^#+ .*`{re.escape(sig)}`", text, re.M), f"no heading for `{sig}` in docs/plugins.md"


ADD_METHODS = sorted(n for n, f in vars(Registry).items() if n.startswith("add_") and callable(f))


@pytest.mark.parametrize("name", ADD_METHODS)
def test_every_registry_add_method_is_documented(name):
    params = [p for p in inspect.signature(getattr(Registry, name)).parameters if p != "self"]
    text = DOCS.read_text(encoding="utf-8")
    assert f"{name}({', '.join(params)}" in text, f"docs/plugins.md does not document `{name}({', '.join(params)})`"


def test_docs_name_the_entry_point_group_marker_and_kit():
    text = DOCS.read_text(encoding="utf-8")
    for needle in ("[project.entry-points.arbiter]", "from arbiter_core import hookimpl",
                   "ARBITER_DISABLE_PLUGIN_AUTOLOAD", "check_pending", "check_arbiter", "check_sensor",
                   "check_antibody", "check_detector", "check_reinforcer", "FakeWorld", "ScriptedReinforcer"):
        assert needle in text, f"docs/plugins.md does not mention {needle}"


def test_docs_example_plugin_runs(tmp_path):
    """The docs' complete example plugin (the first ```python block after 'Example plugin') works."""
    text = DOCS.read_text(encoding="utf-8")
    section = text.split("## Example plugin", 1)[1]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    mod = types.ModuleType("docs_example_plugin")
    exec(compile(code, str(DOCS), "exec"), mod.__dict__)
    reg = registry_from_plugins([mod, idiotypic_plugin])
    new = [n for n in reg.names("arbiter") if n != "idiotypic"]
    assert new, "the docs' example plugin registers no arbiter"
    from arbiter_core.testing import check_arbiter
    for name in new:
        check_arbiter(name, registry=reg, max_examples=20)


# -- the conformance kit on the tiny robot --------------------------------------------------------

def test_conformance_kit_on_the_tiny_robot():
    reg = corridor_registry()
    check_sensor("odo", registry=reg, max_examples=10)
    check_sensor("front", registry=reg, params={"noise": 0.05}, max_examples=10)
    check_sensor(Front, Corridor(), max_examples=5)
    for name in ROBOT.antibodies:
        check_antibody(name, "corridor-bot", registry=reg, max_examples=10)
    check_detector("corridor", ROBOT, registry=reg, max_examples=10)
    check_reinforcer("progress", "corridor-bot", registry=reg, max_examples=10)
    check_reinforcer(ScriptedReinforcer(taus=[0.1, -0.1]), ROBOT, registry=reg, max_examples=10)


def test_fake_world_is_a_simulation_that_run_episode_accepts():
    reg = corridor_registry()
    world = FakeWorld(time_limit=5.0, robot_radius=0.2)
    assert isinstance(world, Simulation)
    result = run_episode(world, "idiotypic", P0, seed=0, robot="corridor-bot", registry=reg)
    assert not result.completed and result.T == pytest.approx(5.0) and result.iterations == 10


# -- the episode loop's bad input, with the tiny robot ---------------------------------------------

@pytest.mark.parametrize("kwargs,argument", [
    (dict(paratope=np.full((3, 4), 0.5)), "paratope"),
    (dict(paratope=np.full((3, 3), 1.5)), "paratope"),
    (dict(paratope=P0, delta=0.25), "delta"),
    (dict(paratope=P0, delta=0.0), "delta"),
    (dict(paratope=P0, time_limit=-1.0), "time_limit"),
    (dict(paratope=P0, seed=-1), "seed"),
    (dict(paratope=P0, seed=1.5), "seed"),
])
def test_run_episode_bad_input_names_the_argument(kwargs, argument):
    kwargs = {"seed": 0, **kwargs}
    with pytest.raises(ac.ArbiterInputError) as info:
        run_episode("corridor", "idiotypic", robot="corridor-bot", registry=corridor_registry(), **kwargs)
    assert str(info.value).startswith(argument), str(info.value)


def test_run_episode_unknown_names():
    reg = corridor_registry()
    with pytest.raises(ac.UnknownComponentError, match="unknown robot 'corridor-robot'; did you mean 'corridor-bot'"):
        run_episode("corridor", "idiotypic", P0, 0, robot="corridor-robot", registry=reg)
    with pytest.raises(ac.ArbiterInputError, match="unknown world 'coridor'"):
        run_episode("coridor", "idiotypic", P0, 0, robot="corridor-bot", registry=reg)
    with pytest.raises(ac.UnknownComponentError, match="unknown arbiter 'idiotipic'"):
        run_episode("corridor", "idiotipic", P0, 0, robot="corridor-bot", registry=reg)
