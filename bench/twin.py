"""Twin benchmark: forecast quality and detection of the installed twins on their plans' test missions.

    python -m bench.twin [--twins data/twins] [--out bench/results/twin.json] [--seed 0]

For every twin: simulate the test missions of its plan(s) (rq1 sensor noise and, where the vessel sees a
current, rq3; rq2 actuator faults for zigzag twins), never seen in training, and report per plan and
future-controls mode the paper's ODDIT under the paper rule (the twin itself, what this measures):
AUROC, TNR@TPR95, alarm rate on normal and OOD rows, and the forecast RMSE per state on normal rows.
Writes JSON; a benchmark, not a test.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from bench.common import RESULTS, ROOT, machine, now
from oddit.detect.calibration import read_calibration
from oddit.detect.registry import ODDIT
from oddit.eval.metrics import auroc, tnr_at_tpr
from oddit.sim.scenario import make_plan
from oddit.sim.simulate import simulate
from oddit.twin import DigitalTwin
from oddit.vessels import get_vessel

def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--twins", default=str(ROOT / "data" / "twins"))
    ap.add_argument("--out", default=str(RESULTS / "twin.json"))
    ap.add_argument("--seed", type=int, default=0, help="plan seed (the shipped twins were trained on seed 0)")
    a = ap.parse_args()
    results = []
    for d in sorted(Path(a.twins).glob("*/manifest.json")):
        twin = DigitalTwin.load(d.parent)
        plans = ["rq2"] if twin.maneuver == "zigzag" else ["rq1"] + (["rq3"] if get_vessel(twin.vessel).supports_current else [])
        for plan in plans:
            test = simulate(make_plan(plan, twin.vessel, seed=a.seed).test)
            for mode in ("causal", "recorded"):
                t0 = time.perf_counter()
                det = read_calibration(twin, d.parent, (mode,), ("paper",), detectors=(ODDIT,)).detector(ODDIT, twin, mode)
                fc = twin.forecasts(test, mode)
                s = det.score(test, fc).assign(forecast=fc.frame(True, False, False)["forecast"])   # that mode's paper threshold
                elapsed = time.perf_counter() - t0
                normal = s[s.ood == 0]
                rmse = {}
                for m, g in test.groupby("mission"):
                    rows = normal[normal.mission == m]
                    rows = rows[rows.t <= g.t.max() - twin.horizon]
                    if len(rows):
                        fc = np.stack(rows["forecast"].to_numpy())                 # (n, H, Y)
                        Yv = g.set_index("t")[list(twin.state_features)]
                        act = np.stack([Yv.loc[t + 1:t + twin.horizon].to_numpy() for t in rows.t])
                        rmse.setdefault("se", []).append(((fc - act) ** 2).reshape(-1, fc.shape[-1]))
                se = np.concatenate(rmse["se"]) if rmse else np.zeros((1, len(twin.state_features)))
                results.append({
                    "twin": d.parent.name, "vessel": twin.vessel, "maneuver": twin.maneuver,
                    "profile": twin.manifest()["profile"]["name"], "trained_mode": twin.future_controls,
                    "plan": plan, "mode": mode, "test_missions": int(test.mission.nunique()), "rows": len(s),
                    "auroc": auroc(s.ood, s.score), "tnr_at_tpr95": tnr_at_tpr(s.ood, s.score),
                    "alarm_rate_normal": float(s.alarm[s.ood == 0].mean()),
                    "alarm_rate_ood": float(s.alarm[s.ood == 1].mean()),
                    "forecast_rmse_normal": dict(zip(twin.state_features, np.sqrt(se.mean(axis=0)).round(5).tolist())),
                    "score_seconds": round(elapsed, 2), "detector": ODDIT, "rule": "paper", "threshold": det.threshold_,
                })
                r = results[-1]
                print(f"{r['twin']:18s} {plan} {mode:8s} AUROC {r['auroc']:.3f} TNR@95 {r['tnr_at_tpr95']:.3f} "
                      f"alarms normal {r['alarm_rate_normal']:.3f} ood {r['alarm_rate_ood']:.3f}")
    out = {"date": now(), "machine": machine(), "results": results}
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(out, indent=1))
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
