"""``arbiter replay``: an animation (GIF, or MP4 through ffmpeg) of one run from its trace.

Frame ``k`` shows the run at simulated time ``k * speed / fps`` (the last traced
iteration started by then), so a run of task time T gives ``floor(T * fps / speed) + 1``
frames of ``1 / fps`` s each; the last frame is the run's end state (its final pose and
doors at T) where the trace has it. Each frame: the maze with its doors (closed ones
drawn as walls), the path so far with stalls (black squares, at each stall's start)
and collisions (red crosses), the robot with its heading, the laser rays and the
camera's field as the opened world's own scanner reads them at the traced pose, the
markers its camera model sees ringed (:mod:`arbiter_core.views.scene`); a caption with the
time, dominant antigen, alpha (Eq. 6), the chosen antibody and tau, the RL score
(Eq. 14) of the last iteration scored by then (none before the first); under it a
strip over the whole run with a cursor, its rows labelled by antibody and its colour
scale beside it: the normalized concentrations (Eq. 13) for idiotypic systems, S1
(Eq. 6) where the trace has it, else the chosen antibody.

The static figure is drawn once; each frame restores it and redraws only the moving
artists (blitting on the Agg canvas).
"""
from __future__ import annotations

import math
import os
import shutil
import subprocess
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.errors import ArbiterError, ArbiterInputError
from arbiter_core.views.plotting import draw_world
from arbiter_core.views.scene import RunScene, markers_in_view, normalized_concentrations, sensor_origin, stall_starts

FORMATS = (".gif", ".mp4")
#: A GIF's frames are held in memory until written (about 0.35 MB each at 80 dpi).
MAX_GIF_FRAMES = 6000
#: Rays drawn of the laser (spread over its field of view) and of the camera's field.
LASER_RAYS = 37
CAMERA_RAYS = 13
#: Above this many antibodies the strip's rows are numbered, not named.
MAX_NAMED_ROWS = 24


class ReplayError(ArbiterError):
    """Writing an animation failed for a reason other than the input (ffmpeg exited non-zero)."""


def frame_iterations(times: np.ndarray, end_time: float, speed: float, fps: float) -> np.ndarray:
    """The traced iteration each frame shows: frame k is at time ``k * speed / fps``."""
    if not (speed > 0 and math.isfinite(speed)):
        raise ArbiterInputError(f"--speed: expected a positive number, got {speed!r}")
    if not (fps > 0 and math.isfinite(fps)):
        raise ArbiterInputError(f"--fps: expected a positive number, got {fps!r}")
    n_frames = int(math.floor(end_time * fps / speed + 1e-9)) + 1
    at = np.arange(n_frames) * (speed / fps)
    return np.clip(np.searchsorted(times, at + 1e-6, side="right") - 1, 0, max(len(times) - 1, 0))


def _strip(scene: RunScene) -> tuple[np.ndarray, str]:
    """The strip's image (antibodies x iterations) and what its colour means."""
    tr = scene.trace
    if "concentrations" in tr and tr["concentrations"].size:
        return normalized_concentrations(tr["concentrations"]).T, "concentration (normalized)"
    if "S1" in tr and tr["S1"].size:
        return tr["S1"].astype(float).reshape(scene.n, -1).T, "S1"
    n_ab = max(len(scene.antibodies), int(tr["chosen"].max()) + 1 if scene.n else 1)
    M = np.zeros((n_ab, scene.n))
    M[tr["chosen"].astype(int), np.arange(scene.n)] = 1.0
    return M, "chosen antibody"


def draw_strip(fig: Any, scene: RunScene, strip: np.ndarray, label: str, box: tuple[float, float, float, float]) -> Any:
    """The strip under the maze (axes at ``box``, figure fractions): ``strip`` (antibodies x
    iterations) over the run's time, its rows labelled by antibody (numbered above
    :data:`MAX_NAMED_ROWS`), its colour scale (``label``) beside it, stall starts and
    collisions marked. Returns its axes."""
    left, bottom, width, height = box
    rows = strip.shape[0]
    sx = fig.add_axes(box)
    cx = fig.add_axes((left + width + 0.02, bottom, 0.015, height))
    times = scene.trace["time"].astype(float)
    t_end = max(scene.end_time, float(times[-1]) if scene.n else 0.0, 1e-9)
    image = sx.imshow(strip, aspect="auto", origin="lower", cmap="viridis", interpolation="nearest",
                      extent=(0.0, t_end, -0.5, rows - 0.5))
    bar = fig.colorbar(image, cax=cx)
    bar.ax.tick_params(labelsize=5)
    bar.set_label(label, fontsize=5, labelpad=2)
    start, collided = stall_starts(scene.trace["stalled"]), scene.trace["collided"]
    if start.any():
        sx.plot(times[start], np.full(int(start.sum()), rows - 0.5), "s", color="k", ms=3, clip_on=False)
    if collided.any():
        sx.plot(times[collided], np.full(int(collided.sum()), -0.5), "x", color="r", ms=3, clip_on=False)
    sx.tick_params(labelsize=6)
    sx.set_xlim(0.0, t_end)
    if rows <= MAX_NAMED_ROWS:
        sx.set_yticks(range(rows), [scene.antibody_name(j) for j in range(rows)], fontsize=4.5)
    else:
        sx.set_yticks([0, rows - 1], ["0", str(rows - 1)], fontsize=5)
    sx.set_ylabel("antibody", fontsize=6, labelpad=1)
    sx.set_xlabel("time (s)   (black: stall starts, red: collisions)", fontsize=6, labelpad=1)
    return sx


