"""Every candidate detector of the installed twins on test missions, beside the recommended one.

    python -m bench.scorers [--twins NAME ...] [--workers 2] [--out bench/results/scorers.json]

For every installed twin (default: the quick ones; ``--twins`` takes any installed twin's name), causal
mode: each detector the recommendation chooses among (``oddit.detect.registry.CANDIDATES`` that apply to
the twin: the paper's ODDIT first, then our scorers), decided by the twin's stored calibrated decision
(threshold and alarm logic for 1 false-alarm episode per hour, fitted on the plan's validation
missions) with its stored normal statistics.  The recommended detector and every candidate's validation
figures are read from the twin's calibration (``oddit calibrate``: best validation AUROC, then recall);
nothing here chooses, the test missions are only reported.  Per detector and plan: AUROC and TNR@TPR95
on the test missions, event recall and median delay (with n), false-alarm episodes per hour over the
*distinct* clean missions (RQ1's seven sigma copies of one path share one clean copy: counted once).
Writes JSON; a benchmark, not a test.
"""
from __future__ import annotations

import argparse
from dataclasses import replace

from bench.common import RESULTS, measure, run_all
from oddit.twin.installed import installed_twins

PLANS = {"waypoint": ("rq1", "rq3"), "zigzag": ("rq2",)}


def _twins(profile: str | None = None) -> list[str]:
    return [n for n, m in installed_twins() if m and m["future_controls"] == "causal"
            and (profile is None or m["profile"]["name"] == profile)]


def _distinct(scenarios: list) -> list[int]:
    """The index of the first mission of every distinct plan (its clean copy stands for the others)."""
    seen, keep = set(), []
    for i, s in enumerate(scenarios):
        key = s.plan.to_json()
        if key not in seen:
            seen.add(key)
            keep.append(i)
    return keep


def run_one(name: str, mode: str = "causal") -> dict:
    from oddit.detect import registry as R
    from oddit.detect.calibration import read_calibration
    from oddit.sim.scenario import Disturbance, make_plan
    from oddit.sim.simulate import simulate
    from oddit.twin import DigitalTwin
    from oddit.twin.inference import set_num_threads
    from oddit.twin.installed import twins_dir
    from oddit.vessels import get_vessel

    set_num_threads(1)
    folder = twins_dir() / name
    twin = DigitalTwin.load(folder)
    names = R.applicable_to(R.candidates_for(twin.world), twin)
    cal = read_calibration(twin, folder, (mode,), ("calibrated",), detectors=names)
    plans = ["rq3"] if twin.current == "unobserved" else \
        [p for p in PLANS[twin.maneuver] if p != "rq3" or get_vessel(twin.vessel).supports_current]
    result = {"twin": name, "mode": mode, "recommended": cal.recommended, "validation": cal.validation, "plans": {}}
    for plan_name in plans:
        test = make_plan(plan_name, twin.vessel, seed=0).test
        keep = _distinct(test)
        clean_sc = [replace(test[i], disturbance=Disturbance()) for i in keep]
        data, clean = simulate(test), simulate(clean_sc)
        w = {i: (s.onset(), s.onset() + s.disturbance.duration) for i, s in enumerate(test)}
        fd, fc = twin.forecasts(data, mode, test), twin.forecasts(clean, mode, clean_sc)
        rows = {}
        for d in names:
            det = cal.detector(d, twin, mode, "calibrated")
            rows[d] = measure(det, det.scorer.score(data, fd), det.scorer.score(clean, fc), w)
        result["plans"][plan_name] = {"events": len(test), "distinct_clean_missions": len(keep), "detectors": rows}
    return result


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--twins", nargs="+", default=None, help="installed twins (default: every quick one)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=str(RESULTS / "scorers.json"))
    a = ap.parse_args(argv)
    twins = a.twins or _twins("quick")
    unknown = sorted(set(twins) - set(_twins()))
    if unknown:
        ap.error(f"not installed causal twins: {', '.join(unknown)}; installed: {', '.join(_twins())}")
    run_all(run_one, twins, a.workers, a.out, {"mode": "causal"})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
