"""Why an unobserved current spike goes undetected at 1 false alarm per hour: what the spike does to
the state, and whether accumulating a score over time (EWMA, CUSUM) finds it.  Validation only.

    python -m bench.studies.current_unobserved [--workers 2] [--out bench/results/current_unobserved.json]

For the quick twins that do not see the current (``<vessel>-waypoint-unobserved-quick``) and the
plan's validation current spikes (0.5 -> 0.65 m/s for 120 s):

1. the spike's effect on the state: per spike, the largest |disturbed - clean| of u and v inside
   the window (the same mission flown without the spike), against the normal spread (std) of u, v;
2. per scorer (oddit, oddit-norm, reactive; causal): AUROC over the validation rows, recall and
   median delay at the calibrated 1/h decision, for the raw score and for its EWMA (lambda) and
   one-sided CUSUM (allowance k = mean + c std of the normal training score), per mission.

A benchmark, not a test; the test missions are not read.
"""
from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np
import pandas as pd

from bench.common import RESULTS, run_all
from oddit.detect import registry as R
from oddit.detect.scorers import StepNormalizedScorer

TWINS = ("otter-waypoint-unobserved-quick", "remus100-waypoint-unobserved-quick")
NORM = next(n for n in R.SCORERS if R.scorer_class(n) is StepNormalizedScorer)   # ODDIT's step-normalised variant
SCORED = (R.ODDIT, NORM, R.REACTIVE)
LAMBDAS = (0.01, 0.03, 0.1)
ALLOWANCES = (0.0, 0.5, 1.0)


def _ewma(x: np.ndarray, lam: float) -> np.ndarray:
    out, a = np.empty(len(x)), x[0]
    for i, v in enumerate(x):
        a = lam * v + (1 - lam) * a
        out[i] = a
    return out


def _per_mission(df: pd.DataFrame, f) -> pd.DataFrame:
    parts = []
    for _, g in df.groupby("mission", sort=False):
        g = g.sort_values("t")
        parts.append(g.assign(score=f(g["score"].to_numpy())))
    return pd.concat(parts, ignore_index=True)


def run_one(name: str) -> dict:
    from bench.studies.ensemble import _evaluate
    from oddit.detect.detector import make_detector
    from oddit.detect.scorers import InnovationScorer
    from oddit.eval.missions import _plan, validation_events
    from oddit.sim.scenario import Disturbance
    from oddit.sim.simulate import simulate
    from oddit.twin import DigitalTwin
    from oddit.twin.inference import set_num_threads
    from oddit.twin.installed import twins_dir

    set_num_threads(1)
    cusum = InnovationScorer._cusum      # the innovation scorer's one-sided CUSUM, g_0 = 0
    twin = DigitalTwin.load(twins_dir() / name)
    plan = _plan(twin, 0)
    events = [s for s in validation_events(twin, 0) if s.disturbance.kind == "current"]
    train, normal, disturbed = simulate(plan.train), simulate(plan.validation_normal), simulate(events)
    clean = simulate([replace(s, disturbance=Disturbance()) for s in events])
    windows = {i: (s.onset(), s.onset() + s.disturbance.duration) for i, s in enumerate(events)}

    effect = {}
    for f in ("u", "v"):
        jumps = []
        for i, (on, end) in windows.items():
            a, b = disturbed[disturbed["mission"] == i], clean[clean["mission"] == i]
            n = min(len(a), len(b))
            inside = ((a["t"] >= on) & (a["t"] < end)).to_numpy()[:n]
            jumps.append(float(np.abs(a[f].to_numpy()[:n] - b[f].to_numpy()[:n])[inside].max()))
        effect[f] = {"median_largest_change": float(np.median(jumps)), "normal_std": float(normal[f].std()),
                     "unit": "m/s"}

    forecasts = {k: twin.forecasts(d, "causal") for k, d in (("train", train), ("normal", normal),
                                                              ("disturbed", disturbed))}
    rows = {}
    for d in SCORED:
        det = make_detector(d, twin, "causal").fit(train, forecasts["train"])
        rt = det.scorer.score(train, forecasts["train"])["score"].to_numpy()
        rn, rd = det.scorer.score(normal, forecasts["normal"]), det.scorer.score(disturbed, forecasts["disturbed"])
        rows[d] = _evaluate(rn, rd, windows)
        for lam in LAMBDAS:
            rows[f"{d} ewma {lam:g}"] = _evaluate(*(_per_mission(r, lambda x: _ewma(x, lam)) for r in (rn, rd)),
                                                  windows)
        for c in ALLOWANCES:
            k = float(rt.mean() + c * rt.std())
            rows[f"{d} cusum k=mean+{c:g}std"] = _evaluate(*(_per_mission(r, lambda x: cusum(x, k)) for r in (rn, rd)),
                                                           windows)
    return {"twin": name, "validation_spikes": len(events), "spike_effect": effect, "scorers": rows}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--twins", nargs="+", default=list(TWINS), choices=list(TWINS))
    ap.add_argument("--out", default=str(RESULTS / "current_unobserved.json"))
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)

    run_all(run_one, a.twins, a.workers, a.out,
            {"benchmark": "current_unobserved", "mode": "causal", "split": "validation only"})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
