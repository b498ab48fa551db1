"""What a learner learned and where its time went, from the compact traces.

Five items per group (world, system), computed from the traced columns only (``time``,
``x``, ``y``, ``theta``, ``dominant``, ``chosen``, ``tau``, ``initial_paratope``,
``final_paratope``) and, for rooms and doors, the world's :class:`~arbiter_core.protocols.WorldMap`:

- ``reward_landscape``: per (dominant antigen, chosen antibody) the iterations n, the mean
  tau (Eq. 14's score) and the share with tau > 0;
- ``learned_policy``: per antigen, the final argmax-P antibody counted over the runs, how
  often the argmax changed during a run, the share of P entries at 0 and at ``p_max``;
- ``time_by_antigen``: the share of simulated time by dominant antigen;
- ``markers``: the share of iterations with the marker antigen (7) dominant, the distance
  per such iteration, first sight to crossing per door, the doors crossed;
- ``looping``: turns (total heading change / 2 pi), coverage of the 0.5 m cells of each
  room, time per room.

The compact trace has no presenting set and no per-iteration door count, so a marker is
"in view" when antigen 7 dominates (a lower bound: an object, close space or a stall
outranks it), a door is crossed at the first traced move across its line, and rooms are
the connected regions of a 0.5 m grid separated by walls and door lines
(docs/assumptions.md, "Learning diagnostics").
"""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterInputError
from arbiter_core.protocols import WorldMap

#: The marker antigen of the Pioneer's Table 1 and the grid of the room coverage (m).
MARKER = 7
CELL = 0.5


# -- per-run pieces (pure functions, tested on hand-built traces) --------------------------------

def durations(time: np.ndarray, end: float) -> np.ndarray:
    """Each iteration's length: the next iteration's start minus its own; the last ends at ``end``."""
    t = np.asarray(time, dtype=float)
    if not len(t):
        return t
    return np.diff(np.append(t, max(float(end), float(t[-1]))))


def landscape_counts(dominant: np.ndarray, chosen: np.ndarray, tau: np.ndarray,
                     shape: tuple[int, int]) -> np.ndarray:
    """An L x N x 3 array: per (antigen, antibody) the iterations, the tau sum and the successes."""
    out = np.zeros(shape + (3,))
    d, c, t = np.asarray(dominant, int), np.asarray(chosen, int), np.asarray(tau, float)
    np.add.at(out, (d, c, 0), 1.0)
    np.add.at(out, (d, c, 1), t)
    np.add.at(out, (d, c, 2), (t > 0).astype(float))
    return out


