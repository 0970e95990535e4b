"""One scoring interface for ODDIT and its baselines (PyOD-style: higher score = more OOD).

- ``OdditDetector``: the digital twin (autoencoder on the *forecast* states).
- ``ResidualDetector(kind="rmse")`` = DTM-R: the RMSE between the forecast made at t-H and the
  actual states over (t-H, t] (normalised), one number per forecast; ``kind="euclid"`` = DTM-E: the
  Euclidean distance of each predicted state from the true state over the state features, decided
  per state like the DTC (threshold on the per-state distances, alarm on their largest). Same DTM.
- ``ReactiveDetector``: the twin's autoencoder on the actual measured [state, control] at t.

Scorers of our own (``SCORERS``, beyond the paper; chosen per twin on validation, ``bench/scorers.py``):
- ``StepNormalizedDetector`` ("oddit-norm"): ODDIT's step errors, each divided by that horizon
  step's normal spread (z = (e_k - mean_k) / std_k on the training forecasts), so the far steps'
  larger normal errors no longer set the threshold alone; alarm on the largest z over the horizon.
- ``InnovationDetector`` ("innovation"): the one-step innovation e_t = y_t - y^_{t|t-1} (the state at
  t against the forecast made at t - 1), its chi-square statistic e' S^-1 e / n on the covariance S
  of normal innovations, accumulated by a one-sided CUSUM g_t = max(0, g_{t-1} + chi2_t - k) with
  k = mean + 0.5 std of the normal chi-square: small persistent shifts (a current) add up.
  It compares with the present state, so it reacts and never anticipates.
- ``PositionCheckDetector`` ("position-check"): the measured position (``x_meas``, ``y_meas``,
  ``z_meas``: what the guidance used) against the logged motion: each sample's measured displacement
  minus the one the velocities and attitude give (R(phi, theta, psi) [u v w], Fossen eq. 2.18,
  trapezoidal over the sample), in metres.  Normal positions agree to centimetres, a faulty
  position sensor by metres.  It checks the present measurement: it reacts at once, and it sees
  only position-sensor faults.
- ``SteeringCheckDetector`` ("steering-check"): the logged rudder against the one the vessel's own
  pilot and steering servo give (``PlanRollout.followed``: the mission's plan replayed along the log,
  a healthy servo law run on its commands from the log's first row), in radians.  A rudder that
  follows its servo agrees to a quarter of a degree; a stuck one is 5 deg off one second after the
  fault (the servo's rate), or, if it was already swinging the way the fault drives it, once it
  passes the commanded angle.  It needs the mission's plan (its scenario, as plan mode does) and
  runs where the twin replays a pilot with a rudder (Mariner waypoint and zigzag, container zigzag)
  and on Remus 100's zigzag, whose servo-less fins never pass the zigzag angle (there: how far past).
  It checks the present rudder: it reacts one second after a fault (at once on Remus 100, whose fin
  is there at once), and it sees only steering faults.
- ``CheckedDetector`` ("oddit-norm+pos", "oddit+steer", "oddit-norm+steer"): a base score with one of
  the checks folded in: the base's score, unless the check's residual d passes the worst one of the
  normal training missions (d_max, at least the check's tolerance: 10 cm, 1 deg); then the larger of
  it and theta * d / d_max, theta being the base's own threshold.  The twin's forecast for what the
  check cannot see, the check for a sensor or a steering gear the vessel should no longer trust;
  while the check agrees the score is the base's exactly.
- ``HeldDetector`` ("oddit+hold", "oddit-norm+hold", "oddit-norm+pos+hold", "oddit+steer+hold",
  "oddit-norm+steer+hold"): another detector's
  score held at its largest over the last ``HOLD_S`` seconds (a causal peak hold).  A stuck rudder
  still swings through its normal range when the command reverses (about 18 s from -45 to +45 deg
  at the servo's 5 deg/s), and there the held control is a normal one: the forecast looks normal
  for those seconds although the fault is on.  The hold keeps the evidence of the seconds before.
  Its price: a normal peak lasts ``HOLD_S`` seconds longer.  Threshold and statistics are the base
  detector's, so with the paper's threshold it alarms as the base with a ``HOLD_S`` s off-delay.

Every detector's ``threshold_`` is mean + 3 std of its training statistic on the (normal) training
missions: of its scores, or, for the per-state deciders (ODDIT, DTM-E), of the per-state values.
"""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from ..errors import ConfigError, DataError, NotFittedError
from .alarms import AlarmLogic
from .thresholds import mean_plus_3std

