"""The peak hold of the "+hold" scorers: its length, chosen on validation missions only.

    python -m bench.studies.hold [--twins NAME ...] [--workers 2] [--out bench/results/hold.json]

For every shipped twin (quick and standard), causal mode: ODDIT, oddit-norm and oddit-norm+pos (the
bases of the held candidates that need no plan, ``BASES``) fitted on the twin's training missions,
scored on its plan's validation missions (normal ones, and the disturbed ones: faults, sensor noise,
current spikes), and each score held at its largest over the last ``h`` seconds
(``oddit.detect.combine.held_scores``) for every ``h`` in ``HOLDS``.  Per twin and scorer: the
validation AUROC at each ``h``.  The length chosen (``chosen_hold_s``) is the one with the best mean
validation AUROC over every twin and scorer; ``oddit.detect.registry.HOLD_S`` is set from it.  The
test missions are never read.  Writes JSON; a benchmark, not a test.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

import numpy as np

from bench.common import RESULTS, run_all
from oddit.detect import registry as R
from oddit.twin.installed import installed_twins

HOLDS = (0, 5, 10, 15, 20, 30, 45, 60)             # [s]; 0 = the scorer as it is
# the held candidates without the steering check, unheld: oddit, oddit-norm, oddit-norm+pos
BASES = tuple(dataclasses.replace(R.parse(n), hold=False).name for n in R.CANDIDATES
              if R.parse(n).hold and not R.needs_plan(n))


def run_one(name: str, mode: str = "causal") -> dict:
    from oddit.detect.combine import held_scores
    from oddit.detect.detector import make_detector
    from oddit.eval import metrics as M
    from oddit.eval.missions import validation_events
    from oddit.sim.scenario import make_plan
    from oddit.sim.simulate import simulate
    from oddit.twin import DigitalTwin
    from oddit.twin.inference import set_num_threads
    from oddit.twin.installed import twins_dir

    set_num_threads(1)
    twin = DigitalTwin.load(twins_dir() / name)
    own = make_plan("rq2" if twin.maneuver == "zigzag" else "rq1", twin.vessel, seed=0)
    train = simulate(own.train)
    normal, disturbed = simulate(own.validation_normal), simulate(validation_events(twin, 0))
    f_train, f_norm, f_dist = (twin.forecasts(d, mode) for d in (train, normal, disturbed))

    out = {"twin": name, "mode": mode, "auroc": {}}
    for base in BASES:
        det = make_detector(base, twin, mode).fit(train, f_train)
        rn, rd = det.scorer.score(normal, f_norm), det.scorer.score(disturbed, f_dist)
        y = np.r_[rd["ood"].to_numpy(), np.zeros(len(rn))]
        out["auroc"][base] = {str(h): round(M.auroc(y, np.r_[held_scores(rd, h), held_scores(rn, h)]), 5)
                              for h in HOLDS}
    return out


def main(argv=None) -> int:
    names = [n for n, m in installed_twins() if m]
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--twins", nargs="+", default=names, choices=names)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=str(RESULTS / "hold.json"))
    a = ap.parse_args(argv)

    run_all(run_one, a.twins, a.workers, a.out, {"mode": "causal", "holds_s": list(HOLDS), "scorers": list(BASES)})
    doc = json.loads(Path(a.out).read_text())
    mean = {h: float(np.mean([r["auroc"][b][str(h)] for r in doc["results"] for b in BASES])) for h in HOLDS}
    doc["mean_auroc"] = {str(h): round(v, 5) for h, v in mean.items()}
    doc["chosen_hold_s"] = max(HOLDS, key=lambda h: mean[h])
    Path(a.out).write_text(json.dumps(doc, indent=1) + "\n")
    print(json.dumps({"mean_auroc": doc["mean_auroc"], "chosen_hold_s": doc["chosen_hold_s"]}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
