"""An experiment's report, rebuilt from its output directory alone.

:func:`build_report` reads ``experiment.json``, ``runs.jsonl`` and the per-run
traces (``traces/*.npz``) and writes:

* ``summary.json``: per stage phi, mean F, the bad-run threshold, per-system
  metrics and per-run F, good and bad; Tables 5 and 6 as rows; the t-test variant;
* ``table5.md``/``table5.csv`` and ``table6.md``/``table6.csv``, and ``report.md``
  with both tables and the plots;
* ``plots/``: ``world_<stage>.png`` (the world with a few trajectories per
  system), ``F_boxplot.png`` (F per system, one panel per stage),
  ``antibody_usage.png`` (share of iterations each antibody ran, per system and
  stage) and ``concentrations.png`` (the concentration timeline of one idiotypic run).
"""
from __future__ import annotations

import csv
import io
import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .errors import ArbiterInputError
from .plotting import draw_world
from .runs import META_FILE, RUNS_FILE, read_runs
from .stats import analyse

TABLE5_COLUMNS = [("stage", "Stage"), ("world", "World"), ("system", "System"), ("T", "T"),
                  ("stalls", "σ"), ("F", "F"), ("mu_pct", "μ (%)"), ("good_pct", "Good (%)"),
                  ("bad_pct", "Bad (%)"), ("completed_pct", "Completed (%)"), ("n", "n")]
TABLE6_COLUMNS = [("stage", "Stage"), ("world", "World"), ("system", "System"), ("T", "T"),
                  ("stalls", "σ"), ("F", "F")]
_TRAJ_COLORS = ("tab:red", "tab:blue", "tab:green", "tab:orange", "tab:purple", "tab:brown")
_DIGITS = {"T": 0, "stalls": 1, "F": 0, "mu_pct": 0, "good_pct": 0, "bad_pct": 0, "completed_pct": 0}


def load_output(out_dir: str | os.PathLike) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    """The recorded metadata (``{}`` if absent) and the run records of an output directory."""
    out = Path(out_dir)
    if not out.is_dir():
        raise ArbiterInputError(f"{out}: no such directory")
    runs = out / RUNS_FILE
    if not runs.exists():
        raise ArbiterInputError(f"{out}: no {RUNS_FILE}; expected the output directory of 'arbiter run'")
    meta: dict[str, Any] = {}
    if (out / META_FILE).exists():
        try:
            meta = json.loads((out / META_FILE).read_text(encoding="utf-8"))
        except ValueError:
            raise ArbiterInputError(f"{out / META_FILE}: not valid JSON") from None
    return meta, read_runs(runs)


def build_report(out_dir: str | os.PathLike, *, registry: Any | None = None, plots: bool | None = None,
                 run_wall_time: float | None = None, runs_this_session: int | None = None) -> dict[str, Any]:
    """Recompute every table, summary and plot of ``out_dir``; return the summary."""
    out = Path(out_dir)
    meta, records = load_output(out)
    config = meta.get("config") or {}
    if "sweep" in config:
        from .sweep_report import build_sweep_report  # the sweep layer builds on this module
        return build_sweep_report(out, meta, records, plots=plots, run_wall_time=run_wall_time,
                                  runs_this_session=runs_this_session)
    stage_list = [(s["name"], s["world"]) for s in config.get("stages", [])] or None
    if stage_list is not None:
        known = {s for s, _ in stage_list}
        records = [r for r in records if r.get("stage") in known]
    order = list((config.get("systems") or {}).keys()) or None
    summary = analyse(records, stages=stage_list, reference=config.get("reference"), order=order)
    summary = {"experiment": meta.get("name") or out.name, "fingerprint": meta.get("fingerprint"),
               "n_runs": len(records), **summary}
    if run_wall_time is not None:
        summary["wall_time_s"] = round(run_wall_time, 2)
        summary["runs_this_session"] = runs_this_session
    for st in summary["stages"]:
        st["systems_run"] = list(st["systems"])

    t5_md, t6_md = table5_markdown(summary["table5"]), table6_markdown(summary["table6"])
    _write(out / "table5.md", t5_md)
    _write(out / "table6.md", t6_md)
    _write(out / "table5.csv", _csv(summary["table5"], [k for k, _ in TABLE5_COLUMNS]))
    _write(out / "table6.csv", _csv(summary["table6"], [k for k, _ in TABLE6_COLUMNS] + ["reference", "n", "n_reference"]))

    want_plots = plots if plots is not None else (config.get("report") or {}).get("plots", True)
    images: list[str] = []
    if want_plots and records:
        images = make_plots(out, meta, records, summary, registry=registry)
    summary["plots"] = images
    _write(out / "summary.json", json.dumps(summary, indent=2, default=_json_default) + "\n")
    _write(out / "report.md", report_markdown(summary, t5_md, t6_md, images))
    return summary


