"""Threshold rules on hand-made score series (expected thresholds worked out by hand)."""
import numpy as np
import pandas as pd
import pytest

from oddit.errors import DataError
from oddit.twin.alarms import AlarmLogic
from oddit.twin.thresholds import calibrated_threshold, episodes_per_hour, mean_plus_3std, normal_hours


def _hour_of_normal_scores():
    """Two missions of 1800 s (one hour): a floor of 0.1 with spikes 0.5 (t=100) and 0.7 (t=500) in
    mission 0, and 0.9 (t=200) and a two-second 0.95 (t=300, 301) in mission 1."""
    rows = []
    for m, spikes in ((0, {100: 0.5, 500: 0.7}), (1, {200: 0.9, 300: 0.95, 301: 0.95})):
        for t in range(1800):
            rows.append({"mission": m, "t": float(t), "score": spikes.get(t, 0.1)})
    return pd.DataFrame(rows)


def test_calibrated_threshold_meets_the_budget_by_hand():
    s = _hour_of_normal_scores()
    assert normal_hours(s) == 1.0
    # above 0.7 only the 0.9 and 0.95 spikes alarm: 2 episodes; above 0.9 only the 0.95 one: 1
    assert calibrated_threshold(s, per_hour=1.0) == 0.9
    assert calibrated_threshold(s, per_hour=2.0) == 0.7
    assert calibrated_threshold(s, per_hour=4.0) == 0.1              # all 4 spikes fit the budget
    assert calibrated_threshold(s, per_hour=0.0) == 0.95             # none allowed: the largest score
    # with a 2-of-2 on-delay the single-second spikes never alarm, so any threshold up to 0.9 meets 1/h
    assert calibrated_threshold(s, per_hour=1.0, logic=AlarmLogic(k=2, n=2)) == 0.1
    assert episodes_per_hour(s, 0.9) == 1.0 and episodes_per_hour(s, 0.1) == 4.0


def test_calibrated_threshold_on_random_scores_is_the_lowest_that_fits():
    rng = np.random.default_rng(0)
    s = pd.DataFrame({"mission": np.repeat([0, 1, 2], 2400), "t": np.tile(np.arange(2400.0), 3),
                      "score": rng.gamma(2.0, 1.0, 7200)})
    thr = calibrated_threshold(s, per_hour=1.0)                      # 2 hours: at most 2 episodes
    assert episodes_per_hour(s, thr) * 2 <= 2
    lower = np.unique(s["score"])[np.unique(s["score"]) < thr]
    assert episodes_per_hour(s, lower[-1]) * 2 > 2                   # the next lower candidate does not fit


def test_bad_inputs():
    with pytest.raises(DataError, match="episodes per hour >= 0"):
        calibrated_threshold(_hour_of_normal_scores(), per_hour=float("nan"))
    with pytest.raises(DataError, match="validation normal missions"):
        calibrated_threshold(pd.DataFrame(columns=["mission", "t", "score"]))
    assert mean_plus_3std([1.0, 2.0, 3.0]) == pytest.approx(2.0 + 3 * np.sqrt(2 / 3))


def test_an_always_on_alarm_does_not_meet_the_budget():
    """One hour at 0.3 with ten isolated 0.5 spikes and one dip to 0.1. Above 0.1 the alarm is on for
    all but one second: 2 episodes, "within" 2 per hour; above 0.3 the spikes give 10. Coming down from
    the top, the rule stops before that: 0.5 (no alarm), never the always-on 0.1; with 10 per hour
    the 10 one-second spikes fit, but 3599 s in alarm exceed 10 x 120 s."""
    score = np.full(3600, 0.3)
    score[100:1001:100] = 0.5
    score[2000] = 0.1
    s = pd.DataFrame({"mission": 0, "t": np.arange(3600.0), "score": score})
    assert episodes_per_hour(s, 0.1) == 2.0 and episodes_per_hour(s, 0.3) == 10.0
    assert calibrated_threshold(s, per_hour=2.0) == 0.5
    assert calibrated_threshold(s, per_hour=10.0) == 0.3
