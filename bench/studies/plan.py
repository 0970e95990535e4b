"""Plan-aware future controls against held ones: does the vessel's own pilot in the twin pay?

    python -m bench.studies.plan [--twins mariner-waypoint-quick otter-waypoint-quick ...] [--workers 2]
                                 [--out bench/results/plan.json]

For each twin: a ``plan`` twin is trained here (quick profile, seed 0, the same training missions
as the shipped quick twin; trained on the logged controls, its paper threshold on its plan forecasts)
and compared on the plan's *test* missions, never seen by a threshold, with:
  * ``causal``: the shipped quick twin (trained and scored with the last control held);
  * ``plan``: the plan twin, its pilot run on its forecast (causal: only what is known at t);
  * ``recorded``: the plan twin fed the logged future controls (it leaks the future: a reference,
    never a lead claim).
Per mode, ODDIT's statistic: AUROC and TNR@TPR95 against the point labels; the calibrated 1/h
decision fitted on the plan's validation missions (threshold and alarm logic, as the shipped twins'
stored decisions) and, on the test missions, event recall (an alarm inside the 120 s window),
median delay, and false-alarm episodes per hour on clean copies of the test missions
(``bench.common.measure``).  Writes JSON; a benchmark, not a test.
"""
from __future__ import annotations

import argparse
import time
from dataclasses import replace

from bench.common import RESULTS, measure, run_all

# the shipped quick twins (folders under data/twins) and the plans whose test missions they are scored on
TWINS = {"mariner-waypoint-quick": ("rq1",), "otter-waypoint-quick": ("rq1", "rq3"), "mariner-zigzag-quick": ("rq2",),
         "container-zigzag-quick": ("rq2",), "remus100-waypoint-quick": ("rq1", "rq3"),
         "npsauv-waypoint-quick": ("rq1", "rq3"), "remus100-zigzag-quick": ("rq2",)}


def run_one(name: str, profile: str = "quick") -> dict:
    import torch

    torch.set_num_threads(1)
    from oddit.detect import registry as R
    from oddit.detect.calibration import read_calibration
    from oddit.detect.detector import make_detector
    from oddit.eval.calibrate import fit_decisions
    from oddit.sim.scenario import Disturbance, make_plan
    from oddit.sim.simulate import simulate
    from oddit.twin import DigitalTwin
    from oddit.twin.installed import twins_dir

    shipped = DigitalTwin.load(twins_dir() / name)
    plan0 = make_plan("rq2" if shipped.maneuver == "zigzag" else "rq1", shipped.vessel, seed=0)
    started = time.perf_counter()
    twin = DigitalTwin(shipped.vessel, shipped.maneuver, profile=profile, future_controls="plan", seed=0,
                       current=shipped.current)
    twin.fit(simulate(plan0.train), plans=plan0.train)
    fit_s = time.perf_counter() - started
    started = time.perf_counter()
    cal = read_calibration(shipped, twins_dir() / name, ("causal",), ("calibrated",), per_hour=1.0,
                           detectors=(R.ODDIT,))
    fitted = fit_decisions(twin, (R.ODDIT,), ("plan", "recorded"), rule="calibrated", per_hour=1.0)
    detectors = {"causal": cal.detector(R.ODDIT, shipped, "causal", "calibrated"),     # the shipped twin's stored one
                 **{m: make_detector(R.ODDIT, twin, m).set_decision(fitted[(R.ODDIT, m)])
                    for m in ("plan", "recorded")}}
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
        for mode, det in detectors.items():
            tw = det.scorer.twin
            t0 = time.perf_counter()       # the forecasts and ODDIT's statistic of the test missions
            s = det.scorer.score(data, tw.forecasts(data, mode, test) if mode == "plan" else None)
            sc_s = time.perf_counter() - t0
            c = det.scorer.score(clean, tw.forecasts(clean, mode, clean_sc) if mode == "plan" else None)
            rows[mode] = {**measure(det, s, c, windows), "score_seconds": round(sc_s, 1),
                          "test_hours": float(len(s) / 3600)}
        result["plans"][plan_name] = {"events": len(test), "modes": rows}
    return result


def main(argv=None) -> int:
    from oddit.detect import registry as R

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--twins", nargs="+", default=list(TWINS), choices=list(TWINS))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--profile", default="quick", help="the plan twins' training profile (the shipped twins are quick)")
    ap.add_argument("--out", default=str(RESULTS / "plan.json"))
    a = ap.parse_args(argv)
    run_all(run_one, a.twins, a.workers, a.out, {"detector": R.ODDIT}, [a.profile] * len(a.twins))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
