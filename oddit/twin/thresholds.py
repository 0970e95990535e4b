"""Threshold rules, both kept (SPEC section 4), applied by every detector to its own statistic.

- ``paper``: mean + 3 std of the training values (the paper; for the per-state deciders, ODDIT and
  DTM-E, of the per-state values), decided per predicted state as the paper does;
- ``calibrated``: fitted on *validation* normal missions, on the exact statistic that raises the
  alarm (after the alarm logic), for a budget of false-alarm episodes per hour (default 1/h).

The calibrated rule is empirical. Coming down from the largest validation score, it takes the
last threshold before the alarm episodes on those normal hours first exceed the budget (steps that
double, then bisection between the last threshold inside the budget and the first outside). It
comes from above on purpose: far down, exceedances merge into few long episodes, and an alarm that
is always on would "meet" any budget of episodes. For the same reason the budget also bounds the
time in alarm: each budgeted false alarm may last at most ``FALSE_ALARM_S`` (a disturbance window),
so at most per_hour x 120 s of every normal hour. With fewer validation hours than one budgeted
episode needs, no episode is allowed and the threshold is the largest validation score.
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..errors import DataError
from .alarms import AlarmLogic

__all__ = ["RULES", "mean_plus_3std", "normal_hours", "episodes_per_hour", "calibrated_threshold"]

RULES = ("paper", "calibrated")
FALSE_ALARM_S = 120.0     # the longest a budgeted false alarm may last [s] (a disturbance window)


def mean_plus_3std(values) -> float:
    """The paper's rule on training values (computed in their own precision, as the twin always has)."""
    v = np.asarray(values)
    if v.size == 0 or not np.isfinite(v).all():
        raise DataError("the paper's threshold needs finite training values")
    return float(v.mean() + 3 * v.std())


def normal_hours(scores: pd.DataFrame) -> float:
    """Hours covered by the scored rows (1 s each), summed over missions."""
    return float(scores.groupby("mission")["t"].size().sum()) / 3600.0


def _episodes(scores: pd.DataFrame, threshold: float, logic: AlarmLogic, alarm=None) -> int:
    alarm = logic.apply_frame(scores, threshold) if alarm is None else alarm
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
    hours = normal_hours(scores)
    allowed = math.floor(per_hour * hours + 1e-9)
    max_alarm_s = per_hour * hours * FALSE_ALARM_S
    s = np.unique(scores["score"].to_numpy(dtype=float))
    if not np.isfinite(s).all():
        raise DataError("validation scores contain NaN or infinite values")

    def fits(threshold: float) -> bool:
        alarm = logic.apply_frame(scores, threshold)
        return int(alarm.sum()) <= max_alarm_s and _episodes(scores, threshold, logic, alarm) <= allowed

    desc = s[::-1]                    # desc[0], the largest score, raises no alarm at all
    good, step = 0, 1
    while True:                       # from the top: double the step until the budget is exceeded
        probe = min(good + step, len(desc) - 1)
        if probe == good:
            return float(desc[good])  # every candidate fits the budget
        if not fits(float(desc[probe])):
            bad = probe
            break
        good, step = probe, step * 2
    while bad - good > 1:             # invariant: desc[good] meets the budget, desc[bad] does not
        mid = (good + bad) // 2
        if fits(float(desc[mid])):
            good = mid
        else:
            bad = mid
    return float(desc[good])