if TYPE_CHECKING:          # torch is loaded with the twin, not with the names of the detectors
    from .twin import DigitalTwin, Forecasts

__all__ = ["BaseDetector", "OdditDetector", "ResidualDetector", "ReactiveDetector", "StepNormalizedDetector",
           "InnovationDetector", "PositionCheckDetector", "SteeringCheckDetector", "CheckedDetector", "HeldDetector",
           "position_residuals", "steering_residuals", "steering_available", "trailing_max", "held_scores", "HOLD_S",
           "DETECTORS", "SCORERS", "STEERED", "detectors_for", "make_detector"]


class BaseDetector:
    """fit(missions) -> self (sets train_scores_, threshold_); score(missions) -> DataFrame of
    mission, t, score, threshold, alarm (and ood); decision_function / predict on its rows."""

    name = "base"
    threshold_rule = "mean+3std"
    needs_fit = False         # True: scoring needs statistics fitted on normal missions (``state``)

    def __init__(self, twin: DigitalTwin, mode: str | None = None, alarm_logic: AlarmLogic | None = None):
        self.twin = twin
        self.mode = mode          # future controls; None = the twin's own mode
        self.alarm_logic = alarm_logic    # None = every exceedance is an alarm (the paper's decision)

    def _scores(self, missions: pd.DataFrame, forecasts: Forecasts | None) -> pd.DataFrame:  # pragma: no cover
        raise NotImplementedError

    def _ensure_twin(self, missions: pd.DataFrame) -> None:
        if not hasattr(self.twin, "threshold_"):
            self.twin.fit(missions)

    @property
    def mode_(self) -> str:
        """The future-controls mode this detector scores in."""
        return self.mode or self.twin.future_controls

    def fit(self, missions: pd.DataFrame, forecasts: Forecasts | None = None) -> "BaseDetector":
        """Fit on normal missions (the twin is trained first if it is not fitted yet).
        ``forecasts``: the twin's ``forecasts(missions, mode)``, to share them between detectors."""
        self._ensure_twin(missions)
        s = self._scores(missions, forecasts)["score"].to_numpy()
        self.train_scores_ = s
        self.threshold_ = mean_plus_3std(s)
        return self

    def score(self, missions: pd.DataFrame, forecasts: Forecasts | None = None) -> pd.DataFrame:
        """Rows of mission, t, score, threshold, alarm, detector, mode (and ood); ``forecasts`` as in ``fit``."""
        if not hasattr(self, "threshold_"):
            raise NotFittedError(f"{type(self).__name__} is not fitted yet; call fit(missions)")
        df = self._scores(missions, forecasts)
        df["threshold"] = self.threshold_
        df["alarm"] = (self.alarm_logic or AlarmLogic()).validate().apply_frame(df, self.threshold_)
        df["detector"] = self.name
        df["mode"] = self.mode_
        return df

    def raw_scores(self, missions: pd.DataFrame, forecasts: Forecasts | None = None) -> pd.DataFrame:
        """mission, t, score (higher = more OOD) and ood if given: the statistic it alarms on, no threshold."""
        self._ensure_twin(missions)
        return self._scores(missions, forecasts)

    def state(self) -> dict:
        """The normal statistics scoring needs (JSON-ready; empty for detectors that need none), as
        ``fit`` set them: kept beside the twin in its calibration and given back by ``with_state``."""
        return {}

    def with_state(self, state: dict) -> "BaseDetector":
        """This detector with the normal statistics of ``state()``; returns self."""
        return self

    def decision_function(self, missions: pd.DataFrame) -> np.ndarray:
        """Scores (n_rows,), higher = more OOD, rows as in ``score``."""
        return self.score(missions)["score"].to_numpy()

    def predict(self, missions: pd.DataFrame) -> np.ndarray:
        return (self.decision_function(missions) > self.threshold_).astype(int)


