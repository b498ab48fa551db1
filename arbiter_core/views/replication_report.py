"""The report of a replications run: the protocol as a distribution over seeds.

:func:`build_replication_report` reads a results directory written by an experiment with
``replications: K`` and writes, from :mod:`arbiter_core.results.replications`:

* ``report.md``: each stage's rank distribution (how often each learner is the best by
  mean F, its median rank), Tables 5 and 6 pooled over the replications, the power of the
  paper's design (how often each claim held at 12 runs per system, and how many runs per
  system it would need to hold in 80 % of resamples), then every replication's Tables 5 and 6;
* ``summary.json`` (all of it), ``ranks.csv``, ``table5.csv`` and ``table6.csv`` (pooled),
  ``power.csv``, ``replications_table5.csv`` and ``replications_table6.csv`` (one row per
  replication and system, the replication in the first column).
"""
from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from arbiter_core.experiments.metrics import CONFIDENCE, N_BOOT
from arbiter_core.experiments.provenance import provenance_lines
from arbiter_core.results import replications as reps_
from arbiter_core.results.declared import declared_figures
from arbiter_core.results.files import json_default, write_text
from arbiter_core.results.tables import (csv_text, interval_columns, markdown_table, statistic_names,
                                         table5_csv_keys, table5_markdown, table6_csv_keys, table6_csv_rows,
                                         table6_markdown)

RANK_COLUMNS = [("stage", "Stage"), ("system", "System"), ("replications", "Replications"),
                ("best", "Best"), ("best_pct", "Best (%)"), ("median_rank", "Median rank"),
                ("mean_rank", "Mean rank"), ("histogram_text", "Ranks (rank: replications)")]
POWER_COLUMNS = [("claim", "Claim"), ("held_text", "Held in (replications)"),
                 ("held_pct", "Held (%)"), ("resampled_text", "Resampled: held (%) at n runs per system"),
                 ("runs_needed_text", "Runs per system for 80 %")]


