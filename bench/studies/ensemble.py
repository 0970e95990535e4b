"""Does an ensemble of twins pay for its cost?  Measured on validation missions only.

    python bench/ensemble.py [--twins mariner-zigzag ...] [--workers 2] [--out bench/results/ensemble.json]

For every twin that has a shipped standard twin beside its quick one (``data/twins/<twin>-standard``),
the two are an ensemble of two independently trained models: each member's ``oddit-norm`` score is
divided by its own threshold (mean + 3 std of its training z) and the members are combined by
their mean or their maximum.  Per member and combination: AUROC over the validation rows, event
recall and median delay at the calibrated 1/h decision (fitted on the same validation missions,
as the calibration does), and the seconds to forecast and score them.  The issue's question:
is the gain worth twice the scoring time?  A benchmark, not a test; the test missions are not read.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _evaluate(rn, rd, windows) -> dict:
    from oddit.eval import metrics as M
    from oddit.twin.thresholds import tune_calibrated

    dec = tune_calibrated(rn, rd, windows, 1.0)
    y = np.r_[rd["ood"].to_numpy(), np.zeros(len(rn))]
    delays = np.array([M.detection_delay(g["t"].to_numpy(), dec.alarm(g), *windows[m])
                       for m, g in rd.groupby("mission")])
    hits = np.isfinite(delays)
    return {"auroc": M.auroc(y, np.r_[rd["score"].to_numpy(), rn["score"].to_numpy()]),
            "recall": float(hits.mean()), "median_delay_s": float(np.median(delays[hits])) if hits.any() else None,
            "logic": dec.logic.describe()}


def run_one(name: str) -> dict:
    import torch

    torch.set_num_threads(1)
    from oddit.eval.calibration import _plan, validation_events
    from oddit.sim.simulate import simulate
    from oddit.twin import DigitalTwin
    from oddit.twin.detectors import make_detector
    from oddit.twin.installed import twins_dir

    members = [DigitalTwin.load(twins_dir() / n) for n in (name, f"{name}-standard")]
    plan = _plan(members[0], 0)
    train = simulate(plan.train)
    events = validation_events(members[0], 0)
    normal, disturbed = simulate(plan.validation_normal), simulate(events)
    windows = {i: (s.onset(), s.onset() + s.disturbance.duration) for i, s in enumerate(events)}
    scores, out = [], {"twin": name, "members": [f"{name} (quick)", f"{name}-standard"],
                       "validation_events": len(events), "rows": {}}
    for label, twin in zip(("quick", "standard"), members):
        det = make_detector("oddit-norm", twin, "causal").fit(train)
        t0 = time.perf_counter()
        rn, rd = det.raw_scores(normal), det.raw_scores(disturbed)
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

    have = sorted(p.name[:-len("-standard")] for p in twins_dir().glob("*-standard"))
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--twins", nargs="+", default=have, choices=have)
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "ensemble.json"))
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    from bench.plan import run_all

    run_all(run_one, a.twins, a.workers, a.out,
            {"benchmark": "ensemble", "mode": "causal", "split": "validation only",
             "detector": "oddit-norm per member, each divided by its own threshold"})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
