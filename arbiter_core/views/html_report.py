"""``arbiter report DIR --html``: one self-contained page, ``DIR/report.html``.

The page needs no network and no other file: its plots are data URIs, its style and
scripts inline, and a Content-Security-Policy forbids loading anything else. It
holds Tables 5 and 6 (with the intervals, at summary.json's ``intervals.confidence``,
and Holm-adjusted levels where it has them), sortable by clicking a header; every PNG under ``DIR/plots``
(sweep heat maps included); and a canvas player over a few chosen runs (the best and
the worst by F of each system of the first stage): the maze with its doors opening
and closing (as the trace records them, :mod:`arbiter_core.views.scene`), the path, the robot
and its heading, a caption with time, dominant antigen, alpha, chosen antibody and
the last scored tau, and the run's end state as its last step; play, pause, speed and a time slider. The player shows its state in
``window.arbiterPlayer`` and the canvas's ``data-*`` attributes. A sweep's page holds
the rows of sweep.csv in place of the tables, and its players the fastest and slowest
runs by T of each system over all cells (:func:`sweep_runs`).
"""
from __future__ import annotations

import base64
import html
import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from arbiter_core.experiments.provenance import provenance_lines
from arbiter_core.results.files import write_text
from arbiter_core.results.reader import load_output
from arbiter_core.results.tables import TABLE6_COLUMNS, TABLE6_DIGITS, fmt, fmt_interval, labelled, table5_view
from arbiter_core.views.scene import RunScene, load_run, stall_starts

REPORT_FILE = "report.html"
#: Suffix of the interval keys of Table 5 rows ([low, high]).
CI_SUFFIX = "_ci"

CSP = ("default-src 'none'; img-src data:; style-src 'unsafe-inline'; script-src 'unsafe-inline'; "
       "base-uri 'none'; form-action 'none'")

STYLE = """
body{font-family:system-ui,sans-serif;margin:1.5em auto;max-width:1100px;color:#222;padding:0 1em}
table{border-collapse:collapse;margin:.5em 0 1.5em;font-size:.9em}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:right}
th{background:#eef;cursor:pointer;user-select:none}
th[data-sort=asc]::after{content:" \\25B2"} th[data-sort=desc]::after{content:" \\25BC"}
td.txt,th.txt{text-align:left} .ci{color:#666;font-size:.85em}
figure{margin:1em 0} figure img{max-width:100%;border:1px solid #ddd}
#player canvas{border:1px solid #999;max-width:100%;background:#fff}
#player .controls{margin:.4em 0;display:flex;gap:.6em;align-items:center;flex-wrap:wrap}
#player input[type=range]{flex:1;min-width:200px} #caption{font-family:monospace;white-space:pre}
"""

SORT_JS = """
var arbiterSortOrder=function(keys,groups,dir){
  /* The order of a table's rows sorted by keys ([0, number] or [1, text]) in dir ('asc'
     or 'desc'), each group (a stage) kept together in its first-seen order; ties keep
     their place. */
  function cmp(a,b){if(a[0]!==b[0])return a[0]-b[0];return a[1]<b[1]?-1:a[1]>b[1]?1:0;}
  var rank={},idx=[];
  for(var i=0;i<keys.length;i++){var g=groups?groups[i]:'';if(!(g in rank))rank[g]=Object.keys(rank).length;idx.push(i);}
  idx.sort(function(p,q){var gp=rank[groups?groups[p]:''],gq=rank[groups?groups[q]:''];if(gp!==gq)return gp-gq;
    var c=cmp(keys[p],keys[q]);if(dir==='desc')c=-c;return c!==0?c:p-q;});
  return idx;
};
(function(){
  if(typeof document==='undefined')return;
  function key(td){var v=td.getAttribute('data-value');var f=parseFloat(v);
    return (v!==null&&v!==''&&isFinite(f))?[0,f]:[1,(td.textContent||'').trim()];}
  document.querySelectorAll('table.sortable').forEach(function(table){
    var group=table.getAttribute('data-group');
    var groupCol=-1;
    table.querySelectorAll('th').forEach(function(th,col){if(group&&th.getAttribute('data-key')===group)groupCol=col;});
    table.querySelectorAll('th').forEach(function(th,col){
      th.addEventListener('click',function(){
        var dir=th.getAttribute('data-sort')==='asc'?'desc':'asc';
        table.querySelectorAll('th').forEach(function(h){h.removeAttribute('data-sort');});
        th.setAttribute('data-sort',dir);
        var body=table.tBodies[0];var rows=Array.prototype.slice.call(body.rows);
        var keys=rows.map(function(r){return key(r.cells[col]);});
        var groups=groupCol<0?null:rows.map(function(r){return r.cells[groupCol].getAttribute('data-value');});
        arbiterSortOrder(keys,groups,dir).forEach(function(k){body.appendChild(rows[k]);});
      });
    });
  });
})();
"""

