"""Plan-aware future controls against held ones: does the vessel's own pilot in the twin pay?

    python bench/plan.py [--twins mariner-waypoint otter-waypoint ...] [--workers 2] [--out bench/results/plan.json]

For each twin: a ``plan`` twin is trained here (quick profile, seed 0, the same training missions
as the shipped twin; trained on the logged controls, its paper threshold on its plan forecasts)
and compared on the plan's *test* missions, never seen by a threshold, with:
  * ``causal``: the shipped quick twin (trained and scored with the last control held);
  * ``plan``: the plan twin, its pilot run on its forecast (causal: only what is known at t);
  * ``recorded``: the plan twin fed the logged future controls (it leaks the future: a reference,
    never a lead claim).
Per mode, ODDIT's statistic: AUROC and TNR@TPR95 against the point labels; the calibrated 1/h
decision fitted on the plan's validation missions (threshold and alarm logic, as the shipped twins'
stored decisions) and, on the test missions, event recall (an alarm inside the 120 s window),
median delay, and false-alarm episodes per hour on clean copies of the test missions.
Writes JSON; a benchmark, not a test.
"""
from __future__ import annotations

import argparse
import concurrent.futures as cf
import datetime as dt
import json
import multiprocessing as mp
import os
import platform
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

TWINS = {"mariner-waypoint": ("rq1",), "otter-waypoint": ("rq1", "rq3"), "mariner-zigzag": ("rq2",),
         "container-zigzag": ("rq2",), "remus100-waypoint": ("rq1", "rq3"), "npsauv-waypoint": ("rq1", "rq3"),
         "remus100-zigzag": ("rq2",)}


def _measure(scores, decision, clean, windows) -> dict:
    from oddit.eval import metrics as M
    from oddit.twin.thresholds import normal_hours

    out = {"auroc": M.auroc(scores["ood"], scores["score"]),
           "tnr_at_tpr95": M.tnr_at_tpr(scores["ood"], scores["score"])}
    hits, delays = 0, []
    for m, g in scores.groupby("mission"):
        on, end = windows[m]
        a = decision.alarm(g)
        d = M.detection_delay(g["t"].to_numpy(), a, on, end)
        if np.isfinite(d):
            hits += 1
            delays.append(d)
    a = decision.alarm(clean)
    fa = sum(M.alarm_episodes(g["t"].to_numpy(), a[clean["mission"].to_numpy() == m]) for m, g in clean.groupby("mission"))
    out.update(recall=hits / len(windows), median_delay_s=float(np.median(delays)) if delays else None,
               false_alarms_per_hour=fa / normal_hours(clean), clean_hours=normal_hours(clean),
               threshold=decision.threshold, logic=decision.logic.describe())
    return out


def run_one(name: str, profile: str = "quick") -> dict:
    import torch

    torch.set_num_threads(1)
    from oddit.eval.calibration import fit_decisions, stored_decisions
    from oddit.sim.scenario import Disturbance, make_plan
    from oddit.sim.simulate import simulate
    from oddit.twin import DigitalTwin
    from oddit.twin.installed import twins_dir

    shipped = DigitalTwin.load(twins_dir() / name)
    plan0 = make_plan("rq2" if shipped.maneuver == "zigzag" else "rq1", shipped.vessel, seed=0)
    started = time.perf_counter()
    twin = DigitalTwin(shipped.vessel, shipped.maneuver, profile=profile, future_controls="plan", seed=0,
                       current=shipped.current)
    twin.fit(simulate(plan0.train), scenarios=plan0.train)
    fit_s = time.perf_counter() - started
    started = time.perf_counter()
    dec = {**stored_decisions(shipped, twins_dir() / name, ("causal",), rule="calibrated", per_hour=1.0),
           **fit_decisions(twin, ("oddit",), ("plan", "recorded"), rule="calibrated", per_hour=1.0)}
    cal_s = time.perf_counter() - started
    result = {"twin": name, "vessel": twin.vessel, "maneuver": twin.maneuver, "plan_profile": profile,
              "plan_fit_seconds": round(fit_s, 1), "plan_calibration_seconds": round(cal_s, 1),
              "plan_threshold_paper": twin.threshold_, "plans": {}}
    for plan_name in TWINS[name]:
        p = make_plan(plan_name, twin.vessel, seed=0)
        test = p.test
        clean_sc = [replace(s, disturbance=Disturbance()) for s in test]
        data, clean = simulate(test), simulate(clean_sc)
        windows = {i: (s.onset(), s.onset() + s.disturbance.duration) for i, s in enumerate(test)}
        rows = {}
        for mode, tw in (("causal", shipped), ("plan", twin), ("recorded", twin)):
            t0 = time.perf_counter()
            s = tw.score(data, mode=mode, scenarios=test, threshold=np.inf)
            sc_s = time.perf_counter() - t0
            c = tw.score(clean, mode=mode, scenarios=clean_sc, threshold=np.inf)
            rows[mode] = {**_measure(s, dec[("oddit", mode)], c, windows), "score_seconds": round(sc_s, 1),
                          "test_hours": float(len(s) / 3600)}
        result["plans"][plan_name] = {"events": len(test), "modes": rows}
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--twins", nargs="+", default=list(TWINS), choices=list(TWINS))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--profile", default="quick", help="the plan twins' training profile (the shipped twins are quick)")
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "plan.json"))
    a = ap.parse_args(argv)
    run_all(run_one, a.twins, a.workers, a.out, {"detector": "oddit"}, [a.profile] * len(a.twins))
    return 0


def run_all(fn, twins: list[str], workers: int, out: str, about: dict, *more) -> None:
    """``fn(twin, *more)`` per twin in spawned worker processes, each result printed as it comes;
    the JSON (date, machine, the calibrated rule, ``about``, wall time, results) written to ``out``."""
    started = time.perf_counter()
    results = []
    with cf.ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as ex:
        for r in ex.map(fn, twins, *more):
            results.append(r)
            print(json.dumps(r), flush=True)
    doc = {"date": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
           "machine": {"platform": platform.platform(), "cpus": os.cpu_count()},
           "threshold_rule": "calibrated, 1 false-alarm episode per hour, fitted on validation",
           **about, "seconds": round(time.perf_counter() - started, 1), "results": results}
    Path(out).write_text(json.dumps(doc, indent=1))


if __name__ == "__main__":
    raise SystemExit(main())