def _json_default(o: Any) -> Any:
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o).__name__)


def _write(path: Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text, encoding="utf-8")
    os.replace(tmp, path)


def _fmt(value: Any, digits: int = 1) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, float):
        if not np.isfinite(value):
            return "n/a"
        return f"{value:.{digits}f}"
    return str(value)


def _md_table(rows: Sequence[Mapping[str, Any]], columns: Sequence[tuple[str, str]],
              digits: Mapping[str, int]) -> str:
    head = "| " + " | ".join(h for _, h in columns) + " |"
    sep = "|" + "|".join("---" if k in ("stage", "world", "system") else "---:" for k, _ in columns) + "|"
    lines = [head, sep]
    last_stage = None
    for r in rows:
        cells = []
        for k, _ in columns:
            v = r.get(k)
            if k in ("stage", "world") and r.get("stage") == last_stage:
                cells.append("")
            else:
                cells.append(_fmt(v, digits.get(k, 1)))
        last_stage = r.get("stage")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def table5_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """Table 5: means of T, sigma, F, mu (%) and good/bad run percentages per system and stage."""
    return _md_table(rows, TABLE5_COLUMNS, _DIGITS)


def table6_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """Table 6: significance levels 100 (1 - p) of each system against the reference."""
    return _md_table(rows, TABLE6_COLUMNS, {"T": 1, "stalls": 1, "F": 1})


def _csv(rows: Sequence[Mapping[str, Any]], keys: Sequence[str]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(keys)
    for r in rows:
        w.writerow(["" if r.get(k) is None else r.get(k) for k in keys])
    return buf.getvalue()


def report_markdown(summary: Mapping[str, Any], t5: str, t6: str, images: Sequence[str]) -> str:
    lines = [f"# {summary['experiment']}", ""]
    lines.append(f"{summary['n_runs']} runs. Reference system for Table 6: {summary['reference']}.")
    if summary.get("wall_time_s") is not None:
        lines.append(f"Last `arbiter run`: {summary.get('runs_this_session')} runs in {summary['wall_time_s']} s wall time.")
    lines.append("")
    for st in summary["stages"]:
        lines.append(f"- stage {st['stage']} in {st['world']}: {st['n_runs']} runs, phi = {_fmt(st['phi'], 3)}, "
                     f"mean F = {_fmt(st['mean_F'], 1)}, bad runs: F >= {_fmt(st['bad_threshold_F'], 1)}")
    lines += ["", "## Table 5: means of T, σ, F and μ, with % of good and bad runs", "", t5,
              "## Table 6: significance levels against the reference", "",
              f"Test: {summary['ttest']}.", "", t6]
    if images:
        lines += ["## Plots", ""]
        lines += [f"![{Path(p).stem}]({p})" for p in images]
    return "\n".join(lines) + "\n"


# -- plots --------------------------------------------------------------------------------

def _figure(w: float, h: float) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(w, h), dpi=110)
    FigureCanvasAgg(fig)
    return fig


def _colors(labels: Sequence[str]) -> dict[str, Any]:
    from matplotlib import colormaps
    cmap = colormaps["tab10" if len(labels) <= 10 else "tab20"]
    return {lab: cmap(i % cmap.N) for i, lab in enumerate(labels)}


def _load_trace(out: Path, rec: Mapping[str, Any]) -> dict[str, np.ndarray] | None:
    name = rec.get("trace")
    if not name:
        return None
    try:
        with np.load(out / name) as z:
            return {k: z[k] for k in z.files}
    except (OSError, ValueError, KeyError):
        return None