def _frame(m, g, idx, s):
    part = pd.DataFrame({"mission": m, "t": g["t"].to_numpy()[idx], "score": s.astype(float)})
    if "ood" in g.columns:
        part["ood"] = g["ood"].to_numpy()[idx]
    return part


class OdditDetector(BaseDetector):
    """The twin itself; its threshold is the twin's (step errors of predicted training states)."""

    name = "oddit"

    def fit(self, missions: pd.DataFrame, forecasts: Forecasts | None = None) -> "OdditDetector":
        """The twin's threshold; in the other future-controls mode, mean + 3 std of that mode's training step errors."""
        self._ensure_twin(missions)
        if self.mode in (None, self.twin.future_controls):
            self.threshold_ = self.twin.threshold_
            self.train_scores_ = getattr(self.twin, "train_errors_", None)
            return self
        err = np.concatenate([np.linalg.norm(resid, axis=-1).ravel()
                              for *_, resid, _, _ in self.twin._forecasts_for(missions, self.mode_, forecasts)])
        self.train_scores_ = err
        self.threshold_ = mean_plus_3std(err)
        return self

    def _scores(self, missions, forecasts):
        cols = ["mission", "t", "score", *(["ood"] if "ood" in missions else [])]
        # raw scores only (each detector decides on its own threshold_), so no threshold of the twin's
        return self.twin.score(missions, mode=self.mode_, forecasts=forecasts, threshold=np.inf)[cols]


class ResidualDetector(BaseDetector):
    """DTM-R (kind="rmse") or DTM-E (kind="euclid") on forecast residuals; rows from t = W - 1 + H."""

    def __init__(self, twin: DigitalTwin, kind: str = "rmse", mode: str | None = None,
                 alarm_logic: AlarmLogic | None = None):
        super().__init__(twin, mode, alarm_logic)
        self.kind = kind

    @property
    def name(self):
        return {"rmse": "dtm-r", "euclid": "dtm-e"}.get(self.kind, self.kind)

    def _residuals(self, missions, forecasts):
        """Per mission: (mission, frame, rows t, squared errors (n - H, H, Y)) of the forecast made at t - H."""
        if self.kind not in ("rmse", "euclid"):
            raise ConfigError(f"unknown residual kind {self.kind!r}; expected one of rmse, euclid")
        H = self.twin.horizon
        for m, g, idx, pred, _, Y, _ in self.twin._forecasts_for(missions, self.mode_, forecasts):
            if len(idx) <= H:
                continue
            # forecast made at idx[j] covers idx[j]+1..idx[j]+H; compare at t = idx[j] + H
            past = pred[:-H]                                      # (n - H, H, Y)
            rows = idx[H:]
            actual = np.stack([Y[t - H + 1:t + 1] for t in rows])  # (n - H, H, Y)
            yield m, g, rows, (past - actual) ** 2

    def _scores(self, missions, forecasts):
        out = []
        for m, g, rows, e2 in self._residuals(missions, forecasts):
            s = np.sqrt(e2.reshape(len(rows), -1).mean(axis=1)) if self.kind == "rmse" else \
                np.sqrt(e2.sum(axis=2)).max(axis=1)               # DTM-E: the farthest predicted state
            out.append(_frame(m, g, rows, s))
        if not out:
            W, H = self.twin.window, self.twin.horizon
            raise DataError(f"no mission is long enough for {self.name}: it compares a forecast with what then "
                            f"happened, so it needs more than W + H = {W + H} s of data")
        return pd.concat(out, ignore_index=True)

    def fit(self, missions: pd.DataFrame, forecasts: Forecasts | None = None) -> "ResidualDetector":
        """DTM-R: mean + 3 std of its training scores. DTM-E: of the per-state distances (decided per state)."""
        if self.kind != "euclid":
            return super().fit(missions, forecasts)
        self._ensure_twin(missions)
        d = np.concatenate([np.sqrt(e2.sum(axis=2)).ravel() for *_, e2 in self._residuals(missions, forecasts)])
        self.train_scores_ = d
        self.threshold_ = mean_plus_3std(d)
        return self


