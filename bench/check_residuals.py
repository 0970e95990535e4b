"""Check residuals: how far each consistency check's residual is from zero on normal missions.

    python -m bench.check_residuals [--out bench/results/check_residuals.json] [--worlds paper,realistic] [--checks LIST]

A check (``oddit.detect.checks``) compares a logged measurement with what the rest of the log says it
should be.  Where its normal residual is zero, or far below any fault's, the check cannot miss by
construction, and its figures say more about the simulator than about the detector.  Per vessel and
manoeuvre with a check, this reports the residual on the normal validation missions (what thresholds
are chosen on) and on the disturbed test missions' OOD rows (median and 5th percentile: how far a fault
puts it), with the check's tolerance.  Position check [m]: ``position_residuals``; position RMS check
[m]: ``position_rms`` (30 samples); position median check [m]: ``position_median`` (30 samples); trimmed
position check [m]: ``position_trimmed`` (30 samples less the window's fixes; the AUVs, realistic world);
steering check [rad, reported in deg]: ``steering_residuals``; current check [m/s]: ``CurrentCheck.residuals``
of the measured ``Vc`` (realistic world, rq3's current spikes; its normal worst per recent mean fitted on the
plan's training missions with the vessel's shipped twin with Vc); drift check [m/s]: ``DriftCheck.residuals``,
the same on the current the motion implies, hard turns left out (``oddit.detect.drift``, fitted on the plan's
training missions with the vessel's shipped twin without Vc; realistic world, rq3).  In both worlds (``oddit.sim.instruments``): in the
paper's, logged velocities are exact and the checks are near-oracles; in the realistic one the
instruments' noise is in every residual.  Writes JSON; not a test.
"""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np

from bench.common import RESULTS, machine, now
from oddit.detect.checks import (CURRENT_TOLERANCE, POSITION_TOLERANCE, RMS_WINDOW, STEERING_TOLERANCE, RecentChange,
                                 checks_depth, fixes_per_window,
                                 periodic_fixes, position_median, position_residuals, position_rms, position_trimmed,
                                 steering_available, steering_residuals)
from oddit.sim.scenario import make_plan
from oddit.sim.simulate import simulate
from oddit.vessels import VESSELS

CASES = {"position": ("rq1", "sensor", 1.0, "m"), "position_rms": ("rq1", "sensor", 1.0, "m"),
         "position_median": ("rq1", "sensor", 1.0, "m"), "position_trimmed": ("rq1", "sensor", 1.0, "m"),
         "steering": ("rq2", "actuator", 180 / math.pi, "deg"), "current": ("rq3", "current", 1.0, "m/s"),
         "drift": ("rq3", "current", 1.0, "m/s")}
TOLERANCE = {"steering": STEERING_TOLERANCE, "current": CURRENT_TOLERANCE, "drift": CURRENT_TOLERANCE}
# the shipped twin each check is fitted with (realistic world): with Vc for the current check, per vessel
# that sees a current; without for the drift check, whose controls it reads
CHECK_TWINS = {"current": {v: f"{v}-waypoint-quick-realistic" for v in ("otter", "npsauv", "remus100")},
               "drift": {v: f"{v}-waypoint-unobserved-quick-realistic" for v in ("otter", "remus100")}}
_FITTED: dict = {}     # (check, vessel) -> the fitted check


_FRAMES: dict = {}     # (vessel, world, plan, part) -> its simulated missions: the two position checks share them


def _residuals(check: str, scenarios: list, key: tuple) -> tuple[np.ndarray, np.ndarray]:
    """All rows' residuals of the missions and their ``ood`` labels (the first row of each mission has
    no position residual, and the first ``RMS_WINDOW`` no RMS: they are left out)."""
    if key not in _FRAMES:
        for k in [k for k in _FRAMES if k[:3] != key[:3]]:      # keep one plan's missions at a time
            del _FRAMES[k]
        _FRAMES[key] = simulate(scenarios)
    frame = _FRAMES[key]
    res, ood, depth = [], [], checks_depth(key[0], key[1])
    for m, g in frame.groupby("mission", sort=True):
        g = g.sort_values("t")
        if check == "position":
            res.append(position_residuals(g, depth))
            ood.append(g["ood"].to_numpy()[1:])
        elif check in ("position_rms", "position_median"):
            res.append((position_rms if check == "position_rms" else position_median)(g, depth=depth))
            ood.append(g["ood"].to_numpy()[RMS_WINDOW:])
        elif check == "position_trimmed":
            res.append(position_trimmed(g, depth=depth, drop=fixes_per_window(key[0], key[1])))
            ood.append(g["ood"].to_numpy()[RMS_WINDOW:])
        elif check in ("current", "drift"):
            r = _fitted(check, key[0]).residuals(g)
            keep = np.arange(len(r)) >= RecentChange.first    # from the row they score on
            res.append(r[keep])
            ood.append(g["ood"].to_numpy()[keep])
        else:
            res.append(steering_residuals(g, scenarios[m].plan))
            ood.append(g["ood"].to_numpy())
    return np.concatenate(res), np.concatenate(ood).astype(bool)