def _world_map(world: str, options: Mapping[str, Any], registry: Any) -> Any:
    try:
        from .registry import get_registry
        reg = registry or get_registry()
        return reg.open_world(world, **dict(options)).world_map()
    except Exception:  # noqa: BLE001 - a report draws what it can
        return None


def make_plots(out: Path, meta: Mapping[str, Any], records: Sequence[Mapping[str, Any]],
               summary: Mapping[str, Any], *, registry: Any | None = None) -> list[str]:
    """Write the report's PNGs under ``out/plots``; return their paths relative to ``out``."""
    plot_dir = out / "plots"
    plot_dir.mkdir(exist_ok=True)
    config = meta.get("config") or {}
    n_traj = int((config.get("report") or {}).get("trajectories", 3))
    stage_cfg = {s["name"]: s for s in config.get("stages", [])}
    order = list((config.get("systems") or {}).keys())
    labels = list(dict.fromkeys(order + [r["system"] for r in records]))
    colors = _colors(labels)
    images: list[str] = []

    def key(r: Mapping[str, Any]) -> tuple:
        return (str(r.get("paratope")), int(r.get("replicate", 0)), r["run_id"])

    # 1. each stage's world with a few trajectories per system: one panel per system
    if n_traj > 0:
        for st in summary["stages"]:
            wm = _world_map(st["world"], (stage_cfg.get(st["stage"]) or {}).get("world_options") or {}, registry)
            labs = list(st["systems"])
            cols = min(len(labs), 5)
            rows = -(-len(labs) // cols)
            aspect = 0.75
            if wm is not None:
                xmin, ymin, xmax, ymax = wm.bounds
                aspect = max(0.2, min(3.0, (ymax - ymin) / max(xmax - xmin, 1e-9)))
            fig = _figure(3.6 * cols, 3.6 * cols * aspect * rows / cols + 0.9 + 0.35 * rows)
            for k, label in enumerate(labs):
                ax = fig.add_subplot(rows, cols, k + 1)
                if wm is not None:
                    draw_world(ax, wm)
                rs = sorted((r for r in records if r["stage"] == st["stage"] and r["system"] == label),
                            key=lambda r: (int(r.get("replicate", 0)), str(r.get("paratope")), r["run_id"]))
                for j, r in enumerate(rs[:n_traj]):
                    tr = _load_trace(out, r)
                    if tr is None or not len(tr["x"]):
                        continue
                    ax.plot(tr["x"], tr["y"], lw=0.7, alpha=0.85, color=_TRAJ_COLORS[j % len(_TRAJ_COLORS)],
                            label=f"{r['paratope']}#{r.get('replicate', 0)}{'' if r.get('completed') else ' (timeout)'}")
                ax.set_title(f"{label}: F = {st['systems'][label]['F']:.0f}", fontsize=8)
                ax.tick_params(labelsize=6)
                ax.xaxis.label.set_size(7)
                ax.yaxis.label.set_size(7)
                if wm is None:
                    ax.set_aspect("equal", adjustable="datalim")
                if rs:
                    ax.legend(fontsize=5, loc="upper left")
            fig.suptitle(f"{st['world']} (stage {st['stage']}): {n_traj} trajectories per system", fontsize=10)
            fig.tight_layout()
            name = f"plots/world_{_safe(st['stage'])}.png"
            fig.savefig(out / name)
            images.append(name)

    # 2. box plots of F per system, one panel per stage
    stages = summary["stages"]
    if stages:
        fig = _figure(max(4.0, 0.55 * max(len(s["systems"]) for s in stages) * len(stages) + 2), 4.2)
        for i, st in enumerate(stages, 1):
            ax = fig.add_subplot(1, len(stages), i)
            labs = list(st["systems"])
            data = [[run["F"] for run in st["runs"] if run["system"] == lab] for lab in labs]
            bp = ax.boxplot(data, patch_artist=True)
            ax.set_xticks(range(1, len(labs) + 1), labs, rotation=45, fontsize=8)
            for patch, lab in zip(bp["boxes"], labs):
                patch.set_facecolor(colors[lab])
                patch.set_alpha(0.6)
            ax.axhline(st["mean_F"], color="0.4", lw=0.8, ls="--")
            ax.set_title(f"F in {st['world']} ({st['stage']})", fontsize=9)
            if i == 1:
                ax.set_ylabel("F = (T + φσ)/2  (lower is better)")
        fig.tight_layout()
        fig.savefig(out / "plots/F_boxplot.png")
        images.append("plots/F_boxplot.png")

    # 3. antibody usage per system (share of iterations), one heat map per stage
    antibodies = list(meta.get("antibodies") or [])
    usage_stages = [st for st in stages if all(s.get("antibody_usage") for s in st["systems"].values())]
    if usage_stages:
        n_ab = len(next(iter(usage_stages[0]["systems"].values()))["antibody_usage"])
        ab_labels = antibodies if len(antibodies) == n_ab else [str(i) for i in range(n_ab)]
        fig = _figure(max(6.0, 0.45 * n_ab + 2), 1.2 + sum(0.3 * len(st["systems"]) + 0.8 for st in usage_stages))
        heights = [len(st["systems"]) for st in usage_stages]
        gs = fig.add_gridspec(len(usage_stages), 1, height_ratios=heights)
        for i, st in enumerate(usage_stages):
            ax = fig.add_subplot(gs[i])
            labs = list(st["systems"])
            M = np.array([st["systems"][lab]["antibody_usage"] for lab in labs], float)
            M = M / np.maximum(M.sum(axis=1, keepdims=True), 1)
            im = ax.imshow(100 * M, aspect="auto", cmap="viridis")
            ax.set_yticks(range(len(labs)), labs, fontsize=8)
            ax.set_xticks(range(n_ab), [f"{j} {a}" if a != str(j) else a for j, a in enumerate(ab_labels)],
                          rotation=60, ha="right", fontsize=7)
            ax.set_title(f"antibody usage (% of iterations) in {st['world']} ({st['stage']})", fontsize=9)
            fig.colorbar(im, ax=ax, fraction=0.03, pad=0.01)
        fig.tight_layout()
        fig.savefig(out / "plots/antibody_usage.png")
        images.append("plots/antibody_usage.png")

    # 4. concentration timeline of one idiotypic run
    stage_idx = {st["stage"]: i for i, st in enumerate(stages)}
    conc_runs = sorted((r for r in records if r.get("idiotypic_difference_stall") is not None
                        or r.get("idiotypic_difference_free") is not None),
                       key=lambda r: (stage_idx.get(r["stage"], len(stage_idx)), not r.get("completed"), key(r)))
    for r in conc_runs:
        tr = _load_trace(out, r)
        if tr is None or "concentrations" not in tr or not len(tr["time"]):
            continue
        C = tr["concentrations"].astype(float)
        C = C / np.maximum(C.sum(axis=1, keepdims=True), 1e-12)
        n_ab = C.shape[1]
        ab_labels = antibodies if len(antibodies) == n_ab else [str(i) for i in range(n_ab)]
        fig = _figure(9, 5.5)
        ax = fig.add_subplot(2, 1, 1)
        ccol = _colors(ab_labels)
        for j in range(n_ab):
            ax.plot(tr["time"], C[:, j], lw=0.8, color=ccol[ab_labels[j]], label=f"{j} {ab_labels[j]}"
                    if ab_labels[j] != str(j) else str(j))
        ax.set_ylabel("normalized concentration")
        ax.set_title(f"concentrations of run {r['run_id']} ({r['system']}, {r['world']}, T = {r['T']:.1f} s)", fontsize=9)
        ax.legend(fontsize=6, ncol=4, loc="upper right")
        ax2 = fig.add_subplot(2, 1, 2, sharex=ax)
        ax2.scatter(tr["time"], tr["alpha"], s=4, marker="|", color="0.5", label="alpha")
        differ = tr["chosen"] != tr["alpha"]
        ax2.scatter(tr["time"][differ], tr["chosen"][differ], s=6, color="r", label="chosen != alpha")
        if tr["stalled"].any():
            ax2.scatter(tr["time"][tr["stalled"]], np.full(int(tr["stalled"].sum()), -1), s=4, marker="s",
                        color="k", label="stalled")
        ax2.set_ylabel("antibody")
        ax2.set_xlabel("time (s)")
        ax2.legend(fontsize=6, loc="upper right")
        fig.tight_layout()
        fig.savefig(out / "plots/concentrations.png")
        images.append("plots/concentrations.png")
        break
    return images


def _safe(name: str) -> str:
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name)
