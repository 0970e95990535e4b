"""Does the calibrated rule keep its false-alarm budget on normal missions it was not fitted on, and how
many normal validation missions does it need for that?

    python -m bench.studies.calibration_hours [--twins ...] [--reps 200] [--out bench/results/calibration_hours.json]

Validation only. Per twin: a pool of the plan's normal validation missions, larger than the calibration's
(``POOL``: paths or zigzag runs of the validation stream, the first of them the calibration's own), scored
by the twin's recommended detector as calibrated (causal).  ``--reps`` times per size (seeded), the
calibrated threshold (``decision.calibrated_threshold``, the stored alarm logic, 1 false alarm per hour) is
fitted on that many missions drawn at random from the pool's first half (per rudder angle for a zigzag twin),
and its false-alarm rate counted on the second half, the same for every fit: the rate a crew would see on
unseen normal missions.  Under two margins for the hours validation did not see: episodes one by one
(Poisson) or clustered by mission (``decision.episode_dispersion``).  Also the plan's own first missions'
threshold, as the calibration draws them, and the validation events' recall at the median threshold.  Per size: the median, 90 % quantile and mean
of those rates, and the share of subsets whose threshold breaks the budget (over 1 per hour on the rest).
The test missions are never read.  Writes JSON; a study, not a test.

The choice it makes (``choose``, per manoeuvre), set after the first two twins' figures under an earlier design
of this study and before the other seven's: of the (margin, size) pairs whose share of fits over the budget is
at most 5 % (the margin's nominal 1 - 0.95) on every twin studied, the one with the highest held-out rate
averaged over the twins (the least budget wasted, so the lowest thresholds: the best recall and lead), then
the fewer missions (cheaper); where no pair meets 5 %, the one with the smallest worst share.  A size of half
the pool is one fit, not a spread, and is left out of the choice.
"""
from __future__ import annotations

import argparse
import json
import time

import numpy as np
import pandas as pd

from bench.common import RESULTS

TWINS = ("remus100-waypoint-unobserved-quick-realistic", "otter-waypoint-unobserved-quick-realistic",
         "remus100-waypoint-quick-realistic", "otter-waypoint-quick-realistic", "npsauv-waypoint-quick-realistic",
         "mariner-waypoint-quick-realistic", "container-zigzag-quick-realistic",
         "mariner-zigzag-standard-realistic", "remus100-zigzag-quick-realistic")
POOL = {"waypoint": 300, "zigzag": 48}       # validation paths / zigzag runs per rudder angle in the pool (two halves)
SIZES = {"waypoint": (30, 60, 90, 150), "zigzag": (8, 16, 24)}   # at most half the pool; the plan's own: 30 paths, 8 runs per angle


def _detector(name: str):
    """The twin ``name`` and its recommended detector as calibrated (causal)."""
    from oddit.detect.calibration import read_calibration
    from oddit.twin import DigitalTwin
    from oddit.twin.installed import twins_dir

    folder = twins_dir() / name
    twin = DigitalTwin.load(folder)
    cal = read_calibration(twin, folder, ("causal",), ("calibrated",))
    return twin, cal.recommended, cal.detector(cal.recommended, twin, "causal")


def pool_scores(name: str, seed: int) -> tuple[pd.DataFrame, dict, dict]:
    """The recommended detector's scores on the pool of normal validation missions, its decision, and what it is."""
    from oddit.sim.scenario import make_plan
    from oddit.sim.simulate import simulate

    twin, rec, det = _detector(name)
    zigzag = twin.maneuver == "zigzag"
    kw = {"zigzag_val": POOL["zigzag"]} if zigzag else {"n_val_normal": POOL["waypoint"]}
    plan = make_plan("rq2" if zigzag else "rq1", twin.vessel, seed=seed, fidelity=twin.fidelity, world=twin.world, **kw)
    scenarios = plan.validation_normal
    frame = simulate(scenarios)
    forecasts = twin.forecasts(frame, det.scorer.forecast_mode or det.mode, scenarios)
    scores = det.scorer.score(frame, forecasts)[["mission", "t", "score"]]
    return scores, det.decision_.to_dict(), {"twin": name, "detector": rec, "stored_threshold": det.decision_.threshold,
                                             "logic": det.decision_.logic.describe(), "pool_missions": len(scenarios),
                                             "pool_hours": round(len(scores) / 3600.0, 2)}