class ReactiveDetector(BaseDetector):
    """Autoencoder on the actual measured step [state, control] at t (reacts, never anticipates)."""

    name = "reactive"

    def _scores(self, missions, forecasts):  # forecasts unused: it reacts to the measured present
        out = []
        W = self.twin.window
        ae = self.twin.forward_[1]
        for m, g, Y, U in self.twin._arrays(self.twin._validate(missions)):
            if len(Y) < W:
                continue
            z = np.c_[Y, U]
            err = np.linalg.norm(z - ae(z), axis=-1)
            idx = np.arange(W - 1, len(Y))
            out.append(_frame(m, g, idx, err[idx]))
        return pd.concat(out, ignore_index=True)


class StepNormalizedDetector(BaseDetector):
    """ODDIT's step errors normalised per horizon step by their normal mean and spread (see the module
    docstring); ``fit`` on normal missions sets ``step_mean_``, ``step_std_`` (H,) and the threshold
    (mean + 3 std of the per-state z values, decided per state like ODDIT)."""

    name = "oddit-norm"
    needs_fit = True

    def state(self) -> dict:
        return {"step_mean": self.step_mean_.tolist(), "step_std": self.step_std_.tolist()}

    def with_state(self, state: dict) -> "StepNormalizedDetector":
        self.step_mean_ = np.asarray(state["step_mean"], dtype=float)
        self.step_std_ = np.asarray(state["step_std"], dtype=float)
        if self.step_mean_.shape != (self.twin.horizon,) or self.step_std_.shape != (self.twin.horizon,):
            raise DataError(f"oddit-norm statistics for a horizon of {self.step_mean_.shape} steps given to a twin "
                            f"of horizon {self.twin.horizon}")
        return self

    def _step_errors(self, missions, forecasts):
        for m, g, idx, _, resid, _, _ in self.twin._forecasts_for(missions, self.mode_, forecasts):
            yield m, g, idx, np.linalg.norm(resid, axis=-1)          # (n, H)

    def fit(self, missions: pd.DataFrame, forecasts: Forecasts | None = None) -> "StepNormalizedDetector":
        self._ensure_twin(missions)
        e = np.concatenate([err for *_, err in self._step_errors(missions, forecasts)])
        self.step_mean_, self.step_std_ = e.mean(axis=0), np.maximum(e.std(axis=0), 1e-12)
        z = (e - self.step_mean_) / self.step_std_
        self.train_scores_ = z.max(axis=1)
        self.threshold_ = mean_plus_3std(z.ravel())
        return self

    def _scores(self, missions, forecasts):
        if not hasattr(self, "step_mean_"):
            raise NotFittedError("oddit-norm normalises by the normal step errors: fit(normal missions) first")
        out = [_frame(m, g, idx, ((err - self.step_mean_) / self.step_std_).max(axis=1))
               for m, g, idx, err in self._step_errors(missions, forecasts)]
        if not out:
            raise DataError(f"no mission is long enough for a full window of {self.twin.window} samples")
        return pd.concat(out, ignore_index=True)


