"""Player/Stage world files (``.world``) as maze worlds.

Understood: comments, ``include "file"`` (relative to the including file), ``define
NAME PARENT ( ... )`` macros (properties inherit and override along the chain), model
instances ``TYPE ( ... )`` and top-level properties. From the models:

* a model with a ``bitmap`` (Stage 2.0.3's ``map``, 4.x's ``floorplan`` or any other):
  the image's pixels with a red channel <= 127 are obstacles (Stage's rule), the image
  is stretched over ``size`` (non-uniformly if need be) centred at ``pose`` and y-flipped,
  and turned into edges once (see :mod:`.bitmap`); ``boundary 1`` adds walls round the
  ``size`` box;
* the first model whose type derives from ``position`` (``pioneer2dx`` and friends via
  pioneer.inc): its ``pose`` is the robot's start; other robots are ignored;
* a model coloured cyan: a door marker; its crossing line is the shorter of the two free
  chords through its centre along its own axes (the doorway it stands in);
* any other model of type ``model`` with ``obstacle_return`` not 0: an obstacle, its
  ``size`` footprint at its ``pose``.

``pose`` is ``[x y z yaw]`` (4.x) or ``[x y yaw]`` (2.x), yaw in degrees; ``size`` is
``[x y z]`` or ``[x y]``; ``interval_sim`` (ms) sets the step. A missing include or a
model of unknown type without geometry is noted (``MazeWorld.notes``, and a warning);
a missing bitmap, an unknown model type with geometry, or a malformed file is an error
naming the file and line.
"""
from __future__ import annotations

import math
import os
import re
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError

from .bitmap import bitmap_geometry
from .geometry import DEG, bounds_of, polyline_segments, rectangle
from .raycast import RayCaster
from .world import MazeWorld, make_door

#: Stage's own model types (a define chain must end in one of them).
STAGE_TYPES = {"model", "position", "ranger", "laser", "sonar", "sensor", "fiducial", "blobfinder",
               "camera", "gripper", "actuator", "blinkenlight", "lightindicator", "bumper", "ptz",
               "power", "speech", "wifi", "blob"}
#: Top-level sections that are not models.
SECTIONS = {"window", "gui"}
#: Used when no included file defines them: both map.inc versions define them so.
FALLBACK_DEFINES = {"map": ("model", {"boundary": (1.0,)}), "floorplan": ("model", {"boundary": (1.0,)})}
#: Clearance for the start searched when a world has no robot.
START_CLEARANCE = 0.3

_TOKEN = re.compile(r"""
    (?P<comment>\#[^\n]*)
  | (?P<string>"[^"\n]*")
  | (?P<open>\() | (?P<close>\)) | (?P<lbr>\[) | (?P<rbr>\])
  | (?P<number>[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)(?![\w.])
  | (?P<word>[A-Za-z_][\w.\-]*(?:\[\d+\])?)
  | (?P<newline>\n)
  | (?P<space>[ \t\r\f]+)
  | (?P<bad>.)
""", re.VERBOSE)


@dataclass
class _Tok:
    kind: str
    text: str
    line: int


@dataclass
class _Prop:
    key: str
    value: tuple
    file: str
    line: int


@dataclass
class _Model:
    type: str
    props: list[_Prop]
    children: list["_Model"]
    file: str
    line: int


@dataclass
class _Define:
    name: str
    parent: str
    props: list[_Prop]
    file: str
    line: int


@dataclass
class _State:
    defines: dict[str, _Define] = field(default_factory=dict)
    models: list[_Model] = field(default_factory=list)
    top: dict[str, _Prop] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)
    seen: set[str] = field(default_factory=set)
    missing_include: bool = False


