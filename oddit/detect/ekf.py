"""A model-based baseline, as a navigation engineer would build it: an extended Kalman filter on the
vessel's own model and its nominal instruments, and the normalised innovation squared (NIS).

At every logged second the filter predicts the vessel's state one second ahead with the vessel's own
physics (``oddit.sim.simulate.propagate``: the MSS model, RK4 at 0.05 s) from the logged actuator
positions, held over the second, and the plan's nominal current; it then compares the logged
measurements (every output but the actuators) with the prediction.  The innovation's NIS
nu' S^-1 nu, divided by the number of measurements m, is 1 on average while model and instruments
agree (a chi-square test reads it at a chosen quantile); a fault, a wrong current or a bad
instrument raises it.

- ``EkfScorer`` (registry name ekf): NIS / m at each t (the chi-square test, thresholded by the Decision).
- ``EkfCusumScorer`` (ekf-cusum): a one-sided CUSUM g_t = max(0, g_{t-1} + NIS_t / m - k) with
  k = mean + 0.5 std of the normal NIS / m: small persistent shifts add up.

R is the world's nominal instrument suite (``oddit.sim.instruments``; the paper world's exact logs get
a floor of 1e-3 in each channel's SI unit); Q is one scale on a per-state base, fitted on normal
missions so that the mean NIS / m is 1 (the filter's consistency).  It knows the model exactly, so it is
a strong reference here and no fair peer on a real vessel, whose model is never exact.  It uses no
twin (the twin only names the vessel and world).
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..errors import DataError, NotFittedError
from ..vessels import get_vessel
from .scorers import Scorer, _concat, score_frame

__all__ = ["VesselEKF", "EkfScorer", "EkfCusumScorer"]

# base process noise per 1 s step (1 sigma) by state, in its SI unit: the scale Q_SCALES fit multiplies it
_Q_BASE = {"u": 0.01, "v": 0.01, "w": 0.01, "p": 1e-3, "q": 1e-3, "r": 1e-3, "x": 0.05, "y": 0.05, "z": 0.05,
           "phi": 1e-3, "theta": 1e-3, "psi": 1e-3}
Q_SCALES = tuple(float(10.0 ** k) for k in np.arange(-2.0, 3.01, 0.5))   # the grid the consistency fit searches
R_FLOOR = 1e-3             # measurement sigma of an exact (paper-world) log, in each channel's SI unit
_ANGLES = ("phi", "theta", "psi")
FIT_MISSIONS = 4           # normal missions the Q scale is fitted on (the filter costs ~1 s per hour)


def _measurement_sigma(vessel: str, world: str) -> dict[str, float]:
    """Each measured channel's sigma in the world's nominal suite (the floor for exact logs)."""
    from ..sim.instruments import SUITES

    v = get_vessel(vessel)
    chans = [c for c in v.outputs if c not in v.controls]
    if world != "realistic":
        return {c: R_FLOOR for c in chans}
    s, out = SUITES[vessel], {}
    for c in chans:
        if c in ("x", "y"):
            # a USBL vessel's position between fixes: the fix plus half a period of dead-reckoning walk
            out[c] = math.hypot(s.fix_sigma_m, s.dr_walk * math.sqrt(s.fix_period_s / 2))
        elif c == "z" and s.position == "gnss":
            out[c] = 2.0 * s.fix_sigma_m
        else:
            out[c] = max(s.channel(c)[0], R_FLOOR)
    return out


class VesselEKF:
    """The filter of one vessel (see the module docstring); ``run`` gives NIS / m per logged row."""

    def __init__(self, vessel: str, world: str = "paper", q_scale: float = 1.0):
        from ..sim.mission import DEFAULT_BETA_C, NORMAL_CURRENT

        self.v = v = get_vessel(vessel)
        self.world, self.q_scale = world, float(q_scale)
        self.motion = [i for i, s in enumerate(v.states) if s not in v.controls]
        self.actuators = [(i, s) for i, s in enumerate(v.states) if s in v.controls]
        sig = _measurement_sigma(vessel, world)
        self.channels = list(sig)
        self.out_idx = [v.outputs.index(c) for c in self.channels]
        self.R = np.diag([sig[c] ** 2 for c in self.channels])
        self.Q = np.diag([(q_scale * _Q_BASE.get(v.states[i], 0.01)) ** 2 for i in self.motion])
        self.angle = np.array([c in _ANGLES for c in self.channels])
        vc = NORMAL_CURRENT if v.supports_current else 0.0
        self.env = v.env(vc, DEFAULT_BETA_C if v.supports_current else 0.0, math.pi / 2, 0.0)

    def _inputs(self, frame: pd.DataFrame) -> np.ndarray:
        missing = [c for c in ("t", *self.v.controls, *self.channels) if c not in frame.columns]
        if missing:
            raise DataError(f"the {self.v.name} EKF needs the logged column(s) {', '.join(missing)}")
        return frame[list(self.v.controls)].to_numpy(dtype=float)

    def _h(self, X: np.ndarray, U: np.ndarray) -> np.ndarray:
        n = len(X)
        return self.v.output(X, np.broadcast_to(U, (n, len(U))), np.broadcast_to(self.env, (n, len(self.env))))[
            :, self.out_idx]

    def run(self, frame: pd.DataFrame) -> np.ndarray:
        """NIS / m at every row of one mission (sorted by t; the first row, where the filter starts, 0)."""
        from ..sim.simulate import propagate

        U_log = self._inputs(frame)
        Z = frame[self.channels].to_numpy(dtype=float)
        t = frame["t"].to_numpy(dtype=float)
        v, M = self.v, self.motion
        first = {c: float(frame[c].iat[0]) for c in v.outputs if c in frame.columns}
        x = v.x0(**{k: val for k, val in first.items() if k in v.states})
        P = np.diag(np.diag(self.Q)) * 10.0
        n, m = len(M), len(self.channels)
        out = np.zeros(len(frame))
        eye = np.eye(n)
        for k in range(1, len(frame)):
            u = U_log[k - 1]
            for i, s in self.actuators:
                x[i] = frame[s].iat[k - 1]                 # the servo where its feedback says it was
            dt = t[k] - t[k - 1]
            eps = 1e-6 * np.maximum(1.0, np.abs(x[M]))
            X = np.repeat(x[None, :], n + 1, axis=0)
            X[np.arange(1, n + 1), M] += eps
            E = np.broadcast_to(self.env, (n + 1, len(self.env)))
            Xp = propagate(v.name, X, np.broadcast_to(u, (n + 1, len(u))), E, dt)
            F = ((Xp[1:, M] - Xp[0, M]) / eps[:, None]).T           # d x_next / d x (motion states)
            x = Xp[0]
            P = F @ P @ F.T + self.Q
            for i, s in self.actuators:
                x[i] = frame[s].iat[k]
            u_k = U_log[k]
            Xh = np.repeat(x[None, :], n + 1, axis=0)
            Xh[np.arange(1, n + 1), M] += eps
            Y = self._h(Xh, u_k)
            H = ((Y[1:] - Y[0]) / eps[:, None]).T                    # d z / d x
            nu = Z[k] - Y[0]
            nu[self.angle] = (nu[self.angle] + np.pi) % (2 * np.pi) - np.pi
            S = H @ P @ H.T + self.R
            try:
                Sinv_nu = np.linalg.solve(S, nu)
                K = np.linalg.solve(S, H @ P).T
            except np.linalg.LinAlgError:
                raise DataError(f"the {v.name} EKF diverged at t = {t[k]:g} s (singular innovation covariance)") from None
            out[k] = float(nu @ Sinv_nu) / m
            x[M] += K @ nu
            A = eye - K @ H
            P = A @ P @ A.T + K @ self.R @ K.T                       # Joseph form: P stays symmetric, positive
        return out


class EkfScorer(Scorer):
    """NIS / m of the vessel's EKF (see the module docstring); ``fit`` sets the Q scale."""

    needs_state = True
    needs_model = True

    def state(self) -> dict:
        return {"q_scale": self.q_scale_}

    def with_state(self, state: dict) -> "EkfScorer":
        self.q_scale_ = float(state["q_scale"])
        return self

    def _ekf(self) -> VesselEKF:
        if not hasattr(self, "q_scale_"):
            raise NotFittedError(f"{self.name} needs its process-noise scale: fit(normal missions) first")
        return VesselEKF(self.twin.vessel, self.twin.world, self.q_scale_)

    def _nis(self, missions: pd.DataFrame):
        df = missions if "mission" in missions.columns else missions.assign(mission=0)
        ekf = self._ekf()
        for m, g in df.groupby("mission", sort=True):
            g = g.sort_values("t", kind="stable")
            if len(g) >= 2:
                yield m, g, ekf.run(g)

    def _fit_scale(self, missions: pd.DataFrame) -> None:
        """The Q scale on the ``Q_SCALES`` grid whose mean NIS / m on (the first FIT_MISSIONS) normal
        missions is closest to 1 in log.  The mean falls as Q grows, so the search walks the grid from
        1 toward the side where the mean is 1 and stops once it has crossed."""
        df = missions if "mission" in missions.columns else missions.assign(mission=0)
        keep = sorted(df["mission"].unique())[:FIT_MISSIONS]
        sub = df[df["mission"].isin(keep)]

        def gap(i: int) -> tuple[float, float]:
            self.q_scale_ = Q_SCALES[i]
            mean = float(np.concatenate([x[1:] for *_, x in self._nis(sub)]).mean())
            return math.log(max(mean, 1e-300)), Q_SCALES[i]

        i = Q_SCALES.index(1.0)
        tried = [gap(i)]
        step = 1 if tried[0][0] > 0 else -1                 # too many large innovations: more process noise
        while 0 <= i + step < len(Q_SCALES):
            i += step
            tried.append(gap(i))
            if (tried[-1][0] > 0) != (tried[0][0] > 0):
                break
        self.q_scale_ = min(tried, key=lambda g: abs(g[0]))[1]

    def fit(self, missions, forecasts=None):
        self._fit_scale(missions)
        return super().fit(missions, forecasts)

    def score(self, missions, forecasts=None):    # forecasts unused: the filter runs on the log itself
        return _concat([score_frame(m, g, np.arange(len(g)), x) for m, g, x in self._nis(missions)],
                       DataError(f"no mission has two rows for {self.name} to filter"))


class EkfCusumScorer(EkfScorer):
    """A one-sided CUSUM of the EKF's NIS / m; ``fit`` also sets the allowance ``k_``."""

    def state(self) -> dict:
        return {"q_scale": self.q_scale_, "k": self.k_}

    def with_state(self, state: dict) -> "EkfCusumScorer":
        self.k_ = float(state["k"])
        return super().with_state(state)

    def fit(self, missions, forecasts=None):
        self._fit_scale(missions)
        nis = np.concatenate([x[1:] for *_, x in self._nis(missions)])
        self.k_ = float(nis.mean() + 0.5 * nis.std())
        self.train_values_ = self.score(missions)["score"].to_numpy()
        return self

    def score(self, missions, forecasts=None):
        if not hasattr(self, "k_"):
            raise NotFittedError(f"{self.name} needs its CUSUM allowance: fit(normal missions) first")
        from .scorers import InnovationScorer

        return _concat([score_frame(m, g, np.arange(len(g)), InnovationScorer._cusum(x, self.k_))
                        for m, g, x in self._nis(missions)],
                       DataError(f"no mission has two rows for {self.name} to filter"))
