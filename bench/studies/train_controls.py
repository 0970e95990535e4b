"""Held or logged training controls for a causal twin (``Profile.train_controls``), on validation only.

    python -m bench.studies.train_controls [--twins NAME ...] [--workers 2] [--out bench/results/train_controls.json]

Per twin: the shipped quick twin (trained with the last control held, as it is scored) against a
quick twin trained here on the logged controls (seed 0, the same training missions), both scored
causal.  On the plan's *validation* missions (normal ones and the calibration's disturbed ones; the
test missions are never read): ODDIT's and oddit-norm's AUROC, and event recall at their calibrated
1/h decision fitted there.  Writes JSON; a benchmark, not a test.
"""
from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np

from bench.common import RESULTS, run_all
from oddit.detect import registry as R
from oddit.detect.scorers import StepNormalizedScorer

# the shipped quick twins (folders under data/twins)
TWINS = ("mariner-zigzag-quick", "container-zigzag-quick", "remus100-zigzag-quick", "mariner-waypoint-quick",
         "remus100-waypoint-quick", "npsauv-waypoint-quick", "otter-waypoint-quick")
NORM = next(n for n in R.SCORERS if R.scorer_class(n) is StepNormalizedScorer)   # ODDIT's step-normalised variant
SCORED = (R.ODDIT, NORM)


def run_one(name: str) -> dict:
    import torch

    torch.set_num_threads(1)
    from oddit.detect.decision import tune_calibrated
    from oddit.detect.detector import make_detector
    from oddit.eval import metrics as M
    from oddit.eval.missions import validation_events
    from oddit.sim.scenario import make_plan
    from oddit.sim.simulate import simulate
    from oddit.twin import DigitalTwin
    from oddit.twin.inference import set_num_threads
    from oddit.twin.installed import twins_dir
    from oddit.twin.profiles import PROFILES

    set_num_threads(1)

    held = DigitalTwin.load(twins_dir() / name)
    plan = make_plan("rq2" if held.maneuver == "zigzag" else "rq1", held.vessel, seed=0)
    train = simulate(plan.train)
    started = time.perf_counter()
    logged = DigitalTwin(held.vessel, held.maneuver, profile=replace(PROFILES["quick"], train_controls="logged"),
                         seed=0).fit(train)
    fit_s = time.perf_counter() - started
    events = validation_events(held, 0)
    normal, disturbed = simulate(plan.validation_normal), simulate(events)
    windows = {i: (s.onset(), s.onset() + s.disturbance.duration) for i, s in enumerate(events)}
    out = {"twin": name, "logged_fit_seconds": round(fit_s, 1), "validation_events": len(events),
           "event_kinds": sorted({s.disturbance.kind for s in events}),
           "validation_normal_hours": round(len(normal) / 3600, 2)}
    for label, tw in (("held", held), ("logged", logged)):
        ft, fn, fd = (tw.forecasts(d, "causal") for d in (train, normal, disturbed))
        rows = {}
        for d in SCORED:
            det = make_detector(d, tw, "causal").fit(train, ft)
            rn, rd = det.scorer.score(normal, fn), det.scorer.score(disturbed, fd)
            decided = det.set_decision(tune_calibrated(rn, rd, windows, 1.0)).decide(rd)
            hits = sum(np.isfinite(M.detection_delay(g["t"].to_numpy(), g["alarm"].to_numpy(), *windows[m]))
                       for m, g in decided.groupby("mission"))
            y = np.r_[rd["ood"].to_numpy(), np.zeros(len(rn))]
            rows[d] = {"auroc": M.auroc(y, np.r_[rd["score"].to_numpy(), rn["score"].to_numpy()]),
                       "recall_at_1_per_hour": hits / len(windows)}
        out[label] = {"forecast_nrmse_mean": tw.metrics_.get("forecast_nrmse_mean"), "scorers": rows}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--twins", nargs="+", default=list(TWINS), choices=list(TWINS))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=str(RESULTS / "train_controls.json"))
    a = ap.parse_args(argv)

    run_all(run_one, a.twins, a.workers, a.out, {"split": "validation only", "mode": "causal", "profile": "quick"})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
