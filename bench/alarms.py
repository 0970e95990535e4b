"""Alarm benchmark: what the shipped twins' alarms are worth, per threshold rule, on missions no
threshold has seen.

    python bench/alarms.py [--clean-hours 20] [--out bench/results/alarms.json] [--quick]

For every shipped twin, causal mode, ODDIT's statistic (the largest step error over the horizon):
  * the ``paper`` threshold (mean + 3 std of the training step errors) and ``calibrated`` thresholds
    fitted on the plan's *validation* normal missions for budgets of 0.25 .. 8 false alarms per hour;
  * on the plan's *test* missions (never used for any threshold): event recall (an alarm inside the
    120 s window), median detection delay, AUROC of the raw score against the ood label, and false
    alarm episodes per hour on at least ``--clean-hours`` of clean missions flown on test paths;
  * OOD arrival (``oddit.twin.envelope``): per event, when the true state first leaves its normal
    envelope; the share of events where it does, the share of those the alarm warned of at or
    before the arrival, and the median lead before arrival (arrival - first alarm);
  * the curve of recall against false alarms per hour over the budgets.
Waypoint twins are measured on rq1 (sensor noise) and, where the vessel sees a current, rq3; zigzag
twins on rq2. Writes JSON; a benchmark, not a test.
"""
from __future__ import annotations

import argparse
import datetime as dt
import json
import math
import os
import platform
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from oddit.eval import metrics as M  # noqa: E402
from oddit.eval.experiments import stored_thresholds  # noqa: E402
from oddit.sim.scenario import Disturbance, make_plan  # noqa: E402
from oddit.sim.simulate import simulate  # noqa: E402
from oddit.twin import DigitalTwin  # noqa: E402
from oddit.twin.envelope import StateEnvelope, arrival_time, lead_before_arrival  # noqa: E402
from oddit.twin.installed import installed_twins, twins_dir  # noqa: E402
from oddit.twin.thresholds import calibrated_threshold, normal_hours  # noqa: E402
from oddit.vessels import get_vessel  # noqa: E402

BUDGETS = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)     # false-alarm episodes per hour for the calibrated rule
TARGET = {"false_alarms_per_hour_max": 1.0, "median_false_alarms_per_hour_max": 0.3}


def _scores(twin, frame):
    return twin.score(frame, mode="causal")[["mission", "t", "score", *(["ood"] if "ood" in frame else [])]]


def _clean_hours(twin, plan_name: str, hours: float) -> pd.DataFrame:
    """Clean missions no threshold has seen, until ``hours`` are scored: waypoint plans fly the test
    paths and further unseen paths (the generator's sequence after the training paths), zigzag plans
    repeat the test runs with new seeds (so new initial speeds)."""
    frames, got, k = [], 0.0, 0
    while got < hours and k < 10:
        if plan_name == "rq2":
            base = make_plan("rq2", twin.vessel, seed=1000 + k, zigzag_tests=1, n_val=0, zigzag_val=0).test
        else:
            n = 20 * (k + 1)
            base = make_plan(plan_name, twin.vessel, seed=0, n_test=n, n_val=0).test
            base = list({json.dumps(s.waypoints): s for s in base}.values())[n - 20:]   # 20 new paths per round
        batch = simulate([replace(s, disturbance=Disturbance()) for s in base])
        s = _scores(twin, batch).assign(mission=lambda d, k=k: d["mission"] + 10_000 * k)
        frames.append(s)
        got += normal_hours(s)
        k += 1
    return pd.concat(frames, ignore_index=True)


def _at(threshold: float, disturbed: pd.DataFrame, onsets: dict, arrivals: dict, clean: pd.DataFrame) -> dict:
    detected, delays, leads, warned = [], [], [], []
    for m, g in disturbed.groupby("mission"):
        onset = onsets[m]
        ev = M.event_metrics(g["t"], (g["score"] > threshold).astype(int), onset, onset + 120.0)
        detected.append(ev["detected"])
        if ev["detected"]:
            delays.append(ev["delay"])
        if math.isfinite(arrivals[m]):     # the state left its envelope: did the alarm come first?
            warned.append(ev["detected"] and ev["first_alarm"] <= arrivals[m])
            if ev["detected"]:
                leads.append(lead_before_arrival(ev["first_alarm"], arrivals[m]))
    fa = sum(M.alarm_episodes(g["t"], (g["score"] > threshold).astype(int)) for _, g in clean.groupby("mission"))
    return {"threshold": round(threshold, 5), "recall": round(float(np.mean(detected)), 4),
            "median_delay_s": float(np.median(delays)) if delays else None,
            "false_alarms_per_hour": round(fa / normal_hours(clean), 3),
            "warned_before_arrival": round(float(np.mean(warned)), 4) if warned else None,
            "median_lead_before_arrival_s": float(np.median(leads)) if leads else None,
            # episodes alone hide an alarm that stays on: the share of clean seconds in alarm beside them
            "clean_time_in_alarm": round(float((clean["score"] > threshold).mean()), 4)}