PLAYER_JS = """
(function(){
  var holder=document.getElementById('arbiter-runs'); if(!holder)return;
  var D=JSON.parse(holder.textContent), runs=D.runs; if(!runs.length)return;
  var canvas=document.getElementById('maze'), ctx=canvas.getContext('2d');
  var pick=document.getElementById('run-pick'), slider=document.getElementById('time-slider');
  var playBtn=document.getElementById('play'), speedSel=document.getElementById('speed');
  var caption=document.getElementById('caption');
  var S={run:0,index:0,playing:false,x:0,y:0,theta:0,time:0}; window.arbiterPlayer=S;
  var W=canvas.width, H=canvas.height, pad=10, sc=1, ox=0, oy=0, last=null, acc=0;
  function world(){return D.worlds[runs[S.run].world];}
  function fit(){var b=world().bounds; sc=Math.min((W-2*pad)/(b[2]-b[0]),(H-2*pad)/(b[3]-b[1]));
    ox=pad-b[0]*sc; oy=H-pad+b[1]*sc;}
  function X(x){return ox+x*sc;} function Y(y){return oy-y*sc;}
  function poly(p){ctx.beginPath();ctx.moveTo(X(p[0][0]),Y(p[0][1]));
    for(var i=1;i<p.length;i++)ctx.lineTo(X(p[i][0]),Y(p[i][1]));ctx.closePath();}
  function seg(s){ctx.beginPath();ctx.moveTo(X(s[0]),Y(s[1]));ctx.lineTo(X(s[2]),Y(s[3]));ctx.stroke();}
  function name(list,i){return i<0?'-':(i<list.length)?list[i]:String(i);}
  function draw(){
    var r=runs[S.run], w=world(), i=S.index; fit();
    ctx.clearRect(0,0,W,H); ctx.fillStyle='#fff'; ctx.fillRect(0,0,W,H);
    ctx.fillStyle='#8c8c8c'; w.obstacles.forEach(function(p){poly(p);ctx.fill();});
    ctx.strokeStyle='#000'; ctx.lineWidth=2; w.walls.forEach(seg);
    w.doors.forEach(function(d,k){var closed=r.doorClosedAt[k]<=i;
      ctx.setLineDash(closed?[]:[5,4]); ctx.strokeStyle=closed?'#8b0000':'#1f77b4'; ctx.lineWidth=closed?3:1;
      seg(d.line); ctx.setLineDash([]); poly(d.marker); ctx.fillStyle=closed?'#ccc':'#0ff'; ctx.fill();});
    ctx.strokeStyle='rgba(31,119,180,.8)'; ctx.lineWidth=1; ctx.beginPath();
    for(var j=0;j<=i;j++){if(j)ctx.lineTo(X(r.x[j]),Y(r.y[j]));else ctx.moveTo(X(r.x[j]),Y(r.y[j]));}
    ctx.stroke();
    for(j=0;j<=i;j++){if(r.stallStart[j]){ctx.fillStyle='#000';ctx.fillRect(X(r.x[j])-2,Y(r.y[j])-2,4,4);}
      if(r.collided[j]){ctx.strokeStyle='#d00';ctx.beginPath();ctx.moveTo(X(r.x[j])-3,Y(r.y[j])-3);
        ctx.lineTo(X(r.x[j])+3,Y(r.y[j])+3);ctx.moveTo(X(r.x[j])+3,Y(r.y[j])-3);ctx.lineTo(X(r.x[j])-3,Y(r.y[j])+3);ctx.stroke();}}
    var x=r.x[i], y=r.y[i], th=r.th[i], rad=w.radius;
    ctx.beginPath(); ctx.arc(X(x),Y(y),Math.max(3,rad*sc),0,2*Math.PI);
    ctx.fillStyle=r.stalled[i]?'#000':(r.collided[i]?'#d62728':'#ff7f0e'); ctx.fill();
    ctx.strokeStyle='#000'; ctx.lineWidth=1.5; ctx.stroke();
    ctx.beginPath(); ctx.moveTo(X(x),Y(y)); ctx.lineTo(X(x+1.5*rad*Math.cos(th)),Y(y+1.5*rad*Math.sin(th))); ctx.stroke();
    S.x=x; S.y=y; S.theta=th; S.time=r.t[i];
    canvas.dataset.robotX=x; canvas.dataset.robotY=y; canvas.dataset.index=i; canvas.dataset.run=r.id;
    var nClosed=r.doorClosedAt.filter(function(a){return a<=i;}).length;
    var tau=(i>0&&i<=r.tau.length)?r.tau[i-1].toFixed(2):'none yet';
    var atEnd=r.end&&i===r.t.length-1;
    caption.textContent=r.label+'\\nt = '+r.t[i].toFixed(1)+' s   doors '+nClosed+'/'+w.doors.length+
      (atEnd?'   end of run ('+(r.completed?'finished':'time limit')+')   last tau = '+tau:
      '   dominant: '+name(D.antigens,r.dominant[i])+'   alpha: '+name(D.antibodies,r.alpha[i])+
      '   chosen: '+name(D.antibodies,r.chosen[i])+'   last tau = '+tau);
    canvas.dataset.doorsClosed=nClosed;
    slider.value=i;
  }
  function setRun(k){S.run=k; S.index=0; slider.max=runs[k].t.length-1; draw();}
  function tick(ts){ if(!S.playing){last=null;return;}
    if(last!==null){acc+=(ts-last)/1000*parseFloat(speedSel.value)/(runs[S.run].delta||D.delta);
      var step=Math.floor(acc); acc-=step; S.index=Math.min(S.index+step,runs[S.run].t.length-1);
      if(S.index>=runs[S.run].t.length-1){S.playing=false;playBtn.textContent='play';}
      draw();}
    last=ts; requestAnimationFrame(tick);}
  runs.forEach(function(r,k){var o=document.createElement('option');o.value=k;o.textContent=r.label;pick.appendChild(o);});
  pick.addEventListener('change',function(){setRun(parseInt(pick.value,10));});
  slider.addEventListener('input',function(){S.index=parseInt(slider.value,10);draw();});
  playBtn.addEventListener('click',function(){S.playing=!S.playing;playBtn.textContent=S.playing?'pause':'play';
    if(S.playing){if(S.index>=runs[S.run].t.length-1)S.index=0;acc=0;requestAnimationFrame(tick);}});
  setRun(0);
})();
"""


