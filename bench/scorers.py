"""Scorers beyond the paper, chosen per twin on validation and then measured on test missions.

    python bench/scorers.py [--twins NAME ...] [--workers 2] [--out bench/results/scorers.json]

For every shipped quick twin (``--twins`` also takes the shipped standard ones), causal mode: ODDIT
(the paper's, the faithful row), ``oddit-norm`` (step errors normalised per horizon step),
``innovation`` (one-step chi-square with CUSUM), ``oddit-norm+pos`` (oddit-norm with the position
check), and ODDIT's, oddit-norm's and oddit-norm+pos's scores held over the last ``HOLD_S`` seconds
(``oddit+hold``, ``oddit-norm+hold``, ``oddit-norm+pos+hold``); on the twins the steering check
runs for (Mariner, container, Remus 100 zigzag) also ODDIT and oddit-norm with it (``oddit+steer``,
``oddit-norm+steer``, and both held), see ``oddit.twin.detectors``.  Each scorer's normal
statistics are fitted on the twin's training missions; the calibrated 1/h decision (threshold and
alarm logic) on the plan's validation missions.
The scorer *chosen* for a twin is the one with the best validation AUROC (then validation recall);
the test missions (never seen before) are only reported.  Per scorer and plan: AUROC and
TNR@TPR95 on the test missions, event recall and median delay at 1/h, false-alarm episodes per
hour on clean copies of the test missions.  Writes JSON; a benchmark, not a test.
"""
from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from oddit.twin.installed import twins_dir  # noqa: E402

SCORED = ("oddit", "oddit-norm", "innovation", "oddit+hold", "oddit-norm+hold", "oddit-norm+pos",
          "oddit-norm+pos+hold", "oddit+steer", "oddit-norm+steer", "oddit+steer+hold", "oddit-norm+steer+hold")
TWINS = {"mariner-waypoint": ("rq1",), "otter-waypoint": ("rq1", "rq3"), "mariner-zigzag": ("rq2",),
         "container-zigzag": ("rq2",), "remus100-waypoint": ("rq1", "rq3"), "npsauv-waypoint": ("rq1", "rq3"),
         "remus100-zigzag": ("rq2",), "otter-waypoint-unobserved": ("rq3",), "remus100-waypoint-unobserved": ("rq3",)}
DEFAULT = list(TWINS)                                             # the quick twins; --twins adds the standard ones
TWINS |= {f"{t}-standard": plans for t, plans in TWINS.items()                 # the standard twins installed
          if (twins_dir() / f"{t}-standard" / "manifest.json").is_file()}


def run_one(name: str, mode: str = "causal") -> dict:
    import torch

    torch.set_num_threads(1)
    from bench.plan import _measure
    from oddit.eval import metrics as M
    from oddit.eval.calibration import validation_events
    from oddit.sim.scenario import Disturbance, make_plan
    from oddit.sim.simulate import simulate
    from oddit.twin import DigitalTwin
    from oddit.twin.detectors import detectors_for, make_detector
    from oddit.twin.thresholds import tune_calibrated

    twin = DigitalTwin.load(twins_dir() / name)
    own = make_plan("rq2" if twin.maneuver == "zigzag" else "rq1", twin.vessel, seed=0)
    train = simulate(own.train)
    events = validation_events(twin, 0)
    normal, disturbed = simulate(own.validation_normal), simulate(events)
    windows = {i: (s.onset(), s.onset() + s.disturbance.duration) for i, s in enumerate(events)}
    f_train, f_norm, f_dist = (twin.forecasts(d, mode, sc) for d, sc in
                               ((train, own.train), (normal, own.validation_normal), (disturbed, events)))
    scored = detectors_for(SCORED, twin.vessel, twin.maneuver)       # "+steer" where the twin replays a rudder pilot
    dets, val = {}, {}
    for d in scored:
        det = make_detector(d, twin, mode).fit(train, f_train)
        rn, rd = det.raw_scores(normal, f_norm), det.raw_scores(disturbed, f_dist)
        dec = tune_calibrated(rn, rd, windows, 1.0)
        allv = np.r_[rd["score"].to_numpy(), rn["score"].to_numpy()]
        y = np.r_[rd["ood"].to_numpy(), np.zeros(len(rn))]
        hits = sum(np.isfinite(M.detection_delay(g["t"].to_numpy(), dec.alarm(g), *windows[m]))
                   for m, g in rd.groupby("mission"))
        val[d] = {"auroc": M.auroc(y, allv), "recall": hits / len(windows), "threshold": dec.threshold}
        dets[d] = (det, dec)
    chosen = max(scored, key=lambda d: (round(val[d]["auroc"], 3), val[d]["recall"]))
    result = {"twin": name, "mode": mode, "validation": val, "chosen": chosen, "plans": {}}
    for plan_name in TWINS[name]:
        test = make_plan(plan_name, twin.vessel, seed=0).test
        clean_sc = [replace(s, disturbance=Disturbance()) for s in test]
        data, clean = simulate(test), simulate(clean_sc)
        w = {i: (s.onset(), s.onset() + s.disturbance.duration) for i, s in enumerate(test)}
        fd, fc = twin.forecasts(data, mode, test), twin.forecasts(clean, mode, clean_sc)
        rows = {}
        for d, (det, dec) in dets.items():
            rows[d] = _measure(det.raw_scores(data, fd), dec, det.raw_scores(clean, fc), w)
        result["plans"][plan_name] = {"events": len(test), "scorers": rows}
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--twins", nargs="+", default=DEFAULT, choices=list(TWINS))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "scorers.json"))
    a = ap.parse_args(argv)
    from bench.plan import run_all

    run_all(run_one, a.twins, a.workers, a.out, {"mode": "causal"})
    return 0

if __name__ == "__main__":
    raise SystemExit(main())
