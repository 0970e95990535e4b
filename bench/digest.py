"""Behaviour digest: SHA-256 of simulated CSVs and of every detector's scores for fixed seeds.

    python -m bench.digest --out bench/results/digest.json [--compare OLD.json]

A refactor that must not change behaviour (the same seeds give the same CSVs and scores) is
checked by running this before and after it and comparing the two files (``--compare`` exits 1
and names every entry that differs).  It covers every vessel and manoeuvre with each disturbance
it can have in both worlds, the CLI's CSV writer, the shipped twins' scores of the paper's four detectors in both
future-controls modes with their stored paper thresholds and of each twin's recommended detector
(causal, calibrated), and two twins trained with the ``test`` profile (weights, threshold, loss
history).
"""
from __future__ import annotations

import argparse
import hashlib
import io
import json
import math
import sys
from pathlib import Path

from bench.common import ROOT
from oddit.detect.calibration import read_calibration
from oddit.detect.registry import PAPER
from oddit.sim.scenario import (Disturbance, Scenario, generate_waypoints, magnitude_of, make_plan,
                                valid_disturbances)
from oddit.sim.simulate import simulate
from oddit.twin import DigitalTwin
from oddit.twin.installed import twins_dir
from oddit.vessels import MEASURED, VESSELS

MAGNITUDE = {"sensor": 5.0, "actuator": math.radians(45.0), "current": 0.65}   # SI
DURATION = {"waypoint": 900.0, "zigzag": 600.0}
MODES = ("causal", "recorded")


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()[:20]


def _csv(df) -> bytes:
    buf = io.StringIO()
    df.to_csv(buf, index=False)
    return buf.getvalue().encode()


def scenarios(world: str = "paper"):
    """One scenario per vessel, manoeuvre and disturbance kind (onset 300 s), seed 7; a waypoint mission
    flies the first path the generator draws from seed 7 (given explicitly: the same missions whatever
    the default path of a scenario without waypoints is).  The realistic world's are named with a
    ``realistic/`` prefix (its sensor magnitude, 5, is a multiple of nominal there)."""
    prefix = "" if world == "paper" else f"{world}/"
    for vessel in sorted(VESSELS):
        for maneuver in VESSELS[vessel].maneuvers:
            wps = {"waypoints": generate_waypoints(vessel, 1, seed=7)[0]} if maneuver == "waypoint" else {}
            for kind in valid_disturbances(vessel, maneuver):
                m = magnitude_of(kind)
                d = Disturbance(kind, MAGNITUDE.get(kind, m.to_si(m.default) if m else 0.0),
                                onset=300.0 if kind != "none" else None)
                yield f"{prefix}{vessel}-{maneuver}-{kind}", Scenario(vessel, maneuver, seed=7, world=world,
                                                                      duration=DURATION[maneuver], disturbance=d, **wps)


def fitted_twins():
    """Two small twins trained from scratch (test profile): a causal zigzag ship, a recorded-mode USV."""
    zz = simulate(make_plan("rq2", "mariner", seed=0, duration=700.0, zigzag_runs=2).train)
    yield "mariner-zigzag-causal", DigitalTwin("mariner", "zigzag", profile="test", seed=0).fit(zz)
    wp = simulate(make_plan("rq1", "otter", seed=0).train[:2])
    yield "otter-waypoint-recorded", DigitalTwin("otter", "waypoint", profile="test", future_controls="recorded",
                                                 seed=1).fit(wp)


def _fit_digest(twin) -> str:
    parts = [v.numpy().tobytes() for net in (twin.relinet_, twin.autoencoder_) for v in net.state_dict().values()]
    parts.append(json.dumps([twin.threshold_, twin.history_, twin.scaler_.to_dict()]).encode())
    return _sha(b"".join(parts))


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default=str(ROOT / "bench" / "results" / "digest.json"))
    p.add_argument("--compare", help="an earlier digest; exit 1 if any entry differs")
    a = p.parse_args(argv)
    sims, frames, measured, plans = {}, {}, {}, {}
    for name, sc in (*scenarios("paper"), *scenarios("realistic")):
        plans[name] = sc.plan
        df = simulate([sc])
        df.attrs["vessel"] = sc.vessel
        meas = [c for c in df.columns if c in MEASURED.values()]
        # a paper mission's motion as before measured positions and the world were logged; a realistic one's whole
        sims[name] = _sha(_csv(df.drop(columns=[*meas, "world"]) if sc.world == "paper" else df))
        measured[name] = _sha(df[meas].to_numpy().tobytes())
        frames[name] = df
    scores = {}
    for folder in sorted(twins_dir().iterdir()):
        if not (folder / "manifest.json").exists():
            continue
        twin = DigitalTwin.load(folder)
        cal = read_calibration(twin, folder, modes=MODES, rules=("paper",), detectors=PAPER)
        rec = read_calibration(twin, folder, ("causal",), ("calibrated",))
        own = ("" if twin.world == "paper" else f"{twin.world}/") + f"{twin.vessel}-{twin.maneuver}-"
        for name, df in frames.items():
            if not name.startswith(own):        # its vessel, manoeuvre and world
                continue
            det = rec.detector(rec.recommended, twin, "causal", "calibrated")     # with the mission's plan
            s = det.score(df, twin.forecasts(df, "causal", [plans[name]]))
            scores[f"{folder.name}/{name}/recommended:{rec.recommended}/causal"] = _sha(
                s[["t", "score", "alarm"]].to_numpy(dtype=float).tobytes())
            for mode in MODES:
                for det in PAPER:
                    s = cal.detector(det, twin, mode, "paper").score(df)
                    scores[f"{folder.name}/{name}/{det}/{mode}"] = _sha(
                        s[["t", "score", "alarm"]].to_numpy(dtype=float).tobytes())
                f = twin.forecasts(df, mode).frame(with_contributions=False, with_step_errors=False)
                scores[f"{folder.name}/{name}/forecast/{mode}"] = _sha(
                    b"".join(f.astype(float).tobytes() for f in f["forecast"]))
    fits = {name: _fit_digest(twin) for name, twin in fitted_twins()}
    report = {"simulate_csv_sha256": sims, "measured_positions_sha256": measured, "scores_sha256": scores,
              "fit_sha256": fits}
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=1) + "\n")
    print(f"{len(sims)} simulated missions, {len(scores)} score digests, {len(fits)} fits -> {out}")
    if a.compare:
        old = json.loads(Path(a.compare).read_text())
        both = [(sec, k) for sec in report for k in set(report[sec]) & set(old.get(sec, {}))]
        diff = [f"{sec}/{k}" for sec, k in both if report[sec][k] != old[sec][k]]
        gone = [f"{sec}/{k}" for sec in old for k in set(old[sec]) - set(report.get(sec, {}))]
        added = sum(len(set(report[sec]) - set(old.get(sec, {}))) for sec in report)
        print(f"compared with {a.compare}: {len(diff)} of {len(both)} common entries differ, {len(gone)} gone, "
              f"{added} added" + "".join(f"\n  {d}" for d in sorted(diff + gone)))
        diff += gone
        return 1 if diff else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
