"""How complete a results directory is: the runs planned and finished per stage and system.

A stage's system is planned ``sum(runs)`` runs (one per initial paratope and replicate);
a ``best`` entry counts as the system chosen once its runs exist, and as
``best of {...} in STAGE`` while it is not chosen yet. :func:`completeness` gives the
rows, :func:`partial_lines` the note the reports print whenever some row's finished
count is below its planned one.
"""
from __future__ import annotations

from collections import Counter
from collections.abc import Mapping, Sequence
from typing import Any


def _best_label(entry: Mapping[str, Any]) -> str:
    among = entry.get("best")
    names = ", ".join(among) if isinstance(among, list) else str(among)
    return f"best of {{{names}}} in {entry.get('in')}"


def completeness(config: Mapping[str, Any], records: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """``{stage, system, planned, finished}`` per stage and system of ``config`` (the
    normalized configuration of ``experiment.json``), in the config's order."""
    finished = Counter((r.get("stage"), r.get("system")) for r in records)
    rows: list[dict[str, Any]] = []
    for stage in config.get("stages") or []:
        name = stage["name"]
        planned = sum(int(v) for v in (stage.get("runs") or {}).values())
        static = [e for e in stage.get("systems") or [] if isinstance(e, str)]
        chosen = [s for (st, s) in finished if st == name and s not in static]
        labels: list[str] = list(static)
        for entry in stage.get("systems") or []:
            if isinstance(entry, str):
                continue
            among = entry.get("best") if isinstance(entry.get("best"), list) else []
            pick = next((s for s in chosen if s in among and s not in labels), None)
            labels.append(pick if pick is not None else _best_label(entry))
        for label in dict.fromkeys(labels):
            rows.append({"stage": name, "system": label, "planned": planned,
                         "finished": finished.get((name, label), 0)})
    return rows


def is_partial(rows: Sequence[Mapping[str, Any]]) -> bool:
    """Whether some stage and system has fewer finished runs than planned."""
    return any(r["finished"] < r["planned"] for r in rows)


def partial_lines(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """A Markdown note and table of the rows short of their plan; none when complete."""
    if not is_partial(rows):
        return []
    done, planned = sum(r["finished"] for r in rows), sum(r["planned"] for r in rows)
    lines = [f"**Partial results: {done} of {planned} planned runs finished.** Stages and systems with "
             f"fewer runs than planned:", "", "| Stage | System | Finished | Planned |", "|---|---|---:|---:|"]
    lines += [f"| {r['stage']} | {r['system']} | {r['finished']} | {r['planned']} |"
              for r in rows if r["finished"] < r["planned"]]
    return lines + [""]
