"""A learned controls forecaster where the vessel's controller can't be run in the twin (the AUVs).

    python -m bench.studies.learned_controls [--twins remus100-zigzag ...] [--workers 2]
                                             [--out bench/results/learned_controls.json]

Plan mode refuses the AUV pilots (``oddit.twin.plan``: replayed from a 1 s log their heading
integrators drift from the ones the vessel ran).  The issue's fallback is a forecaster of the
controls learned from normal data.  Per vessel and manoeuvre (``TWINS``: the twins are trained here,
no shipped twin is read), on the plan's training missions (seed 0):

* a quick twin trained on the logged controls (``Profile.train_controls = "logged"``), so its
  forecaster has learned the vessel's response to whatever controls it is fed;
* two controls forecasters from the normalised window (states and controls) to the H s of logged
  controls after it: ``ridge`` (linear, on the window's last L s; L and the ridge penalty chosen on
  a quarter of the *training* missions held out, then refitted on all of them) and ``mlp`` (2 x 256,
  ReLU, the whole window, MSE, Adam, 60 epochs, seeded).

The twin is scored on the plan's *validation* missions only (normal ones and the calibration's
disturbed ones; the test missions are never read) with ODDIT's statistic, the same forecaster fed
these horizons: ``held`` (the last control, causal), ``ridge`` and ``mlp`` (learned, causal) and
``recorded`` (the logged future: a reference that leaks it).  Also: the controls' forecast RMSE
(normalised units) of each on the normal validation missions.  Writes JSON; a benchmark, not a test.
"""
from __future__ import annotations

import argparse
import time
from dataclasses import replace

import numpy as np

from bench.common import RESULTS, run_all

TWINS = ("remus100-zigzag", "remus100-waypoint", "npsauv-waypoint")
HIDDEN, EPOCHS, BATCH, LR = 256, 60, 256, 1e-3


def _windows(twin, missions, stride: int, targets: bool):
    """Per mission: (rows idx, ood labels, y window, u window, logged future controls), normalised."""
    from oddit.twin.windows import window_index

    out = []
    for _, g, Y, U in twin.normalised(missions):
        idx = window_index(len(Y), twin.window, twin.horizon, stride, with_targets=targets)
        if idx.size:
            _, yw, uw, uf = twin.cut_windows(Y, U, "recorded", idx=idx)
            ood = g["ood"].to_numpy()[idx] if "ood" in g.columns else np.zeros(len(idx))
            out.append((idx, ood, yw, uw, uf))
    return out


def _inputs(yw, uw) -> np.ndarray:
    return np.c_[yw.reshape(len(yw), -1), uw.reshape(len(uw), -1)].astype(np.float32)


RIDGE_LAST, RIDGE_ALPHA = (5, 10, 20), (1.0, 10.0, 100.0, 1e3, 1e4)


class RidgeControls:
    """u_{t+1..t+H} from the window's last ``last`` seconds, one ridge regression (scikit-learn)."""

    def __init__(self, last: int, alpha: float):
        from sklearn.linear_model import Ridge

        self.last, self.alpha, self.model = last, alpha, Ridge(alpha=alpha)

    def _x(self, yw, uw):
        return _inputs(yw[:, -self.last:], uw[:, -self.last:])

    def fit(self, parts):
        self.model.fit(np.concatenate([self._x(p[2], p[3]) for p in parts]),
                       np.concatenate([p[4].reshape(len(p[4]), -1) for p in parts]))
        return self

    def __call__(self, yw, uw, shape):
        return self.model.predict(self._x(yw, uw)).reshape(shape)


def fit_ridge(twin, train) -> tuple[RidgeControls, dict]:
    """L and the penalty with the least controls RMSE on the last quarter of the training missions
    (held out by mission), then refitted on all of them."""
    parts = _windows(twin, train, 2, True)
    cut = len(parts) - max(1, len(parts) // 4)
    fit, held_out = parts[:cut], parts[cut:]
    target = np.concatenate([p[4] for p in held_out])
    err = {}
    for last in RIDGE_LAST:
        for alpha in RIDGE_ALPHA:
            f = RidgeControls(last, alpha).fit(fit)
            pred = np.concatenate([f(p[2], p[3], p[4].shape) for p in held_out])
            err[(last, alpha)] = float(np.sqrt(((pred - target) ** 2).mean()))
    last, alpha = min(err, key=err.get)
    return RidgeControls(last, alpha).fit(parts), {"last_s": last, "alpha": alpha, "held_out_rmse": err[(last, alpha)]}


class MLPControls:
    def __init__(self, net):
        self.net = net

    def __call__(self, yw, uw, shape):
        import torch

        with torch.no_grad():
            return self.net(torch.from_numpy(_inputs(yw, uw))).numpy().reshape(shape)


def fit_controls_forecaster(twin, train):
    """The MLP window -> horizon controls, trained on the logged controls of the normal training missions."""
    import torch

    parts = _windows(twin, train, 2, True)
    X = torch.from_numpy(np.concatenate([_inputs(p[2], p[3]) for p in parts]))
    T = torch.from_numpy(np.concatenate([p[4].reshape(len(p[4]), -1) for p in parts]).astype(np.float32))
    torch.manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Linear(X.shape[1], HIDDEN), torch.nn.ReLU(), torch.nn.Linear(HIDDEN, HIDDEN),
                              torch.nn.ReLU(), torch.nn.Linear(HIDDEN, T.shape[1]))
    opt = torch.optim.Adam(net.parameters(), LR)
    gen = torch.Generator().manual_seed(0)
    for _ in range(EPOCHS):
        perm = torch.randperm(len(X), generator=gen)
        for i in range(0, len(X), BATCH):
            b = perm[i:i + BATCH]
            loss = ((net(X[b]) - T[b]) ** 2).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
    return MLPControls(net.eval()), len(X)


