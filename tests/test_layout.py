"""The layout's rules, read from the source with ``ast`` (docs/architecture.md).

* Imports point down only: ``arbiter_core.cli`` -> ``views`` -> ``results`` ->
  ``experiments`` -> the core (the top-level modules of ``arbiter_core``). Plugins and
  simulators import only the core, never each other.
* No import cycle between modules, function-level imports included.
* No private name (``_x``) imported from another module.
* No function over 80 lines and no module over 500 lines.
* The core is robot- and middleware-agnostic: no registered robot's name anywhere in its
  text, and no ROS module (no module of its own for ROS, no import of a ROS library, no
  ROS message type).
"""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from arbiter_core import get_registry

ROOT = Path(__file__).resolve().parents[1]
#: Source folders and the top-level package name each one's packages get.
SOURCES = {"arbiter_core": ROOT / "arbiter_core", "plugins": ROOT / "plugins", "sims": ROOT / "sims"}
#: Layers of arbiter_core, lowest first: a module may import its own layer and those below.
LAYERS = ("core", "experiments", "results", "views", "cli")
MAX_FUNCTION_LINES = 80
MAX_MODULE_LINES = 500


def _modules() -> dict[str, Path]:
    """Dotted module name -> file, for every module of arbiter_core, plugins/* and sims/*."""
    out: dict[str, Path] = {}
    for path in sorted((ROOT / "arbiter_core").rglob("*.py")):
        out[_dotted(path.relative_to(ROOT))] = path
    for folder in (ROOT / "plugins", ROOT / "sims"):
        for path in sorted(folder.rglob("*.py")):
            out[_dotted(path.relative_to(folder))] = path
    return out


