"""Alarm benchmark: what the installed twins' alarms are worth, per detector and threshold rule, on
missions no threshold has seen.

    python -m bench.alarms [--detectors oddit,recommended] [--clean-hours 20] [--out bench/results/alarms.json] [--quick]

For every installed causal twin and every detector of ``--detectors`` (default the paper's ODDIT and the
twin's recommended detector, named in every result), causal mode:
  * the ``paper`` decision (mean + 3 std of the training step errors, every exceedance an alarm) and
    the ``calibrated`` one (threshold and alarm logic fitted on the plan's *validation* missions,
    ``oddit.detect.decision``) for budgets of 0.25 .. 8 false alarms per hour; the 1/h one is the
    twin's stored decision (checked here against a refit);
  * on the plan's *test* missions (never used for any threshold): event recall (an alarm inside the
    120 s window), median detection delay, AUROC of the raw score against the ood label, and false
    alarm episodes per hour on at least ``--clean-hours`` of clean missions flown on test paths;
  * OOD arrival (``oddit.detect.envelope``): per event, when the true state first leaves its normal
    envelope; the share of events where it does, the share of those the alarm warned of at or
    before the arrival, the median lead before arrival (arrival - first alarm) with its n, and the
    median of lead - (arrival - onset): what the alarm gains over one at the onset itself (never
    positive: an alarm at the onset has the largest lead there is);
  * the curve of recall against false alarms per hour over the budgets.
Waypoint twins are measured on rq1 (sensor noise, a fresh sample every integration step: the
paper's) and, where the vessel sees a current, rq3 (measured Vc with 0.004 m/s noise; the
``-unobserved`` twins without Vc as an input); zigzag twins on rq2. Writes JSON; a benchmark, not
a test.
"""
from __future__ import annotations

import argparse
import concurrent.futures as cf
import json
import math
import multiprocessing as mp
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from bench.common import RESULTS, machine, now
from oddit.detect import registry as R
from oddit.detect.calibration import read_calibration
from oddit.detect.decision import normal_hours, tune_calibrated
from oddit.detect.envelope import arrival_time, lead_before_arrival
from oddit.eval import metrics as M
from oddit.eval.missions import validation_events
from oddit.sim.scenario import Disturbance, make_plan
from oddit.sim.simulate import simulate
from oddit.twin import DigitalTwin
from oddit.twin.installed import installed_twins, twins_dir
from oddit.vessels import get_vessel

BUDGETS = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)     # false-alarm episodes per hour for the calibrated rule
TARGET = {"false_alarms_per_hour_max": 1.0, "median_false_alarms_per_hour_max": 0.3}


def _scores(det, frame, scenarios):
    """The detector's raw scores of a frame of missions flown by ``scenarios`` (their plans only)."""
    fc = det.scorer.twin.forecasts(frame, "causal", scenarios) if det.scorer.needs_plan else None
    return det.scorer.score(frame, fc)


def _clean_hours(det, plan_name: str, hours: float) -> pd.DataFrame:
    """Clean missions no threshold has seen, until ``hours`` are scored: waypoint plans fly the test
    paths and further unseen paths (the generator's sequence after the training paths), zigzag plans
    repeat the test runs with new seeds (so new initial speeds, headings and switching headings)."""
    frames, got, k, twin = [], 0.0, 0, det.scorer.twin
    while got < hours and k < 10:
        if plan_name == "rq2":
            base = make_plan("rq2", twin.vessel, seed=1000 + k, zigzag_tests=1, n_val=0, zigzag_val=0).test
        else:
            n = 20 * (k + 1)
            base = make_plan(plan_name, twin.vessel, seed=0, n_test=n, n_val=0).test
            base = list({json.dumps(s.waypoints): s for s in base}.values())[n - 20:]   # 20 new paths per round
        clean_sc = [replace(s, disturbance=Disturbance()) for s in base]
        s = _scores(det, simulate(clean_sc), clean_sc).assign(mission=lambda d, k=k: d["mission"] + 10_000 * k)
        frames.append(s)
        got += normal_hours(s)
        k += 1
    return pd.concat(frames, ignore_index=True)


