"""Card-vessel benchmark: a vessel ODDIT does not simulate, its twin learnt and calibrated from its logs alone.

    python -m bench.card_vessel [--vessel container] [--hours 2] [--test-hours 2] [--profile quick]
                                [--eval-seeds 0,1,2] [--out bench/results/card_vessel-VESSEL.json]

The "unknown vessel" is one of ours in the realistic world, its logs renamed and rescaled as a stranger
writes them (own column names, knots, degrees, deg/s, rps; 2 % of rows lost) and read back through a
card written for them: the twin never learns which vessel it is, and nothing is simulated for it.
Normal logs of ``--hours`` (15 min missions of no plan, seeds 2000+) train and validate the twin
(split by mission); each evaluation seed draws ``--test-hours`` of held-out normal logs of other
missions (seeds 3000 + 100 k + i).  On them: false alarms per hour of the recommended detector
(calibrated rule, 1/h) on the clean logs, and the share of injected faults detected (an alarm inside
the fault's window), one of each kind per log with a seeded onset: GNSS noise of sigma 0.1 ship
length, each control reading frozen, each angle control's reading biased 10 deg.  The twin is
calibrated as ``oddit train`` does (cross-fitted: 2 h of logs validate on 0.75 h; ``oddit.eval.crossfit``)
and, the same twin, again by the rules before (``EARLIER``: the validation split alone with the tail,
and without it), each judged on the same logs and faults.  Targets (issue 30):
<= 1 false alarm/h, >= 90 % of GNSS-noise events, >= 80 % of freezes and biases, training and
calibration of a 2 h log set in <= 10 min.  Writes JSON; not a test.
"""
from __future__ import annotations

import argparse
import json
import math
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from bench.common import RESULTS, machine, now

KNOT = 1852 / 3600
MISSION_S = 900.0
MANEUVER = {"container": "zigzag", "mariner": "zigzag", "otter": "waypoint", "remus100": "waypoint",
            "npsauv": "waypoint"}
# canonical column -> (the stranger's column name, its unit there, factor from the canonical unit to it)
STRANGER = {"t": ("time_s", "s", 1.0), "x": ("north_m", "m", 1.0), "y": ("east_m", "m", 1.0),
            "u": ("stw [kn]", "kn", 1 / KNOT), "v": ("sway [m/s]", "m/s", 1.0), "w": ("heave [m/s]", "m/s", 1.0),
            "p": ("roll rate [deg/s]", "deg/s", 180 / math.pi), "q": ("pitch rate [deg/s]", "deg/s", 180 / math.pi),
            "r": ("rot [deg/s]", "deg/s", 180 / math.pi), "phi": ("roll [deg]", "deg", 180 / math.pi),
            "theta": ("pitch [deg]", "deg", 180 / math.pi), "psi": ("hdg [deg]", "deg", 180 / math.pi),
            "delta_r": ("rudder [deg]", "deg", 180 / math.pi), "delta_s": ("stern plane [deg]", "deg", 180 / math.pi),
            "n": ("shaft [rps]", "rps", 1 / 60), "n_left": ("port shaft [rps]", "rps", 1 / 60),
            "n_right": ("stbd shaft [rps]", "rps", 1 / 60)}


# The same twin calibrated again by the rules before, judged on the same logs and faults.
EARLIER = {"before_crossfit": {"options": {"crossfit": False},
                               "rule": "calibrated on the validation split alone, the tail extrapolated (before "
                                       "2026-12-25's cross-fitting)"},
           "empirical_rule": {"options": {"crossfit": False, "tail": False},
                              "rule": "calibrated on the validation split alone, without the tail (the largest "
                                      "validation score; before 2026-12-24's tail rule)"}}


def stranger_card(vessel: str):
    """The card a stranger would write for ``vessel``'s logs as ``as_stranger`` writes them."""
    from oddit.cards import VesselCard, builtin_card

    own = builtin_card(vessel, current="unobserved")
    cols = [c for c in own.columns]
    return VesselCard(name=f"stranger-{vessel}", length_m=own.length_m,
                      columns={c: STRANGER[c][0] for c in cols},
                      units={c: STRANGER[c][1] for c in cols if STRANGER[c][1] not in ("s", "m", "m/s")},
                      states=own.states, controls=own.controls, positions=own.positions)