def _horizon(twin, forecasters, how, yw, uw, uf):
    if how == "held":
        return np.repeat(uw[:, -1:, :], twin.horizon, axis=1)
    return uf if how == "recorded" else forecasters[how](yw, uw, uf.shape)


def _scores(twin, forecasters, missions, how: str):
    """ODDIT's statistic (max over the horizon of the reconstruction error) per row, and the labels."""
    s, y = [], []
    for idx, ood, yw, uw, uf in _windows(twin, missions, 1, False):
        u = _horizon(twin, forecasters, how, yw, uw, uf).astype(np.float32)
        _, resid = twin._step_errors(yw, uw, u)      # the twin's own forward passes
        s.append(np.linalg.norm(resid, axis=-1).max(axis=1))
        y.append(ood)
    return np.concatenate(s), np.concatenate(y)


def _controls_rmse(twin, forecasters, missions) -> dict:
    err = {h: [] for h in ("held", *forecasters)}
    for _, _, yw, uw, uf in _windows(twin, missions, 1, True):
        for h in err:
            err[h].append(((_horizon(twin, forecasters, h, yw, uw, uf) - uf) ** 2).ravel())
    return {k: float(np.sqrt(np.concatenate(v).mean())) for k, v in err.items()}


def run_one(name: str) -> dict:
    import torch

    torch.set_num_threads(1)
    from oddit.eval import metrics as M
    from oddit.eval.missions import validation_events
    from oddit.sim.scenario import make_plan
    from oddit.sim.simulate import simulate
    from oddit.twin import DigitalTwin
    from oddit.twin.inference import set_num_threads
    from oddit.twin.profiles import PROFILES

    set_num_threads(1)
    vessel, maneuver = name.split("-")
    plan = make_plan("rq2" if maneuver == "zigzag" else "rq1", vessel, seed=0)
    train = simulate(plan.train)
    started = time.perf_counter()
    twin = DigitalTwin(vessel, maneuver, profile=replace(PROFILES["quick"], train_controls="logged"), seed=0).fit(train)
    twin_s = time.perf_counter() - started
    started = time.perf_counter()
    ridge, chosen = fit_ridge(twin, train)
    ridge_s = time.perf_counter() - started
    started = time.perf_counter()
    mlp, n_windows = fit_controls_forecaster(twin, train)
    mlp_s = time.perf_counter() - started
    forecasters = {"ridge": ridge, "mlp": mlp}
    events = validation_events(twin, 0)
    normal, disturbed = simulate(plan.validation_normal), simulate(events)
    rows = {}
    for how in ("held", "ridge", "mlp", "recorded"):
        sn, _ = _scores(twin, forecasters, normal, how)
        sd, yd = _scores(twin, forecasters, disturbed, how)
        rows[how] = {"auroc": M.auroc(np.r_[yd, np.zeros(len(sn))], np.r_[sd, sn]),
                     "tnr_at_tpr95": M.tnr_at_tpr(np.r_[yd, np.zeros(len(sn))], np.r_[sd, sn])}
    kinds = sorted({s.disturbance.kind for s in events})
    return {"twin": name, "twin_fit_seconds": round(twin_s, 1), "ridge": {**chosen, "fit_seconds": round(ridge_s, 1)},
            "mlp_fit_seconds": round(mlp_s, 1), "controls_forecaster_windows": n_windows,
            "validation_events": len(events), "event_kinds": kinds,
            "validation_normal_hours": round(len(normal) / 3600, 2),
            "controls_rmse_normal": _controls_rmse(twin, forecasters, normal), "oddit": rows}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--twins", nargs="+", default=list(TWINS), choices=list(TWINS))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default=str(RESULTS / "learned_controls.json"))
    a = ap.parse_args(argv)

    run_all(run_one, a.twins, a.workers, a.out,
            {"split": "validation only", "statistic": "oddit", "twin_profile": "quick, train_controls=logged",
             "ridge_grid": {"last_s": list(RIDGE_LAST), "alpha": list(RIDGE_ALPHA)},
             "mlp": f"2x{HIDDEN} ReLU, Adam lr {LR}, {EPOCHS} epochs, batch {BATCH}, seed 0"})
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