def chosen_runs(summary: Mapping[str, Any], per_system: int) -> list[tuple[str, str]]:
    """(run_id, label) of the ``per_system`` best and worst runs by F of each system of
    the first stage, best first; a run is listed once."""
    if per_system <= 0 or not summary.get("stages"):
        return []
    st = summary["stages"][0]
    out: list[tuple[str, str]] = []
    seen: set[str] = set()
    for system in st["systems"]:
        rs = sorted((r for r in st["runs"] if r["system"] == system), key=lambda r: (r["F"], r["run_id"]))
        picks = [(r, "best") for r in rs[:per_system]] + [(r, "worst") for r in rs[::-1][:per_system]]
        for r, which in picks:
            if r["run_id"] not in seen:
                seen.add(r["run_id"])
                out.append((r["run_id"], f"{system} {which} F = {r['F']:.0f}: {r['run_id']}"))
    return out


def _round(a: np.ndarray, digits: int) -> list[float]:
    return np.round(np.asarray(a, dtype=float), digits).tolist()


def world_json(scene: RunScene) -> dict[str, Any]:
    """The world map of a scene for the player: bounds, walls, obstacles, doors, radius."""
    wm = scene.world_map
    return {"bounds": [float(v) for v in wm.bounds],
            "walls": _round(np.asarray(wm.walls, dtype=float).reshape(-1, 4), 3),
            "obstacles": [_round(p, 3) for p in wm.obstacles],
            "doors": [{"line": _round(np.asarray(d.line).reshape(4), 3), "marker": _round(d.marker, 3)}
                      for d in wm.doors],
            "radius": float(wm.robot_radius)}


