"""Reproduce benchmark: wall time of ``oddit reproduce`` (RQ1-RQ4 end to end) on this machine.

    python -m bench.reproduce [--small] [--workers N] [--profile recommended|quick|standard] [--detectors LIST]
                              [--report-detector NAME] [--world paper|realistic] [--vessels LIST] [--db FILE]
                              [--eval-seeds 0,1,2] [--out bench/results/reproduce.json]

Runs the real CLI in a fresh DuckDB file, then reads back from the store how many missions and runs
it holds and, for ``--report-detector`` (default each twin's recommended detector; every key and row
names it), the AUROC per RQ and future-controls mode and the event figures per rule: recall, delay,
false alarms per hour over the distinct clean hours (stated), leads as medians with n.  Target: <= 2 h
on the 2-core dev machine; ``--small`` is the demo/CI variant.  ``--detectors`` (default the paper's four
and the recommended) sets what is scored; ``by_detector`` compares them.  ``--profile`` picks the twins
(default the installed one validation ranks best per vessel and manoeuvre).  ``--db`` keeps the results
database (default: a temporary one), for ``oddit report --detector`` of the other detectors.
``--eval-seeds`` repeats the reproduction over evaluation seeds (fresh test missions, the same twins and
calibrations; ``oddit reproduce --eval-seed``) and adds ``across_eval_seeds``: per cell each seed's mean
AUROC, their median, and a 95 % bootstrap interval over the pooled missions (and, where a cell holds several
magnitudes or zigzag angles, the mean AUROC per magnitude and per angle over every seed: the sensor cells'
multiples of nominal beside the paper's sigma rows, the rudder cells' zigzag angles beside its 10-30 deg
columns); recall, false alarms per hour over every seed's distinct clean hours with a 95 % interval that
resamples those missions (``report.rate_interval``), and median leads with n.  Writes JSON; not a test.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.common import RESULTS, ROOT, machine, now
from oddit.detect import registry as R
from oddit.eval.report import (bootstrap_interval, distinct_clean_missions, distinct_false_alarms, rate_interval,
                               run_table, runs_of)
from oddit.eval.store import Store

TARGET_S = {"full": 2 * 3600}
EVENT = ("detected", "delay", "left_envelope", "warned_before_arrival")
LEADS = ("lead", "lead_before_arrival", "lead_beyond_onset_alarm")


def _events(g):
    """Event figures of one cell: means, false alarms over the distinct clean hours, median leads with n."""
    import pandas as pd

    row = {c: round(float(g[c].mean()), 4) for c in EVENT if c in g}
    row.update({k: round(float(v), 4) for k, v in distinct_false_alarms(g).items()})
    for c in LEADS:
        if c in g:
            row[f"{c}_median"], row[f"{c}_n"] = float(g[c].median()) if g[c].notna().any() else None, int(g[c].count())
    if "detector" in g:                   # not where the cell is one detector's (it is in the keys then)
        row["detector"] = ", ".join(sorted(set(g["detector"])))
    return pd.Series(row)


def seed_runs(store, eids: list[int]):
    """The runs of one evaluation seed's experiments (one per vessel or group of vessels run with it),
    ``mission`` numbered through them (each experiment numbers its own from 0)."""
    import pandas as pd

    parts = [run_table(store, e) for e in eids]
    runs = pd.concat(parts, ignore_index=True)
    start = 0
    for e, p in zip(eids, parts):              # experiment ids ascending: a stable numbering
        runs.loc[runs["experiment_id"] == e, "mission"] += start
        start += int(p["mission"].max()) + 1
    return runs


def summarize(store, eids: list[int], detector: str) -> dict:
    """The figures of one evaluation seed's experiments: ``detector``'s AUROC and event figures per cell,
    every detector's side by side under the calibrated rule; every row names its detector."""
    runs = seed_runs(store, eids)
    own, who = runs_of(runs, detector)
    auroc = (own.groupby(["disturbance", "mode", "vessel", "detector"])["auroc"].mean().round(4).reset_index()
             .to_dict(orient="records"))
    by_rule = (own.groupby(["disturbance", "mode", "rule", "current"], observed=True)
               .apply(_events, include_groups=False).reset_index().to_dict(orient="records"))
    keys = ["disturbance", "mode", "current", "detector"]     # every detector side by side, calibrated rule
    cal = runs[runs.rule == "calibrated"]
    side = (cal.groupby(keys)[["auroc", "tnr_at_tpr95"]].mean().round(4)
            .join(cal.groupby(keys).apply(_events, include_groups=False)).reset_index().to_dict(orient="records"))
    return {"missions": int(runs["mission"].nunique()), "runs": int(len(runs)),
            "detectors": sorted(runs.detector.unique()), "modes": sorted(runs["mode"].unique()),
            "twins": sorted(runs["twin"].unique()), "summary_detector": who,
            "mean_auroc": auroc,        # of summary_detector, each row naming its detector
            "by_rule": by_rule,         # detected, delay [s], false alarms/h over distinct clean hours, median leads [s]
            "by_detector": side}


