"""The drift check: the current the motion implies (a navigator's set and drift), and how fast it changes.

A twin that reads no current sensor still sees the current in the logged motion: the speeds are over
the ground (GNSS velocity, a bottom-locked DVL), and the water does not move with the controls.  At each
sample the body-frame ground velocity is

    u = a . phi + rho k u_c,    v = b . phi + k v_c,    (u_c, v_c) = R(psi)^T (c_N, c_E),

with phi the features of what moves the vessel through the water (its logged controls and yaw rate, now
and ``LAGS`` seconds before, their squares, the pitch), (c_N, c_E) the current in NED and rho k, k how
much of the current's surge and sway components the ground velocity takes up (a propeller at fixed
revolutions gives less thrust in a following current: Remus 100 keeps about 56 % of it in surge).
``fit`` finds a, b and rho by least squares on normal training missions, each with a current of its own
that it never reads (a constant per mission: the walk's slow part is noise here).  ``score`` inverts it
at every sample, (u_c, v_c) = ((u - a . phi) / rho, v - b . phi), turns that to NED with the measured
heading, and holds its recent means (``checks.CURRENT_SHORTS``) against its median over up to
``checks.CURRENT_BASE`` before (``checks.RecentChange``, in m/s up to the scale k): the current check's
rule, on a current estimated rather than measured.  A current spike moves the estimate by its
size within seconds; a hard turn moves it by the model's error, so, as a navigator reads set and drift on
a steady leg, the samples of a hard turn and the ``TURN_HOLD`` after it are left out (a yaw rate past
``TURN_QUANTILE`` of the training missions' |r|) and the residual holds its last steady value through it.
It runs where the twin reads no current sensor (with one, ``+cur`` reads it) and the vessel sees a current.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from ..errors import ConfigError, DataError, NotFittedError
from .checks import RecentChange

__all__ = ["DriftCheck", "drift_features", "LAGS"]

# [samples of 1 s] how far back the water-velocity features reach: a turn's speed loss and sway follow the
# rudder and yaw rate by seconds to tens of seconds (set on validation: Remus 100's spikes, the check alone, per-row
# AUROC 0.927 with the present values only, 0.972 with these, at most 0.973 with up to 10 lags out to 40 s)
LAGS = (0, 2, 5, 10, 20)
STATES = ("r",)                 # the measured states among the features besides the controls
PITCH = "theta"                 # the pitch, where logged (the AUVs' speed over the ground follows cos theta)
# A hard turn: |r| past this quantile of the training missions' (the water-velocity model's worst errors are in
# the waypoint turns); its samples and the TURN_HOLD [samples of 1 s] after it are left out.  Set on validation
# (Remus 100's spikes: quantiles 0.90-0.99, holds 0-10 s; the normal worst 0.22 -> 0.12 m/s, AUROC 0.972 -> 0.982)
TURN_QUANTILE, TURN_HOLD = 0.95, 10
# The least a training mission's heading must spread (1 - |mean exp(i psi)|, 0.05 = a standard deviation of
# about 18 deg) for its current to be told from the vessel's own speed through the water
MIN_HEADING_SPREAD = 0.05


def _lagged(x: np.ndarray, k: int) -> np.ndarray:
    """``x`` k samples before, the first value held before the start (causal)."""
    return x if k == 0 else np.r_[np.full(min(k, len(x)), x[0]), x[:max(len(x) - k, 0)]]


def drift_features(g: pd.DataFrame, controls: tuple[str, ...]) -> np.ndarray:
    """(rows, p) raw features of one mission: 1; per lag the controls, their squares, r and |r|; the pitch
    and its cosine where logged (zeros where not)."""
    cols = [np.ones(len(g))]
    for k in LAGS:
        for c in (*controls, *STATES):
            x = g[c].to_numpy(dtype=float)
            cols += [_lagged(x, k), _lagged(np.abs(x) if c in STATES else x * x, k)]
    th = g[PITCH].to_numpy(dtype=float) if PITCH in g.columns else np.zeros(len(g))
    return np.column_stack([*cols, th, np.cos(th)])


class DriftCheck(RecentChange):
    """The current the motion implies, its recent means against its median over the minutes before [m/s up
    to the fitted scale] (see the module docstring).  ``fit`` on normal training missions sets the
    features' ``center_`` and ``spread_``, the water-velocity coefficients ``surge_`` and ``sway_``, ``rho_``
    and the hard turn's yaw rate ``turn_`` [rad/s], then ``RecentChange``'s ``worst_``."""

    key = "drift"
    gaps = True               # the hard turns are left out

    @property
    def controls(self) -> tuple[str, ...]:
        return tuple(self.twin.control_features)

    def _ready(self, frame: pd.DataFrame) -> None:
        from ..vessels import VESSEL_NAMES, get_vessel
        from .checks import reads_current

        tw = self.twin
        if reads_current(tw):
            raise ConfigError(f"the drift check estimates the current from the motion, and the {tw.name} twin reads the "
                              "current sensor: use the current check (+cur)")
        if tw.vessel in VESSEL_NAMES and not get_vessel(tw.vessel).supports_current:
            raise ConfigError(f"the drift check estimates the current from the motion, and the {tw.vessel} sees no "
                              "current in ODDIT's simulator")
        need = ["u", "v", "psi", *self.controls, *STATES]
        missing = [c for c in need if c not in frame.columns]
        if missing:
            raise DataError(f"the drift check reads {', '.join(need)} (the speeds over the ground, the heading, the "
                            f"controls and yaw rate); the data lacks {', '.join(missing)}")

    def _z(self, g: pd.DataFrame) -> np.ndarray:
        return (drift_features(g, self.controls) - self.center_) / self.spread_

    def fit(self, missions, forecasts=None):
        frame = self.twin.check(missions)
        self._ready(frame)
        groups = [g for _, g in frame.groupby("mission", sort=True)]
        spread = max(1.0 - abs(np.mean(np.exp(1j * g["psi"].to_numpy(dtype=float)))) for g in groups)
        if spread < MIN_HEADING_SPREAD:
            raise DataError(f"the drift check cannot tell the current from the vessel's own speed on these training "
                            f"missions: none turns (circular variance of the heading {spread:.3f}, at least "
                            f"{MIN_HEADING_SPREAD} wanted: legs some 20 deg apart or more)")
        raw = np.vstack([drift_features(g, self.controls) for g in groups])
        self.center_, self.spread_ = raw.mean(axis=0), raw.std(axis=0)
        self.center_[0], self.spread_[self.spread_ < 1e-9] = 0.0, 1.0        # the constant stays 1
        self.turn_ = float(np.quantile(np.abs(frame["r"].to_numpy(dtype=float)), TURN_QUANTILE))
        n, m = raw.shape[1], len(groups)
        rows, y = [], []
        for i, g in enumerate(groups):
            z, psi = self._z(g), g["psi"].to_numpy(dtype=float)
            cu, su, nz = np.cos(psi), np.sin(psi), np.zeros((len(g), 4 * m))
            eu, ev = nz.copy(), nz.copy()
            eu[:, 4 * i], eu[:, 4 * i + 1] = cu, su                      # rho k c_N, rho k c_E in surge
            ev[:, 4 * i + 2], ev[:, 4 * i + 3] = -su, cu                 # k c_N, k c_E in sway
            rows += [np.hstack([z, np.zeros_like(z), eu]), np.hstack([np.zeros_like(z), z, ev])]
            y += [g["u"].to_numpy(dtype=float), g["v"].to_numpy(dtype=float)]
        X = np.vstack(rows)
        coef, _, rank, _ = np.linalg.lstsq(X, np.concatenate(y), rcond=None)
        self.surge_, self.sway_, cur = coef[:n], coef[n:2 * n], coef[2 * n:].reshape(m, 4)
        sway = float(np.sum(cur[:, 2:] ** 2))
        if rank < X.shape[1] or sway < 1e-6:
            raise DataError("the drift check cannot tell the current from the vessel's own speed on these training "
                            "missions: it needs missions sailed on more than one heading")
        self.rho_ = float(np.sum(cur[:, :2] * cur[:, 2:]) / sway)
        if not self.rho_ > 0.05:
            raise DataError(f"the drift check found the surge taking up {self.rho_:.2f} of the current's (at least 0.05 "
                            "is physical): the training missions do not show the current in the motion")
        return super().fit(missions, forecasts)

    def state(self) -> dict:
        return {"center": self.center_.tolist(), "spread": self.spread_.tolist(), "surge": self.surge_.tolist(),
                "sway": self.sway_.tolist(), "rho": self.rho_, "turn": self.turn_, **super().state()}

    def with_state(self, state: dict) -> "DriftCheck":
        self.center_, self.spread_, self.surge_, self.sway_ = (np.asarray(state[k], dtype=float)
                                                              for k in ("center", "spread", "surge", "sway"))
        self.rho_, self.turn_ = float(state["rho"]), float(state["turn"])
        n = 1 + 2 * len(LAGS) * (len(self.controls) + len(STATES)) + 2
        if any(a.shape != (n,) for a in (self.center_, self.spread_, self.surge_, self.sway_)):
            raise DataError(f"drift check statistics of {len(self.surge_)} features given to a twin of {n} "
                            f"(controls {', '.join(self.controls)})")
        return super().with_state(state)

    def current_ned(self, g: pd.DataFrame) -> np.ndarray:
        """(rows, 2) the current the motion implies, NED, in m/s up to the scale k (one mission)."""
        z, psi = self._z(g), g["psi"].to_numpy(dtype=float)
        uc = (g["u"].to_numpy(dtype=float) - z @ self.surge_) / self.rho_
        vc = g["v"].to_numpy(dtype=float) - z @ self.sway_
        return np.column_stack([np.cos(psi) * uc - np.sin(psi) * vc, np.sin(psi) * uc + np.cos(psi) * vc])

    def steady(self, g: pd.DataFrame) -> np.ndarray:
        """(rows,) bool: not in a hard turn (|r| > ``turn_``) nor within ``TURN_HOLD`` samples after one (causal)."""
        hard = pd.Series(np.abs(g["r"].to_numpy(dtype=float)) > self.turn_, dtype=float)
        return hard.rolling(TURN_HOLD + 1, min_periods=1).max().to_numpy() == 0.0

    def current(self, g: pd.DataFrame) -> np.ndarray:
        """(rows, 2) ``current_ned`` on the steady samples, NaN in the hard turns."""
        if not hasattr(self, "rho_"):
            raise NotFittedError(f"{self.name or 'the drift check'} needs its water-velocity model: fit(normal "
                                 "missions) first")
        c = self.current_ned(g)
        c[~self.steady(g)] = np.nan
        return c