def run_json(scene: RunScene, label: str) -> dict[str, Any]:
    """One run's trace for the player, one entry per state: the traced iterations and,
    where recorded, the end state (pose and doors at T; no antibody, tau or flags)."""
    tr = scene.trace
    stalled = tr["stalled"].astype(bool)
    start = stall_starts(stalled)
    poses = [scene.pose_at(i) for i in range(scene.states)]
    extra = [-1] if scene.has_end else []
    flag = [0] if scene.has_end else []
    return {"id": scene.record["run_id"], "label": label, "system": scene.record.get("system"),
            "world": scene.record["world"], "t": _round([scene.time_at(i) for i in range(scene.states)], 2),
            "x": _round([p[0] for p in poses], 3), "y": _round([p[1] for p in poses], 3),
            "th": _round([p[2] for p in poses], 3), "chosen": tr["chosen"].astype(int).tolist() + extra,
            "alpha": tr["alpha"].astype(int).tolist() + extra, "dominant": tr["dominant"].astype(int).tolist() + extra,
            "tau": _round(tr["tau"], 2), "stalled": stalled.astype(int).tolist() + flag,
            "stallStart": start.astype(int).tolist() + flag, "collided": tr["collided"].astype(int).tolist() + flag,
            "end": scene.has_end, "completed": bool(scene.record.get("completed")),
            "doorClosedAt": scene.door_closed_at.astype(int).tolist(), "delta": scene.delta}


def interval_label(summary: Mapping[str, Any]) -> str:
    """``95 % interval``: the level of the summary's intervals (``intervals.confidence``)."""
    level = (summary.get("intervals") or {}).get("confidence")
    return f"{100 * float(level):g} % interval" if isinstance(level, (int, float)) else "interval"


def _cell(value: Any, digits: int, ci: Any = None, text: bool = False) -> str:
    raw = "" if value is None or (isinstance(value, float) and not np.isfinite(value)) else value
    shown = html.escape(fmt(value, digits))
    interval = fmt_interval(ci, digits)
    if interval is not None:
        shown += f' <span class="ci">{html.escape(interval)}</span>'
    cls = ' class="txt"' if text else ""
    return f'<td{cls} data-value="{html.escape(str(raw))}">{shown}</td>'


def table_html(rows: Sequence[Mapping[str, Any]], columns: Sequence[tuple[str, str]],
               digits: Mapping[str, int], table_id: str,
               text_keys: Sequence[str] = ("stage", "world", "system"), group: str | None = "stage") -> str:
    """A sortable table; each cell's raw value in ``data-value``, a ``KEY_ci`` pair shown after it.
    Sorting keeps the rows of each ``group`` column value (a stage: F is scored per stage)
    together, in their order, and sorts within each."""
    head = "".join(f'<th{" class=txt" if k in text_keys else ""} data-key="{html.escape(k)}">'
                   f'{html.escape(h)}</th>' for k, h in columns)
    body = []
    for r in rows:
        cells = "".join(_cell(r.get(k), digits.get(k, 1), r.get(k + CI_SUFFIX), k in text_keys)
                        for k, _ in columns)
        body.append(f"<tr>{cells}</tr>")
    grouped = f' data-group="{html.escape(group)}"' if group and any(k == group for k, _ in columns) else ""
    return (f'<table id="{table_id}" class="sortable"{grouped}><thead><tr>{head}</tr></thead>'
            f'<tbody>{"".join(body)}</tbody></table>')


def plot_files(out: Path, summary: Mapping[str, Any]) -> list[str]:
    """Every PNG under ``out/plots``, the report's own first, in its order."""
    listed = [p for p in summary.get("plots") or [] if (out / p).is_file() and p.endswith(".png")]
    extra = sorted(str(p.relative_to(out)) for p in (out / "plots").glob("*.png")) if (out / "plots").is_dir() else []
    return list(dict.fromkeys(listed + extra))


def _data_uri(path: Path) -> str:
    return "data:image/png;base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def sweep_runs(records: Sequence[Mapping[str, Any]], per_system: int) -> list[tuple[str, str]]:
    """(run_id, label) of the ``per_system`` fastest and slowest traced runs by T of each
    system over every cell of a sweep (F is scored per cell, T compares across cells)."""
    out: list[tuple[str, str]] = []
    seen: set[str] = set()
    if per_system <= 0:
        return out
    systems = list(dict.fromkeys(r["system"] for r in records))
    for system in systems:
        rs = sorted((r for r in records if r["system"] == system and r.get("trace")),
                    key=lambda r: (float(r["T"]), r["run_id"]))
        for r, which in [(r, "best") for r in rs[:per_system]] + [(r, "worst") for r in rs[::-1][:per_system]]:
            if r["run_id"] not in seen:
                seen.add(r["run_id"])
                out.append((r["run_id"], f"{system} {which} T = {float(r['T']):.0f}: {r['run_id']}"))
    return out


