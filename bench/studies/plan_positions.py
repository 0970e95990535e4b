"""Plan mode's pilot replayed on the measured positions against the true ones, under sensor noise.

    python -m bench.studies.plan_positions [--out bench/results/plan_positions.json]

For a Mariner and an Otter waypoint mission with sigma = 6 m position noise from 200 s for 120 s
(the paper's fresh sample per 0.05 s step, and GNSS-like fixes held 1 s), the pilot (``PlanRollout``)
is replayed along the log up to t with the measured positions (``x_meas`` ...) in place of the true
ones, or with the true ones, and run 1-10 s ahead on the true states; its controls are compared with
the logged ones (mean absolute error per control, 1, 3 and 10 s ahead), and so is the held control
(causal mode's guess).  Says why plan mode replays the true positions.  Writes JSON; not a test.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from bench.common import RESULTS, machine, now
from oddit.sim.scenario import PLAN_PATHS, Disturbance, Scenario, generate_waypoints
from oddit.sim.simulate import simulate
from oddit.twin.plan import PlanRollout
from oddit.vessels import MEASURED, get_vessel

AHEAD = (1, 3, 10)


def errors(vessel: str, rate_hz: float | None) -> dict:
    v = get_vessel(vessel)
    # the path seed 4 drew when a scenario's own path came from the plans' stream (the recorded results' path;
    # a Scenario given no waypoints now draws from FREE_PATHS)
    wps = generate_waypoints(vessel, 1, seed=4, stream=PLAN_PATHS)[0]
    sc = Scenario(vessel, "waypoint", waypoints=wps, duration=800.0, seed=4,
                  disturbance=Disturbance("sensor", 6.0, onset=200.0, duration=120.0, rate_hz=rate_hz))
    g = simulate([sc])
    S, C = g[list(v.feature_states)].to_numpy(), g[list(v.controls)].to_numpy()
    idx = np.arange(205, 300, 3)                    # inside the noise window, 10 s before its end at most
    out = {"controls": list(v.controls)}
    for name in ("measured", "true"):
        frame = g.copy()
        if name == "measured":
            for c, m in MEASURED.items():
                if c in frame:
                    frame[c] = frame[m]
        b = PlanRollout(sc.plan, frame).start(idx)
        err = [np.abs(b.advance(S[idx + k - 1], v.feature_states) - C[idx + k]).mean(axis=0) for k in range(1, 11)]
        out[f"pilot_on_{name}_positions"] = {f"{k}s": err[k - 1].round(5).tolist() for k in AHEAD}
    out["held_control"] = {f"{k}s": np.abs(C[idx] - C[idx + k]).mean(axis=0).round(5).tolist() for k in AHEAD}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default=str(RESULTS / "plan_positions.json"))
    a = ap.parse_args()
    res = {"benchmark": "plan_positions", "date": now(), "machine": machine(), "sigma_m": 6.0,
           "units": "mean |control - logged control| in the control's unit (rad, rpm)", "results": {}}
    for vessel in ("mariner", "otter"):
        for rate in (None, 1.0):
            res["results"][f"{vessel}, noise {'every step' if rate is None else '1 Hz fixes'}"] = errors(vessel, rate)
    Path(a.out).write_text(json.dumps(res, indent=1) + "\n")
    print(json.dumps(res["results"], indent=1))


if __name__ == "__main__":
    main()
