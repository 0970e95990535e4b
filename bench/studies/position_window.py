"""Which windowed statistic of the position residual separates an AUV's GNSS/USBL sensor fault best?

    python -m bench.studies.position_window [--twins NAME ...] [--seeds 0 1] [--out bench/results/position_window.json]

For the AUVs' realistic waypoint twins: the plan's validation missions of plan seeds ``--seeds`` (the
normal ones, and the sensor events among the disturbed ones: GNSS sigma 2-8 x nominal), each mission's
position residual (``oddit.detect.checks.position_residuals``) over windows of ``WINDOWS`` samples, as
its RMS, median, 25 % quantile and RMS without its largest 10, 20 or 30 % (``position_trimmed``).  Per
statistic: the per-row AUROC of the check alone, the fault rows against every normal row, scored from
the row the checks are (the twin's window, 30 samples).  The test missions are never read; no twin is
run (the checks read the log).  Writes JSON; a study, not a test.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from bench.common import RESULTS

WINDOWS = (10, 15, 20, 30)          # [samples]
TRIMS = (0.1, 0.2, 0.3)             # the fraction of each window's largest residuals left out
TWINS = ("npsauv-waypoint-quick-realistic", "remus100-waypoint-quick-realistic")


def statistics(r: np.ndarray, window: int) -> dict[str, np.ndarray]:
    """Every candidate statistic of residuals ``r`` over sliding windows (element j: residuals j..j+window-1)."""
    x = np.lib.stride_tricks.sliding_window_view(r, window)
    out = {"rms": np.sqrt(np.mean(x ** 2, axis=1)), "median": np.median(x, axis=1),
           "q25": np.quantile(x, 0.25, axis=1)}
    sq = np.sort(x ** 2, axis=1)
    for f in TRIMS:
        out[f"trim{round(100 * f)}"] = np.sqrt(sq[:, :int(round(window * (1 - f)))].mean(axis=1))
    return out


def run_one(name: str, seed: int) -> dict:
    from oddit.detect.checks import checks_depth, position_residuals
    from oddit.eval import metrics as M
    from oddit.eval.missions import _Missions
    from oddit.sim.simulate import simulate
    from oddit.twin import DigitalTwin
    from oddit.twin.installed import twins_dir

    twin = DigitalTwin.load(twins_dir() / name)
    data = _Missions(twin, seed)
    events = [s for s in data.events if s.disturbance.kind == "sensor"]
    parts = {"normal": data.normal, "disturbed": simulate(events)}
    depth, first = checks_depth(twin.vessel, twin.world), max(twin.window - 1, max(WINDOWS))
    scores: dict[str, dict[str, list]] = {"normal": {}, "disturbed": {}}
    labels = []
    for part, frame in parts.items():
        for _, g in frame.groupby("mission", sort=True):
            r, rows = position_residuals(g, depth), np.arange(first, len(g))
            for w in WINDOWS:
                for k, v in statistics(r, w).items():
                    scores[part].setdefault(f"{k}@{w}", []).append(v[rows - w])
            if part == "disturbed":
                labels.append(g["ood"].to_numpy()[rows])
    y = np.r_[np.concatenate(labels), np.zeros(sum(len(a) for a in scores["normal"]["rms@30"]))]
    auroc = {k: round(M.auroc(y, np.r_[np.concatenate(scores["disturbed"][k]), np.concatenate(scores["normal"][k])]), 5)
             for k in scores["normal"]}
    return {"twin": name, "plan_seed": seed, "sensor_events": len(events),
            "normal_hours": round(len(data.normal) / 3600.0, 2), "auroc": dict(sorted(auroc.items(), key=lambda kv: -kv[1]))}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--twins", nargs="+", default=list(TWINS))
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1])
    ap.add_argument("--out", default=str(RESULTS / "position_window.json"))
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    results = [run_one(n, s) for n in a.twins for s in a.seeds]
    keys = results[0]["auroc"].keys()
    mean = {k: round(float(np.mean([r["auroc"][k] for r in results])), 5) for k in keys}
    doc = {"study": "position_window", "date": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "split": "validation only",
           "events": "sensor (GNSS/USBL sigma 2-8 x nominal)", "statistic_of": "oddit.detect.checks.position_residuals",
           "seconds": round(time.perf_counter() - t0, 1), "results": results,
           "mean_auroc": dict(sorted(mean.items(), key=lambda kv: -kv[1]))}
    Path(a.out).write_text(json.dumps(doc, indent=1) + "\n")
    print(json.dumps(dict(list(doc["mean_auroc"].items())[:8])))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