def event_scores(name: str, seed: int) -> tuple[pd.DataFrame, dict]:
    """The recommended detector's scores on the calibration's disturbed validation missions, and their
    (onset, end) windows [s]."""
    from oddit.eval.missions import _Missions

    twin, _, det = _detector(name)
    data = _Missions(twin, seed)
    return data.scored(det, "disturbed")[["mission", "t", "score"]], data.windows


def cached_pool(name: str, seed: int, cache: str | None):
    """``pool_scores`` and ``event_scores``, kept in ``cache`` (a folder; None: not kept) for a second run:
    scores, decision, what it is, event scores, windows."""
    from pathlib import Path

    from oddit.detect.decision import Decision

    if cache is None:
        scores, decision, out = pool_scores(name, seed)
        return (scores, Decision.from_dict("calibrated", decision), out, *event_scores(name, seed))
    path = Path(cache) / f"{name}-{seed}"
    path.mkdir(parents=True, exist_ok=True)
    if not (path / "scores.parquet").is_file():
        scores, decision, out = pool_scores(name, seed)
        scores.to_parquet(path / "scores.parquet")
        (path / "info.json").write_text(json.dumps({"decision": decision, "out": out}))
    if not (path / "events.parquet").is_file():
        events, windows = event_scores(name, seed)
        events.to_parquet(path / "events.parquet")
        (path / "windows.json").write_text(json.dumps({str(k): v for k, v in windows.items()}))
    info = json.loads((path / "info.json").read_text())
    windows = {int(k): tuple(v) for k, v in json.loads((path / "windows.json").read_text()).items()}
    return (pd.read_parquet(path / "scores.parquet"), Decision.from_dict("calibrated", info["decision"]), info["out"],
            pd.read_parquet(path / "events.parquet"), windows)


MARGINS = {"poisson": False, "clustered": True}    # the margin for unseen hours: episodes one by one, or by mission


def run_one(name: str, seed: int, reps: int, cache: str | None = None) -> dict:
    """Per margin and size: the held-out false-alarm rates of ``reps`` random fits, and of the plan's own first
    paths; the validation events' recall and median delay at the median threshold."""
    from oddit.detect.decision import _recall_and_delay, calibrated_threshold, episodes_per_hour

    scores, decision, out, events, windows = cached_pool(name, seed, cache)
    groups = scores.groupby("mission", sort=True).indices
    missions = np.array(sorted(groups))
    zigzag = name.split("-")[1] == "zigzag"
    size_of = POOL["zigzag" if zigzag else "waypoint"]   # missions per group (rudder angle; one group of paths)
    group, run = missions // size_of, missions % size_of  # the pool's scenarios come group by group

    def part(ms):
        return scores.iloc[np.concatenate([groups[m] for m in ms])]

    half = size_of // 2          # every fit drawn from each group's first half, counted on the second halves
    held = part(missions[run >= half])

    def first(k):                 # each group's first k: the plan's own order, as the calibration draws them
        return missions[run < k]

    def draw(k, rng):             # k of each group's first half, at random
        return np.concatenate([rng.permutation(missions[(group == g) & (run < half)])[:k] for g in np.unique(group)])

    out["margins"] = {}
    for margin, clustered in MARGINS.items():
        rng = np.random.default_rng(seed)                 # the same draws for every margin
        got = out["margins"][margin] = {}
        for size in SIZES["zigzag" if zigzag else "waypoint"]:
            n = len(first(size))
            rates, thresholds = [], []
            for _ in range(reps):
                thr = calibrated_threshold(part(draw(size, rng)), 1.0, decision.logic, dispersion=clustered)
                thresholds.append(thr)
                rates.append(episodes_per_hour(held, thr, decision.logic))
            r = np.asarray(rates)
            own = calibrated_threshold(part(first(size)), 1.0, decision.logic, dispersion=clustered)
            recall, delay = _recall_and_delay(events, windows, float(np.median(thresholds)), decision.logic)
            got[str(size)] = {
                "fit_missions": n, "fit_hours": round(len(part(first(size))) / 3600.0, 2),
                "held_out_hours": round(len(held) / 3600.0, 2),
                "held_out_fa_per_hour": {"median": round(float(np.median(r)), 3), "q90": round(float(np.quantile(r, 0.9)), 3),
                                         "mean": round(float(r.mean()), 3)},
                "share_over_budget": round(float((r > 1.0).mean()), 3),
                "threshold": {"median": float(np.median(thresholds)), "q10": float(np.quantile(thresholds, 0.1)),
                              "q90": float(np.quantile(thresholds, 0.9))},
                "validation_events_at_median_threshold": {"recall": round(recall, 3), "median_delay_s": delay},
                "own_first": {"threshold": own, "held_out_fa_per_hour": round(episodes_per_hour(held, own, decision.logic), 3)}}
    return out