def _tokens(text: str, shown: str) -> list[_Tok]:
    out, line = [], 1
    for m in _TOKEN.finditer(text):
        kind = m.lastgroup
        if kind == "newline":
            line += 1
        elif kind in ("space", "comment"):
            pass
        elif kind == "bad":
            what = "an unterminated string" if m.group() == '"' else f"unexpected character {m.group()!r}"
            raise ArbiterInputError(f"{shown}:{line}: malformed world file: {what}")
        else:
            out.append(_Tok(kind, m.group(), line))
    return out


class _Parser:
    def __init__(self, toks: list[_Tok], shown: str):
        self.toks, self.i, self.shown = toks, 0, shown

    def error(self, tok: _Tok | None, msg: str) -> ArbiterInputError:
        line = tok.line if tok else (self.toks[-1].line if self.toks else 1)
        return ArbiterInputError(f"{self.shown}:{line}: malformed world file: {msg}")

    def peek(self, k: int = 0) -> _Tok | None:
        j = self.i + k
        return self.toks[j] if j < len(self.toks) else None

    def take(self, kind: str, what: str) -> _Tok:
        tok = self.peek()
        if tok is None or tok.kind != kind:
            found = "the end of the file" if tok is None else repr(tok.text)
            raise self.error(tok, f"expected {what}, found {found}")
        self.i += 1
        return tok

    def value(self) -> tuple:
        tok = self.peek()
        if tok is None:
            raise self.error(tok, "expected a value, found the end of the file")
        if tok.kind == "lbr":
            self.i += 1
            vals = []
            while True:
                t = self.peek()
                if t is None:
                    raise self.error(tok, "unclosed '['")
                if t.kind == "rbr":
                    self.i += 1
                    return tuple(vals)
                if t.kind not in ("number", "string", "word"):
                    raise self.error(t, f"unexpected {t.text!r} in a [ ] value")
                vals.append(self.atom(t))
                self.i += 1
        if tok.kind in ("number", "string", "word"):
            self.i += 1
            return (self.atom(tok),)
        raise self.error(tok, f"expected a value, found {tok.text!r}")

    @staticmethod
    def atom(tok: _Tok) -> Any:
        if tok.kind == "number":
            return float(tok.text)
        if tok.kind == "string":
            return tok.text[1:-1]
        return tok.text

    def body(self, file: str, opener: _Tok) -> tuple[list[_Prop], list[_Model]]:
        props, children = [], []
        while True:
            tok = self.peek()
            if tok is None:
                raise self.error(opener, "unclosed '(' (opened here)")
            if tok.kind == "close":
                self.i += 1
                return props, children
            word = self.take("word", "a property or model name")
            nxt = self.peek()
            if nxt is not None and nxt.kind == "open":
                self.i += 1
                p, c = self.body(file, nxt)
                children.append(_Model(word.text, p, c, file, word.line))
            else:
                props.append(_Prop(word.text, self.value(), file, word.line))


def _parse_file(path: Path, shown: str, state: _State, depth: int = 0) -> None:
    key = str(path.resolve())
    if key in state.seen:
        return
    state.seen.add(key)
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise ArbiterInputError(f"{shown}: cannot read the world file: {exc}") from None
    p = _Parser(_tokens(text, shown), shown)
    while p.peek() is not None:
        tok = p.take("word", "a statement (include, define, a model or a property)")
        if tok.text == "include":
            name = p.take("string", "a quoted file name after include")
            target = path.parent / name.text[1:-1]
            if not target.is_file():
                state.notes.append(f"{shown}:{tok.line}: include {name.text} not found; skipped")
                state.missing_include = True
            elif depth > 20:
                raise ArbiterInputError(f"{shown}:{tok.line}: includes nested too deeply")
            else:
                _parse_file(target, target.name, state, depth + 1)
        elif tok.text == "define":
            name = p.take("word", "a name after define")
            parent = p.take("word", f"the parent type of {name.text!r}")
            opener = p.take("open", f"'(' after 'define {name.text} {parent.text}'")
            props, _children = p.body(shown, opener)
            state.defines[name.text] = _Define(name.text, parent.text, props, shown, tok.line)
        else:
            nxt = p.peek()
            if nxt is not None and nxt.kind == "open":
                p.i += 1
                props, children = p.body(shown, nxt)
                if tok.text not in SECTIONS:
                    state.models.append(_Model(tok.text, props, children, shown, tok.line))
            else:
                state.top[tok.text] = _Prop(tok.text, p.value(), shown, tok.line)


