"""Heading-invariant twins against the paper's absolute heading, on validation missions only.

    python -m bench.studies.heading --before DIR --after DIR [--twins NAME ...] [--out bench/results/heading.json]

``--before`` and ``--after`` are folders of calibrated twins of the same names, trained on the same
missions with the same seed and profile bar one setting: ``Profile.heading`` (absolute before, relative
after; ``heading.json``) or ``Profile.current_axes`` (speed before, body after; ``current_axes.json``).  Per
twin, from each twin's calibration (``oddit calibrate``: the plan's validation missions): the recommended
detector, its validation AUROC and event recall at the calibrated rule, the paper's ODDIT's, and the
forecast RMSE of u, v, r on the training windows.  Then each twin's recommended detector, calibrated
rule, causal mode, scores the plan's normal validation missions as they are and *turned*: the whole
mission rotated about the origin by ``TURNS`` (positions, heading; body velocities and controls are the
same), which is the same voyage on other headings: false alarms per hour over them.  A heading-invariant
twin should give the same figure on every turn; an absolute one sails headings it never trained on.
The test missions are never read.  Writes JSON; a study, not a test.
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from bench.common import RESULTS

TURNS = (0.0, 90.0, 180.0)          # [deg]


def turned(missions, degrees: float):
    """``missions`` sailed ``degrees`` further clockwise about the origin (north x, east y)."""
    a = math.radians(degrees)
    out = missions.copy()
    c, s = math.cos(a), math.sin(a)
    for x, y in (("x", "y"), ("x_meas", "y_meas"), ("x_true", "y_true")):
        if x in out.columns and y in out.columns:
            out[x], out[y] = c * missions[x] - s * missions[y], s * missions[x] + c * missions[y]
    for col in ("psi", "psi_true", "beta_c", "beta_c_true", "beta_w_true"):
        if col in out.columns:
            out[col] = missions[col] + a
    return out


def turned_scenario(sc, degrees: float):
    """The scenario of a turned mission: its waypoints rotated and its initial heading turned alike, so
    a check that replays the pilot (the steering check) replays the same voyage."""
    import dataclasses

    a = math.radians(degrees)
    c, s = math.cos(a), math.sin(a)
    changes = {}
    if sc.waypoints:                     # the first leg's bearing gives the initial heading unless stated
        changes["waypoints"] = tuple((c * w[0] - s * w[1], s * w[0] + c * w[1], *w[2:]) for w in sc.waypoints)
    if "psi" in sc.initial or not sc.waypoints:
        changes["initial"] = {**sc.initial, "psi": sc.initial.get("psi", 0.0) + a}
    return dataclasses.replace(sc, **changes)


def _figures(folder: Path) -> dict:
    cal = json.loads((folder / "calibration.json").read_text())
    man = json.loads((folder / "manifest.json").read_text())
    rec = cal["recommended"]
    v = rec["validation"]
    return {"heading": man["profile"].get("heading", "absolute"),
            "current_axes": man["profile"].get("current_axes", "speed"), "recommended": rec["detector"],
            "validation_auroc": v[rec["detector"]]["auroc"], "validation_recall": v[rec["detector"]]["recall"],
            "oddit_validation_auroc": v["oddit"]["auroc"], "oddit_validation_recall": v["oddit"]["recall"],
            "validation_normal_hours": rec["validation_normal_hours"],
            "forecast_rmse": {k: x for k, x in man["metrics"]["forecast_rmse"].items() if k in ("u", "v", "r")}}


def run_one(before: Path, after: Path) -> dict:
    from oddit.detect.calibration import read_calibration
    from oddit.eval import metrics as M
    from oddit.eval.missions import _plan
    from oddit.sim.simulate import simulate
    from oddit.twin import DigitalTwin

    out = {"before": _figures(before), "after": _figures(after)}
    twin0 = DigitalTwin.load(before)
    scenarios = _plan(twin0, 0).validation_normal
    normal = simulate(scenarios)
    hours = sum((g["t"].iat[-1] - g["t"].iat[0] + 1.0) / 3600.0 for _, g in normal.groupby("mission"))
    for tag, folder in (("before", before), ("after", after)):
        twin = DigitalTwin.load(folder)
        cal = read_calibration(twin, folder)
        det = cal.detector(cal.recommended, twin, "causal", "calibrated")
        per_turn = {}
        for deg in TURNS:
            missions = turned(normal, deg)
            plans = [turned_scenario(sc, deg) for sc in scenarios]
            s = det.score(missions, twin.forecasts(missions, "causal", plans))
            per_turn[f"{deg:g}"] = round(sum(M.false_alarms_per_hour(g["t"], g["alarm"]) * (
                (g["t"].iat[-1] - g["t"].iat[0] + 1.0) / 3600.0) for _, g in s.groupby("mission")) / hours, 3)
        out[tag]["false_alarms_per_hour_turned"] = per_turn
    out["normal_hours"] = round(hours, 2)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--before", required=True, type=Path)
    ap.add_argument("--after", required=True, type=Path)
    ap.add_argument("--twins", nargs="*", help="twin folder names (default: every one in both folders)")
    ap.add_argument("--out", type=Path, default=RESULTS / "heading.json")
    a = ap.parse_args(argv)
    names = a.twins or sorted(p.parent.name for p in a.after.glob("*/calibration.json")
                              if (a.before / p.parent.name / "calibration.json").exists())
    results = json.loads(a.out.read_text()) if a.out.exists() else {}
    for name in names:
        print(f"{name} ...", flush=True)
        results[name] = run_one(a.before / name, a.after / name)
        b, f = results[name]["before"], results[name]["after"]
        print(f"  before {b['recommended']} {b['validation_auroc']:.3f}/{b['validation_recall']:.2f} "
              f"turned FA/h {b['false_alarms_per_hour_turned']}; after {f['recommended']} "
              f"{f['validation_auroc']:.3f}/{f['validation_recall']:.2f} turned FA/h {f['false_alarms_per_hour_turned']}")
        a.out.write_text(json.dumps(results, indent=1, sort_keys=True))
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