def as_stranger(m: pd.DataFrame, card, rng) -> pd.DataFrame:
    """One simulated mission as the stranger logs it: the measured positions, its names and units, the
    heading wrapped to +-180 deg, 2 % of rows lost."""
    src = {"x": "x_meas", "y": "y_meas"}
    out = {}
    for c in card.columns:
        x = m[src.get(c, c)].to_numpy(dtype=float)
        if c == "psi":
            x = np.angle(np.exp(1j * x))
        out[STRANGER[c][0]] = x * STRANGER[c][2]
    raw = pd.DataFrame(out)
    return raw[rng.uniform(size=len(raw)) > 0.02].reset_index(drop=True)


def logs(vessel: str, seeds, card, rng) -> list[pd.DataFrame]:
    from oddit.sim.scenario import free_scenario
    from oddit.sim.simulate import simulate

    runs = simulate([free_scenario(vessel, MANEUVER[vessel], seed=s, duration=MISSION_S, world="realistic")
                     for s in seeds])
    return [as_stranger(g, card, rng) for _, g in runs.groupby("mission", sort=True)]


def faults(card) -> list[tuple[str, str | None, str]]:
    """(kind, control, magnitude as `oddit inject` takes it) of the evaluation's faults."""
    return ([("gnss-noise", None, "0.1L")] + [("control-freeze", c, None) for c in card.controls]
            + [("control-bias", c, "10") for c in card.controls if c.startswith("delta")])


def evaluate(twin, folder, card, test_logs, detector: str, rng) -> dict:
    """``detector``'s false alarms on the clean held-out logs and its detections of injected faults."""
    from oddit.detect.calibration import read_calibration
    from oddit.eval import metrics as M
    from oddit.inject import inject, parse_magnitude
    from oddit.resample import read_with_card

    det = read_calibration(twin, folder, ("causal",), ("calibrated",), 1.0, detectors=(detector,)).detector(
        detector, twin, "causal", "calibrated")
    fa, hours = 0, 0.0
    for i, raw in enumerate(test_logs):
        frame, _ = read_with_card(raw, card, source=f"test{i}")
        d = det.decide(det.score(frame))
        for _, g in d.groupby("mission"):
            fa += M.alarm_episodes(g["t"].to_numpy(), g["alarm"].to_numpy(), det.decision_.logic.min_gap)
        hours += len(frame) / 3600.0
    by_kind: dict[str, list] = {}
    for i, raw in enumerate(test_logs):
        t0 = float(raw[card.columns["t"]].iloc[0])
        for kind, control, text in faults(card):
            onset = float(rng.uniform(180.0, MISSION_S - 300.0))
            f = inject(raw, card, kind, onset, parse_magnitude(text, kind, card), control, 240.0,
                       seed=int(rng.integers(2**31)))
            frame, _ = read_with_card(f, card, source=f"test{i}")
            d = det.decide(det.score(frame))
            hit = [M.detection_delay(g["t"].to_numpy(), g["alarm"].to_numpy(), t0 + onset, t0 + onset + 240.0)
                   for _, g in d.groupby("mission")]                  # every segment (a lost-row gap splits one)
            delay = min((h for h in hit if np.isfinite(h)), default=math.nan)
            by_kind.setdefault(f"{kind}{f' {control}' if control else ''}", []).append(delay)
    events = {k: {"n": len(v), "detected": round(float(np.isfinite(v).mean()), 4),
                  "median_delay_s": float(np.nanmedian(v)) if np.isfinite(v).any() else None}
              for k, v in by_kind.items()}
    return {"detector": detector, "false_alarms": int(fa), "clean_hours": round(hours, 3),
            "false_alarms_per_hour": round(fa / hours, 4) if hours else None, "events": events}