def _resolve(model: _Model, state: _State) -> tuple[str | None, dict[str, _Prop]]:
    """The model's root Stage type (None if unknown) and its merged properties."""
    chain, t = [], model.type
    while t not in STAGE_TYPES:
        d = state.defines.get(t)
        if d is None:
            fb = FALLBACK_DEFINES.get(t)
            if fb is None:
                root = None
                break
            chain.append(_Define(t, fb[0], [_Prop(k, v, model.file, model.line) for k, v in fb[1].items()],
                                 model.file, model.line))
            t = fb[0]
            continue
        if len(chain) > 50 or any(c.name == d.name for c in chain):
            raise ArbiterInputError(f"{d.file}:{d.line}: define {d.name!r} derives from itself")
        chain.append(d)
        t = d.parent
    else:
        root = t
    props: dict[str, _Prop] = {}
    for d in reversed(chain):
        for p in d.props:
            props[p.key] = p
    for p in model.props:
        props[p.key] = p
    return root, props


def _numbers(p: _Prop, n_min: int, n_max: int, what: str) -> list[float]:
    vals = list(p.value)
    if not (n_min <= len(vals) <= n_max) or not all(isinstance(v, float) for v in vals):
        raise ArbiterInputError(f"{p.file}:{p.line}: {p.key}: expected {what}, got {' '.join(map(str, vals))}")
    return vals


def _pose(props: dict[str, _Prop]) -> tuple[float, float, float]:
    p = props.get("pose")
    if p is None:
        return (0.0, 0.0, 0.0)
    v = _numbers(p, 2, 4, "[x y z yaw] or [x y yaw]")
    yaw = v[3] if len(v) == 4 else (v[2] if len(v) == 3 else 0.0)
    return (v[0], v[1], yaw * DEG)


def _size(props: dict[str, _Prop]) -> tuple[float, float, float | None] | None:
    p = props.get("size")
    if p is None:
        return None
    v = _numbers(p, 2, 3, "[x y z] or [x y]")
    if v[0] <= 0 or v[1] <= 0 or (len(v) == 3 and v[2] < 0):   # z: a marker's height
        raise ArbiterInputError(f"{p.file}:{p.line}: size: expected x > 0, y > 0 and z >= 0, "
                                f"got {' '.join(f'{n:g}' for n in v)}")
    return (v[0], v[1], v[2] if len(v) == 3 else None)


def _flag(props: dict[str, _Prop], key: str, default: float) -> float:
    p = props.get(key)
    if p is None:
        return default
    v = p.value[0] if p.value else default
    return float(v) if isinstance(v, float) else default


def _is_cyan(props: dict[str, _Prop]) -> bool:
    p = props.get("color")
    if p is not None and p.value and isinstance(p.value[0], str):
        name = p.value[0].strip().lower().replace(" ", "")
        if name.startswith("cyan") or name == "aqua" or name in ("#00ffff", "#0ff"):
            return True
    p = props.get("color_rgba")
    if p is not None and len(p.value) >= 3 and all(isinstance(v, float) for v in p.value[:3]):
        r, g, b = p.value[:3]
        return r <= 0.25 and g >= 0.5 and b >= 0.5 and abs(g - b) <= 0.2
    return False