def _at(det, dec, disturbed: pd.DataFrame, onsets: dict, arrivals: dict, clean: pd.DataFrame) -> dict:
    det.set_decision(dec)
    alarm = pd.Series(det.decide(disturbed)["alarm"].to_numpy(), index=disturbed.index)
    clean_alarm = pd.Series(det.decide(clean)["alarm"].to_numpy(), index=clean.index)
    detected, delays, leads, beyond, warned = [], [], [], [], []
    for m, g in disturbed.groupby("mission"):
        onset = onsets[m]
        ev = M.event_metrics(g["t"], alarm[g.index], onset, onset + 120.0)
        detected.append(ev["detected"])
        if ev["detected"]:
            delays.append(ev["delay"])
        if math.isfinite(arrivals[m]):     # the state left its envelope: did the alarm come first?
            warned.append(ev["detected"] and ev["first_alarm"] <= arrivals[m])
            if ev["detected"]:
                leads.append(lead_before_arrival(ev["first_alarm"], arrivals[m]))
                beyond.append(leads[-1] - (arrivals[m] - onset))
    fa = sum(M.alarm_episodes(g["t"], clean_alarm[g.index], dec.logic.min_gap) for _, g in clean.groupby("mission"))
    return {"threshold": round(dec.threshold, 5), "alarm_logic": dec.logic.describe(),
            "recall": round(float(np.mean(detected)), 4),
            "median_delay_s": float(np.median(delays)) if delays else None,
            "false_alarms_per_hour": round(fa / normal_hours(clean), 3),
            "warned_before_arrival": round(float(np.mean(warned)), 4) if warned else None,
            "median_lead_before_arrival_s": float(np.median(leads)) if leads else None, "lead_n": len(leads),
            "median_lead_beyond_onset_alarm_s": float(np.median(beyond)) if beyond else None,
            # episodes alone hide an alarm that stays on: the share of clean seconds in alarm beside them
            "clean_time_in_alarm": round(float(clean_alarm.mean()), 4)}


def _arrivals(det, envelope, plan) -> tuple[pd.DataFrame, dict, dict]:
    test = simulate(plan.test)
    onsets = {i: s.onset() for i, s in enumerate(plan.test)}
    out = envelope.outside(test)
    arrivals = {i: arrival_time(g["t"], out[g.index], onsets[i], onsets[i] + 120.0) for i, g in test.groupby("mission")}
    return _scores(det, test, plan.test), onsets, arrivals


def measure_twin(name: str, n_test: int, clean_h: float, detectors: tuple[str, ...]) -> list[dict]:
    """Every plan and detector of one twin; its validation and clean hours are scored once per detector
    and shared by its plans (the clean missions of rq1 and rq3 are the same normal missions)."""
    from oddit.twin.inference import set_num_threads

    set_num_threads(1)                  # two twins in parallel on the two cores
    t0 = time.perf_counter()
    folder = twins_dir() / name
    twin = DigitalTwin.load(folder)
    cal = read_calibration(twin, folder, ("causal",))
    results = []
    for name_d in R.applicable_to(R.expand(detectors, cal.recommended), twin):
        results += _measure_detector(name, twin, cal, name_d, n_test, clean_h)
    for r in results:
        r["seconds_for_twin"] = round(time.perf_counter() - t0, 1)
    return results