def _fitted(check: str, vessel: str) -> RecentChange:
    """The current or drift check of the vessel's shipped twin (``CHECK_TWINS``), fitted on its plan's
    training missions."""
    if (check, vessel) not in _FITTED:
        from oddit.detect.registry import make_scorer
        from oddit.twin import DigitalTwin
        from oddit.twin.installed import twins_dir

        twin = DigitalTwin.load(twins_dir() / CHECK_TWINS[check][vessel])
        train = simulate(make_plan("rq1", vessel, seed=0, world=twin.world).train)
        _FITTED[(check, vessel)] = make_scorer(f"{check}-check", twin).fit(train)
    return _FITTED[(check, vessel)]


def measure(vessel: str, check: str, world: str = "paper") -> dict:
    plan_name, kind, scale, unit = CASES[check]
    plan = make_plan(plan_name, vessel, seed=0, world=world)
    normal, _ = _residuals(check, plan.validation_normal, (vessel, world, plan_name, "normal"))
    test = [s for s in plan.test if s.disturbance.kind == kind]
    faulty, ood = _residuals(check, test, (vessel, world, plan_name, "test"))
    on_fault = faulty[ood]
    tol = TOLERANCE.get(check, POSITION_TOLERANCE)
    q = lambda a, p: round(float(np.quantile(a, p)) * scale, 6)  # noqa: E731
    return {"vessel": vessel, "check": check, "world": world, "unit": unit, "tolerance": round(tol * scale, 6),
            "normal_validation": {"missions": len(plan.validation_normal), "rows": int(normal.size),
                                  "median": q(normal, 0.5), "p99_9": q(normal, 0.999), "max": q(normal, 1.0),
                                  "share_exactly_zero": round(float(np.mean(normal == 0.0)), 4)},
            "test_ood_rows": {"disturbance": kind, "missions": len(test), "rows": int(on_fault.size),
                              "p5": q(on_fault, 0.05), "median": q(on_fault, 0.5)},
            "fault_p5_over_normal_max": (round(float(np.quantile(on_fault, 0.05) / normal.max()), 1)
                                         if normal.max() > 0 else None)}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(RESULTS / "check_residuals.json"))
    ap.add_argument("--worlds", default="paper,realistic", help="comma list of paper,realistic (default both)")
    ap.add_argument("--checks", default=",".join(CASES),
                    help=f"comma list of {','.join(CASES)} (default all); with fewer, the out file's other rows are kept")
    a = ap.parse_args(argv)
    checks, worlds = a.checks.split(","), a.worlds.split(",")
    unknown = sorted(set(checks) - set(CASES))
    if unknown:
        ap.error(f"unknown check(s) {', '.join(unknown)}; expected some of {', '.join(CASES)}")
    out_path = Path(a.out)
    before = json.loads(out_path.read_text()) if out_path.exists() and set(checks) != set(CASES) else {"rows": []}
    kept = [r for r in before["rows"] if not (r["check"] in checks and r["world"] in worlds)]
    rows = []
    for world in worlds:
        for name, v in sorted(VESSELS.items()):
            for check, maneuver in (("position", "waypoint"), ("position_rms", "waypoint"), ("position_median", "waypoint"),
                                    ("position_trimmed", "waypoint"), ("steering", "zigzag"), ("current", "waypoint"),
                                    ("drift", "waypoint")):
                if check not in checks:
                    continue
                runs = {"steering": steering_available(name, maneuver),
                        "position_trimmed": world == "realistic" and periodic_fixes(name),
                        "current": world == "realistic" and name in CHECK_TWINS["current"],
                        "drift": world == "realistic" and name in CHECK_TWINS["drift"]}.get(check, True)
                if maneuver in v.maneuvers and runs:
                    rows.append(measure(name, check, world))
                    print(json.dumps(rows[-1]), flush=True)
    out = {"benchmark": "check_residuals", "date": now(), "machine": machine(), "worlds": worlds,
           "checks": checks, "kept_rows": {"n": len(kept), "date": before.get("date")},
           "plans": "rq1 (position), rq2 (steering) and rq3 (current, drift), seed 0: normal validation missions; test "
                    "missions' OOD rows",
           "rows": kept + rows}
    out_path.write_text(json.dumps(out, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