def _seeded_runs(store, eids: dict[int, list[int]], detector: str):
    """``detector``'s runs of every evaluation seed's experiments (``eids``: seed -> experiments), with an
    ``eval_seed`` column; the calibrated rule's where it was run."""
    import pandas as pd

    runs = pd.concat([runs_of(seed_runs(store, e), detector)[0].assign(eval_seed=k) for k, e in eids.items()],
                     ignore_index=True)
    return runs[runs["rule"] == "calibrated"] if "calibrated" in set(runs["rule"]) else runs


def _false_alarms_over_seeds(g) -> tuple[float | None, float, list | None]:
    """(false alarms per hour, clean hours, its 95 % interval with the distinct clean missions resampled)
    of runs over evaluation seeds: each seed's distinct clean missions (``distinct_false_alarms``), the
    seeds' missions all counted (each seed draws new ones)."""
    import numpy as np
    import pandas as pd

    fa = [distinct_false_alarms(s) for _, s in g.groupby("eval_seed")]
    hours = float(np.nansum([f["clean_hours"] for f in fa]))
    alarms = float(np.nansum([f["false_alarms_per_hour"] * f["clean_hours"] for f in fa]))
    ci = None
    if {"false_alarms_clean", "clean_hours", "clean_mission"} <= set(g.columns):
        once = pd.concat([distinct_clean_missions(s) for _, s in g.groupby("eval_seed")])
        lo, hi = rate_interval(once["false_alarms_clean"], once["clean_hours"])
        ci = None if np.isnan(lo) else [round(lo, 4), round(hi, 4)]
    return (round(alarms / hours, 4) if hours else None), round(hours, 2), ci


def across_eval_seeds(store, eids: dict[int, list[int]], detector: str) -> list[dict]:
    """Per (disturbance, mode, vessel, current, detector) cell over evaluation seeds (``eids``: seed ->
    experiments; current: the RQ3 twin variant, observed elsewhere)."""
    runs = _seeded_runs(store, eids, detector)
    out = []
    keys = ["disturbance", "mode", "vessel", "current", "detector"]
    runs["current"] = runs["current"].fillna("observed") if "current" in runs else "observed"
    for key, g in runs.groupby(keys, observed=True):
        per_seed = g.groupby("eval_seed")["auroc"].mean()
        lo, hi = bootstrap_interval(g["auroc"])
        rate, hours, rate_ci = _false_alarms_over_seeds(g)
        row = dict(zip(keys, key))
        row.update({"eval_seeds": sorted(int(k) for k in per_seed.index), "missions": int(len(g)),
                    "auroc_by_seed": [round(float(x), 4) for x in per_seed], "auroc_median": round(float(per_seed.median()), 4),
                    "auroc_ci95": [round(lo, 4), round(hi, 4)],
                    "detected": round(float(g["detected"].mean()), 4) if "detected" in g else None,
                    "false_alarms_per_hour": rate, "false_alarms_per_hour_ci95": rate_ci, "clean_hours": hours})
        if "magnitude" in g and g["magnitude"].nunique() > 1:   # the sensor cells: one figure per multiple of nominal
            row["auroc_by_magnitude"] = {f"{m:g}": round(float(a), 4)
                                         for m, a in g.groupby("magnitude")["auroc"].mean().items()}
        if "delta_deg" in g and g["delta_deg"].nunique() > 1:   # the zigzag cells: one figure per zigzag angle [deg]
            row["auroc_by_zigzag_deg"] = {f"{d:g}": round(float(a), 4)
                                          for d, a in g.groupby("delta_deg")["auroc"].mean().items()}
        for c in LEADS:
            if c in g:
                row[f"{c}_median"] = float(g[c].median()) if g[c].notna().any() else None
                row[f"{c}_n"] = int(g[c].count())
        out.append(row)
    return out