class InnovationDetector(BaseDetector):
    """Chi-square of the one-step innovation with a one-sided CUSUM (see the module docstring);
    ``fit`` on normal missions sets ``mean_``, ``precision_`` (S^-1), the allowance ``k_`` and the
    threshold (mean + 3 std of the normal CUSUM)."""

    name = "innovation"
    needs_fit = True

    def state(self) -> dict:
        return {"mean": self.mean_.tolist(), "precision": self.precision_.tolist(), "k": self.k_}

    def with_state(self, state: dict) -> "InnovationDetector":
        self.mean_ = np.asarray(state["mean"], dtype=float)
        self.precision_ = np.asarray(state["precision"], dtype=float)
        self.k_ = float(state["k"])
        n = len(self.twin.state_features)
        if self.mean_.shape != (n,) or self.precision_.shape != (n, n):
            raise DataError(f"innovation statistics for {len(self.mean_)} states given to a twin of {n}")
        return self

    def _innovations(self, missions, forecasts):
        for m, g, idx, pred, _, Y, _ in self.twin._forecasts_for(missions, self.mode_, forecasts):
            keep = idx + 1 < len(Y)
            rows = idx[keep] + 1                                     # the forecast made at t - 1 is checked at t
            yield m, g, rows, Y[rows] - pred[keep, 0]

    def _chi2(self, e):
        d = e - self.mean_
        return np.einsum("ni,ij,nj->n", d, self.precision_, d) / e.shape[1]

    @staticmethod
    def _cusum(x, k):
        g, out = 0.0, np.empty(len(x))
        for i, v in enumerate(x):
            g = max(0.0, g + v - k)
            out[i] = g
        return out

    def fit(self, missions: pd.DataFrame, forecasts: Forecasts | None = None) -> "InnovationDetector":
        self._ensure_twin(missions)
        parts = list(self._innovations(missions, forecasts))
        e = np.concatenate([p[3] for p in parts]).astype(float)
        self.mean_ = e.mean(axis=0)
        cov = np.cov(e, rowvar=False).reshape(e.shape[1], e.shape[1])
        self.precision_ = np.linalg.pinv(cov + 1e-9 * np.eye(len(cov)))
        chi = self._chi2(e)
        self.k_ = float(chi.mean() + 0.5 * chi.std())
        self.train_scores_ = self._scores(missions, forecasts)["score"].to_numpy()
        self.threshold_ = mean_plus_3std(self.train_scores_)
        return self

    def _scores(self, missions, forecasts):
        if not hasattr(self, "precision_"):
            raise NotFittedError("innovation needs the normal innovations' covariance: fit(normal missions) first")
        out = [_frame(m, g, rows, self._cusum(self._chi2(e.astype(float)), self.k_))
               for m, g, rows, e in self._innovations(missions, forecasts) if len(rows)]
        if not out:
            raise DataError(f"no mission is long enough for a full window of {self.twin.window} samples and one more")
        return pd.concat(out, ignore_index=True)


# A position that agrees with dead reckoning to 10 cm over a sample is consistent: the trapezoid rule's
# error in a hard turn is centimetres, and a GNSS-grade fix is no finer.  oddit-norm+pos scales the
# position check by the larger of this and the worst normal training inconsistency [m].
POSITION_TOLERANCE = 0.1


def position_residuals(g: pd.DataFrame) -> np.ndarray:
    """(rows - 1,) [m]: |measured displacement - dead-reckoned displacement| between consecutive rows of
    one mission; the displacement the motion gives is R(phi, theta, psi) [u v w] (Fossen eq. 2.18,
    body to NED), trapezoidal over each sample.  Needs ``x_meas``, ``y_meas`` (and ``z_meas`` for the
    vessels that log depth), as ``oddit simulate`` writes them."""
    has_z = "z_meas" in g.columns and "w" in g.columns
    need = ["x_meas", "y_meas", *(["z_meas"] if has_z else [])]
    missing = [c for c in need if c not in g.columns]
    if missing:
        raise DataError(f"the position check needs the measured positions {', '.join(need)} (the position the "
                        f"guidance used, which `oddit simulate` logs); the data lacks {', '.join(missing)}")
    col = lambda c: g[c].to_numpy(dtype=float) if c in g.columns else np.zeros(len(g))  # noqa: E731
    u, v, w, phi, th, psi = (col(c) for c in ("u", "v", "w", "phi", "theta", "psi"))
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(th), np.sin(th), np.cos(psi), np.sin(psi)
    vel = [u * cp * ct + v * (cp * st * sf - sp * cf) + w * (sp * sf + cp * cf * st),
           u * sp * ct + v * (cp * cf + sf * st * sp) + w * (st * sp * cf - cp * sf),
           -u * st + v * ct * sf + w * ct * cf][:len(need)]
    dt = np.diff(g["t"].to_numpy(dtype=float))
    r = [np.diff(col(c)) - 0.5 * (q[1:] + q[:-1]) * dt for c, q in zip(need, vel)]
    return np.sqrt(np.sum(np.square(r), axis=0))


