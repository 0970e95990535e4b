"""Where does the drift check lose its AUROC on an unobserved current spike, and does a cheap change win it back?

    python -m bench.studies.drift_model [--seeds 0 1 2 3] [--out bench/results/drift_model.json]

For the realistic waypoint twins without a current sensor: the plan's validation missions of plan seeds
``--seeds`` (the normal ones, and the current spikes among the disturbed ones), the drift check fitted on the
plan's training missions, alone, scored from the row it is (``RecentChange._missions``).  Per variant, the
per-row AUROC of the spike rows against every normal row, and the normal residual's worst and 99.9 %
quantile:

- ``shipped``: ``drift.DriftCheck`` as it is;
- ``filtered``: the controls and yaw rate through first-order low-passes (2, 5, 10, 20 s) instead of the
  point lags (``drift.LAGS``): the speed through the water follows the controls through the vessel's
  dynamics, and a filter also averages their feedback noise;
- ``products``: the shipped features plus the pairwise products of the controls and yaw rate, now and 5
  and 10 s before;
- ``yaw_accel``: a hard turn is also a change of yaw rate over 2 s past its training 98 % quantile (the
  turn's entry, before |r| passes ``TURN_QUANTILE``);
- ``gap_least5``: through a hard turn the residual holds the least of its last 5 steady values, not the
  last one (a turn's entry leaves a high value that the hold carries through the turn).

And two diagnoses, for evaluation only (they read the simulator's ``*_true`` columns, which no detector
reads): ``true_current``, the same statistic on the true current (``Vc_true``, ``beta_c_true``): what a
perfect water-velocity model would give; and the estimate's error against it on the normal steady samples
(std per NED component after the median over the 300 s before, per sample and over 2 and 15 samples),
with the logged speeds, heading, yaw rate and controls as measured, and with them replaced by their true
values (what the instruments' noise adds).  The test missions are never read.  Writes JSON; a study, not
a test.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import time

import numpy as np
import pandas as pd

from bench.common import RESULTS, machine, now

TWINS = ("otter-waypoint-unobserved-quick-realistic", "remus100-waypoint-unobserved-quick-realistic")
TAUS = (2, 5, 10, 20)        # [s] the low-passes of ``filtered``
YAW_LAG, YAW_QUANTILE = 2, 0.98
LEAST_OF = 5


def _lowpass(x: np.ndarray, tau: float) -> np.ndarray:
    """First-order low-pass of 1 s samples with time constant ``tau`` [s], started at the first value."""
    from scipy.signal import lfilter

    a = 1.0 / tau
    y, _ = lfilter([a], [1.0, a - 1.0], x, zi=[(1.0 - a) * x[0]])
    return y


def filtered_features(g: pd.DataFrame, controls: tuple[str, ...]) -> np.ndarray:
    from oddit.detect import drift as D

    cols = [np.ones(len(g))]
    for c in (*controls, *D.STATES):
        x = g[c].to_numpy(dtype=float)
        for v in (x, np.abs(x) if c in D.STATES else x * x):
            cols += [v, *(_lowpass(v, t) for t in TAUS)]
    th = g[D.PITCH].to_numpy(dtype=float) if D.PITCH in g.columns else np.zeros(len(g))
    return np.column_stack([*cols, th, np.cos(th)])


def product_features(g: pd.DataFrame, controls: tuple[str, ...], shipped=None) -> np.ndarray:
    from oddit.detect import drift as D

    raw = [g[c].to_numpy(dtype=float) for c in (*controls, *D.STATES)]
    extra = [D._lagged(raw[i] * raw[j], k) for i in range(len(raw)) for j in range(i + 1, len(raw)) for k in (0, 5, 10)]
    return np.column_stack([shipped(g, controls), *extra])


@contextlib.contextmanager
def features(fn):
    """The drift check's features replaced by ``fn`` (``drift_features``' signature) inside the block."""
    from oddit.detect import drift as D

    shipped = D.drift_features
    D.drift_features = fn
    try:
        yield
    finally:
        D.drift_features = shipped


def variants():
    from oddit.detect import drift as D
    from oddit.detect.checks import CURRENT_SHORTS, current_residuals

    class YawAccel(D.DriftCheck):
        def fit(self, missions, forecasts=None):
            frame = self.twin.check(missions)
            self.accel_ = float(np.quantile(np.concatenate([self._accel(g) for _, g in frame.groupby("mission")]),
                                            YAW_QUANTILE))
            return super().fit(missions, forecasts)

        @staticmethod
        def _accel(g):
            r = g["r"].to_numpy(dtype=float)
            return np.abs(r - D._lagged(r, YAW_LAG))

        def steady(self, g):
            hard = (np.abs(g["r"].to_numpy(dtype=float)) > self.turn_) | (self._accel(g) > self.accel_)
            return pd.Series(hard, dtype=float).rolling(D.TURN_HOLD + 1, min_periods=1).max().to_numpy() == 0.0

    class GapLeast(D.DriftCheck):
        def residual_set(self, g):
            c, out = self.current(g), []
            gap = np.isnan(c).any(axis=1)
            for s in CURRENT_SHORTS:
                r = pd.Series(current_residuals(c, short=s, min_short=max(s // 2, 1)))
                held = r.rolling(LEAST_OF, min_periods=1).min().where(~gap).ffill()
                out.append(r.where(~gap).fillna(held).ffill().fillna(0.0).to_numpy())
            return np.column_stack(out)

    shipped = D.drift_features
    return {"shipped": (D.DriftCheck, shipped), "filtered": (D.DriftCheck, filtered_features),
            "products": (D.DriftCheck, lambda g, c: product_features(g, c, shipped)),
            "yaw_accel": (YawAccel, shipped), "gap_least5": (GapLeast, shipped)}


def _true_current(g: pd.DataFrame) -> np.ndarray:
    v, b = g["Vc_true"].to_numpy(dtype=float), g["beta_c_true"].to_numpy(dtype=float)
    return np.column_stack([v * np.cos(b), v * np.sin(b)])


def _figures(y, disturbed, normal) -> dict:
    from oddit.eval import metrics as M

    return {"auroc": round(M.auroc(y, np.nan_to_num(np.r_[disturbed, normal])), 4),
            "normal_worst": round(float(np.nanmax(normal)), 4),
            "normal_q999": round(float(np.nanquantile(normal, 0.999)), 4)}


def run_one(name: str, seed: int) -> dict:
    from oddit.detect.checks import CURRENT_SHORTS, current_residuals
    from oddit.eval.missions import _Missions
    from oddit.sim.simulate import simulate
    from oddit.twin import DigitalTwin
    from oddit.twin.installed import twins_dir

    twin = DigitalTwin.load(twins_dir() / name)
    data = _Missions(twin, seed)
    disturbed = simulate([s for s in data.events if s.disturbance.kind == "current"])
    out, y = {}, None
    for vn, (cls, fn) in variants().items():
        with features(fn):
            chk = cls(twin).fit(data.train)
            res = {}
            for part, frame in (("normal", data.normal), ("disturbed", disturbed)):
                ms = list(chk._missions(frame))
                res[part] = np.concatenate([chk.residuals(g)[rows] for _, g, rows in ms])
                if part == "disturbed" and y is None:
                    labels = np.concatenate([g["ood"].to_numpy()[rows] for _, g, rows in ms])
                    y = np.r_[labels, np.zeros(len(res["normal"]))]
            out[vn] = _figures(y, res["disturbed"], res["normal"])
            if vn == "shipped":
                shipped = chk
    # diagnoses (the simulator's truth; evaluation only)
    truth = {}
    for part, frame in (("normal", data.normal), ("disturbed", disturbed)):
        sets = []
        for _, g, rows in shipped._missions(frame):
            c = _true_current(g)
            c[~shipped.steady(g)] = np.nan
            r = np.column_stack([pd.Series(current_residuals(c, short=s, min_short=max(s // 2, 1))).ffill()
                                 .fillna(0.0).to_numpy() for s in CURRENT_SHORTS])
            sets.append(r[rows])
        truth[part] = np.vstack(sets)
    worst = np.nanmax(truth["normal"], axis=0)
    out["true_current"] = _figures(y, *(np.max(truth[p] / worst, axis=1) * worst[-1] for p in ("disturbed", "normal")))
    errors = {}
    for label, true_cols in (("as_logged", ()), ("instruments_true", ("u", "v", "psi", "r", *shipped.controls))):
        es = []
        for _, g, _ in shipped._missions(data.normal):
            g2 = g.copy()
            for c in true_cols:
                g2[c] = g2[f"{c}_true"]
            e = shipped.current_ned(g2) - _true_current(g)
            e = e - pd.DataFrame(e).rolling(300, min_periods=30).median().shift(2).to_numpy()
            e[~shipped.steady(g)] = np.nan
            es.append(e)
        e = pd.DataFrame(np.vstack(es))
        errors[label] = {f"mean_of_{w}": [round(float(v), 4) for v in e.rolling(w).mean().std()] for w in (1, 2, 15)}
    return {"twin": name, "plan_seed": seed, "current_events": int(len(disturbed["mission"].unique())),
            "normal_hours": round(len(data.normal) / 3600.0, 2), "variants": out, "estimate_error_m_s": errors}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--twins", nargs="+", default=list(TWINS))
    ap.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3])
    ap.add_argument("--out", default=str(RESULTS / "drift_model.json"))
    a = ap.parse_args(argv)
    t0 = time.perf_counter()
    runs = []
    for n in a.twins:
        for s in a.seeds:
            runs.append(run_one(n, s))
            print(json.dumps({k: runs[-1][k] for k in ("twin", "plan_seed", "variants")}), flush=True)
    names = list(runs[0]["variants"])
    gain = {v: {"mean_auroc": round(float(np.mean([r["variants"][v]["auroc"] for r in runs])), 4),
                "runs_better_than_shipped": sum(r["variants"][v]["auroc"] > r["variants"]["shipped"]["auroc"] for r in runs),
                "worst_change_vs_shipped": round(float(min(r["variants"][v]["auroc"] - r["variants"]["shipped"]["auroc"]
                                                            for r in runs)), 4)} for v in names}
    doc = {"study": "drift_model", "date": now(), "machine": machine(), "split": "validation only",
           "world": "realistic", "check": "the drift check alone, per-row AUROC on the current spikes",
           "summary": gain, "runs": runs, "seconds": round(time.perf_counter() - t0, 1)}
    with open(a.out, "w") as f:
        json.dump(doc, f, indent=1)
    print(json.dumps(gain, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