def _experiment_parts(summary: Mapping[str, Any]) -> list[str]:
    """The header, stage list and Tables 5 and 6 of one experiment's page."""
    parts = [f"<p>{summary.get('n_runs', 0)} runs. Reference system for Table 6: "
             f"{html.escape(str(summary.get('reference')))}.</p><ul>"]
    for st in summary.get("stages", []):
        parts.append(f"<li>stage {html.escape(str(st['stage']))} in {html.escape(str(st['world']))}: "
                     f"{st['n_runs']} runs, φ = {fmt(st.get('phi'), 3)}, mean F = {fmt(st.get('mean_F'), 1)}, "
                     f"bad runs: F ≥ {fmt(st.get('bad_threshold_F'), 1)}</li>")
    parts.append("</ul>")
    short = [r for r in summary.get("runs_planned") or [] if r["finished"] < r["planned"]]
    if short:
        done = sum(r["finished"] for r in summary["runs_planned"])
        planned = sum(r["planned"] for r in summary["runs_planned"])
        parts += [f'<p class="partial"><strong>Partial results: {done} of {planned} planned runs finished.</strong> '
                  "Stages and systems with fewer runs than planned:</p>",
                  table_html(short, [("stage", "Stage"), ("system", "System"), ("finished", "Finished"),
                                     ("planned", "Planned")], {}, "partial")]
    parts += ["<h2>Table 5: means of T, σ, F and μ, with % of good and bad runs</h2>",
              f"<p>Click a header to sort. Brackets: {interval_label(summary)}, where the summary has one.</p>",
              table_html(*table5_view(summary.get("table5") or [], summary.get("figure_headings")), "table5"),
              "<h2>Table 6: significance levels against the reference</h2>",
              f"<p>Test: {html.escape(str(summary.get('ttest', '')))}.</p>",
              table_html(labelled(summary.get("table6") or []), TABLE6_COLUMNS, TABLE6_DIGITS, "table6")]
    return parts


def sweep_columns(summary: Mapping[str, Any]) -> list[tuple[str, str]]:
    """The sweep table's columns: the axes, then sweep.csv's columns."""
    from arbiter_core.experiments.sweep import csv_columns
    from arbiter_core.views.sweep_report import SWEEP_HEADINGS
    named = {"stage": "Stage", "world": "World", "system": "System", **SWEEP_HEADINGS, **(summary.get("headings") or {})}
    columns = (*(summary.get("columns") or csv_columns()), *(summary.get("statistic_columns") or ()))
    return [(a["name"], a["name"]) for a in summary["sweep"]] + [(k, named.get(k, k)) for k in columns]


def _sweep_parts(summary: Mapping[str, Any]) -> list[str]:
    """The cells and the table of sweep.csv's rows of a sweep's page."""
    from arbiter_core.experiments.sweep import format_value
    from arbiter_core.views.sweep_report import SWEEP_DIGITS, figure_digits
    axes = [a["name"] for a in summary["sweep"]]
    rows = [{**r, **{a: format_value(r[a]) for a in axes}} for r in summary.get("rows") or []]
    return [f"<p>A sweep of {len(summary.get('cells') or [])} cells over "
            + ", ".join(f"{html.escape(a['name'])} ({html.escape(str(a['path']))}: "
                        f"{html.escape(', '.join(format_value(v) for v in a['values']))})" for a in summary["sweep"])
            + f"; {summary.get('n_runs', 0)} of {summary.get('planned_runs', 0)} planned runs recorded; "
            f"φ per {html.escape(str(summary.get('sweep_phi', 'cell')))}.</p>",
            "<h2>Cells: the rows of sweep.csv</h2>", "<p>Click a header to sort.</p>",
            table_html(rows, sweep_columns(summary), {**SWEEP_DIGITS, **figure_digits(summary.get("columns") or ())},
                       "sweep",
                       text_keys=("stage", "world", "system", *axes))]