class PositionCheckDetector(BaseDetector):
    """The measured position against the logged motion, in metres (see the module docstring)."""

    name = "position-check"
    short, key, tolerance = "pos", "position", POSITION_TOLERANCE

    def _ensure_twin(self, missions: pd.DataFrame) -> None:     # it uses the twin only for its window
        pass

    def _rows(self, missions):
        W = self.twin.window
        for m, g in self.twin._validate(missions).groupby("mission", sort=True):
            if len(g) >= max(W, 2):
                d = position_residuals(g)
                idx = np.arange(max(W - 1, 1), len(g))
                yield m, g, idx, d[idx - 1]

    def _scores(self, missions, forecasts):      # forecasts unused: it checks the measured present
        out = [_frame(m, g, idx, d) for m, g, idx, d in self._rows(missions)]
        if not out:
            raise DataError(f"no mission is long enough for a full window of {self.twin.window} samples")
        return pd.concat(out, ignore_index=True)


# A rudder that follows its servo agrees with the replayed pilot to a quarter of a degree (the worst on
# the normal Mariner and container zigzags: the zigzag's first command falls between two 0.05 s pilot
# steps, at 5 deg/s); a stuck rudder is 5 deg off one second after its fault (the servo's rate).  The
# "+steer" scorers scale the steering check by the larger of this and the worst normal one [rad].
STEERING_TOLERANCE = math.radians(1.0)


def steering_available(vessel: str, maneuver: str) -> bool:
    """Whether the steering check can run: a rudder (``delta_r``) and either a pilot the twin replays
    (``oddit.twin.plan.PLAN_PILOTS``) or a zigzag, whose rudder never passes the zigzag angle."""
    from ..vessels import get_vessel
    from .plan import PLAN_PILOTS

    return "delta_r" in get_vessel(vessel).controls and ((vessel, maneuver) in PLAN_PILOTS or maneuver == "zigzag")


def steering_pilots() -> str:
    """The (vessel, manoeuvre) pilots the steering check runs for, in words (for messages)."""
    from ..sim.pilots import PILOTS

    return ", ".join(f"{v} {m}" for v, m in PILOTS if steering_available(v, m))


def steering_residuals(g: pd.DataFrame, scenario) -> np.ndarray:
    """(rows,) [rad] for one mission's rows sorted by t: |logged rudder - where a healthy steering gear
    would have it| (``PlanRollout.followed``: the vessel's pilot replayed along the log up to the row,
    its servo law run on the commands from the first row).  A zigzag whose pilot the log cannot
    replay (Remus 100: its yaw turns within a 1 s sample, so the replay misses the switches) has no
    servo and its rudder never passes the zigzag angle: there, how far the rudder is past it."""
    from .plan import PLAN_PILOTS, PlanRollout

    d = g["delta_r"].to_numpy(dtype=float)
    if (scenario.vessel, scenario.maneuver) in PLAN_PILOTS:
        pr = PlanRollout(scenario, g)
        return np.abs(d - pr.followed()[:, pr.vessel.controls.index("delta_r")])
    return np.maximum(np.abs(d) - min(scenario.zigzag_delta, scenario.rudder_limit()), 0.0)