def _dotted(rel: Path) -> str:
    parts = list(rel.with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = _modules()


def _imports(name: str, path: Path) -> list[tuple[int, str, list[str]]]:
    """(line, imported module, names) of every import of ``path``, relative ones resolved."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found += [(node.lineno, a.name, []) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[:len(anchor) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            found.append((node.lineno, base, [a.name for a in node.names]))
    return found


def _targets(module: str, names: list[str]) -> list[str]:
    """The project modules an import reaches: ``from pkg import sub`` reaches ``pkg.sub``."""
    hits = [f"{module}.{n}" for n in names if f"{module}.{n}" in MODULES]
    if len(hits) < len(names) or not names:
        parts = module.split(".")
        while parts and ".".join(parts) not in MODULES:
            parts.pop()
        if parts:
            hits.append(".".join(parts))
    return hits


def _layer(module: str) -> str | None:
    parts = module.split(".")
    if parts[0] != "arbiter_core":
        return None
    return parts[1] if len(parts) > 1 and parts[1] in LAYERS[1:] else "core"


def _graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {m: set() for m in MODULES}
    for name, path in MODULES.items():
        for _, module, names in _imports(name, path):
            graph[name].update(t for t in _targets(module, names) if t != name)
    return graph


def test_imports_point_down_only():
    bad = []
    for name, path in MODULES.items():
        mine = _layer(name)
        top = name.split(".")[0]
        for line, module, names in _imports(name, path):
            for target in _targets(module, names):
                theirs = _layer(target)
                where = f"{path.relative_to(ROOT)}:{line}: {name} imports {target}"
                if mine is None:   # a plugin or a simulator
                    if theirs is None and target.split(".")[0] != top:
                        bad.append(f"{where} (a plugin imports another plugin)")
                    elif theirs not in (None, "core"):
                        bad.append(f"{where} (a plugin imports the {theirs} layer)")
                elif theirs is None:
                    bad.append(f"{where} (the core imports a plugin or a simulator)")
                elif LAYERS.index(theirs) > LAYERS.index(mine):
                    bad.append(f"{where} (an arrow up: {mine} -> {theirs})")
    assert not bad, "\n".join(bad)


def test_there_is_no_import_cycle():
    graph = _graph()
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    cycles: list[list[str]] = []

    def visit(v: str) -> None:   # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    assert not cycles, "import cycles: " + "; ".join(" <-> ".join(c) for c in cycles)


def test_no_private_name_is_imported_from_another_module():
    bad = []
    for name, path in MODULES.items():
        for line, module, names in _imports(name, path):
            for n in names:
                if n.startswith("_") and not (n.startswith("__") and n.endswith("__")):
                    bad.append(f"{path.relative_to(ROOT)}:{line}: from {module} import {n}")
    assert not bad, "\n".join(bad)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_modules_and_functions_are_small(name):
    path = MODULES[name]
    text = path.read_text(encoding="utf-8")
    lines = text.count("\n")
    assert lines <= MAX_MODULE_LINES, f"{path.relative_to(ROOT)}: {lines} lines (at most {MAX_MODULE_LINES})"
    long = [f"{node.name} ({node.end_lineno - node.lineno + 1} lines, line {node.lineno})"
            for node in ast.walk(ast.parse(text))
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
            and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES]
    assert not long, f"{path.relative_to(ROOT)}: functions over {MAX_FUNCTION_LINES} lines: {', '.join(long)}"


def test_the_checks_see_every_layer_and_plugin():
    """The walk above is not vacuous: it finds each layer and the built-in plugins."""
    layers = {_layer(m) for m in MODULES} - {None}
    assert layers == set(LAYERS)
    tops = {m.split(".")[0] for m in MODULES}
    assert {"arbiter_idiotypic", "arbiter_probabilistic", "arbiter_pioneer", "arbiter_maze"} <= tops
    assert any(_targets(m, n) for name, path in MODULES.items() for _, m, n in _imports(name, path))


#: Python libraries of ROS (and of its bag formats) that only a plugin may use.
ROS_LIBRARIES = ("rclpy", "rosbags", "rosbag2_py", "mcap", "mcap_ros2", "rosidl_runtime_py", "tf2_ros",
                 "builtin_interfaces")
ROS_MESSAGE_TYPE = re.compile(r"^\w+_msgs(/msg)?/\w+$|^\w+_msgs$")


def _core_modules() -> dict[str, Path]:
    return {name: path for name, path in MODULES.items() if name.split(".")[0] == "arbiter_core"}


def _strings(path: Path) -> list[tuple[int, str]]:
    return [(node.lineno, node.value) for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
            if isinstance(node, ast.Constant) and isinstance(node.value, str)]


def _is_ros(module: str) -> bool:
    return module.split(".")[0] in ROS_LIBRARIES or bool(ROS_MESSAGE_TYPE.match(module.split(".")[0]))


def test_the_core_names_no_robot():
    robots = get_registry().names("robot")
    assert robots, "no robot registered: the check would be vacuous"
    bad = []
    for name, path in _core_modules().items():
        for lineno, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            bad += [f"{path.relative_to(ROOT)}:{lineno}: names the robot {robot!r}"
                    for robot in robots if robot.lower() in line.lower()]
    assert not bad, "\n".join(bad)


def test_the_core_has_no_ros_module():
    bad = [f"{path.relative_to(ROOT)}: a ROS module in the core" for name, path in _core_modules().items()
           if any("ros" in part.lower() for part in name.split(".")[1:])]
    for name, path in _core_modules().items():
        for line, module, _ in _imports(name, path):
            if _is_ros(module):
                bad.append(f"{path.relative_to(ROOT)}:{line}: imports {module}")
        for line, text in _strings(path):
            if _is_ros(text) or ROS_MESSAGE_TYPE.match(text):
                bad.append(f"{path.relative_to(ROOT)}:{line}: names the ROS module or message {text!r}")
    assert not bad, "\n".join(bad)


def test_the_robot_and_ros_checks_are_not_vacuous():
    """The same checks find the robot names in the robot plugins and ROS in the ROS plugin."""
    robots = get_registry().names("robot")
    plugin_text = "\n".join(p.read_text(encoding="utf-8") for n, p in MODULES.items() if n not in _core_modules())
    assert all(robot.lower() in plugin_text.lower() for robot in robots)
    ros = [(n, m) for n, p in MODULES.items() for _, m, _ in _imports(n, p) if _is_ros(m)]
    ros += [(n, t) for n, p in MODULES.items() for _, t in _strings(p) if _is_ros(t) or ROS_MESSAGE_TYPE.match(t)]
    assert ros and all(n.startswith("arbiter_ros2") for n, _ in ros), ros
