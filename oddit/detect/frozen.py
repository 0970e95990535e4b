"""The frozen-reading check: a logged reading that repeats itself exactly for longer than it ever did.

A live instrument's reading never holds still: its noise and its resolution move it by a step or more
most seconds, even where the quantity it measures is steady (a shaft at constant speed).  A reading
that a failed sensor, a dead data link or a logger that forward-fills the last value keeps writing
repeats the same number, bit for bit.  The check counts, for each logged reading (the twin's states
and controls and the measured position), how many samples the present value has repeated exactly, and
divides by the longest such run of that reading on the normal training missions: 1 is the longest
normal run, 2 a run twice as long.  The score is the largest over the readings (dimensionless; 0 where
no reading is checked).  A reading that holds one value through a whole normal training mission (a
column logged as a constant) is left out: its repeating says nothing.

It sees only readings frozen at a value; a reading stuck with its noise still on (an analogue output
at a fixed level, digitised afresh each sample), or biased, or drifting, is not frozen to it.  A
reading as coarse as its own variation (a quantity at rest logged at a resolution its noise never
crosses) repeats in normal logs too; its longest normal run is then long and the check waits as long.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from ..errors import DataError, NotFittedError
from .scorers import Scorer, _concat, score_frame

__all__ = ["FrozenCheck", "repeat_runs", "POSITIONS"]

POSITIONS = ("x_meas", "y_meas", "z_meas")     # the measured position, where logged


def repeat_runs(x: np.ndarray) -> np.ndarray:
    """(n,) for each sample, how many samples before it in a row hold exactly its value (0: it differs
    from the one before; NaN never equals anything)."""
    x = np.asarray(x)
    same = np.r_[False, x[1:] == x[:-1]]
    start = np.maximum.accumulate(np.where(~same, np.arange(len(x)), 0))
    return np.arange(len(x)) - start


class FrozenCheck(Scorer):
    """The longest exact repeat of a logged reading, over that reading's longest on the normal training
    missions (see the module docstring).  ``fit`` sets ``readings_`` and ``normal_runs_`` [samples]."""

    key = "frozen"
    tolerance = 1.0           # a run as long as the longest normal one is no fault
    fold = "normal_max"       # folded in, a run past every normal one maps to the base's normal peak
    needs_state = True

    def readings(self, frame: pd.DataFrame) -> tuple[str, ...]:
        """The logged readings checked: the log columns the twin's features come from and the measured
        position where logged."""
        return (*self.twin.columns, *(c for c in POSITIONS if c in frame.columns))

    def fit(self, missions, forecasts=None):
        frame = self.twin.check(missions)
        readings = self.readings(frame)
        runs, constant = np.zeros(len(readings)), np.zeros(len(readings), dtype=bool)
        for _, g in frame.groupby("mission", sort=True):
            longest = np.array([repeat_runs(g[c].to_numpy()).max(initial=0) for c in readings])
            runs, constant = np.maximum(runs, longest), constant | (longest >= len(g) - 1)
        # a reading that holds one value through a whole normal mission (a column logged as a constant) says
        # nothing by repeating itself: it is left out
        self.readings_ = tuple(c for c, k in zip(readings, constant) if not k)
        self.normal_runs_ = np.maximum(runs[~constant], 1.0)   # a reading that never repeats: one sample's
        return super().fit(missions, forecasts)

    def state(self) -> dict:
        return {"readings": list(self.readings_), "normal_runs": self.normal_runs_.tolist()}

    def with_state(self, state: dict) -> "FrozenCheck":
        self.readings_, self.normal_runs_ = tuple(state["readings"]), np.asarray(state["normal_runs"], dtype=float)
        if len(self.readings_) != len(self.normal_runs_) or not np.all(self.normal_runs_ >= 1):
            raise DataError(f"frozen-reading check statistics of {len(self.normal_runs_)} runs for "
                            f"{len(self.readings_)} readings (each run at least 1 sample)")
        return self

    def score(self, missions, forecasts=None):   # forecasts unused: it checks the logged recent past
        if not hasattr(self, "normal_runs_"):
            raise NotFittedError(f"{self.name or 'the frozen-reading check'} needs each reading's longest normal "
                                 "repeat: fit(normal missions) first")
        frame = self.twin.check(missions)
        missing = [c for c in self.readings_ if c not in frame.columns]
        if missing:
            raise DataError(f"the frozen-reading check was fitted on {', '.join(self.readings_)}; the data lacks "
                            f"{', '.join(missing)}")
        W, out = self.twin.window, []
        for m, g in frame.groupby("mission", sort=True):
            if len(g) >= W:
                runs = np.column_stack([np.zeros(len(g)), *(repeat_runs(g[c].to_numpy()) / k
                                                            for c, k in zip(self.readings_, self.normal_runs_))])
                rows = np.arange(W - 1, len(g))
                out.append(score_frame(m, g, rows, runs.max(axis=1)[rows]))
        return _concat(out, self._too_short())