def measure(name: str, twin, plan_name: str, n_test: int, clean_h: float) -> dict:
    t0 = time.perf_counter()
    zz = plan_name == "rq2"
    plan = make_plan(plan_name, twin.vessel, seed=0, n_test=n_test, zigzag_tests=5 if zz else 3)
    val = _scores(twin, simulate(plan.validation_normal))
    test = simulate(plan.test)
    disturbed = _scores(twin, test)
    onsets = {i: s.onset() for i, s in enumerate(plan.test)}
    envelope = StateEnvelope(twin.vessel).fit(simulate(plan.train))
    out = envelope.outside(test)
    arrivals = {i: arrival_time(g["t"], out[g.index], onsets[i], onsets[i] + 120.0) for i, g in test.groupby("mission")}
    clean = _clean_hours(twin, plan_name, clean_h)
    paper = float(stored_thresholds(twin, twins_dir() / name, ("causal",))[("oddit", "causal")])
    rows = {"paper": _at(paper, disturbed, onsets, arrivals, clean)}
    for b in BUDGETS:
        rows[f"calibrated_{b:g}_per_hour"] = _at(calibrated_threshold(val, b), disturbed, onsets, arrivals, clean)
    return {"twin": name, "plan": plan_name, "mode": "causal", "test_missions": len(plan.test),
            "validation_normal_hours": round(normal_hours(val), 2), "clean_test_hours": round(normal_hours(clean), 2),
            "auroc": round(M.auroc(disturbed["ood"], disturbed["score"]), 4),
            "events_state_left_envelope": round(float(np.mean([math.isfinite(a) for a in arrivals.values()])), 4),
            "rules": rows,
            "seconds": round(time.perf_counter() - t0, 1)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clean-hours", type=float, default=20.0)
    ap.add_argument("--n-test", type=int, default=10, help="test paths per waypoint plan (default 10, the paper's)")
    ap.add_argument("--quick", action="store_true", help="two twins, 2 test paths, 2 clean hours (a smoke run)")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "alarms.json"))
    a = ap.parse_args()
    if a.quick:
        a.clean_hours, a.n_test = 2.0, 2
    results = []
    for name, man in installed_twins():
        if not man or man.get("future_controls") != "causal" or (a.quick and name not in ("otter-waypoint", "mariner-zigzag")):
            continue
        twin = DigitalTwin.load(twins_dir() / name)
        plans = ["rq2"] if twin.maneuver == "zigzag" else ["rq1"] + (["rq3"] if get_vessel(twin.vessel).supports_current else [])
        for plan_name in plans:
            r = measure(name, twin, plan_name, a.n_test, a.clean_hours)
            results.append(r)
            print(name, plan_name, json.dumps({k: (v["recall"], v["false_alarms_per_hour"]) for k, v in r["rules"].items()}),
                  flush=True)
    at1 = [r["rules"]["calibrated_1_per_hour"]["false_alarms_per_hour"] for r in results]
    summary = {"calibrated_1_per_hour": {"max_false_alarms_per_hour": max(at1), "median_false_alarms_per_hour":
                                         float(np.median(at1)),
                                         "mean_recall": round(float(np.mean([r["rules"]["calibrated_1_per_hour"]["recall"]
                                                                             for r in results])), 4)},
               "paper": {"max_false_alarms_per_hour": max(r["rules"]["paper"]["false_alarms_per_hour"] for r in results),
                         "mean_recall": round(float(np.mean([r["rules"]["paper"]["recall"] for r in results])), 4)}}
    summary["met"] = {"max": summary["calibrated_1_per_hour"]["max_false_alarms_per_hour"] <= TARGET["false_alarms_per_hour_max"],
                      "median": summary["calibrated_1_per_hour"]["median_false_alarms_per_hour"]
                      <= TARGET["median_false_alarms_per_hour_max"]}
    out = {"benchmark": "alarms", "date": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
           "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version()},
           "settings": {"clean_hours_min": a.clean_hours, "n_test": a.n_test, "budgets": BUDGETS, "seed": 0,
                        "statistic": "ODDIT, max step error over the 60 s horizon, causal future controls"},
           "targets": TARGET, "summary": summary, "results": results}
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(out, indent=1, default=lambda x: None if isinstance(x, float) and math.isnan(x) else x) + "\n")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