def false_alarms_by_twin(store, eids: dict[int, list[int]], detector: str) -> list[dict]:
    """Per twin, false alarms per hour under the calibrated rule over every clean mission it met in any
    cell of any evaluation seed, each distinct mission counted once per seed (``distinct_false_alarms``)."""
    runs = _seeded_runs(store, eids, detector)
    out = []
    for twin, g in runs.groupby("twin"):
        rate, hours, rate_ci = _false_alarms_over_seeds(g)
        out.append({"twin": twin, "detector": ", ".join(sorted(set(g["detector"]))),
                    "eval_seeds": sorted(int(k) for k in g["eval_seed"].unique()),
                    "false_alarms_per_hour": rate, "false_alarms_per_hour_ci95": rate_ci, "clean_hours": hours})
    return out


SIDE_DETECTORS = (R.ODDIT, R.REACTIVE, *R.MODEL_BASED)    # reported beside the summary detector, where run


def seeded_figures(store, eids: dict[int, list[int]], detector: str, side: tuple[str, ...] = SIDE_DETECTORS) -> dict:
    """The figures over evaluation seeds: per cell for ``detector`` and for each side detector (``side``)
    that was run, and per twin the false alarms over all its distinct clean hours."""
    ran = set().union(*(seed_runs(store, e)["detector"] for e in eids.values()))
    return {"across_eval_seeds": across_eval_seeds(store, eids, detector),
            "across_eval_seeds_by_detector": {d: across_eval_seeds(store, eids, d) for d in side if d in ran},
            "false_alarms_by_twin": false_alarms_by_twin(store, eids, detector)}


