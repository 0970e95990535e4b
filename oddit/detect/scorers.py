"""The base scorers: a twin's statistic at every present t, higher = more OOD (PyOD's direction).

A scorer turns a twin's forecasts (or the measured rows) into one number per mission and present
t; it makes no alarm (``oddit.detect.detector.Detector`` does, with a ``Decision``).  Its name is
given by the registry (``oddit.detect.registry``), the one place names are written.

- ``OdditScorer``: the paper's ODDIT, the DTC's reconstruction error of the *forecast* states, the
  largest (or mean, the twin's ``reduce``) step error over the horizon.
- ``ResidualScorer`` (``kind`` "rmse" = DTM-R, "euclid" = DTM-E): the paper's RQ4 baselines on the
  same DTM.  DTM-R: the RMSE between the forecast made at t - H and the actual states over (t - H, t]
  (normalised), one number per forecast.  DTM-E: the Euclidean distance of each predicted state from
  the true state over the state features, decided per state like the DTC (its paper threshold is on
  the per-state distances, the score their largest).
- ``ReactiveScorer``: the twin's autoencoder on the actual measured [state, control] at t.
- ``StepNormalizedScorer``: ODDIT's step errors, each divided by that horizon step's normal spread
  (z = (e_k - mean_k) / std_k on the training forecasts), so the far steps' larger normal errors no
  longer set the threshold alone; the score is the largest z over the horizon.
- ``InnovationScorer``: the one-step innovation e_t = y_t - y^_{t|t-1} (the state at t against the
  forecast made at t - 1), its chi-square statistic e' S^-1 e / n on the covariance S of normal
  innovations, accumulated by a one-sided CUSUM g_t = max(0, g_{t-1} + chi2_t - k) with k = mean +
  0.5 std of the normal chi-square: small persistent shifts (a current) add up.  It compares with the
  present state, so it reacts and never anticipates.
- ``ResponseScorer``: the response check, the innovation's statistic ``RESPONSE_S`` steps out: the state
  at t against the forecast made at t - K with the controls *logged* over (t - K, t] (recorded mode; the
  forecaster's step k reads the controls up to its own step only, so at t it reads nothing later than
  t: causal).  A control reading that no longer says what the actuator does (frozen, biased) drives a
  forecast the motion does not follow; over K seconds the difference grows past the normal model
  error.  It stands in, for a vessel ODDIT does not simulate, for the steering check's pilot and servo.

Each scorer's ``fit`` on normal missions sets the normal statistics it needs (``state()``, kept in
the twin's calibration) and ``train_values_``, the training values the paper rule takes mean + 3 std
of: its scores, or, for the per-state deciders (ODDIT, DTM-E), the per-state values.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Iterator

import numpy as np
import pandas as pd

from ..errors import DataError, NotFittedError
from .decision import mean_plus_3std

if TYPE_CHECKING:          # the twin's types only: scoring needs no torch
    from ..twin.twin import DigitalTwin, Forecasts

__all__ = ["Scorer", "OdditScorer", "ResidualScorer", "ReactiveScorer", "StepNormalizedScorer", "InnovationScorer",
           "ResponseScorer", "DtmE", "score_frame", "RESPONSE_S"]

# [s] how far ahead the response check compares forecast and motion: half the horizon, set a priori (as
# the position RMS check's 30 s) between a bias's effect, which grows with it, and the normal model error
RESPONSE_S = 30


class Scorer:
    """A twin's statistic per mission and present t (see the module docstring).

    Parameters
    ----------
    twin : DigitalTwin
    mode : future-controls mode to score in; None = the twin's own.
    """

    name = ""                 # set by the registry
    needs_state = False       # scoring needs normal statistics fitted on normal missions (``state``)
    needs_plan = False        # scoring replays each mission's plan (``Forecasts`` made with plans)
    needs_model = False       # scoring runs the simulated vessel's own model (none for a card vessel)
    forecast_mode = None      # the future-controls mode of the forecasts it reads, where not the one it scores in

    def __init__(self, twin: DigitalTwin, mode: str | None = None):
        self.twin = twin
        self.mode = mode

    @property
    def mode_(self) -> str:
        """The future-controls mode this scorer scores in."""
        return self.mode or self.twin.future_controls

    def fit(self, missions: pd.DataFrame, forecasts: Forecasts | None = None) -> "Scorer":
        """Normal statistics and ``train_values_`` from normal ``missions``; returns self.
        ``forecasts``: the twin's ``forecasts(missions, mode)``, to share one DTM pass."""
        self.train_values_ = self.score(missions, forecasts)["score"].to_numpy()
        return self

    def paper_threshold(self) -> float:
        """The paper rule's threshold: mean + 3 std of ``train_values_``."""
        if not hasattr(self, "train_values_"):
            raise NotFittedError(f"{self.name} has no training values yet: fit(normal missions) first")
        return mean_plus_3std(self.train_values_)

    def score(self, missions: pd.DataFrame, forecasts: Forecasts | None = None) -> pd.DataFrame:  # pragma: no cover
        """mission, t, score (higher = more OOD) and ood where ``missions`` has it, sorted by mission and t."""
        raise NotImplementedError

    def state(self) -> dict:
        """The normal statistics scoring needs (JSON-ready; empty for scorers that need none), as
        ``fit`` set them: kept in the twin's calibration and given back by ``with_state``."""
        return {}

    def with_state(self, state: dict) -> "Scorer":
        """This scorer with the normal statistics of ``state()``; returns self."""
        return self

    def step_values(self, step_errors: np.ndarray) -> np.ndarray | None:
        """The per-step values (H,) this score is the largest of, for one forecast's step errors
        (ODDIT and its normalised variant: which horizon step crosses the threshold); None where the
        score is no such maximum."""
        return None

    def _step_errors(self, missions: pd.DataFrame, forecasts: Forecasts | None) -> Iterator[tuple]:
        """Per mission: (mission, frame, rows, step errors (n, H)); streamed from the twin when no
        ``forecasts`` are given (memory independent of the log's length), else from them."""
        if forecasts is None:
            yield from self.twin.step_errors(missions, self.mode_)
        else:
            for f in self._forecasts(missions, forecasts):
                yield f.mission, f.frame, f.rows, f.step_errors

    def _forecasts(self, missions: pd.DataFrame, forecasts: Forecasts | None) -> Forecasts:
        """``forecasts``, checked to be the twin's of these missions in this mode, or made now."""
        if forecasts is None:
            return self.twin.forecasts(missions, self.mode_)
        return forecasts.require(self.twin, missions, self.mode_)

    def _too_short(self, extra: str = "") -> DataError:
        return DataError(f"no mission is long enough for {self.name}: it needs a full window of "
                         f"{self.twin.window} samples{extra}")