def load_stage_world(path: str | os.PathLike) -> MazeWorld:
    """Read a Player/Stage world file (see the module docstring)."""
    world_file = Path(path)
    shown = world_file.name
    if not world_file.is_file():
        raise ArbiterInputError(f"{world_file}: world file not found")
    state = _State()
    _parse_file(world_file, shown, state)
    dirs = {world_file.name: world_file.parent}
    for key in state.seen:
        dirs.setdefault(Path(key).name, Path(key).parent)

    walls, wall_labels = [], []
    obstacles, obstacle_labels = [], []
    bitmaps, markers = [], []
    start = start_line = None
    unknown: dict[str, _Model] = {}
    robots = 0
    for m in state.models:
        root, props = _resolve(m, state)
        where = f"{m.file}:{m.line}"
        if root is None:
            matters = "bitmap" in props or "size" in props or _is_cyan(props)
            if matters:
                hint = " (its definition may be in a missing include)" if state.missing_include else ""
                raise ArbiterInputError(f"{where}: unknown model type {m.type!r}{hint}: not a Stage model "
                                        "and not defined by any included file")
            unknown.setdefault(m.type, m)
            continue
        name = props["name"].value[0] if "name" in props and props["name"].value else m.type
        pose = _pose(props)
        size = _size(props)
        if "bitmap" in props:
            bitmaps.append(_bitmap(props["bitmap"], size, pose, name, m, dirs.get(props["bitmap"].file, world_file.parent)))
            if _flag(props, "boundary", 0.0):
                box = rectangle(pose[:2], size[:2], pose[2])
                walls.append(polyline_segments(np.vstack([box, box[:1]])))
                wall_labels += [f"boundary of {name!r} ({where})"] * 4
        elif root == "position":
            robots += 1
            if start is None:
                start, start_line = pose, (m.line if m.file == shown else None)
        elif _is_cyan(props):
            markers.append((pose, size, where))
        elif root == "model" and _flag(props, "obstacle_return", 1.0) != 0.0:
            if size is None:
                state.notes.append(f"{where}: model {name!r} has no size; ignored")
                continue
            obstacles.append(rectangle(pose[:2], size[:2], pose[2]))
            obstacle_labels.append(f"{m.type} {name!r} ({where})")
    _note_ignored(state, unknown, robots, shown)

    wall_arr = np.concatenate(walls) if walls else np.zeros((0, 2, 2))
    draft = MazeWorld(name=world_file.stem, bounds=(0.0, 0.0, 1.0, 1.0), walls=wall_arr,
                      start=(0.0, 0.0, 0.0), obstacles=tuple(obstacles), bitmaps=tuple(bitmaps),
                      source=shown, wall_labels=tuple(wall_labels), obstacle_labels=tuple(obstacle_labels))
    edges, _ = draft.solid_edges()
    caster = RayCaster(edges)
    doors = [_marker_door(caster, *mk, i) for i, mk in enumerate(markers)]

    bounds = bounds_of([wall_arr.reshape(-1, 2), *obstacles,
                        *(rectangle(bm.pose[:2], bm.size, bm.pose[2]) for bm in bitmaps)])
    lines = {}
    if start is None:
        start = _free_start(draft, bounds)
        state.notes.append(f"{shown}: no position model (robot); starting at the free point nearest "
                           f"the middle, ({start[0]:.2f}, {start[1]:.2f})")
    elif start_line is not None:
        lines["start"] = start_line
    dt = _interval(state)
    x0, y0, x1, y1 = bounds
    bounds = (min(x0, start[0]), min(y0, start[1]), max(x1, start[0]), max(y1, start[1]))
    for note in state.notes:
        warnings.warn(note, stacklevel=2)
    return MazeWorld(name=world_file.stem, bounds=bounds, walls=wall_arr, start=start,
                     obstacles=tuple(obstacles), doors=tuple(doors), bitmaps=tuple(bitmaps),
                     source=shown, description=f"Player/Stage world {shown}", dt=dt,
                     wall_labels=tuple(wall_labels), obstacle_labels=tuple(obstacle_labels),
                     lines=lines, notes=tuple(state.notes))


