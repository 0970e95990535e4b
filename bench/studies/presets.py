"""Curated demo presets for the Live twin: per vessel, a scenario where its shipped twin warns early.

    python -m bench.studies.presets [--seeds 8] [--world paper|realistic] [--vessels LIST] [--out oddit/app/presets.json]

For each vessel's default manoeuvre (waypoint where it has one), as the Live page plays it by default:
the installed twin validation ranks best for it, its recommended detector in causal mode with its
stored calibrated decision and envelope.  It plays every disturbance the vessel can have at its
default magnitude, onset 600 s, over seeds ``1000 ..`` on ``free_scenario`` missions (a path or zigzag
of no plan: the test missions are never touched), exactly as the page does (``LiveSession``), and
keeps the run with the longest lead before the vessel's state left its
normal envelope among those with no false alarm; where no run has such a lead (the state never
left its envelope, or the twin was late), the earliest alarm after the onset without a false alarm.
These are demonstrations, chosen by their outcome and labelled as such on the page; they are not an
evaluation (docs/evaluation.md is).
Writes the presets with what was measured for each, and the world they were played in: a run for one
world replaces that world's presets in the file (of the vessels it plays) and keeps the others.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

from bench.common import ROOT
from oddit.app.live import LiveSession
from oddit.detect import registry as R
from oddit.detect.calibration import read_calibration
from oddit.detect.recommend import recommended_twin
from oddit.sim.scenario import KINDS, Disturbance, free_scenario, magnitude_of, valid_disturbances
from oddit.twin import DigitalTwin
from oddit.vessels import VESSEL_NAMES, get_vessel

ONSET = 600.0
FIRST_SEED = 1000


def candidates(vessel: str, seeds: int, world: str = "paper"):
    v = get_vessel(vessel)
    maneuver = "waypoint" if "waypoint" in v.maneuvers else v.maneuvers[0]
    for kind in valid_disturbances(vessel, maneuver):
        if kind == "none":
            continue
        mag = magnitude_of(kind, world)
        for seed in range(FIRST_SEED, FIRST_SEED + seeds):
            yield maneuver, kind, 0.0 if mag is None else mag.default, seed


def play(vessel: str, maneuver: str, kind: str, magnitude: float, seed: int, twin, detector, envelope,
         world: str = "paper") -> dict:
    mag = magnitude_of(kind, world)
    sc = free_scenario(vessel, maneuver, seed, duration=3600.0 if maneuver == "waypoint" else 1200.0, world=world,
                       disturbance=Disturbance(kind, 0.0 if mag is None else mag.to_si(magnitude), onset=ONSET))
    live = LiveSession(sc, twin, "causal", detector=detector, envelope=envelope)
    live.advance(live.n)
    d = live.debrief()
    return {"vessel": vessel, "maneuver": maneuver, "disturbance": kind, "magnitude": magnitude, "seed": seed,
            "onset": ONSET, "world": world, "warned_first": d.envelope == "yes", "lead_s": d.lead, "false_alarms": d.false_alarms,
            "first_alarm_s": d.first_alarm, "arrival_s": d.arrival}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=8)
    ap.add_argument("--world", choices=("paper", "realistic"), default="paper")
    ap.add_argument("--vessels", help="comma list (default every vessel)")
    ap.add_argument("--out", default=str(ROOT / "oddit" / "app" / "presets.json"))
    a = ap.parse_args()
    vessels = a.vessels.split(",") if a.vessels else list(VESSEL_NAMES)
    presets, tried_of = [], {}
    world_tag = "" if a.world == "paper" else f" ({a.world} world)"
    for vessel in vessels:
        v = get_vessel(vessel)
        maneuver = "waypoint" if "waypoint" in v.maneuvers else v.maneuvers[0]
        folder = recommended_twin(f"{vessel}-{maneuver}", world=a.world)
        twin = DigitalTwin.load(folder)
        cal = read_calibration(twin, folder, ("causal",), ("calibrated",))
        detector = cal.detector(cal.recommended, twin, "causal", "calibrated")
        envelope = cal.envelope(twin)
        runs = []
        for maneuver, kind, magnitude, seed in candidates(vessel, a.seeds, a.world):
            runs.append(play(vessel, maneuver, kind, magnitude, seed, twin, detector, envelope, a.world))
            tried_of[vessel] = tried_of.get(vessel, 0) + 1
            print(json.dumps(runs[-1]), flush=True)
        clean = [r for r in runs if r["false_alarms"] == 0 and r["first_alarm_s"] is not None]
        led = [r for r in clean if r["warned_first"] and r["lead_s"] is not None]
        if led:
            best = max(led, key=lambda r: r["lead_s"])
            best["name"] = (f"{v.title}{world_tag}: {KINDS[best['disturbance']].label}, warned {best['lead_s']:.0f} s "
                            "before the vessel left its normal envelope")
        elif clean:
            best = min(clean, key=lambda r: r["first_alarm_s"])
            best["name"] = (f"{v.title}{world_tag}: {KINDS[best['disturbance']].label}, alarm "
                            f"{best['first_alarm_s'] - best['onset']:.0f} s after the onset, no false alarm")
        else:
            print(f"{vessel}: no run alarmed without a false alarm in {a.seeds} seeds per disturbance", flush=True)
            continue
        presets.append({**best, "twin": folder.name, "detector": detector.name})
    try:                                   # the presets of other worlds, and of vessels not played, stay
        old = json.loads(Path(a.out).read_text())
    except (OSError, ValueError):
        old = {}
    kept = [p for p in old.get("presets", [])
            if p.get("world", "paper") != a.world or p.get("vessel") not in vessels]
    by_vessel = old.get("tried_by_world_vessel", {})       # runs played per world and vessel, for the runs kept
    by_vessel[a.world] = {**by_vessel.get(a.world, {}), **tried_of}
    tried_by = {**old.get("tried_by_world", {"paper": old.get("tried", 0)}),
                **{w: sum(n.values()) for w, n in by_vessel.items()}}
    out = {"chosen_by": "python -m bench.studies.presets (outcome on seeds 1000+ of free_scenario, onset 600 s; "
                        "demonstrations, not an evaluation)",
           "twin_mode": "causal", "rule": "calibrated", "detector": R.RECOMMENDED, "tried": sum(tried_by.values()),
           "tried_by_world": tried_by, "tried_by_world_vessel": by_vessel, "presets": [*kept, *presets]}
    Path(a.out).write_text(json.dumps(out, indent=1) + "\n")
    print(f"{len(presets)} {a.world}-world presets of {len(vessels)} vessels -> {a.out}")


if __name__ == "__main__":
    main()