class SteeringCheckDetector(BaseDetector):
    """The logged rudder against the one the vessel's own pilot and steering servo give, in radians
    (see the module docstring).  It replays each mission's plan, so it scores ``Forecasts`` that carry
    the missions' scenarios (``twin.forecasts(missions, mode, scenarios)``)."""

    name = "steering-check"
    short, key, tolerance = "steer", "steering", STEERING_TOLERANCE

    def _ensure_twin(self, missions: pd.DataFrame) -> None:     # it uses the twin only for its window
        pass

    def _scores(self, missions, forecasts):      # the forecasts only for the missions' scenarios
        from .plan import scenario_of

        tw = self.twin
        if not steering_available(tw.vessel, tw.maneuver):
            raise ConfigError(f"the steering check replays the vessel's pilot and rudder servo: it runs for "
                              f"{steering_pilots()}, not a {tw.vessel} {tw.maneuver} twin")
        if forecasts is None or forecasts.scenarios is None:
            raise ConfigError("the steering check replays each mission's plan, so it needs the missions' scenarios: "
                              "pass forecasts=twin.forecasts(missions, mode, scenarios) (each mission's Scenario "
                              "by mission id), or use a scorer without '+steer'")
        tw._forecasts_for(missions, self.mode_, forecasts)          # the Forecasts of these missions
        out = []
        for m, g in tw._validate(missions).groupby("mission", sort=True):
            if len(g) >= tw.window:
                g = g.sort_values("t", kind="stable")
                sc = scenario_of(forecasts.scenarios, m, tw.vessel, tw.maneuver, "the steering check")
                d = steering_residuals(g, sc)
                idx = np.arange(tw.window - 1, len(g))
                out.append(_frame(m, g, idx, d[idx]))
        if not out:
            raise DataError(f"no mission is long enough for a full window of {tw.window} samples")
        return pd.concat(out, ignore_index=True)


class CheckedDetector(BaseDetector):
    """``base``'s score with a consistency check (``PositionCheckDetector``, ``SteeringCheckDetector``)
    folded in, see the module docstring.  ``fit`` fits the base, then sets ``scale_``, the check's
    worst residual on the normal missions (at least its ``tolerance``), and ``weight_``, the base's
    threshold, which a residual of ``scale_`` maps to; the threshold stays the base's."""

    needs_fit = True

    def __init__(self, base: BaseDetector, check: BaseDetector):
        super().__init__(base.twin, base.mode, base.alarm_logic)
        self.base, self.check = base, check
        self.name = f"{base.name}+{check.short}"
        self.threshold_rule = base.threshold_rule

    def _ensure_twin(self, missions: pd.DataFrame) -> None:
        self.base._ensure_twin(missions)

    def state(self) -> dict:
        k = self.check.key
        return {**self.base.state(), f"{k}_scale": self.scale_, f"{k}_weight": self.weight_}

    def with_state(self, state: dict) -> "CheckedDetector":
        self.base.with_state(state)
        self.scale_, self.weight_ = (float(state[f"{self.check.key}_{x}"]) for x in ("scale", "weight"))
        return self

    def fit(self, missions: pd.DataFrame, forecasts: Forecasts | None = None) -> "CheckedDetector":
        self.base.fit(missions, forecasts)           # the base's statistics and threshold
        d = self.check.raw_scores(missions, forecasts)["score"].to_numpy()
        self.scale_ = max(float(d.max()), self.check.tolerance)
        self.weight_ = self.threshold_ = float(self.base.threshold_)
        self.train_scores_ = self._scores(missions, forecasts)["score"].to_numpy()
        return self

    def _scores(self, missions, forecasts):
        z = self.base._scores(missions, forecasts)
        if not hasattr(self, "scale_"):
            raise NotFittedError(f"{self.name} scales the {self.check.name} by the normal missions': fit first")
        c = self.check.raw_scores(missions, forecasts)
        d = z[["mission", "t"]].merge(c[["mission", "t", "score"]], on=["mission", "t"], how="left")["score"].to_numpy()
        term = np.where(d > self.scale_, self.weight_ * d / self.scale_, -np.inf)
        z["score"] = np.fmax(z["score"].to_numpy(), term)
        return z


# [s] the peak hold of the "+hold" scorers: the length with the best validation AUROC over the shipped twins
# (bench/hold.py -> bench/results/hold.json; test missions unseen)
HOLD_S = 10.0


def trailing_max(t: np.ndarray, s: np.ndarray, hold_s: float) -> np.ndarray:
    """(n,) the largest of ``s`` over t - hold_s <= t' <= t at every sample of one mission (``t`` [s],
    increasing): causal, it reads no later sample."""
    if hold_s <= 0 or len(s) == 0:
        return np.asarray(s, dtype=float)
    r = pd.Series(np.asarray(s, dtype=float), index=pd.to_timedelta(np.asarray(t, dtype=float), unit="s"))
    return r.rolling(pd.Timedelta(seconds=hold_s), closed="both").max().to_numpy()