def pool(results: dict, detectors) -> dict:
    """Per detector, over the evaluation seeds: false alarms per hour over all clean hours, and each
    fault kind's share detected per seed, its median and the events in all."""
    out = {}
    for d in detectors:
        fa = sum(results[k][d]["false_alarms"] for k in results)
        hours = sum(results[k][d]["clean_hours"] for k in results)
        kinds = next(iter(results.values()))[d]["events"].keys()
        out[d] = {"false_alarms_per_hour": round(fa / hours, 4), "clean_hours": round(hours, 2),
                  "detected": {kind: {"by_seed": [results[k][d]["events"][kind]["detected"] for k in results],
                                      "median_over_seeds": float(np.median([results[k][d]["events"][kind]["detected"]
                                                                            for k in results])),
                                      "n": sum(results[k][d]["events"][kind]["n"] for k in results)}
                               for kind in kinds}}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--vessel", default="container", choices=sorted(MANEUVER))
    ap.add_argument("--hours", type=float, default=2.0, help="normal log hours to train and validate on")
    ap.add_argument("--test-hours", type=float, default=2.0, help="held-out normal log hours per evaluation seed")
    ap.add_argument("--profile", default="quick", choices=("quick", "test", "paper"))
    ap.add_argument("--eval-seeds", default="0,1,2")
    ap.add_argument("--seed", type=int, default=0, help="the twin's seed (its split, its training)")
    ap.add_argument("--out")
    a = ap.parse_args()
    from oddit.detect import registry as R
    from oddit.eval.calibrate import calibrate
    from oddit.twin.card_twin import train_card_twin

    card = stranger_card(a.vessel)
    rng = np.random.default_rng(a.seed)
    n_train = max(2, round(a.hours * 3600 / MISSION_S))
    n_test = max(1, round(a.test_hours * 3600 / MISSION_S))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "logs"
        folder.mkdir()
        for k, raw in enumerate(logs(a.vessel, range(2000, 2000 + n_train), card, rng)):
            raw.to_csv(folder / f"trial{k:02d}.csv", index=False)
        said: list[str] = []
        out = Path(tmp) / "twin"
        t0 = time.perf_counter()
        twin = train_card_twin(card, [folder], out, profile=a.profile, seed=a.seed, say=said.append)
        t1 = time.perf_counter()
        copies = {name: Path(tmp) / f"twin-{name}" for name in EARLIER}
        for where in copies.values():
            shutil.copytree(out, where)
        cal = calibrate(twin, out, modes=("causal",))                       # as `oddit train` does
        t2 = time.perf_counter()
        runs_state = json.loads((out / "calibration.json").read_text())["scorers"]["causal"].get(R.CHECKS["frozen"], {})
        earlier = {name: calibrate(twin, copies[name], modes=("causal",), **EARLIER[name]["options"])
                   for name in EARLIER}                                   # the same twin, the rules before
        seeds = [int(k) for k in a.eval_seeds.split(",")]
        runs = {"shipped": (out, cal), **{name: (copies[name], earlier[name]) for name in EARLIER}}
        results = {name: {} for name in runs}
        for k in seeds:
            test_logs = logs(a.vessel, range(3000 + 100 * k, 3000 + 100 * k + n_test), card, rng)
            faults_rng = lambda: np.random.default_rng(10_000 + k)        # noqa: E731 - the same faults for all
            for name, (where, c) in runs.items():
                results[name][str(k)] = {d: evaluate(twin, where, card, test_logs, d, faults_rng())
                                         for d in dict.fromkeys((c.recommended, R.ODDIT))}

    def figures(c, res) -> dict:
        dets = tuple(dict.fromkeys((c.recommended, R.ODDIT)))
        return {"recommended": c.recommended, "recommended_why": c.why(),
                "decisions": {d: c.decisions[("calibrated", d, "causal")].to_dict() for d in dets},
                "pooled": pool(res, dets), "by_eval_seed": res}

    result = {"benchmark": "card_vessel", "date": now(), "machine": machine(), "vessel_behind_the_card": a.vessel,
              "maneuver": MANEUVER[a.vessel], "world": "realistic", "mode": "causal",
              "rule": "calibrated, 1 false alarm per hour, on the card twin's own validation logs: every mission "
                      "scored out of fold where the validation split is too short for the budget (cross-fitted), "
                      "the tail extrapolated where even that is",
              "profile": a.profile, "card": card.to_dict(), "train_hours": round(n_train * MISSION_S / 3600, 2),
              "test_hours_per_seed": round(n_test * MISSION_S / 3600, 2), "eval_seeds": seeds,
              "split_and_notes": [s for s in said if "training mission" in s or "warning" in s],
              "train_s": round(t1 - t0, 1), "calibrate_s": round(t2 - t1, 1),
              "train_and_calibrate_s": round(t2 - t0, 1), "target_train_and_calibrate_s": 600,
              **figures(cal, results["shipped"]),
              "frozen_check_normal_runs_s": dict(zip(runs_state.get("readings", []), runs_state.get("normal_runs", []))),
              **{name: {"rule": EARLIER[name]["rule"], **figures(earlier[name], results[name])} for name in EARLIER}}
    path = Path(a.out or RESULTS / f"card_vessel-{a.vessel}.json")
    path.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps({k: result[k] for k in ("train_and_calibrate_s", "recommended", "pooled")}, indent=1))
    for name in EARLIER:
        print(name, json.dumps({k: result[name][k] for k in ("recommended", "pooled")}, indent=1))


if __name__ == "__main__":
    main()