def _measure_detector(name, twin, cal, detector, n_test, clean_h) -> list[dict]:
    det = cal.detector(detector, twin, "causal", "calibrated")
    if twin.current == "unobserved":
        plans = ["rq3"]                                   # the variant exists for the current spike
    else:
        plans = ["rq2"] if twin.maneuver == "zigzag" else ["rq1"] + (["rq3"] if get_vessel(twin.vessel).supports_current else [])
    base = make_plan("rq2" if twin.maneuver == "zigzag" else "rq1", twin.vessel, seed=0)   # what it was calibrated on
    val = _scores(det, simulate(base.validation_normal), base.validation_normal)
    events = validation_events(twin, 0)
    val_d = _scores(det, simulate(events), events)
    windows = {i: (s.onset(), s.onset() + s.disturbance.duration) for i, s in enumerate(events)}
    clean = _clean_hours(det, plans[0], clean_h)
    paper, stored = cal.decisions[("paper", detector, "causal")], cal.decisions[("calibrated", detector, "causal")]
    decisions = {f"calibrated_{b:g}_per_hour": tune_calibrated(val, val_d, windows, b) for b in BUDGETS}
    if decisions["calibrated_1_per_hour"] != stored:
        raise SystemExit(f"{name} {detector}: the stored calibrated decision {stored} is not what its validation gives: "
                         f"{decisions['calibrated_1_per_hour']}")
    results = []
    for plan_name in plans:
        zz = plan_name == "rq2"
        plan = make_plan(plan_name, twin.vessel, seed=0, n_test=n_test, zigzag_tests=5 if zz else 3)
        disturbed, onsets, arrivals = _arrivals(det, cal.envelope(twin), plan)
        rows = {"paper": _at(det, paper, disturbed, onsets, arrivals, clean)}
        rows.update({k: _at(det, dec, disturbed, onsets, arrivals, clean) for k, dec in decisions.items()})
        r = {"twin": name, "detector": detector, "recommended": detector == cal.recommended, "plan": plan_name,
             "mode": "causal", "current": twin.current,
             "test_missions": len(plan.test), "validation_normal_hours": round(normal_hours(val), 2),
             "clean_test_hours": round(normal_hours(clean), 2),
             "auroc": round(M.auroc(disturbed["ood"], disturbed["score"]), 4),
             "events_state_left_envelope": round(float(np.mean([math.isfinite(a) for a in arrivals.values()])), 4),
             "rules": rows}
        if plan_name == "rq1":          # the 1 Hz held-fix noise model beside the per-step one (half the paths)
            held = make_plan("rq1", twin.vessel, seed=0, n_test=max(n_test // 2, 1))
            held = replace(held, test=[replace(s, disturbance=replace(s.disturbance, rate_hz=1.0)) for s in held.test])
            d1, o1, a1 = _arrivals(det, cal.envelope(twin), held)
            r["sensor_noise_1hz"] = {"test_missions": len(held.test),
                                     "auroc": round(M.auroc(d1["ood"], d1["score"]), 4),
                                     "calibrated_1_per_hour": _at(det, stored, d1, o1, a1, clean),
                                     "paper": _at(det, paper, d1, o1, a1, clean)}
        results.append(r)
    return results


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clean-hours", type=float, default=20.0)
    ap.add_argument("--n-test", type=int, default=10, help="test paths per waypoint plan (default 10, the paper's)")
    ap.add_argument("--quick", action="store_true", help="two twins, 2 test paths, 2 clean hours (a smoke run)")
    ap.add_argument("--workers", type=int, default=2, help="twins measured in parallel (one torch thread each)")
    ap.add_argument("--twins", help="comma list of installed twins to measure (default all); their results replace "
                                    "those of the same twins in --out, the others are kept")
    ap.add_argument("--merge", nargs="+", metavar="JSON",
                    help="measure nothing: join the results of these earlier runs (one per twin) into --out")
    ap.add_argument("--detectors", default=f"{R.ODDIT},{R.RECOMMENDED}",
                    help="comma list of detectors or groups (default: the paper's ODDIT and each twin's recommended)")
    ap.add_argument("--out", default=str(RESULTS / "alarms.json"))
    a = ap.parse_args()
    if a.quick:
        a.clean_hours, a.n_test = 2.0, 2
    only = set(a.twins.split(",")) if a.twins else None
    names = [n for n, man in installed_twins() if man and man.get("future_controls") == "causal"
             and (not a.quick or n in ("otter-waypoint-quick", "mariner-zigzag-quick")) and (only is None or n in only)]
    detectors = tuple(x.strip() for x in a.detectors.split(",") if x.strip())
    results = []
    if only is not None and Path(a.out).exists():          # keep the other twins' results of an earlier run
        results = [r for r in json.loads(Path(a.out).read_text())["results"] if r["twin"] not in only]
    if a.merge:
        joined = {(r["twin"], r["detector"], r["plan"]): r for f in a.merge
                  for r in json.loads(Path(f).read_text())["results"]}
        names, results = [], list(joined.values())
    ctx = mp.get_context("spawn")
    with cf.ProcessPoolExecutor(max_workers=a.workers, mp_context=ctx) as pool:
        futures = {pool.submit(measure_twin, n, a.n_test, a.clean_hours, detectors): n for n in names}
        for fut in cf.as_completed(futures):
            for r in fut.result():
                results.append(r)
                print(r["twin"], r["detector"], r["plan"], json.dumps({k: (v["recall"], v["false_alarms_per_hour"])
                                                        for k, v in r["rules"].items()}), flush=True)
    results.sort(key=lambda r: (r["twin"], r["detector"], r["plan"]))
    summary = {}
    for kind in (R.ODDIT, "recommended"):             # the paper's ODDIT on every twin; each twin's recommended one
        rows = [r for r in results if (r["detector"] == R.ODDIT if kind == R.ODDIT else r["recommended"])]
        if not rows:
            continue
        per_twin = {r["twin"]: r["rules"] for r in rows}       # false alarms are the twin's: one value each
        summary[kind] = {rule: {"max_false_alarms_per_hour": max(v[rule]["false_alarms_per_hour"] for v in per_twin.values()),
                                "median_false_alarms_per_hour": float(np.median([v[rule]["false_alarms_per_hour"]
                                                                                 for v in per_twin.values()])),
                                "mean_recall": round(float(np.mean([r["rules"][rule]["recall"] for r in rows])), 4)}
                         for rule in ("calibrated_1_per_hour", "paper")}
        summary[kind]["detectors"] = sorted({r["detector"] for r in rows})
        at1 = summary[kind]["calibrated_1_per_hour"]
        summary[kind]["met"] = {"max": at1["max_false_alarms_per_hour"] <= TARGET["false_alarms_per_hour_max"],
                                "median": at1["median_false_alarms_per_hour"] <= TARGET["median_false_alarms_per_hour_max"]}
    out = {"benchmark": "alarms", "date": now(), "machine": machine(),
           "settings": {"clean_hours_min": a.clean_hours, "n_test": a.n_test, "budgets": BUDGETS, "seed": 0,
                        "detectors": list(detectors), "future_controls": "causal",
                        "sensor_noise": "a fresh sample every integration step (the paper's); rq1 also at 1 Hz held "
                                        "fixes on half the test paths (sensor_noise_1hz)",
                        "measured_current_noise_m_s": 0.004,
                        "calibrated_rule": "threshold for the budget at 95 % Poisson confidence on the validation "
                                           "normal hours, alarm logic chosen by validation recall"},
           "targets": TARGET, "summary": summary, "results": results}
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(out, indent=1, default=lambda x: None if isinstance(x, float) and math.isnan(x) else x) + "\n")
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