def score_frame(mission, frame: pd.DataFrame, rows: np.ndarray, score: np.ndarray) -> pd.DataFrame:
    """One mission's scores at its rows ``rows``: mission, t, score (and ood where the frame has it)."""
    part = pd.DataFrame({"mission": mission, "t": frame["t"].to_numpy()[rows], "score": score.astype(float)})
    if "ood" in frame.columns:
        part["ood"] = frame["ood"].to_numpy()[rows]
    return part


def _concat(parts: list[pd.DataFrame], error: DataError) -> pd.DataFrame:
    if not parts:
        raise error
    return pd.concat(parts, ignore_index=True)


class OdditScorer(Scorer):
    """The paper's ODDIT: the DTC's reconstruction error of the forecast states.

    Its paper threshold in the twin's own mode is the twin's (mean + 3 std of the step errors of the
    predicted training states)."""

    def fit(self, missions: pd.DataFrame, forecasts: Forecasts | None = None) -> "OdditScorer":
        if self.mode_ == self.twin.future_controls:
            self.train_values_ = getattr(self.twin, "train_errors_", None)
            return self
        self.train_values_ = np.concatenate([e.ravel() for *_, e in self._step_errors(missions, forecasts)])
        return self

    def paper_threshold(self) -> float:
        if self.mode_ == self.twin.future_controls:
            return float(self.twin.threshold_)
        return super().paper_threshold()

    def score(self, missions, forecasts=None):
        reduce = np.max if self.twin.reduce == "max" else np.mean
        return _concat([score_frame(m, g, rows, reduce(e, axis=1)) for m, g, rows, e in
                        self._step_errors(missions, forecasts)], self._too_short())

    def step_values(self, step_errors):
        return np.asarray(step_errors, dtype=float)