def choose(runs: list[dict]) -> dict:
    """The choice the docstring sets out, on ``runs``: per (margin, size) the worst share over budget and the mean
    held-out rate over the twins, by manoeuvre (a fit of a whole half, one draw, is left out), and the pair kept."""
    out = {}
    for zigzag in (False, True):
        rs = [r for r in runs if (r["twin"].split("-")[1] == "zigzag") == zigzag]
        if not rs:
            continue
        half = POOL["zigzag" if zigzag else "waypoint"] // 2
        pairs = {f"{m} {n}": {"worst_share_over_budget": max(r["margins"][m][n]["share_over_budget"] for r in rs),
                              "mean_held_out_fa_per_hour": round(float(np.mean([r["margins"][m][n]["held_out_fa_per_hour"]["mean"]
                                                                                 for r in rs])), 3)}
                 for m in MARGINS for n in rs[0]["margins"][m] if int(n) < half}
        ok = {k: v for k, v in pairs.items() if v["worst_share_over_budget"] <= 0.05}
        pool = ok or pairs                  # none meets 5 %: the pair with the smallest worst share instead
        key = (lambda k: (-pool[k]["mean_held_out_fa_per_hour"], int(k.split()[1]))) if ok else \
            (lambda k: (pool[k]["worst_share_over_budget"], -pool[k]["mean_held_out_fa_per_hour"]))
        out["zigzag" if zigzag else "waypoint"] = {"twins": [r["twin"] for r in rs], "pairs": pairs,
                                                   "met_5_percent": bool(ok), "kept": min(pool, key=key)}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--twins", nargs="+", default=list(TWINS))
    ap.add_argument("--seed", type=int, default=0, help="the plan seed (the calibration's: 0)")
    ap.add_argument("--reps", type=int, default=200)
    ap.add_argument("--out", default=str(RESULTS / "calibration_hours.json"))
    ap.add_argument("--cache", default=None, help="a folder to keep each twin's pool scores in for a second run")
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    results = []
    for n in a.twins:
        results.append(run_one(n, a.seed, a.reps, a.cache))
        print(json.dumps(results[-1]), flush=True)
    doc = {"study": "calibration_hours", "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "split": "validation only",
           "budget_per_hour": 1.0, "mode": "causal", "rule": "calibrated", "plan_seed": a.seed, "reps": a.reps,
           "pool": POOL, "choice": choose(results), "runs": results, "seconds": round(time.perf_counter() - t0, 1)}
    with open(a.out, "w") as f:
        json.dump(doc, f, indent=1)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