class Renderer:
    """Draws the frames of one :class:`RunScene` on one reused figure."""

    def __init__(self, scene: RunScene, *, dpi: int = 80, width: float = 8.0):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.collections import LineCollection, PolyCollection
        from matplotlib.figure import Figure
        from matplotlib.lines import Line2D
        from matplotlib.patches import Circle, Polygon

        self.scene = scene
        wm = scene.world_map
        x0, y0, x1, y1 = wm.bounds
        aspect = max(0.2, min(2.0, (y1 - y0) / max(x1 - x0, 1e-9)))
        strip, strip_label = _strip(scene)
        rows = strip.shape[0]
        named = rows <= MAX_NAMED_ROWS
        maze_h = width * aspect
        strip_in = max(0.85, 0.1 * rows) if named else 0.85
        height = maze_h + strip_in + 1.35
        # even pixel sizes: yuv420p video needs them
        wpx, hpx = 2 * round(width * dpi / 2), 2 * round(height * dpi / 2)
        fig = Figure(figsize=(wpx / dpi, hpx / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(fig)
        self.fig = fig
        top, bottom, strip_h, gap = 0.45 / height, 0.4 / height, strip_in / height, 0.5 / height
        left = 1.0 / width if named else 0.07
        ax = fig.add_axes((left, bottom + strip_h + gap, 0.9 - left + 0.07, 1 - top - bottom - strip_h - gap))
        draw_world(ax, wm, show_start=False, margin=0.2)
        ax.tick_params(labelsize=6)
        ax.xaxis.label.set_size(7)
        ax.yaxis.label.set_size(7)
        sx = draw_strip(fig, scene, strip, strip_label, (left, bottom, 0.86 - left, strip_h))
        start, collided = stall_starts(scene.trace["stalled"]), scene.trace["collided"]

        r = wm.robot_radius
        anim: list[Any] = []

        def add(artist: Any) -> Any:
            artist.set_animated(True)
            anim.append(artist)
            return artist

        self.closed = add(LineCollection([], colors="darkred", linewidths=2.5, zorder=6))
        ax.add_collection(self.closed)
        self.dim = add(PolyCollection([], facecolors="0.8", edgecolors="0.5", linewidths=0.8, zorder=6))
        ax.add_collection(self.dim)
        self.cam = add(Polygon(np.zeros((3, 2)), closed=True, facecolor="gold", alpha=0.25, edgecolor="none", zorder=2))
        ax.add_patch(self.cam)
        self.rays = add(LineCollection([], colors="tab:red", linewidths=0.4, alpha=0.5, zorder=3))
        ax.add_collection(self.rays)
        self.seen = add(PolyCollection([], facecolors="none", edgecolors="magenta", linewidths=2.0, zorder=7))
        ax.add_collection(self.seen)
        self.path = add(Line2D([], [], color="tab:blue", lw=0.8, alpha=0.8, zorder=4))
        ax.add_line(self.path)
        self.stall_pts = add(Line2D([], [], ls="none", marker="s", ms=3, color="k", zorder=8))
        ax.add_line(self.stall_pts)
        self.hit_pts = add(Line2D([], [], ls="none", marker="x", ms=4, color="r", mew=1.0, zorder=8))
        ax.add_line(self.hit_pts)
        self.body = add(Circle((0, 0), r, facecolor="tab:orange", edgecolor="k", lw=1.0, alpha=0.9, zorder=9))
        ax.add_patch(self.body)
        self.heading = add(Line2D([], [], color="k", lw=1.5, zorder=10))
        ax.add_line(self.heading)
        self.cursor = add(sx.axvline(0.0, color="w", lw=1.2))
        self.caption = add(fig.text(0.07, 1 - 0.25 / height, "", fontsize=8, family="monospace", va="center"))
        self.animated = anim
        self.canvas.draw()
        self.background = self.canvas.copy_from_bbox(fig.bbox)
        self.size = (wpx, hpx)
        self._stall_idx = np.flatnonzero(start)
        self._hit_idx = np.flatnonzero(collided)
        self._laser_b = np.linspace(-0.5, 0.5, LASER_RAYS) * math.radians(scene.laser.fov)
        self._cam_b = np.linspace(-0.5, 0.5, CAMERA_RAYS) * math.radians(scene.camera.fov)

    def update(self, i: int) -> None:
        """Set the moving artists to state ``i`` (a traced iteration, or the end state n)."""
        sc, tr = self.scene, self.scene.trace
        x, y, th = sc.pose_at(i)
        doors = sc.world_map.doors
        closed = np.flatnonzero(sc.doors_at(i)).tolist()
        self.closed.set_segments([np.asarray(doors[k].line, float) for k in closed])
        self.dim.set_verts([np.asarray(doors[k].marker, float) for k in closed])
        lx, ly = sensor_origin((x, y, th), sc.laser.offset)
        d = sc.laser_ranges(i, self._laser_b)
        d = np.zeros(0) if d is None else d
        b = self._laser_b[:len(d)] + th
        ends = np.stack([lx + d * np.cos(b), ly + d * np.sin(b)], axis=1)
        self.rays.set_segments(np.stack([np.broadcast_to((lx, ly), ends.shape), ends], axis=1))
        cx, cy = sensor_origin((x, y, th), sc.camera.offset)
        dc = sc.camera_ranges(i, self._cam_b)
        dc = np.zeros(len(self._cam_b)) if dc is None else dc
        fan = np.stack([cx + dc * np.cos(self._cam_b + th), cy + dc * np.sin(self._cam_b + th)], axis=1)
        self.cam.set_xy(np.vstack([[cx, cy], fan]))
        self.seen.set_verts([np.asarray(doors[k].marker, float) for k in markers_in_view(sc, i)])
        last = min(i, sc.n - 1)
        px, py = tr["x"][:last + 1], tr["y"][:last + 1]
        if i >= sc.n:
            px, py = np.append(px, x), np.append(py, y)
        self.path.set_data(px, py)
        s = self._stall_idx[self._stall_idx <= i]
        self.stall_pts.set_data(tr["x"][s], tr["y"][s])
        h = self._hit_idx[self._hit_idx <= i]
        self.hit_pts.set_data(tr["x"][h], tr["y"][h])
        self.body.center = (x, y)
        end = i >= sc.n
        self.body.set_facecolor("tab:orange" if end else "k" if tr["stalled"][i] else
                                ("tab:red" if tr["collided"][i] else "tab:orange"))
        r = sc.world_map.robot_radius
        self.heading.set_data([x, x + 1.4 * r * math.cos(th)], [y, y + 1.4 * r * math.sin(th)])
        t = sc.time_at(i)
        self.cursor.set_xdata([t, t])
        self.caption.set_text(caption(sc, i, len(closed)))

    def frame(self, i: int) -> np.ndarray:
        """The RGB image (H x W x 3, uint8) of iteration ``i``."""
        self.update(i)
        canvas = self.canvas
        canvas.restore_region(self.background)
        for a in self.animated:
            (a.axes or self.fig).draw_artist(a)
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def caption(scene: RunScene, i: int, n_closed: int) -> str:
    """The caption of state ``i``: run, time and doors closed; then the dominant antigen,
    alpha, the chosen antibody and the tau of the last iteration scored by then (Eq. 14:
    an iteration is scored when it ends, so none at the first)."""
    tr, rec = scene.trace, scene.record
    head = (f"{rec.get('system', '?')} {rec.get('paratope', '')} in {rec.get('world', '?')}   "
            f"t = {scene.time_at(i):6.1f} s   doors {n_closed}/{len(scene.world_map.doors)}")
    tau = f"{float(tr['tau'][i - 1]):+.2f}" if 0 < i <= scene.n else "none yet"
    if i >= scene.n:
        done = "finished" if rec.get("completed") else "time limit"
        return f"{head}   end of run ({done})\nlast tau = {tau}"
    chosen, alpha = int(tr["chosen"][i]), int(tr["alpha"][i])
    mark = "" if chosen == alpha else " (idiotypic)" if "concentrations" in tr else " (not alpha)"
    return (f"{head}\ndominant: {scene.antigen_name(int(tr['dominant'][i]))}   alpha: {scene.antibody_name(alpha)}   "
            f"chosen: {scene.antibody_name(chosen)}{mark}   last tau = {tau}")


def frame_states(scene: RunScene, speed: float, fps: float) -> np.ndarray:
    """The state each frame shows: :func:`frame_iterations`, the last frame the end state where recorded."""
    idx = frame_iterations(scene.trace["time"].astype(float), scene.end_time, speed, fps)
    if scene.has_end and len(idx):
        idx[-1] = scene.n
    return idx


def render_frames(scene: RunScene, *, speed: float = 20.0, fps: float = 10.0, dpi: int = 80,
                  renderer: Renderer | None = None) -> Iterator[np.ndarray]:
    """The frames of ``scene``'s animation (see the module docstring)."""
    renderer = renderer or Renderer(scene, dpi=dpi)
    for i in frame_states(scene, speed, fps):
        yield renderer.frame(int(i))


def _write_gif(frames: Iterator[np.ndarray], path: str, fps: float, sample: np.ndarray) -> int:
    """Frames in one palette (taken from ``sample``, frames stacked), no dithering."""
    from PIL import Image
    palette = Image.fromarray(sample).quantize(colors=255, method=Image.Quantize.MEDIANCUT)
    images = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
    images[0].save(path, format="GIF", save_all=True, append_images=images[1:], duration=round(1000 / fps),
                   loop=0, optimize=False)
    return len(images)


def _write_mp4(frames: Iterator[np.ndarray], path: str, fps: float, size: tuple[int, int], shown: Path) -> int:
    """Frames piped to ffmpeg (H.264) writing ``path``; errors name ``shown``, the file asked for."""
    cmd = [shutil.which("ffmpeg") or "ffmpeg", "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{size[0]}x{size[1]}",
           "-r", f"{fps:g}", "-i", "-", "-an", "-c:v", "libx264", "-pix_fmt", "yuv420p", "-f", "mp4", path]
    proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
    n = 0
    try:
        for f in frames:
            proc.stdin.write(f.tobytes())  # type: ignore[union-attr]
            n += 1
    except BrokenPipeError:
        pass
    finally:
        proc.stdin.close()  # type: ignore[union-attr]
        err = proc.stderr.read().decode(errors="replace").strip()  # type: ignore[union-attr]
        code = proc.wait()
    if code != 0:
        raise ReplayError(f"{shown}: ffmpeg failed: {(err.splitlines() or ['exit ' + str(code)])[-1]}")
    return n


def write_replay(scene: RunScene, output: str | os.PathLike, *, speed: float = 20.0, fps: float = 10.0,
                 dpi: int = 80, progress: Callable[[int, int], None] | None = None) -> int:
    """Write ``scene``'s animation to ``output`` (.gif, or .mp4 with ffmpeg); return the
    number of frames. The file appears whole or not at all."""
    out = Path(output)
    suffix = out.suffix.lower()
    if suffix not in FORMATS:
        raise ArbiterInputError(f"{out}: expected an output file ending in {' or '.join(FORMATS)}")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise ArbiterInputError(f"{out}: writing .mp4 needs ffmpeg on PATH (apt-get install ffmpeg); or write a .gif")
    if not out.parent.is_dir():
        raise ArbiterInputError(f"{out}: no such directory {out.parent}")
    if not scene.n:
        raise ArbiterInputError(f"run {scene.record['run_id']}: its trace has no iterations")
    total = len(frame_iterations(scene.trace["time"].astype(float), scene.end_time, speed, fps))
    if suffix == ".gif" and total > MAX_GIF_FRAMES:
        raise ArbiterInputError(f"{out}: {total} frames is too many for a GIF (at most {MAX_GIF_FRAMES}); "
                                f"raise --speed, lower --fps, or write .mp4")
    renderer = Renderer(scene, dpi=dpi)
    frames = render_frames(scene, speed=speed, fps=fps, renderer=renderer)
    if progress is not None:
        frames = _counting(frames, total, progress)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=suffix, dir=out.parent)
    except OSError as exc:
        raise ArbiterInputError(f"{out}: cannot write here: {exc.strerror or exc}") from None
    os.close(fd)
    try:
        if suffix == ".gif":
            sample = np.vstack([renderer.frame(k) for k in (0, scene.n // 2, scene.states - 1)])
            n = _write_gif(frames, tmp, fps, sample)
        else:
            n = _write_mp4(frames, tmp, fps, renderer.size, out)
        umask = os.umask(0)
        os.umask(umask)
        os.chmod(tmp, 0o666 & ~umask)
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return n


def _counting(frames: Iterator[np.ndarray], total: int, progress: Callable[[int, int], None]) -> Iterator[np.ndarray]:
    for k, f in enumerate(frames, 1):
        progress(k, total)
        yield f
