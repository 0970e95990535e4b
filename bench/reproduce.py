"""Reproduce benchmark: wall time of ``oddit reproduce`` (RQ1-RQ4 end to end) on this machine.

    python bench/reproduce.py [--small] [--workers N] [--profile quick|standard] [--detectors LIST]
                              [--db FILE] [--out bench/results/reproduce.json]

Runs the real CLI in a fresh DuckDB file, then reads back from the store how many missions and runs
it holds and the ODDIT AUROC per RQ and future-controls mode.  Target: <= 2 h for the quick
profile on the 2-core dev machine; ``--small`` is the demo/CI variant.  ``--detectors`` adds our
scorers (``oddit-norm``) beside the paper's four; ``by_detector`` then compares them.  ``--profile
standard`` scores with the shipped standard twins where there are any (quick ones elsewhere).  ``--db`` keeps
the results database (default: a temporary one), for ``oddit report --detector`` of the other detectors.
Writes JSON; not a test.
"""
from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from oddit.eval.report import run_table
from oddit.eval.store import Store

ROOT = Path(__file__).resolve().parents[1]
TARGET_S = {"full": 2 * 3600}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--small", action="store_true")
    ap.add_argument("--workers", type=int)
    ap.add_argument("--profile", choices=("quick", "standard"), default="quick",
                    help="the twins: quick, or standard where one is shipped (`oddit reproduce --profile`)")
    ap.add_argument("--detectors", help="comma list for `oddit reproduce --detectors` (default the paper's four)")
    ap.add_argument("--modes", help="comma list for `oddit reproduce --modes` (default causal,recorded)")
    ap.add_argument("--report-detector", default="oddit", help="whose tables the report and the summary hold")
    ap.add_argument("--out", default=None, help="default bench/results/reproduce[-small].json")
    ap.add_argument("--db", help="the DuckDB file to run into (kept; it must not exist yet); default a temporary one")
    a = ap.parse_args()
    variant = "small" if a.small else "full"
    out = Path(a.out or ROOT / "bench" / "results" / f"reproduce{'-small' if a.small else ''}.json")
    report = out.with_name(out.stem + "-report.md")      # the paper-style tables of this run, kept
    if a.db and Path(a.db).exists():
        ap.error(f"--db {a.db} exists already; name a new file")
    with tempfile.TemporaryDirectory() as tmp:
        db = Path(a.db) if a.db else Path(tmp) / "bench.duckdb"
        cmd = [sys.executable, "-m", "oddit", "reproduce", "--profile", a.profile, "--db", str(db),
               "--out", str(report), *(["--small"] if a.small else []),
               *(["--workers", str(a.workers)] if a.workers else []),
               *(["--detectors", a.detectors] if a.detectors else []),
               *(["--modes", a.modes] if a.modes else []), "--report-detector", a.report_detector]
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, cwd=ROOT, env={**os.environ, "PYTHONUNBUFFERED": "1"})
        wall = time.perf_counter() - t0
        store = Store(db)
        eid = int(store.experiments()["experiment_id"].max())
        runs = run_table(store, eid)
        own = runs[runs.detector == a.report_detector]
        auroc = own.groupby(["disturbance", "mode"])["auroc"].mean().round(4).reset_index().to_dict(orient="records")
        cols = [c for c in ("detected", "delay", "false_alarms_per_hour", "left_envelope", "warned_before_arrival",
                            "lead_before_arrival") if c in own]
        by_rule = (own.groupby(["disturbance", "mode", "rule", "current"])[cols].mean().round(4).reset_index()
                   .to_dict(orient="records"))
        result = {
            "benchmark": "reproduce", "variant": variant, "profile": a.profile,
            "date": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
            "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version()},
            "wall_s": round(wall, 1), "target_s": TARGET_S.get(variant), "missions": int(runs["mission"].nunique()),
            "runs": int(len(runs)), "detectors": sorted(runs.detector.unique()), "modes": sorted(runs["mode"].unique()),
            "seconds_per_mission": round(wall / max(runs["mission"].nunique(), 1), 2),
            "summary_detector": a.report_detector,
            "oddit_mean_auroc": auroc,    # of summary_detector (ODDIT unless --report-detector says otherwise)
            "oddit_by_rule": by_rule,     # detected, delay [s], false alarms/h, arrival shares, lead before arrival [s]
        }
        if a.detectors:                 # every detector side by side: AUROC, TNR@TPR95 and the calibrated decisions
            keys = ["disturbance", "mode", "current", "detector"]
            result["by_detector"] = (
                runs[runs.rule == "calibrated"].groupby(keys)[["auroc", "tnr_at_tpr95", *cols]].mean().round(4)
                .reset_index().to_dict(orient="records"))
        result["report"] = str(report.relative_to(ROOT)) if report.is_relative_to(ROOT) else str(report)
        store.close()
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=1))
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