def experiments_by_seed(store, since: int = 0) -> dict[int, list[int]]:
    """Evaluation seed -> its experiments: for each vessel, plan and current variants, the last stored
    experiment run with that seed (its config's ``eval_seed``, 0 if none), so that vessels, plans and
    variants run apart add up and a rerun replaces the earlier one.  ``since``: only experiments from that
    id on (a batch run with other twins than the database's earlier ones, summarized apart)."""
    last: dict[tuple, int] = {}
    experiments = store.experiments().sort_values("experiment_id")
    for _, e in experiments[experiments["experiment_id"] >= since].iterrows():
        config = json.loads(e["config"])
        for v in config.get("vessels") or ["all"]:
            key = (int(config.get("eval_seed", 0) or 0), v, config.get("plan"), tuple(config.get("currents") or ()))
            last[key] = int(e["experiment_id"])
    out: dict[int, set[int]] = {}
    for (k, *_), eid in last.items():
        out.setdefault(k, set()).add(eid)
    return {k: sorted(v) for k, v in sorted(out.items())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--small", action="store_true")
    ap.add_argument("--workers", type=int)
    ap.add_argument("--profile", choices=("recommended", "quick", "standard"), default="recommended",
                    help="the twins (`oddit reproduce --profile`): recommended (default), or one profile's")
    ap.add_argument("--detectors", help="comma list for `oddit reproduce --detectors` (default paper,recommended)")
    ap.add_argument("--modes", help="comma list for `oddit reproduce --modes` (default causal,recorded)")
    ap.add_argument("--report-detector", default="recommended", help="whose tables the report and the summary hold")
    ap.add_argument("--world", choices=("paper", "realistic"), default="paper",
                    help="`oddit reproduce --world` (default paper)")
    ap.add_argument("--vessels", help="comma list for `oddit reproduce --vessel` (default all)")
    ap.add_argument("--out", default=None, help="default bench/results/reproduce[-small].json")
    ap.add_argument("--eval-seeds", help="comma list of evaluation seeds (`oddit reproduce --eval-seed`; default 0)")
    ap.add_argument("--db", help="the DuckDB file to run into (kept; it must not exist yet); default a temporary one")
    ap.add_argument("--summarize", metavar="DB", help="run nothing: summarize this results database (a kept --db) "
                                                     "into --out, per evaluation seed the last experiment of each vessel")
    ap.add_argument("--side-detectors", default=",".join(SIDE_DETECTORS), metavar="LIST",
                    help="with --summarize: the detectors reported beside the summary one over evaluation seeds, "
                         f"where run (default {','.join(SIDE_DETECTORS)}; e.g. add the detector a change replaced)")
    ap.add_argument("--since-experiment", type=int, default=0, metavar="ID",
                    help="with --summarize: only the experiments from ID on (e.g. those run after the twins were "
                         "trained again)")
    a = ap.parse_args()
    if a.summarize:
        store = Store(a.summarize, read_only=True)
        eids = experiments_by_seed(store, a.since_experiment)
        if not eids:
            ap.error(f"{a.summarize} holds no experiment from id {a.since_experiment} on")
        result = {"benchmark": "reproduce", "summarized_from": a.summarize, "date": now(), "machine": machine(),
                  **({"since_experiment": a.since_experiment} if a.since_experiment else {}),
                  **summarize(store, eids[min(eids)], a.report_detector), "eval_seeds": list(eids)}
        if len(eids) > 1:
            result["by_eval_seed"] = {str(k): summarize(store, e, a.report_detector) for k, e in eids.items()}
            result.update(seeded_figures(store, eids, a.report_detector, tuple(a.side_detectors.split(","))))
        Path(a.out or RESULTS / "reproduce.json").write_text(json.dumps(result, indent=1) + "\n")
        return
    variant = "small" if a.small else "full"
    out = Path(a.out or ROOT / "bench" / "results" / f"reproduce{'-small' if a.small else ''}.json")
    report = out.with_name(out.stem + "-report.md")      # the paper-style tables of this run, kept
    if a.db and Path(a.db).exists():
        ap.error(f"--db {a.db} exists already; name a new file")
    with tempfile.TemporaryDirectory() as tmp:
        db = Path(a.db) if a.db else Path(tmp) / "bench.duckdb"
        seeds = [int(k) for k in a.eval_seeds.split(",")] if a.eval_seeds else [0]
        cmd = [sys.executable, "-m", "oddit", "reproduce", "--profile", a.profile, "--db", str(db),
               *(["--small"] if a.small else []),
               *(["--workers", str(a.workers)] if a.workers else []),
               *(["--detectors", a.detectors] if a.detectors else []),
               *(["--modes", a.modes] if a.modes else []), "--report-detector", a.report_detector,
               "--world", a.world, *[x for v in (a.vessels.split(",") if a.vessels else []) for x in ("--vessel", v)]]
        t0 = time.perf_counter()
        eids = {}
        for k in seeds:                      # one experiment per evaluation seed, in one database
            rep = report if k == seeds[0] else report.with_name(f"{report.stem}-eval{k}.md")
            subprocess.run([*cmd, "--out", str(rep), "--eval-seed", str(k)], check=True, cwd=ROOT,
                           env={**os.environ, "PYTHONUNBUFFERED": "1"})
            with Store(db, read_only=True) as s:
                eids[k] = [int(s.experiments()["experiment_id"].max())]
        wall = time.perf_counter() - t0
        store = Store(db)
        eid = eids[seeds[0]]
        summary = summarize(store, eid, a.report_detector)
        result = {"benchmark": "reproduce", "variant": variant, "profile": a.profile, "world": a.world,
                  "vessels": a.vessels.split(",") if a.vessels else "all", "date": now(),
                  "machine": machine(), "wall_s": round(wall, 1), "target_s": TARGET_S.get(variant),
                  "seconds_per_mission": round(wall / max(summary["missions"], 1), 2), **summary}
        result["report"] = str(report.relative_to(ROOT)) if report.is_relative_to(ROOT) else str(report)
        result["eval_seeds"] = seeds                     # the figures above are the first seed's
        if len(seeds) > 1:
            result["by_eval_seed"] = {str(k): summarize(store, e, a.report_detector) for k, e in eids.items()}
            result.update(seeded_figures(store, eids, a.report_detector))
        store.close()
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1))
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