def replication_summary(meta: Mapping[str, Any], records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """Every number of the report (see the module), from the directory's metadata and records."""
    config = meta.get("config") or {}
    base = config.get("base") or {}
    stages = [(s["name"], s["world"]) for s in base.get("stages", [])]
    order = list((base.get("systems") or {}).keys())
    reference = base.get("reference") or (order[0] if order else None)
    baselines = list(meta.get("baselines", ()))
    rep_cfg = base.get("report") or {}
    conf, n_boot = rep_cfg.get("confidence", CONFIDENCE), rep_cfg.get("bootstrap", N_BOOT)
    seeds = {int(k): int(v) for k, v in (config.get("seeds") or {}).items()}
    by_rep = reps_.by_replication(r for r in records if r.get("stage") in {s for s, _ in stages})
    tables = reps_.replication_tables(by_rep, seeds, stages=stages, reference=reference, order=order,
                                      baselines=baselines, confidence=conf, n_boot=n_boot,
                                      figures=declared_figures(meta, base))
    rows = reps_.run_rows(tables, by_rep)
    seed = int(base.get("seed") or 0)
    claims = reps_.claims(tables, rows, reference, stages, baselines) if reference else []
    return {
        "experiment": meta.get("name"), "fingerprint": meta.get("fingerprint"), "provenance": meta.get("provenance"),
        "replications": int(config.get("replications") or len(by_rep)), "replications_run": sorted(by_rep),
        "runs_per_system": {s["name"]: sum((s.get("runs") or {}).values()) for s in base.get("stages", [])},
        "seeds": {str(k): v for k, v in seeds.items()}, "n_runs": len(rows), "reference": reference,
        "figure_headings": next((t["figure_headings"] for t in tables.values()), {}),
        "ranks": [r for st, _ in stages for r in reps_.rank_distribution(tables, st, baselines)],
        "table5": reps_.pooled_table5(rows, stages, order, seed=seed, baselines=baselines, confidence=conf,
                                      n_boot=n_boot),
        "table6": reps_.pooled_table6(rows, stages, reference, order, baselines) if reference else [],
        "power": reps_.power(claims, seed=seed),
        "power_method": (f"resampling: {reps_.POWER_RESAMPLES} draws of n runs per system, with replacement, from "
                         f"the runs pooled over the replications (each run's F with its own replication's phi); "
                         f"claims of Table 6 at {reps_.CLAIM_LEVEL:g} % (one-tailed Welch)"),
        "per_replication": {str(k): {"seed": seeds.get(k), "table5": t["table5"], "table6": t["table6"]}
                            for k, t in tables.items()},
    }


def build_replication_report(out: Path, meta: Mapping[str, Any], records: Sequence[Mapping[str, Any]], *,
                             run_wall_time: float | None = None,
                             runs_this_session: int | None = None) -> dict[str, Any]:
    """Write the report files of a replications directory (see the module); return the summary."""
    summary = replication_summary(meta, records)
    if run_wall_time is not None:
        summary["wall_time_s"] = round(run_wall_time, 2)
        summary["runs_this_session"] = runs_this_session
    write_text(out / "summary.json", json.dumps(summary, indent=2, default=json_default) + "\n")
    ranks = [_rank_row(r) for r in summary["ranks"]]
    write_text(out / "ranks.csv", csv_text(ranks, [k for k, _ in RANK_COLUMNS if k != "histogram_text"]
                                           + ["histogram_text"]))
    write_text(out / "table5.csv", csv_text(interval_columns(summary["table5"]), table5_csv_keys()
                                            + statistic_names(summary["table5"]) + ["replications"]))
    write_text(out / "table6.csv", csv_text(table6_csv_rows(summary["table6"]), table6_csv_keys()))
    power_rows = [_power_row(p) for p in summary["power"]]
    write_text(out / "power.csv", csv_text(power_rows, ["claim", "stage", "system", "metric", "held", "replications",
                                                        "held_pct", "runs_needed", "resampled_text"]))
    per5, per6 = [], []
    for k, t in summary["per_replication"].items():
        per5 += [{"replication": k, **r} for r in interval_columns(t["table5"])]
        per6 += [{"replication": k, **r} for r in table6_csv_rows(t["table6"])]
    write_text(out / "replications_table5.csv", csv_text(per5, ["replication", *table5_csv_keys(),
                                                                *statistic_names(per5)]))
    write_text(out / "replications_table6.csv", csv_text(per6, ["replication", *table6_csv_keys()]))
    write_text(out / "report.md", report_markdown(summary, ranks, power_rows))
    return summary


def _design(summary: Mapping[str, Any]) -> str:
    """The runs per system of each stage, as the replications ran them."""
    runs = summary.get("runs_per_system") or {}
    return "runs per system per replication: " + ", ".join(f"{k} {v}" for k, v in runs.items()) if runs \
        else "the file's runs per system"


def _rank_row(r: Mapping[str, Any]) -> dict[str, Any]:
    return {**r, "histogram_text": ", ".join(f"{k}: {v}" for k, v in r["histogram"].items())}


def _power_row(p: Mapping[str, Any]) -> dict[str, Any]:
    ci = p["held_pct_ci"]
    return {**p, "held_text": f"{p['held']} of {p['replications']}"
            + (f" [{ci[0]:.0f}, {ci[1]:.0f}] %" if ci else ""),
            "resampled_text": ", ".join(f"{n}: {v:.0f}" for n, v in p["resampled_pct"].items()),
            "runs_needed_text": str(p["runs_needed"]) if p["runs_needed"] is not None
            else f"more than {max(int(n) for n in p['resampled_pct'])}"}


def report_markdown(summary: Mapping[str, Any], ranks: Sequence[Mapping[str, Any]],
                    power_rows: Sequence[Mapping[str, Any]]) -> str:
    """report.md of a replications run (see the module)."""
    K, done = summary["replications"], len(summary["replications_run"])
    lines = [f"# {summary.get('experiment')}: the protocol over {K} seeds", "",
             f"{done} of {K} replications, {summary['n_runs']} runs; each replication is the whole protocol "
             "from its own seed (seeds in summary.json). Intervals are 95 % unless the file says otherwise.", "",
             *provenance_lines(summary.get("provenance")), "",
             "## Rank by mean F among the learners, per replication", "",
             "Baselines are not ranked. Rank 1 is the lowest mean F of the stage in that replication "
             "(ties share the better rank). All: [ranks.csv](ranks.csv).", "",
             markdown_table(ranks, RANK_COLUMNS, {"best_pct": 0, "median_rank": 1, "mean_rank": 2}),
             "## Table 5 pooled over the replications", "",
             "Every replication's runs together; each run's F uses its own replication's phi. The last "
             "column is how many replications ran the system in the stage. [table5.csv](table5.csv).", "",
             table5_markdown([{**r, "n": f"{r['n']} ({r['replications']} rep.)"} for r in summary["table5"]],
                             summary["figure_headings"]),
             "## Table 6 pooled over the replications", "",
             "One-tailed Welch test that the system's mean is greater (worse) than the reference's, on the "
             "pooled runs, as 100 (1 - p), and after Holm's correction. [table6.csv](table6.csv).", "",
             table6_markdown(summary["table6"]),
             "## The power of the paper's design", "",
             f"How often each claim held in the replications ({_design(summary)}), and "
             f"{summary['power_method']}. [power.csv](power.csv).", "",
             markdown_table(power_rows, POWER_COLUMNS, {"held_pct": 0}),
             "## Each replication", "",
             "[replications_table5.csv](replications_table5.csv), "
             "[replications_table6.csv](replications_table6.csv).", ""]
    for k, t in summary["per_replication"].items():
        lines += [f"### Replication {k} (seed {t['seed']})", "",
                  table5_markdown(t["table5"], summary["figure_headings"]),
                  table6_markdown(t["table6"])]
    return "\n".join(lines) + "\n"

