"""How many samples should the current and drift checks' recent mean hold (their response to a current spike)?

    python -m bench.studies.current_window [--seeds 0 1] [--out bench/results/current_window.json]

For the realistic waypoint twins that see a current: the plan's validation missions of plan seeds ``--seeds``
(the normal ones, and the current spikes among the disturbed ones), each mission's current, measured (``Vc``,
the current check) or estimated from the motion (``DriftCheck.current_ned``, the drift check, fitted on the
plan's training missions), held against its median over the minutes before (``checks.current_residuals``)
with a recent mean over ``SHORTS`` samples; and the largest of two such residuals, each over its own
normal worst on the training missions (``multi:A+B``), or the shorter scaled by sqrt(A / B), as white
noise would scale it (``sqrt:A+B``).  Per statistic: the per-row AUROC of the check
alone, the spike rows against every normal row, scored from the row the checks are.  The test missions
are never read; no forecast is made (the checks read the log).  Writes JSON; a study, not a test.  It chose
``checks.CURRENT_SHORTS`` = (2, 15), the best pair for the drift check and within 0.0001 of the best for the
current check (bench/studies/README.md).
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np
import pandas as pd

from bench.common import RESULTS

SHORTS = (1, 2, 3, 5, 7, 10, 15, 20)    # [samples of 1 s] the recent mean's length
PAIRS = ((2, 10), (3, 10), (5, 10), (2, 15), (3, 15), (5, 15), (3, 20), (5, 20))
TWINS = ("otter-waypoint-quick-realistic", "npsauv-waypoint-quick-realistic", "remus100-waypoint-quick-realistic",
         "otter-waypoint-unobserved-quick-realistic", "remus100-waypoint-unobserved-quick-realistic")


def residuals(kind: str, g: pd.DataFrame, drift, short: int) -> np.ndarray:
    """One mission's residual with a recent mean of ``short`` samples, as the check computes it."""
    from oddit.detect.checks import current_residuals

    if kind == "current":
        return current_residuals(g["Vc"].to_numpy(dtype=float), short=short)
    c = drift.current_ned(g)
    c[~drift.steady(g)] = np.nan
    r = current_residuals(c, short=short, min_short=max(short // 2, 1))
    return pd.Series(r).ffill().fillna(0.0).to_numpy()


def run_one(name: str, seed: int) -> dict:
    from oddit.detect.checks import CURRENT_MIN_BASE, reads_current
    from oddit.detect.drift import DriftCheck
    from oddit.eval import metrics as M
    from oddit.eval.missions import _Missions
    from oddit.sim.simulate import simulate
    from oddit.twin import DigitalTwin
    from oddit.twin.installed import twins_dir

    twin = DigitalTwin.load(twins_dir() / name)
    kind = "current" if reads_current(twin) else "drift"
    data = _Missions(twin, seed)
    drift = None if kind == "current" else DriftCheck(twin).fit(data.train)
    events = [s for s in data.events if s.disturbance.kind == "current"]
    first = max(twin.window - 1, max(SHORTS) + CURRENT_MIN_BASE - 1)
    parts = {"train": data.train, "normal": data.normal, "disturbed": simulate(events)}
    scores: dict[str, dict[int, list]] = {p: {s: [] for s in SHORTS} for p in parts}
    labels = []
    for part, frame in parts.items():
        for _, g in frame.groupby("mission", sort=True):
            g = twin.check(g)
            rows = np.arange(first, len(g))
            for s in SHORTS:
                scores[part][s].append(residuals(kind, g, drift, s)[rows])
            if part == "disturbed":
                labels.append(g["ood"].to_numpy()[rows])
    cat = {p: {s: np.concatenate(v) for s, v in d.items()} for p, d in scores.items()}
    worst = {s: float(np.nanmax(cat["train"][s])) for s in SHORTS}
    stats = {f"short{s}": (cat["disturbed"][s], cat["normal"][s]) for s in SHORTS}
    for a, b in PAIRS:
        stats[f"multi:{a}+{b}"] = tuple(np.maximum(cat[p][a] / worst[a], cat[p][b] / worst[b])
                                        for p in ("disturbed", "normal"))
        stats[f"sqrt:{a}+{b}"] = tuple(np.maximum(cat[p][a] * np.sqrt(a / b), cat[p][b])
                                       for p in ("disturbed", "normal"))
    y = np.r_[np.concatenate(labels), np.zeros(len(cat["normal"][SHORTS[0]]))]
    auroc = {k: round(M.auroc(y, np.nan_to_num(np.r_[d, n])), 5) for k, (d, n) in stats.items()}
    return {"twin": name, "check": kind, "plan_seed": seed, "current_events": len(events),
            "normal_hours": round(len(data.normal) / 3600.0, 2),
            "normal_worst_train": {f"short{s}": round(w, 4) for s, w in worst.items()},
            "auroc": dict(sorted(auroc.items(), key=lambda kv: -kv[1]))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--twins", nargs="+", default=list(TWINS))
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1])
    ap.add_argument("--out", default=str(RESULTS / "current_window.json"))
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    results = []
    for n in a.twins:
        for s in a.seeds:
            results.append(run_one(n, s))
            print(json.dumps({k: results[-1][k] for k in ("twin", "plan_seed", "auroc")}), flush=True)
    mean = {}
    for kind in ("current", "drift"):
        rs = [r for r in results if r["check"] == kind]
        if rs:
            mean[kind] = dict(sorted(((k, round(float(np.mean([r["auroc"][k] for r in rs])), 5))
                                      for k in rs[0]["auroc"]), key=lambda kv: -kv[1]))
    doc = {"study": "current_window", "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "split": "validation only",
           "world": "realistic", "shorts": list(SHORTS), "pairs": [list(p) for p in PAIRS],
           "mean_auroc": mean, "runs": results, "seconds": round(time.perf_counter() - t0, 1)}
    with open(a.out, "w") as f:
        json.dump(doc, f, indent=1)
    print(json.dumps(mean, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