def _player_parts(out: Path, meta: Mapping[str, Any], picks: Sequence[tuple[str, str]], what: str,
                  registry: Any | None) -> list[str]:
    """The canvas player over the runs ``picks`` (its data as inline JSON)."""
    worlds: dict[str, Any] = {}
    runs = []
    delta = 0.5
    for rid, label in picks:
        scene = load_run(out, rid, registry=registry)
        worlds.setdefault(scene.record["world"], world_json(scene))
        runs.append(run_json(scene, label))
        delta = scene.delta
    data = {"antibodies": list(meta.get("antibodies") or []), "antigens": list(meta.get("antigens") or []),
            "delta": delta, "worlds": worlds, "runs": runs}
    payload = json.dumps(data, separators=(",", ":")).replace("</", "<\\/")
    first = next(iter(worlds.values()))["bounds"]
    height = int(900 * max(0.2, min(2.0, (first[3] - first[1]) / max(first[2] - first[0], 1e-9)))) + 20
    return ["<h2>Runs</h2>",
            f"<p>{what} ({len(runs)}). Black squares: "
            "stall starts; red crosses: collisions; doors turn dark red once crossed.</p>",
            '<div id="player"><div class="controls"><select id="run-pick"></select>'
            '<button id="play" type="button">play</button>'
            '<label>speed <select id="speed"><option value="10">10x</option>'
            '<option value="20" selected>20x</option><option value="50">50x</option>'
            '<option value="100">100x</option></select></label>'
            '<input id="time-slider" type="range" min="0" max="0" value="0" step="1"></div>'
            f'<canvas id="maze" width="900" height="{height}"></canvas><div id="caption"></div></div>',
            f'<script type="application/json" id="arbiter-runs">{payload}</script>']


def build_html(out_dir: str | os.PathLike, summary: Mapping[str, Any], *, runs_per_system: int = 1,
               registry: Any | None = None) -> str:
    """The page's text (see the module docstring): an experiment's tables, or a sweep's
    table of cells; the plots; the players."""
    out = Path(out_dir)
    meta, records = load_output(out)
    traced = {r["run_id"] for r in records if r.get("trace")}
    name = html.escape(str(summary.get("experiment") or out.name))
    parts = [f"<h1>{name}</h1>"]
    prov = provenance_lines(summary.get("provenance"))
    if prov:
        parts.append('<ul class="provenance">' + "".join(f"<li>{html.escape(line)}</li>" for line in prov) + "</ul>")
    if summary.get("sweep"):
        parts += _sweep_parts(summary)
        picks = sweep_runs(records, runs_per_system)
        what = "The fastest and slowest runs by T of each system over all cells"
    else:
        parts += _experiment_parts(summary)
        picks = [(rid, label) for rid, label in chosen_runs(summary, runs_per_system) if rid in traced]
        what = "The best and worst runs by F of each system of the first stage"
    if picks:
        parts += _player_parts(out, meta, picks, what, registry)
    images = plot_files(out, summary)
    if images:
        parts.append("<h2>Plots</h2>")
        for rel in images:
            label = html.escape(Path(rel).stem)
            parts.append(f'<figure><img alt="{label}" src="{_data_uri(out / rel)}">'
                         f"<figcaption>{html.escape(rel)}</figcaption></figure>")
    scripts = f"<script>{SORT_JS}</script>" + (f"<script>{PLAYER_JS}</script>" if picks else "")
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f'<meta http-equiv="Content-Security-Policy" content="{CSP}">'
            '<meta name="viewport" content="width=device-width, initial-scale=1">'
            f"<title>{name}: report</title><style>{STYLE}</style></head><body>"
            + "\n".join(parts) + scripts + "</body></html>\n")


def write_html_report(out_dir: str | os.PathLike, summary: Mapping[str, Any] | None = None, *,
                      runs_per_system: int = 1, registry: Any | None = None) -> Path:
    """Write ``out_dir/report.html`` (from ``summary``, default: ``summary.json``); return its path."""
    out = Path(out_dir)
    if summary is None:
        from arbiter_core.errors import ArbiterInputError
        try:
            summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise ArbiterInputError(f"{out / 'summary.json'}: cannot read it ({exc}); run 'arbiter report {out}'") from None
    path = out / REPORT_FILE
    write_text(path, build_html(out, summary, runs_per_system=runs_per_system, registry=registry))
    return path
