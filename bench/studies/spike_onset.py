"""How much of a current spike's AUROC is lost in its first seconds (the detector's response time)?

    python -m bench.studies.spike_onset --db RQ3.duckdb [--detector-like 'drift-check%'] [--out F]

Reads stored RQ3 runs (``oddit experiment --plan rq3 ...``; the test missions, already evaluated: this
picks nothing) and gives, per vessel, the per-row AUROC of the detector's score over the current
missions (calibrated rule, causal mode), and the same with the first k seconds after each spike's onset
left out of the positives (k = 5, 10, 20, 30).  What the leaving-out recovers is the share of the gap to
100 % that the statistic's response time costs; what is left is normal rows that score as high as the
spike's.  Writes JSON; not a test.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from bench.common import RESULTS, machine, now

SKIPS_S = (5, 10, 20, 30)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--db", required=True, help="a results database holding RQ3 runs")
    ap.add_argument("--detector-like", default="drift-check%", help="SQL LIKE pattern of the detector")
    ap.add_argument("--out", default=str(RESULTS / "spike_onset.json"))
    a = ap.parse_args()
    import duckdb
    from sklearn.metrics import roc_auc_score

    con = duckdb.connect(a.db, read_only=True)
    rows = con.execute("""select r.vessel, r.detector, r.world, r.current, r.seed, t.t, t.score, t.ood, e.onset
                          from traces t join runs r using (run_id) left join events e using (run_id)
                          where r.rule = 'calibrated' and r.mode = 'causal' and r.disturbance = 'current'
                            and r.detector like ?""", [a.detector_like]).df()
    out = {}
    for (vessel, detector, world, current), g in rows.groupby(["vessel", "detector", "world", "current"]):
        y, s = g["ood"].to_numpy(), g["score"].to_numpy()
        since = (g["t"] - g["onset"]).to_numpy()
        full = roc_auc_score(y, s)
        out[vessel] = {"detector": detector, "world": world, "current": current, "missions": int(g["seed"].nunique()),
                       "rows": len(g), "spike_rows": int(y.sum()), "auroc": round(full, 4),
                       "auroc_without_first_s": {str(k): round(roc_auc_score(y[~((y == 1) & (since < k))],
                                                                             s[~((y == 1) & (since < k))]), 4)
                                                 for k in SKIPS_S}}
        out[vessel]["gap_recovered_by_10_s"] = round((out[vessel]["auroc_without_first_s"]["10"] - full) / (1 - full), 3)
    result = {"study": "spike_onset", "date": now(), "machine": machine(), "db": Path(a.db).name,
              "mode": "causal", "rule": "calibrated (1 false alarm per hour on validation)", "by_vessel": out}
    Path(a.out).write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
