"""Combinators: a scorer with a check folded in (``Checked``), a scorer held over the last seconds (``Held``).

- ``Checked(base, check)`` (``BASE+pos``, ``BASE+steer``, ``BASE+rms``): the base's score, unless the
  check's residual d passes the worst one of the normal training missions (d_max, at least the check's
  tolerance: 10 cm, 1 deg); then the larger of it and theta * d / d_max, theta being the base's own
  paper threshold, or, for a check whose ``fold`` is ``"normal_max"`` (the position RMS check), the
  base's largest score on the normal training missions.  The paper threshold suits checks whose faults
  are orders past their normal residuals (the paper world's); where a fault is a few times the normal
  noise (the realistic world's fixes), a residual just past its normal worst must still pass a
  calibrated threshold set near the base's normal peaks, which the paper threshold is far below.  The twin's forecast for what the check cannot see, the check for a sensor or a
  steering gear the vessel should no longer trust; while the check agrees the score is the base's
  exactly.  A check with a model of its own (the drift check) is fitted with the base, and its model
  is kept in the combined state.
- ``Held(base)`` (``BASE+hold``): the base's score held at its largest over the last ``HOLD_S``
  seconds (``registry.HOLD_S``; a causal peak hold).  A stuck rudder still swings through its normal range when the
  command reverses (about 18 s from -45 to +45 deg at the servo's 5 deg/s), and there the held control
  is a normal one: the forecast looks normal for those seconds although the fault is on.  The hold
  keeps the evidence of the seconds before.  Its price: a normal peak lasts ``HOLD_S`` seconds longer.
  Statistics and paper threshold are the base's, so under the paper rule it alarms as the base with a
  ``HOLD_S`` s off-delay.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from ..errors import NotCalibratedError, NotFittedError
from .scorers import Scorer

__all__ = ["Checked", "Held", "trailing_max", "held_scores"]


class Checked(Scorer):
    """``base``'s score with a consistency check folded in (see the module docstring).  ``fit`` fits the
    base, then sets ``scale_``, the check's worst residual on the normal missions (at least its
    ``tolerance``), and ``weight_``, the base's paper threshold (or its normal maximum, by the check's
    ``fold``), which a residual of ``scale_`` maps to; the paper threshold stays the base's."""

    needs_state = True

    def __init__(self, base: Scorer, check: Scorer):
        super().__init__(base.twin, base.mode)
        self.base, self.check = base, check
        self.needs_plan = base.needs_plan or check.needs_plan
        self.forecast_mode = base.forecast_mode       # the checks read no forecast

    def state(self) -> dict:
        k = self.check.key
        own = {f"{k}_state": self.check.state()} if self.check.needs_state else {}
        return {**self.base.state(), f"{k}_scale": self.scale_, f"{k}_weight": self.weight_, **own}

    def with_state(self, state: dict) -> "Checked":
        self.base.with_state(state)
        k = self.check.key
        self.scale_, self.weight_ = (float(state[f"{k}_{x}"]) for x in ("scale", "weight"))
        if self.check.needs_state:                   # a check with normal statistics of its own
            if f"{k}_state" not in state:
                raise NotCalibratedError(f"{self.name}'s normal statistics lack the {self.check.name}'s own (a calibration "
                                         "from before that check had any): calibrate the twin again")
            self.check.with_state(state[f"{k}_state"])
        return self

    def fit(self, missions, forecasts=None):
        self.base.fit(missions, forecasts)           # the base's statistics and threshold
        if self.check.needs_state:
            self.check.fit(missions, forecasts)
        d = self.check.score(missions, forecasts)["score"].to_numpy()
        self.scale_ = max(float(d.max()), self.check.tolerance)
        if getattr(self.check, "fold", "paper_threshold") == "normal_max":
            self.weight_ = float(np.max(self.base.score(missions, forecasts)["score"].to_numpy()))
        else:
            self.weight_ = float(self.base.paper_threshold())
        self.train_values_ = self.score(missions, forecasts)["score"].to_numpy()
        return self

    def paper_threshold(self) -> float:
        if not hasattr(self, "weight_"):
            raise NotFittedError(f"{self.name} scales the {self.check.name} by the normal missions': fit first")
        return float(self.base.paper_threshold())

    def score(self, missions, forecasts=None):
        z = self.base.score(missions, forecasts)
        if not hasattr(self, "scale_"):
            raise NotFittedError(f"{self.name} scales the {self.check.name} by the normal missions': fit first")
        c = self.check.score(missions, forecasts)
        d = z[["mission", "t"]].merge(c[["mission", "t", "score"]], on=["mission", "t"], how="left")["score"].to_numpy()
        term = np.where(d > self.scale_, self.weight_ * d / self.scale_, -np.inf)
        z["score"] = np.fmax(z["score"].to_numpy(), term)
        return z

    def step_values(self, step_errors):
        return self.base.step_values(step_errors)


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


class Held(Scorer):
    """``base``'s score held at its largest over the last ``hold_s`` seconds (the registry's ``HOLD_S`` for
    ``+hold``; see the module docstring);
    ``fit``, ``state`` and the paper threshold are the base's."""

    def __init__(self, base: Scorer, hold_s: float):
        super().__init__(base.twin, base.mode)
        self.base, self.hold_s = base, float(hold_s)
        self.needs_state, self.needs_plan = base.needs_state, base.needs_plan
        self.forecast_mode = base.forecast_mode

    def state(self) -> dict:
        return self.base.state()

    def with_state(self, state: dict) -> "Held":
        self.base.with_state(state)
        return self

    def fit(self, missions, forecasts=None):
        self.base.fit(missions, forecasts)
        self.train_values_ = self.base.train_values_
        return self

    def paper_threshold(self) -> float:
        return self.base.paper_threshold()

    def score(self, missions, forecasts=None):
        df = self.base.score(missions, forecasts)
        df["score"] = held_scores(df, self.hold_s)
        return df
