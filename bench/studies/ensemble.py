"""Does an ensemble of twins pay for its cost?  Measured on validation missions only.

    python -m bench.studies.ensemble [--twins mariner-zigzag ...] [--workers 2] [--out bench/results/ensemble.json]

For every vessel+manoeuvre with both a shipped quick and a shipped standard twin
(``data/twins/<twin>-quick`` and ``data/twins/<twin>-standard``), the two are an ensemble of two
independently trained models: each member's ``oddit-norm`` score is divided by its own threshold
(mean + 3 std of its training z) and the members are combined by their mean or their maximum.  Per
member and combination: AUROC over the validation rows, event recall and median delay at the
calibrated 1/h decision (fitted on the same validation missions, as the calibration does), and the
seconds to forecast and score them.  The issue's question: is the gain worth twice the scoring time?
A benchmark, not a test; the test missions are not read.
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from bench.common import RESULTS, run_all
from oddit.detect import registry as R
from oddit.detect.scorers import StepNormalizedScorer

NORM = next(n for n in R.SCORERS if R.scorer_class(n) is StepNormalizedScorer)   # ODDIT's step-normalised variant


def _evaluate(rn, rd, windows) -> dict:
    """AUROC over the normal (``rn``) and disturbed (``rd``) validation scores, and event recall and
    median delay on ``rd`` at the calibrated 1/h decision fitted on both (``windows``: mission -> (onset, end))."""
    from oddit.detect.decision import tune_calibrated
    from oddit.detect.detector import Detector
    from oddit.eval import metrics as M

    dec = tune_calibrated(rn, rd, windows, 1.0)
    decided = Detector(None).set_decision(dec).decide(rd)      # these scores decided again: the alarm column
    y = np.r_[rd["ood"].to_numpy(), np.zeros(len(rn))]
    delays = np.array([M.detection_delay(g["t"].to_numpy(), g["alarm"].to_numpy(), *windows[m])
                       for m, g in decided.groupby("mission")])
    hits = np.isfinite(delays)
    return {"auroc": M.auroc(y, np.r_[rd["score"].to_numpy(), rn["score"].to_numpy()]),
            "recall": float(hits.mean()), "median_delay_s": float(np.median(delays[hits])) if hits.any() else None,
            "logic": dec.logic.describe()}


def run_one(name: str) -> dict:
    from oddit.detect.detector import make_detector
    from oddit.eval.missions import _plan, validation_events
    from oddit.sim.simulate import simulate
    from oddit.twin import DigitalTwin
    from oddit.twin.inference import set_num_threads
    from oddit.twin.installed import twins_dir

    set_num_threads(1)
    folders = (f"{name}-quick", f"{name}-standard")
    members = [DigitalTwin.load(twins_dir() / n) for n in folders]
    plan = _plan(members[0], 0)
    train = simulate(plan.train)
    events = validation_events(members[0], 0)
    normal, disturbed = simulate(plan.validation_normal), simulate(events)
    windows = {i: (s.onset(), s.onset() + s.disturbance.duration) for i, s in enumerate(events)}
    scores, out = [], {"twin": name, "members": list(folders), "validation_events": len(events), "rows": {}}
    for label, twin in zip(("quick", "standard"), members):
        det = make_detector(NORM, twin, "causal").fit(train)
        t0 = time.perf_counter()
        rn, rd = det.scorer.score(normal), det.scorer.score(disturbed)
        seconds = time.perf_counter() - t0
        scores.append((rn, rd, det.threshold_))
        out["rows"][label] = {**_evaluate(rn, rd, windows), "score_seconds": round(seconds, 1)}
    for how, combine in (("mean", np.mean), ("max", np.max)):
        frames = []
        for j in (0, 1):
            base = scores[0][j][["mission", "t", "ood"]] if j else scores[0][j][["mission", "t"]]
            keys = list(zip(base["mission"], base["t"]))
            z = np.stack([s[j].set_index(["mission", "t"]).loc[keys, "score"].to_numpy() / s[2] for s in scores])
            frames.append(base.assign(score=combine(z, axis=0)))
        out["rows"][f"ensemble {how}"] = {**_evaluate(*frames, windows),
                                         "score_seconds": round(sum(r["score_seconds"] for k, r in out["rows"].items()
                                                                    if not k.startswith("ensemble")), 1)}
    best_single = max(out["rows"]["quick"]["auroc"], out["rows"]["standard"]["auroc"])
    out["auroc_gain_over_best_member"] = max(out["rows"]["ensemble mean"]["auroc"],
                                             out["rows"]["ensemble max"]["auroc"]) - best_single
    return out


def main(argv=None) -> int:
    from oddit.twin.installed import twins_dir

    have = sorted(p.name[:-len("-standard")] for p in twins_dir().glob("*-standard")
                  if (p.parent / (p.name[:-len("-standard")] + "-quick")).is_dir())
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--twins", nargs="+", default=have, choices=have)
    ap.add_argument("--out", default=str(RESULTS / "ensemble.json"))
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)

    run_all(run_one, a.twins, a.workers, a.out,
            {"benchmark": "ensemble", "mode": "causal", "split": "validation only",
             "detector": f"{NORM} per member, each divided by its own threshold"})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
