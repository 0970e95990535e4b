"""OOD arrival: when the vessel's *true* state first leaves its normal envelope.

The paper claims a warning before the vessel reaches an OOD state, so the reference is the state,
not the random onset of the disturbance. ``StateEnvelope`` is a state-only monitor, fitted on normal
training missions: for each state feature, the band between its ``q`` and ``1 - q`` quantiles (default
q = 0: the whole range seen in normal training, start transients included),
widened by ``margin`` of its normal range on both sides. A sample is outside when any feature is
outside its band. The heading ``psi`` is left out: on a waypoint mission it takes any value, so it
bounds nothing.

A realistic-world log holds what the instruments report; its true states are in ``*_true``
columns (``oddit.sim.instruments``), and the envelope reads those where they exist (fitted and
evaluated on the truth, never on instrument noise). They are evaluation only: no twin or detector
reads them.

Arrival of an event = the first time at or after the onset, and before the window ends plus
``after_s``, at which the state is outside. Lead before arrival = arrival - first alarm (positive:
the twin warned before the vessel got there). An event whose state never leaves has no arrival.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..errors import DataError, NotFittedError
from ..sim.instruments import true_column
from ..vessels import get_vessel

__all__ = ["StateEnvelope", "arrival_time", "lead_before_arrival"]


@dataclass
class StateEnvelope:
    """Per-feature quantile bands of the normal true states (see the module's docstring)."""

    vessel: str
    q: float = 0.0
    margin: float = 0.05
    states: tuple[str, ...] | None = None     # the state features; None: the simulated vessel's

    @classmethod
    def of(cls, twin) -> "StateEnvelope":
        """The envelope of ``twin``'s state features (a card vessel's too)."""
        return cls(twin.vessel, states=tuple(twin.state_features))

    @property
    def features(self) -> tuple[str, ...]:
        states = self.states if self.states is not None else get_vessel(self.vessel).feature_states
        return tuple(f for f in states if f != "psi")

    def fit(self, missions: pd.DataFrame) -> "StateEnvelope":
        """Bands from normal missions (rows with ood = 1 are refused: they are not normal)."""
        if "ood" in missions and missions["ood"].any():
            raise DataError("the envelope is fitted on normal missions only: the data has rows with ood = 1")
        X = self._values(missions)
        lo, hi = np.quantile(X, self.q, axis=0), np.quantile(X, 1 - self.q, axis=0)
        pad = self.margin * np.maximum(hi - lo, 1e-9)
        self.lower_, self.upper_ = lo - pad, hi + pad
        return self

    def outside(self, missions: pd.DataFrame) -> np.ndarray:
        """Per row (bool): is any state feature outside its band?"""
        if not hasattr(self, "lower_"):
            raise NotFittedError("this StateEnvelope is not fitted yet; call fit(normal_missions)")
        X = self._values(missions)
        return ((X < self.lower_) | (X > self.upper_)).any(axis=1)

    def _values(self, missions: pd.DataFrame) -> np.ndarray:
        cols = [true_column(f) if true_column(f) in missions else f for f in self.features]
        missing = [f for f in cols if f not in missions]
        if missing:
            raise DataError(f"the {self.vessel} envelope needs column(s) {', '.join(missing)}")
        return missions[cols].to_numpy(dtype=float)


def arrival_time(t, outside, onset: float, end: float, after_s: float = 120.0) -> float:
    """First t in [onset, end + after_s) at which the state is outside; NaN if it never is."""
    t = np.asarray(t, dtype=float)
    o = np.asarray(outside, dtype=bool)
    hit = np.flatnonzero(o & (t >= onset) & (t < end + after_s))
    return float(t[hit[0]]) if hit.size else math.nan


def lead_before_arrival(first_alarm: float, arrival: float) -> float:
    """arrival - first alarm [s]; NaN when either is missing."""
    return float(arrival - first_alarm) if math.isfinite(first_alarm) and math.isfinite(arrival) else math.nan