class ResidualScorer(Scorer):
    """The paper's DTM-R: the forecast made at t - H against what then happened (RMSE).

    ``kind = "rmse"``; DTM-E (``"euclid"``) is the same residual's farthest state; rows from t = W - 1 + H."""

    kind = "rmse"

    def _residuals(self, missions, forecasts):
        """Per mission: (mission, frame, rows t, squared errors (n - H, H, Y)) of the forecast made at t - H."""
        H = self.twin.horizon
        for f in self._forecasts(missions, forecasts):
            if len(f.rows) <= H:
                continue
            # the forecast made at rows[j] covers rows[j]+1..rows[j]+H; compare at t = rows[j] + H
            rows = f.rows[H:]
            actual = np.stack([f.Y[t - H + 1:t + 1] for t in rows])     # (n - H, H, Y)
            yield f.mission, f.frame, rows, (f.pred[:-H] - actual) ** 2

    def _distances(self, e2: np.ndarray) -> np.ndarray:
        return np.sqrt(e2.sum(axis=2))                                   # (n, H): per predicted state

    def score(self, missions, forecasts=None):
        out = []
        for m, g, rows, e2 in self._residuals(missions, forecasts):
            s = np.sqrt(e2.reshape(len(rows), -1).mean(axis=1)) if self.kind == "rmse" else \
                self._distances(e2).max(axis=1)                          # DTM-E: the farthest predicted state
            out.append(score_frame(m, g, rows, s))
        W, H = self.twin.window, self.twin.horizon
        return _concat(out, DataError(f"no mission is long enough for {self.name}: it compares a forecast with "
                                      f"what then happened, so it needs more than W + H = {W + H} s of data"))

    def fit(self, missions, forecasts=None):
        """DTM-R: its training scores. DTM-E: the per-state distances (decided per state)."""
        if self.kind != "euclid":
            return super().fit(missions, forecasts)
        self.train_values_ = np.concatenate([self._distances(e2).ravel()
                                             for *_, e2 in self._residuals(missions, forecasts)])
        return self


class DtmE(ResidualScorer):
    """The paper's DTM-E: the farthest predicted state from the true one (``ResidualScorer``)."""

    kind = "euclid"


class ReactiveScorer(Scorer):
    """The DTC on the measured present [state, control] at t: the paper's reactive reference (never anticipates)."""

    def score(self, missions, forecasts=None):   # forecasts unused: it reacts to the measured present
        W = self.twin.window
        return _concat([score_frame(m, g, np.arange(W - 1, len(err)), err[W - 1:])
                        for m, g, err in self.twin.row_errors(missions) if len(err) >= W], self._too_short())


class StepNormalizedScorer(Scorer):
    """ODDIT's step errors over each horizon step's normal spread.

    See the module docstring; ``fit`` on normal missions sets ``step_mean_``, ``step_std_`` (H,) and the
    training values (the per-state z values, decided per state like ODDIT)."""

    needs_state = True

    def state(self) -> dict:
        return {"step_mean": self.step_mean_.tolist(), "step_std": self.step_std_.tolist()}

    def with_state(self, state: dict) -> "StepNormalizedScorer":
        self.step_mean_ = np.asarray(state["step_mean"], dtype=float)
        self.step_std_ = np.asarray(state["step_std"], dtype=float)
        if self.step_mean_.shape != (self.twin.horizon,) or self.step_std_.shape != (self.twin.horizon,):
            raise DataError(f"{self.name} statistics for a horizon of {self.step_mean_.shape} steps given to a "
                            f"twin of horizon {self.twin.horizon}")
        return self

    def fit(self, missions, forecasts=None):
        e = np.concatenate([err for *_, err in self._step_errors(missions, forecasts)])
        self.step_mean_, self.step_std_ = e.mean(axis=0), np.maximum(e.std(axis=0), 1e-12)
        self.train_values_ = ((e - self.step_mean_) / self.step_std_).ravel()
        return self

    def score(self, missions, forecasts=None):
        if not hasattr(self, "step_mean_"):
            raise NotFittedError(f"{self.name} normalises by the normal step errors: fit(normal missions) first")
        return _concat([score_frame(m, g, rows, self.step_values(err).max(axis=1))
                        for m, g, rows, err in self._step_errors(missions, forecasts)], self._too_short())

    def step_values(self, step_errors):
        return (np.asarray(step_errors) - self.step_mean_) / self.step_std_


