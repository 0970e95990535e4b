"""Threshold studio speed: stored ODDIT traces decided again, as the Compare page does.

    python -m bench.studio [--runs 200] [--out bench/results/studio.json]

A temporary DuckDB file holds ``--runs`` one-hour ODDIT runs (synthetic scores: noise, a few
false bumps before the onset, a response after it; the figures measure speed, not detection).
Times loading their traces and one studio update (the budget's threshold, every run decided, the
trade-off curve of 25 thresholds) with the 3-of-5 alarm logic. Target (issue 12): <= 2 s.
"""
from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import platform
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from bench.common import ROOT
from oddit.detect.decision import AlarmLogic
from oddit.detect.registry import ODDIT
from oddit.eval import studio
from oddit.eval.report import run_table
from oddit.eval.store import RunRecord, Store


def _run(rng, i: int, n: int = 3600, onset: float = 1800.0) -> RunRecord:
    t = np.arange(n, dtype=float)
    s = 0.3 + 0.05 * rng.standard_normal(n)
    for b in rng.integers(0, int(onset) - 20, 2):
        s[b:b + int(rng.integers(2, 12))] += rng.uniform(0.5, 1.2)
    s[int(onset):int(onset) + 120] += rng.uniform(0.4, 2.0)
    trace = pd.DataFrame({"t": t, "score": s, "threshold": 1.0, "alarm": (s > 1.0).astype(int),
                          "ood": ((t >= onset) & (t < onset + 120)).astype(int), "x": 0.0, "y": 0.0, "z": np.nan,
                          "psi": 0.0})
    ev = {"onset": onset, "end": onset + 120, "first_alarm": np.nan, "delay": np.nan, "lead": np.nan,
          "detected": False, "arrival": onset + float(rng.integers(10, 90))}
    now = pd.Timestamp.now(tz="UTC")
    return RunRecord(None, i, "otter", "waypoint", "current", 1.0, ODDIT, "causal", "otter-waypoint-quick", "quick", i,
                     {"vessel": "otter"}, {"auroc": 0.5, "threshold": 1.0}, [ev], trace, now, now, rule="paper",
                     current="observed")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "studio.json"))
    a = ap.parse_args()
    rng = np.random.default_rng(0)
    logic = AlarmLogic(3, 5)
    with tempfile.TemporaryDirectory() as tmp, Store(Path(tmp) / "studio.duckdb") as st:
        eid = st.create_experiment("studio bench", "sweep", {})
        st.save_runs([_run(rng, i) for i in range(a.runs)])
        st.finish_experiment(eid)
        runs = run_table(st, None)
        t0 = time.perf_counter()
        sr = studio.load_runs(st, runs, ODDIT)
        t1 = time.perf_counter()
        updates = []
        for budget in (1.0, 0.5, 2.0):
            u0 = time.perf_counter()
            thr = studio.threshold_for_budget(sr, budget, logic)
            summ = studio.summary(studio.decide(sr, thr, logic), sr.normal_hours)
            studio.tradeoff(sr, logic)
            updates.append(round(time.perf_counter() - u0, 3))
    result = {"benchmark": "studio", "date": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
              "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version()},
              "runs": a.runs, "samples": int(sum(len(x) for x in sr.t)), "logic": logic.describe(),
              "load_traces_s": round(t1 - t0, 3), "update_s": updates, "last_summary": summ,
              "target_s": 2.0, "met": max(updates) + (t1 - t0) <= 2.0}
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