def _marker_door(caster: RayCaster, pose: tuple[float, float, float], size: tuple | None, where: str,
                 index: int):
    """A door for a cyan model: the shorter free chord through its centre along its axes."""
    x, y, yaw = pose
    sx, sy = (size[0], size[1]) if size else (0.3, 0.3)
    best = None
    for axis in (yaw, yaw + math.pi / 2):
        ahead, back = caster.cast(x, y, np.array([axis, axis + math.pi]), 10.0)
        if ahead >= 10.0 or back >= 10.0:
            continue
        length = ahead + back
        if best is None or length < best[0]:
            c, s = math.cos(axis), math.sin(axis)
            best = (length, np.array([[x - back * c, y - back * s], [x + ahead * c, y + ahead * s]]))
    if best is None:
        raise ArbiterInputError(f"{where}: the cyan model at ({x:g}, {y:g}) is not in a doorway "
                                "(no walls within 10 m on both sides along its axes)")
    height = size[2] if size and size[2] else max(sx, sy)
    return make_door(best[1], max(sx, sy), (x, y), height, label=f"marker {index} ({where})")


def _free_start(world: MazeWorld, bounds: tuple[float, float, float, float]) -> tuple[float, float, float]:
    x0, y0, x1, y1 = bounds
    cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
    step = 0.25
    nx, ny = int((x1 - x0) / step) + 1, int((y1 - y0) / step) + 1
    gx, gy = np.meshgrid(x0 + step * np.arange(nx), y0 + step * np.arange(ny))
    order = np.argsort(np.hypot(gx - cx, gy - cy), axis=None)
    for k in order:
        x, y = float(gx.flat[k]), float(gy.flat[k])
        if world.blocked_by(x, y, START_CLEARANCE) is None:
            return (x, y, 0.0)
    raise ArbiterInputError(f"{world.source}: no free place for the robot anywhere in the world")


def _bitmap(bp: Any, size: Any, pose: Any, name: str, m: Any, folder: Path) -> Any:
    """A model's ``bitmap`` read as geometry (dark pixels solid), sized and posed as the model."""
    from PIL import Image, UnidentifiedImageError

    where = f"{m.file}:{m.line}"
    if not bp.value or not isinstance(bp.value[0], str):
        raise ArbiterInputError(f"{bp.file}:{bp.line}: bitmap: expected a quoted file name")
    if size is None:
        raise ArbiterInputError(f"{where}: model {name!r} has a bitmap but no size")
    img_path = folder / bp.value[0]
    if not img_path.is_file():
        raise ArbiterInputError(f"{bp.file}:{bp.line}: bitmap {bp.value[0]!r} not found "
                                f"(looked for {img_path})")
    try:
        with Image.open(img_path) as img:
            red = np.asarray(img.convert("RGB"))[:, :, 0]
    except (UnidentifiedImageError, OSError) as exc:
        raise ArbiterInputError(f"{bp.file}:{bp.line}: bitmap {bp.value[0]!r} cannot be read: {exc}") from None
    return bitmap_geometry(red <= 127, size[:2], pose, f"{m.type} {name!r} ({where})")


def _interval(state: Any) -> float | None:
    """The world's ``interval_sim`` (ms) as the step dt in seconds, or None."""
    if "interval_sim" not in state.top:
        return None
    dt = _numbers(state.top["interval_sim"], 1, 1, "milliseconds")[0] / 1000.0
    if dt <= 0:
        p = state.top["interval_sim"]
        raise ArbiterInputError(f"{p.file}:{p.line}: interval_sim: expected a positive number")
    return dt


def _note_ignored(state: Any, unknown: dict, robots: int, shown: str) -> None:
    """Notes for model types without geometry and for robots after the first."""
    for kind, m in unknown.items():
        state.notes.append(f"{m.file}:{m.line}: unknown model type {kind!r} without geometry; ignored")
    if robots > 1:
        state.notes.append(f"{shown}: {robots} robots; the first one is simulated, the others are ignored")