class InnovationScorer(Scorer):
    """The one-step innovation's chi-square, accumulated by a one-sided CUSUM.

    See the module docstring; ``fit`` on normal missions sets ``mean_``, ``precision_`` (S^-1) and the
    allowance ``k_``."""

    needs_state = True

    def state(self) -> dict:
        return {"mean": self.mean_.tolist(), "precision": self.precision_.tolist(), "k": self.k_}

    def with_state(self, state: dict) -> "InnovationScorer":
        self.mean_ = np.asarray(state["mean"], dtype=float)
        self.precision_ = np.asarray(state["precision"], dtype=float)
        self.k_ = float(state["k"])
        n = len(self.twin.state_features)
        if self.mean_.shape != (n,) or self.precision_.shape != (n, n):
            raise DataError(f"{self.name} statistics for {len(self.mean_)} states given to a twin of {n}")
        return self

    def _innovations(self, missions, forecasts):
        for f in self._forecasts(missions, forecasts):
            keep = f.rows + 1 < len(f.Y)
            rows = f.rows[keep] + 1                                  # the forecast made at t - 1 is checked at t
            yield f.mission, f.frame, rows, f.Y[rows] - f.pred[keep, 0]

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

    def fit(self, missions, forecasts=None):
        forecasts = self._forecasts(missions, forecasts)
        e = np.concatenate([p[3] for p in self._innovations(missions, forecasts)]).astype(float)
        self.mean_ = e.mean(axis=0)
        cov = np.cov(e, rowvar=False).reshape(e.shape[1], e.shape[1])
        self.precision_ = np.linalg.pinv(cov + 1e-9 * np.eye(len(cov)))
        chi = self._chi2(e)
        self.k_ = float(chi.mean() + 0.5 * chi.std())
        return super().fit(missions, forecasts)

    def score(self, missions, forecasts=None):
        if not hasattr(self, "precision_"):
            raise NotFittedError(f"{self.name} needs the normal innovations' covariance: fit(normal missions) first")
        return _concat([score_frame(m, g, rows, self._cusum(self._chi2(e.astype(float)), self.k_))
                        for m, g, rows, e in self._innovations(missions, forecasts) if len(rows)],
                       self._too_short(" and one more"))


class ResponseScorer(InnovationScorer):
    """The response check (see the module docstring): ``InnovationScorer``'s chi-square and CUSUM on
    the error of the recorded-mode forecast ``RESPONSE_S`` steps out, made of its own recorded-mode
    forecasts whatever mode it is asked to score in (they are causal at the step it reads)."""

    forecast_mode = "recorded"

    def _forecasts(self, missions, forecasts):
        if forecasts is not None and forecasts.mode == "recorded":
            return forecasts.require(self.twin, missions, "recorded")
        return self.twin.forecasts(missions, "recorded")

    def _innovations(self, missions, forecasts):
        k = min(RESPONSE_S, self.twin.horizon)
        for f in self._forecasts(missions, forecasts):
            keep = f.rows + k < len(f.Y)
            rows = f.rows[keep] + k                                  # the forecast made at t - k is checked at t
            yield f.mission, f.frame, rows, f.Y[rows] - f.pred[keep, k - 1]

