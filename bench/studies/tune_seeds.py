"""Does a searched standard profile beat quick under other training seeds, or only under the search's?

    python -m bench.studies.tune_seeds --twin NAME [--seeds 1 2] [--workers 2]
                                       [--out bench/results/tune_seeds-NAME.json]

A search picks the trial with the best validation AUROC, so its best value is an optimistic estimate
of what its profile gives: the training seed alone moves the objective by a few hundredths on some
twins (docs/twin.md, Otter waypoint). Here the twin's recorded standard profile
(``oddit/twin/standard_profiles.json``) and quick are trained again under other seeds, on the same
training missions, and scored with the search's own objective (ODDIT's AUROC on the plan's validation
missions of seed 0, causal; the test missions are never read). The seed-0 values are the record's.
Writes JSON; a benchmark, not a test.
"""
from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from bench.common import RESULTS, machine, now


def run_one(twin: str, which: str, seed: int) -> dict:
    import torch

    torch.set_num_threads(1)
    from oddit.eval.tune import _data, validation_auroc
    from oddit.twin import DigitalTwin
    from oddit.twin import profiles as P
    from oddit.twin.inference import set_num_threads

    set_num_threads(1)
    vessel, maneuver = twin.split("-")[:2]
    current = "unobserved" if twin.endswith("-unobserved") else "observed"
    profile = P.PROFILES["quick"] if which == "quick" else P.standard_profiles()[twin]
    data = _data(vessel, maneuver, current, 0)
    (train, train_sc), _, _ = data
    model = DigitalTwin(vessel, maneuver, profile=profile, future_controls="causal", seed=seed, current=current)
    started = time.perf_counter()
    model.fit(train, plans=train_sc)
    fit_s = time.perf_counter() - started
    return {"profile": which, "seed": seed, "validation_auroc": validation_auroc(model, data, "causal"),
            "fit_seconds": round(fit_s, 1)}


def main(argv=None) -> int:
    import concurrent.futures as cf
    import json
    import multiprocessing as mp

    from oddit.twin import profiles as P

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--twin", required=True, help="a twin with a recorded standard profile, e.g. mariner-waypoint")
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2], help="training seeds besides the search's 0")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out")
    a = ap.parse_args(argv)
    record = P.standard_profiles()
    if a.twin not in record:
        ap.error(f"no standard profile is recorded for {a.twin!r}; recorded: {', '.join(sorted(record))}")
    entry = json.loads(P.STANDARD_FILE.read_text())[a.twin]
    jobs = [(which, s) for s in a.seeds for which in ("standard", "quick")]
    started = time.perf_counter()
    runs = []
    with cf.ProcessPoolExecutor(a.workers, mp_context=mp.get_context("spawn")) as ex:
        for done in cf.as_completed([ex.submit(run_one, a.twin, which, s) for which, s in jobs]):
            runs.append(done.result())
            print(json.dumps(runs[-1]), flush=True)                 # each as it comes: the slow ones last
    runs.sort(key=lambda r: (r["seed"], r["profile"] != "standard"))
    runs = [{"profile": "standard", "seed": 0, "validation_auroc": entry["validation_auroc"], "from": "record"},
            {"profile": "quick", "seed": 0, "validation_auroc": entry["quick_validation_auroc"], "from": "record"}] + runs
    by = {w: [r["validation_auroc"] for r in runs if r["profile"] == w] for w in ("standard", "quick")}
    wins = sum(s > q for s, q in zip(by["standard"], by["quick"]))
    doc = {"date": now(), "machine": machine(),
           "twin": a.twin, "mode": "causal", "split": "validation only (plan seed 0)",
           "objective": "ODDIT AUROC on the validation missions", "study": entry["study"],
           "seconds": round(time.perf_counter() - started, 1), "runs": runs,
           "mean": {w: float(np.mean(v)) for w, v in by.items()},
           "standard_beats_quick": f"{wins} of {len(by['quick'])} seeds"}
    out = Path(a.out or RESULTS / f"tune_seeds-{a.twin}.json")
    out.write_text(json.dumps(doc, indent=1) + "\n")
    print(json.dumps({k: doc[k] for k in ("mean", "standard_beats_quick")}))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