def argmax_changes(initial: np.ndarray, chosen: np.ndarray, dominant: np.ndarray, tau: np.ndarray,
                   p_max: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Replay Eq. 14 from the initial paratope; per antigen, the number of iterations after
    which the argmax-P antibody of its column changed, and the final argmax per antigen."""
    P = np.array(initial, dtype=float)
    best = np.argmax(P, axis=0)
    changes = np.zeros(P.shape[1], dtype=np.int64)
    for c, d, r in zip(np.asarray(chosen, int).tolist(), np.asarray(dominant, int).tolist(),
                       np.asarray(tau, float).tolist()):
        P[c, d] = min(p_max, max(0.0, P[c, d] + r))
        b = int(np.argmax(P[:, d]))
        if b != best[d]:
            changes[d] += 1
            best[d] = b
    return changes, best


def turns(theta: np.ndarray) -> float:
    """Total heading change over the run, in whole turns: sum |wrapped d theta| / 2 pi."""
    th = np.asarray(theta, dtype=float)
    if len(th) < 2:
        return 0.0
    d = (np.diff(th) + math.pi) % (2 * math.pi) - math.pi
    return float(np.abs(d).sum() / (2 * math.pi))


def _crosses(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether each move p[k] -> q[k] crosses the segment a-b (proper intersection)."""
    def orient(u, v, w):
        return np.sign((v[..., 0] - u[..., 0]) * (w[..., 1] - u[..., 1])
                       - (v[..., 1] - u[..., 1]) * (w[..., 0] - u[..., 0]))
    return ((orient(p, q, a) * orient(p, q, b) < 0) & (orient(a, b, p) * orient(a, b, q) < 0))


def door_crossings(x: np.ndarray, y: np.ndarray, doors: Sequence[np.ndarray], crossed: int) -> list[int | None]:
    """Per door (in order), the iteration at whose start the robot is first past its line; the
    doors are taken in sequence, each after the previous one, and at most ``crossed`` of them.
    A door crossed after the last traced pose (the run's final crossing) is the last iteration."""
    pts = np.stack([np.asarray(x, float), np.asarray(y, float)], axis=1)
    out: list[int | None] = []
    start = 0
    for k, line in enumerate(doors):
        if k >= crossed:
            out.append(None)
            continue
        a, b = np.asarray(line, float)
        hit = np.flatnonzero(_crosses(pts[start:-1], pts[start + 1:], a, b)) if len(pts) > start + 1 else []
        j = int(hit[0]) + start + 1 if len(hit) else len(pts) - 1
        out.append(j)
        start = j
    return out


def room_grid(world_map: WorldMap, cell: float = CELL) -> tuple[np.ndarray, int]:
    """The room of every ``cell``-sized grid square of the world (rows by y, columns by x):
    connected regions whose neighbours are not separated by a wall or a door line."""
    x0, y0, x1, y1 = world_map.bounds
    nx, ny = max(1, int(math.ceil((x1 - x0) / cell))), max(1, int(math.ceil((y1 - y0) / cell)))
    cx = x0 + (np.arange(nx) + 0.5) * cell
    cy = y0 + (np.arange(ny) + 0.5) * cell
    segs = [np.asarray(w, float) for w in world_map.walls] + [np.asarray(d.line, float) for d in world_map.doors]
    gx, gy = np.meshgrid(cx, cy)
    centres = np.stack([gx, gy], axis=-1)

    def open_between(p: np.ndarray, q: np.ndarray) -> np.ndarray:
        ok = np.ones(p.shape[:-1], dtype=bool)
        for s in segs:
            ok &= ~_crosses(p, q, s[0], s[1]) & ~_touches(p, q, s[0], s[1])
        return ok

    right = open_between(centres[:, :-1], centres[:, 1:])
    up = open_between(centres[:-1, :], centres[1:, :])
    label = -np.ones((ny, nx), dtype=np.int64)
    rooms = 0
    for j0 in range(ny):
        for i0 in range(nx):
            if label[j0, i0] >= 0:
                continue
            stack = [(j0, i0)]
            label[j0, i0] = rooms
            while stack:
                j, i = stack.pop()
                for jj, ii, ok in ((j, i + 1, i + 1 < nx and right[j, i]), (j, i - 1, i > 0 and right[j, i - 1]),
                                   (j + 1, i, j + 1 < ny and up[j, i]), (j - 1, i, j > 0 and up[j - 1, i])):
                    if ok and label[jj, ii] < 0:
                        label[jj, ii] = rooms
                        stack.append((jj, ii))
            rooms += 1
    return _order_rooms(label, rooms, world_map, cell), rooms


def _touches(p: np.ndarray, q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Whether a segment end lies on the move p -> q (a wall ending exactly on a grid line)."""
    out = np.zeros(p.shape[:-1], dtype=bool)
    for e in (a, b):
        cross = (q[..., 0] - p[..., 0]) * (e[1] - p[..., 1]) - (q[..., 1] - p[..., 1]) * (e[0] - p[..., 0])
        dot = (e[0] - p[..., 0]) * (q[..., 0] - p[..., 0]) + (e[1] - p[..., 1]) * (q[..., 1] - p[..., 1])
        length = (q[..., 0] - p[..., 0]) ** 2 + (q[..., 1] - p[..., 1]) ** 2
        out |= (np.abs(cross) < 1e-12) & (dot > 0) & (dot < length)
    return out


def _order_rooms(label: np.ndarray, rooms: int, world_map: WorldMap, cell: float) -> np.ndarray:
    """Renumber rooms so the start's room is 0 and the rest follow by first door reached
    (a door joins the rooms on its two sides); rooms no door reaches come last."""
    def room_at(px: float, py: float) -> int:
        return int(label[_index(py, world_map.bounds[1], cell, label.shape[0]),
                         _index(px, world_map.bounds[0], cell, label.shape[1])])
    order = [room_at(*world_map.start[:2])]
    for door in world_map.doors:
        (ax, ay), (bx, by) = np.asarray(door.line, float)
        mx, my = (ax + bx) / 2, (ay + by) / 2
        nx_, ny_ = -(by - ay), (bx - ax)
        norm = math.hypot(nx_, ny_) or 1.0
        for s in (1, -1):
            r = room_at(mx + s * cell * nx_ / norm, my + s * cell * ny_ / norm)
            if r not in order:
                order.append(r)
    order += [r for r in range(rooms) if r not in order]
    remap = np.empty(rooms, dtype=np.int64)
    remap[order] = np.arange(rooms)
    return remap[label]


def _index(v: np.ndarray | float, lo: float, cell: float, n: int) -> np.ndarray | int:
    return np.clip(np.floor((np.asarray(v, float) - lo) / cell).astype(np.int64), 0, n - 1)


def grid_cells(x: np.ndarray, y: np.ndarray, world_map: WorldMap, shape: tuple[int, int],
               cell: float = CELL) -> tuple[np.ndarray, np.ndarray]:
    """(row, column) of the grid square of every pose."""
    return (_index(y, world_map.bounds[1], cell, shape[0]), _index(x, world_map.bounds[0], cell, shape[1]))


# -- one group ---------------------------------------------------------------------------------

class LearningGroup:
    """Accumulates the five items over the runs of one world and system."""

    def __init__(self, n: int, l: int, p_max: float = 1.0, world_map: WorldMap | None = None):
        self.n, self.l, self.p_max, self.world_map = n, l, p_max, world_map
        self.runs = self.iterations = 0
        self.counts = np.zeros((l, n, 3))
        self.time = np.zeros(l)
        self.final = np.zeros((l, n), dtype=np.int64)
        self.changes: list[np.ndarray] = []
        self.at_zero: list[float] = []
        self.at_max: list[float] = []
        self.marker_iterations = 0
        self.marker_distance = 0.0
        self.doors_crossed: list[int] = []
        self.sight_to_cross: dict[int, list[float]] = {}
        self.turns: list[float] = []
        self.rooms = room_grid(world_map) if world_map is not None else None
        self.room_time: list[np.ndarray] = []
        self.room_coverage: list[np.ndarray] = []

    def add(self, tr: Mapping[str, np.ndarray], T: float, doors_crossed: int) -> None:
        d, c, tau = tr["dominant"].astype(int), tr["chosen"].astype(int), tr["tau"].astype(float)
        dt = durations(tr["time"], T)
        x, y = tr["x"].astype(float), tr["y"].astype(float)
        self.runs += 1
        self.iterations += len(d)
        self.counts += landscape_counts(d, c, tau, (self.l, self.n))
        np.add.at(self.time, d, dt)
        if "initial_paratope" in tr:
            changes, final = argmax_changes(tr["initial_paratope"], c, d, tau, self.p_max)
            self.changes.append(changes)
        else:
            final = np.argmax(tr["final_paratope"], axis=0)
        self.final[np.arange(self.l), final] += 1
        P = np.asarray(tr["final_paratope"], float)
        self.at_zero.append(float(np.mean(P <= 0.0)))
        self.at_max.append(float(np.mean(P >= self.p_max - 1e-6)))
        step = np.hypot(np.diff(x), np.diff(y)) if len(x) > 1 else np.zeros(0)
        marker = d == MARKER
        self.marker_iterations += int(marker.sum())
        self.marker_distance += float(step[marker[:-1]].sum()) if len(step) else 0.0
        self.doors_crossed.append(int(doors_crossed))
        self.turns.append(turns(tr["theta"]))
        if self.world_map is not None and len(d):
            self._rooms_and_doors(tr, x, y, dt, marker, doors_crossed)

    def _rooms_and_doors(self, tr: Mapping[str, np.ndarray], x: np.ndarray, y: np.ndarray, dt: np.ndarray,
                         marker: np.ndarray, doors_crossed: int) -> None:
        label, rooms = self.rooms
        rows, cols = grid_cells(x, y, self.world_map, label.shape)
        room = label[rows, cols]
        self.room_time.append(np.bincount(room, weights=dt, minlength=rooms))
        visited = np.zeros(label.shape, dtype=bool)
        visited[rows, cols] = True
        size = np.bincount(label.ravel(), minlength=rooms)
        self.room_coverage.append(np.bincount(label[visited], minlength=rooms) / np.maximum(size, 1))
        t = np.asarray(tr["time"], float)
        crossings = door_crossings(x, y, [door.line for door in self.world_map.doors], doors_crossed)
        since = 0
        for k, j in enumerate(crossings):
            if j is None:
                break
            seen = np.flatnonzero(marker[since:j + 1])
            if len(seen):
                self.sight_to_cross.setdefault(k, []).append(float(t[j] - t[since + seen[0]]))
            since = j

    def result(self, antigens: Sequence[str] = (), antibodies: Sequence[str] = ()) -> dict[str, Any]:
        return {"reward_landscape": self._landscape(antigens, antibodies),
                "learned_policy": self._policy(antigens, antibodies),
                "time_by_antigen": self._time(antigens),
                "markers": self._markers(),
                "looping": self._looping()}

    def _landscape(self, antigens: Sequence[str], antibodies: Sequence[str]) -> dict[str, Any]:
        cells = []
        for j in range(self.l):
            for i in range(self.n):
                k, s, w = self.counts[j, i]
                if k:
                    cells.append({"antigen": j, "antibody": i, "n": int(k), "mean_tau": s / k, "success": w / k})
        return {"iterations": self.iterations, "cells": cells,
                "best_by_mean_tau": {str(j): _best(self.counts[j]) for j in range(self.l)}}

    def _policy(self, antigens: Sequence[str], antibodies: Sequence[str]) -> dict[str, Any]:
        changes = np.array(self.changes) if self.changes else None
        per = {}
        for j in range(self.l):
            counts = {str(i): int(v) for i, v in enumerate(self.final[j]) if v}
            top = int(np.argmax(self.final[j]))
            per[str(j)] = {"final_argmax": counts, "most_common": top,
                           "most_common_share": float(self.final[j, top] / self.runs) if self.runs else None,
                           "argmax_changes_mean": None if changes is None else float(changes[:, j].mean()),
                           "runs_argmax_never_changed": None if changes is None else int((changes[:, j] == 0).sum())}
        return {"runs": self.runs, "antigens": per,
                "share_at_zero": float(np.mean(self.at_zero)) if self.at_zero else None,
                "share_at_p_max": float(np.mean(self.at_max)) if self.at_max else None}

    def _time(self, antigens: Sequence[str]) -> dict[str, Any]:
        total = float(self.time.sum())
        share = self.time / total if total > 0 else np.zeros(self.l)
        return {"seconds": float(total), "share": {str(j): float(v) for j, v in enumerate(share)}}

    def _markers(self) -> dict[str, Any]:
        doors = {str(k): {"runs": len(v), "median_s": float(np.median(v))} for k, v in sorted(self.sight_to_cross.items())}
        crossed = np.array(self.doors_crossed)
        return {"iterations_share": self.marker_iterations / self.iterations if self.iterations else None,
                "distance_per_iteration": self.marker_distance / self.marker_iterations
                if self.marker_iterations else None,
                "first_sight_to_crossing": doors if self.world_map is not None else None,
                "doors_crossed_mean": float(crossed.mean()) if len(crossed) else None,
                "doors_crossed": {str(v): int((crossed == v).sum()) for v in sorted(set(crossed.tolist()))}}

    def _looping(self) -> dict[str, Any]:
        out: dict[str, Any] = {"turns_mean": float(np.mean(self.turns)) if self.turns else None,
                               "turns_per_run": [round(t, 2) for t in self.turns]}
        if self.room_time:
            rt, cov = np.array(self.room_time), np.array(self.room_coverage)
            out["rooms"] = [{"room": r + 1, "time_mean_s": float(rt[:, r].mean()),
                             "coverage_mean": float(cov[:, r].mean())} for r in range(rt.shape[1])]
        else:
            out["rooms"] = None
        return out


def _best(counts: np.ndarray) -> int | None:
    """The antibody of highest mean tau for one antigen (among those tried), or None."""
    n = counts[:, 0]
    if not n.any():
        return None
    mean = np.where(n > 0, counts[:, 1] / np.maximum(n, 1), -np.inf)
    return int(np.argmax(mean))


# -- words --------------------------------------------------------------------------------------

def _name(names: Sequence[str], i: int) -> str:
    return f"{names[i]} {i}" if i < len(names) else str(i)


def learning_markdown(g: Mapping[str, Any], antigens: Sequence[str], antibodies: Sequence[str]) -> list[str]:
    """Paragraphs saying what the system learned and where its time went."""
    pol, tba, mk, lp = g["learned_policy"], g["time_by_antigen"], g["markers"], g["looping"]
    learned = []
    for j, v in pol["antigens"].items():
        if v["most_common_share"] is not None:
            learned.append(f"{_name(antigens, int(j))} -> {_name(antibodies, v['most_common'])} "
                           f"({100 * v['most_common_share']:.0f}% of runs)")
    changes = [f"{_name(antigens, int(j))} {v['argmax_changes_mean']:.1f}" for j, v in pol["antigens"].items()
               if v["argmax_changes_mean"] is not None]
    lines = ["**What it learned** (argmax P at the end of a run). " + "; ".join(learned) + ". "
             + (f"Argmax changes per run: {', '.join(changes)}. " if changes else "")
             + (f"P entries at 0: {100 * pol['share_at_zero']:.0f}%, at p_max: {100 * pol['share_at_p_max']:.0f}%."
                if pol["share_at_zero"] is not None else ""), ""]
    land = g["reward_landscape"]
    best = [f"{_name(antigens, int(j))} -> {_name(antibodies, b)}" for j, b in land["best_by_mean_tau"].items()
            if b is not None]
    lines += [f"**Reward landscape.** Highest mean tau among the antibodies tried: {'; '.join(best)}.", ""]
    share = sorted(((float(v), int(j)) for j, v in tba["share"].items()), reverse=True)
    lines += ["**Where its time went.** " + ", ".join(f"{100 * v:.0f}% {_name(antigens, j)}" for v, j in share if v > 0)
              + "." + _rooms_words(lp) + (f" {lp['turns_mean']:.0f} turns per run." if lp["turns_mean"] is not None
                                          else ""), ""]
    if mk["iterations_share"] is not None:
        doors = mk["first_sight_to_crossing"] or {}
        lines += [f"**Markers.** The marker antigen dominates {100 * mk['iterations_share']:.1f}% of iterations"
                  + (f", {mk['distance_per_iteration']:.2f} m travelled per such iteration"
                     if mk["distance_per_iteration"] is not None else "")
                  + (". First sight to crossing, median: " + ", ".join(f"door {int(k) + 1} {v['median_s']:.0f} s "
                                                                      f"({v['runs']} runs)" for k, v in doors.items())
                     if doors else "")
                  + f". Doors crossed per run: {mk['doors_crossed_mean']:.1f}.", ""]
    return lines


def _rooms_words(lp: Mapping[str, Any]) -> str:
    rooms = lp.get("rooms")
    if not rooms:
        return ""
    return " Time per room: " + ", ".join(f"room {r['room']} {r['time_mean_s']:.0f} s ({100 * r['coverage_mean']:.0f}% "
                                          f"covered)" for r in rooms if r["time_mean_s"] > 0) + "."


def world_map_of(registry: Any, config: Mapping[str, Any], stage: str, world: str) -> WorldMap | None:
    """The geometry of ``world`` as stage ``stage`` of ``config`` opened it, or None if the world
    cannot be opened here or gives no ``world_map()`` (rooms and doors are then not reported)."""
    st = next((s for s in config.get("stages", []) if s.get("name") == stage), {})
    try:
        spec = registry.get("robot", config.get("robot") or "")
        sim = registry.open_world(world, **{"robot_radius": spec.radius, **dict(st.get("world_options") or {})})
    except ArbiterInputError:
        return None
    get = getattr(sim, "world_map", None)
    return get() if callable(get) else None
