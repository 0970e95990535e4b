"""Threshold rules, both kept (SPEC section 4), applied by every detector to its own statistic.

- ``paper``: mean + 3 std of the training values (the paper; for the per-state deciders, ODDIT and
  DTM-E, of the per-state values), decided per predicted state as the paper does;
- ``calibrated``: fitted on *validation* normal missions, on the exact statistic that raises the
  alarm (after the alarm logic), for a budget of false-alarm episodes per hour (default 1/h).

The calibrated rule is empirical: the lowest threshold, found by bisection over the validation
scores, at which the alarm episodes on those normal hours stay within the budget (episodes fall,
nearly monotonically, as the threshold rises; the returned threshold always meets the budget on
the validation data). With fewer validation hours than one budgeted episode needs, no episode is
allowed and the threshold is the largest validation score.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..errors import DataError
from .alarms import AlarmLogic

__all__ = ["RULES", "mean_plus_3std", "normal_hours", "episodes_per_hour", "calibrated_threshold"]

RULES = ("paper", "calibrated")


def mean_plus_3std(values) -> float:
    """The paper's rule on training values."""
    v = np.asarray(values, dtype=float)
    if v.size == 0 or not np.isfinite(v).all():
        raise DataError("the paper's threshold needs finite training values")
    return float(v.mean() + 3 * v.std())


def normal_hours(scores: pd.DataFrame) -> float:
    """Hours covered by the scored rows (1 s each), summed over missions."""
    return float(scores.groupby("mission")["t"].size().sum()) / 3600.0


def _episodes(scores: pd.DataFrame, threshold: float, logic: AlarmLogic) -> int:
    alarm = logic.apply_frame(scores, threshold)
    starts = 0
    for _, pos in scores.groupby("mission", sort=False).indices.items():
        a = alarm[pos]
        starts += int(a[0] == 1) + int(((a[1:] == 1) & (a[:-1] == 0)).sum())
    return starts


def episodes_per_hour(scores: pd.DataFrame, threshold: float, logic: AlarmLogic | None = None) -> float:
    """Alarm episodes per hour on ``scores`` (normal missions: every episode is a false alarm)."""
    return _episodes(scores, threshold, logic or AlarmLogic()) / max(normal_hours(scores), 1e-12)


def calibrated_threshold(scores: pd.DataFrame, per_hour: float = 1.0, logic: AlarmLogic | None = None) -> float:
    """The calibrated rule on validation normal ``scores`` (columns mission, t, score; sorted by t in
    each mission): the lowest threshold whose alarm episodes stay within ``per_hour`` per hour."""
    if not (isinstance(per_hour, (int, float)) and math.isfinite(per_hour) and per_hour >= 0):
        raise DataError(f"the false-alarm budget must be a number of episodes per hour >= 0; got {per_hour!r}")
    if scores.empty:
        raise DataError("the calibrated threshold needs validation normal missions with scores")
    logic = (logic or AlarmLogic()).validate()
    allowed = math.floor(per_hour * normal_hours(scores) + 1e-9)
    s = np.unique(scores["score"].to_numpy(dtype=float))
    if not np.isfinite(s).all():
        raise DataError("validation scores contain NaN or infinite values")
    lo, hi = 0, len(s) - 1            # s[hi] (the largest score) raises no alarm at all
    if _episodes(scores, float(s[lo]), logic) <= allowed:
        return float(s[lo])
    while hi - lo > 1:                # invariant: s[lo] exceeds the budget, s[hi] meets it
        mid = (lo + hi) // 2
        if _episodes(scores, float(s[mid]), logic) <= allowed:
            hi = mid
        else:
            lo = mid
    return float(s[hi])
