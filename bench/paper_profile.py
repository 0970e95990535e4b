"""What the `paper` profile costs here: a few epochs of it, timed per phase, extrapolated to 600 + 1000 + 100.

    python -m bench.paper_profile [--vessel remus100] [--epochs 2] [--out bench/results/paper_profile.json]

Trains the paper architecture (2 x 256, dropout 0.25, stride 1, batch 256, lr 0.0025) for ``--epochs``
epochs of each phase on the rq1 (waypoint) or rq2 (zigzag) training missions, and compares its forecast
quality with the installed quick twin on the same training data.  A benchmark, not a test.
"""
from __future__ import annotations

import argparse
import datetime as dt
import json
import time
from dataclasses import replace
from pathlib import Path

from oddit.sim.scenario import make_plan
from oddit.sim.simulate import simulate
from oddit.twin import PROFILES, DigitalTwin
from oddit.twin.installed import profile_twins

from bench.common import ROOT


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--vessel", default="remus100")
    ap.add_argument("--maneuver", default="waypoint")
    ap.add_argument("--epochs", type=int, default=2)
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "paper_profile.json"))
    a = ap.parse_args()
    paper = PROFILES["paper"]
    prof = replace(paper, name="paper-truncated", epochs_init=a.epochs, epochs_pred=a.epochs, epochs_ae=a.epochs)
    train = simulate(make_plan("rq2" if a.maneuver == "zigzag" else "rq1", a.vessel, seed=0).train)
    stamps = [time.perf_counter()]
    twin = DigitalTwin(a.vessel, a.maneuver, profile=prof, seed=0)
    twin.fit(train, progress=lambda done, total: stamps.append(time.perf_counter()))
    dts = [b - c for b, c in zip(stamps[1:], stamps[:-1])]
    e = a.epochs
    # the first epoch's gap includes data preparation; take the last epoch of each phase
    per = {"init": dts[e - 1], "pred": dts[2 * e - 1], "ae": dts[3 * e - 1]}
    full = per["init"] * paper.epochs_init + per["pred"] * paper.epochs_pred + per["ae"] * paper.epochs_ae
    quick_path = profile_twins("quick").get(f"{a.vessel}-{a.maneuver}")
    quick = DigitalTwin.load(quick_path).metrics_ if quick_path is not None else None
    out = {"date": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
           "vessel": a.vessel, "maneuver": a.maneuver, "epochs_run_per_phase": e,
           "seconds_per_epoch": per, "train_windows": twin.metrics_["train_windows"],
           "extrapolated_full_paper_hours": full / 3600,
           "paper_truncated_forecast_nrmse_train": twin.metrics_["forecast_nrmse_mean"],
           "quick_forecast_nrmse_train": quick and quick["forecast_nrmse_mean"],
           "note": "NRMSE of the 60-step forecasts on the training windows; paper-truncated ran only "
                   f"{e} of 600/1000/100 epochs"}
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(out, indent=1))
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