def held_scores(frame: pd.DataFrame, hold_s: float) -> np.ndarray:
    """(rows,) ``frame``'s ``score`` held over ``hold_s`` seconds (``trailing_max``) within each ``mission``."""
    t, s = frame["t"].to_numpy(dtype=float), frame["score"].to_numpy(dtype=float).copy()
    for idx in frame.groupby("mission", sort=False).indices.values():
        s[idx] = trailing_max(t[idx], s[idx], hold_s)
    return s


class HeldDetector(BaseDetector):
    """``base``'s score held at its largest over the last ``hold_s`` seconds (see the module docstring);
    ``fit``, ``state`` and the threshold are the base detector's."""

    def __init__(self, base: BaseDetector, hold_s: float = HOLD_S):
        super().__init__(base.twin, base.mode, base.alarm_logic)
        self.base, self.hold_s = base, float(hold_s)
        self.name = f"{base.name}+hold"
        self.needs_fit = base.needs_fit
        self.threshold_rule = base.threshold_rule

    def _ensure_twin(self, missions: pd.DataFrame) -> None:
        self.base._ensure_twin(missions)

    def state(self) -> dict:
        return self.base.state()

    def with_state(self, state: dict) -> "HeldDetector":
        self.base.with_state(state)
        return self

    def fit(self, missions: pd.DataFrame, forecasts: Forecasts | None = None) -> "HeldDetector":
        self.base.fit(missions, forecasts)
        self.threshold_, self.train_scores_ = self.base.threshold_, self.base.train_scores_
        return self

    def _scores(self, missions, forecasts):
        df = self.base._scores(missions, forecasts)
        df["score"] = held_scores(df, self.hold_s)
        return df


DETECTORS = ("oddit", "dtm-r", "dtm-e", "reactive")     # the paper's four: ODDIT and its RQ4 baselines
CHECKED = {"oddit-norm+pos": "position-check", "oddit+steer": "steering-check", "oddit-norm+steer": "steering-check"}
HELD = ("oddit+hold", "oddit-norm+hold", "oddit-norm+pos+hold", "oddit+steer+hold", "oddit-norm+steer+hold")
SCORERS = ("oddit-norm", "innovation", "position-check", "steering-check", *CHECKED, *HELD)   # ours, beyond the paper
STEERED = tuple(d for d in SCORERS if d == "steering-check" or "+steer" in d)     # they need steering_available


def detectors_for(names: tuple[str, ...], vessel: str, maneuver: str) -> tuple[str, ...]:
    """The detectors among ``names`` that can score a (vessel, manoeuvre) twin's missions: the
    ``STEERED`` scorers only where the steering check runs (``steering_available``)."""
    steer = steering_available(vessel, maneuver)
    return tuple(d for d in names if steer or d not in STEERED)


def make_detector(name: str, twin: DigitalTwin, mode: str | None = None,
                  alarm_logic: AlarmLogic | None = None) -> BaseDetector:
    """A detector by name on a (fitted or unfitted) twin, scoring with future controls ``mode``."""
    simple = {"oddit": OdditDetector, "reactive": ReactiveDetector, "oddit-norm": StepNormalizedDetector,
              "innovation": InnovationDetector, "position-check": PositionCheckDetector,
              "steering-check": SteeringCheckDetector}
    if name in simple:
        return simple[name](twin, mode, alarm_logic)
    if name in ("dtm-r", "dtm-e"):
        return ResidualDetector(twin, {"dtm-r": "rmse", "dtm-e": "euclid"}[name], mode, alarm_logic)
    if name in CHECKED:
        return CheckedDetector(make_detector(name.rsplit("+", 1)[0], twin, mode, alarm_logic),
                               make_detector(CHECKED[name], twin, mode))
    if name in HELD:
        return HeldDetector(make_detector(name.removesuffix("+hold"), twin, mode, alarm_logic))
    raise ConfigError(f"unknown detector {name!r}; expected one of {', '.join(DETECTORS + SCORERS)}")
