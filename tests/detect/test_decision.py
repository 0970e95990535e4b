"""Threshold rules on hand-made score series (expected thresholds worked out by hand)."""
import numpy as np
import pandas as pd
import pytest

from oddit.errors import DataError
from oddit.detect.decision import AlarmLogic
from oddit.detect.decision import (Decision, allowed_episodes, calibrated_threshold, episode_dispersion, episodes_per_hour, mean_plus_3std, normal_hours,
                                   tail_threshold,
                                   tune_calibrated)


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
    assert calibrated_threshold(s, per_hour=1.0, confidence=0) == 0.9
    assert calibrated_threshold(s, per_hour=2.0, confidence=0) == 0.7
    assert calibrated_threshold(s, per_hour=4.0, confidence=0) == 0.1              # all 4 spikes fit the budget
    assert calibrated_threshold(s, per_hour=0.0, confidence=0) == 0.95             # none allowed: the largest score
    # with a 2-of-2 on-delay the single-second spikes never alarm, so any threshold up to 0.9 meets 1/h
    assert calibrated_threshold(s, per_hour=1.0, logic=AlarmLogic(k=2, n=2), confidence=0) == 0.1
    assert episodes_per_hour(s, 0.9) == 1.0 and episodes_per_hour(s, 0.1) == 4.0


def _missions_with_spikes(counts, hours=1.0):
    """One mission per count, each ``hours`` long at 0.1 with that many 1-s spikes of 0.9, 600 s apart."""
    n = int(hours * 3600)
    rows = []
    for m, c in enumerate(counts):
        score = np.full(n, 0.1)
        score[600 * (np.arange(c) + 1)] = 0.9
        rows.append(pd.DataFrame({"mission": m, "t": np.arange(n, dtype=float), "score": score}))
    return pd.concat(rows, ignore_index=True)


def test_episode_dispersion_by_hand():
    """Pearson's dispersion of per-mission episode counts against one rate per hour: counts 3, 0, 0 in three
    1-h missions (rate 1/h, 1 expected each) give ((3-1)^2 + 1 + 1) / 1 / (3 - 1) = 3; 1, 1, 1 give 0,
    clipped to 1 (as a Poisson process); no episode, 1."""
    assert episode_dispersion(_missions_with_spikes([3, 0, 0]), 0.5) == pytest.approx(3.0, abs=1e-12)
    assert episode_dispersion(_missions_with_spikes([1, 1, 1]), 0.5) == 1.0
    assert episode_dispersion(_missions_with_spikes([0, 0]), 0.5) == 1.0
    # 2 h and 1 h, counts 4 and 0: expected 8/3 and 4/3, ((4/3)^2 / (8/3) + (4/3)^2 / (4/3)) / 1 = 2
    two = pd.concat([_missions_with_spikes([4], 2.0), _missions_with_spikes([0]).assign(mission=1)], ignore_index=True)
    assert episode_dispersion(two, 0.5) == pytest.approx(2.0, abs=1e-12)


def test_clustered_episodes_count_as_fewer_independent_ones():
    """The quasi-Poisson bound, phi x chi2(0.95; 2k / phi + 2) / 2 within per_hour x hours: with phi = 2 in
    10 h at 1/h, chi2(0.95; k + 2) <= 10, and chi2(0.95; 4) = 9.488 < 10 < chi2(0.95; 5) = 11.070 (tables),
    so k = 2 (4 without the clusters); in 9.4 h, k = 1."""
    assert allowed_episodes(10.0, 1.0, dispersion=2.0) == 2 and allowed_episodes(9.4, 1.0, dispersion=2.0) == 1
    assert allowed_episodes(10.0, 1.0, dispersion=1.0) == allowed_episodes(10.0, 1.0) == 4
    assert allowed_episodes(10.0, 1.0, dispersion=0.5) == 4                        # never below Poisson
    # 10 one-hour missions, the spikes of 0.2..0.8 all in the first two: clustered, so fewer may alarm
    score = np.full(36000, 0.1)
    score[np.r_[np.arange(10) * 300 + 300, 3600 + np.arange(10) * 300 + 300]] = np.linspace(0.2, 0.8, 20)
    s = pd.DataFrame({"mission": np.repeat(np.arange(10), 3600), "t": np.tile(np.arange(3600.0), 10), "score": score})
    assert calibrated_threshold(s, 1.0, dispersion=True) > calibrated_threshold(s, 1.0, dispersion=False)


def test_calibrated_threshold_on_random_scores_is_the_lowest_that_fits():
    rng = np.random.default_rng(0)
    s = pd.DataFrame({"mission": np.repeat([0, 1, 2], 2400), "t": np.tile(np.arange(2400.0), 3),
                      "score": rng.gamma(2.0, 1.0, 7200)})
    thr = calibrated_threshold(s, per_hour=1.0, confidence=0)                      # 2 hours: at most 2 episodes
    assert episodes_per_hour(s, thr) * 2 <= 2
    lower = np.unique(s["score"])[np.unique(s["score"]) < thr]
    assert episodes_per_hour(s, lower[-1]) * 2 > 2                   # the next lower candidate does not fit


def test_allowed_episodes_are_the_poisson_upper_bound():
    """Garwood's one-sided 95 % upper limits for a Poisson count k: 2.996, 4.744, 6.296, 7.754, 9.154,
    10.513 (k = 0..5), so in 10 h at 1/h at most 4 episodes keep the bound within the budget; under
    2.996 h not even none does; without a margin it is floor(per_hour x hours)."""
    assert allowed_episodes(10.0, 1.0) == 4 and allowed_episodes(10.6, 1.0) == 5
    assert allowed_episodes(3.0, 1.0) == 0 and allowed_episodes(2.9, 1.0) == -1
    assert allowed_episodes(20.0, 0.5) == 4 and allowed_episodes(2.5, 2.0) == 1
    assert allowed_episodes(10.0, 1.0, confidence=0) == 10
    # 20 one-second spikes in 10 h (0.2, one of them 0.9): with the margin only the 4 highest may alarm
    score = np.full(36000, 0.1)
    score[np.arange(20) * 1800 + 900] = np.r_[np.linspace(0.2, 0.8, 19), 0.9]
    s = pd.DataFrame({"mission": np.repeat(np.arange(10), 3600), "t": np.tile(np.arange(3600.0), 10), "score": score})
    assert calibrated_threshold(s, 1.0) == pytest.approx(np.linspace(0.2, 0.8, 19)[-4])   # 0.8, 0.767, 0.733, 0.9 alarm
    assert calibrated_threshold(s, 1.0, confidence=0) == pytest.approx(np.linspace(0.2, 0.8, 19)[-10])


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
    assert calibrated_threshold(s, per_hour=2.0, confidence=0) == 0.5
    assert calibrated_threshold(s, per_hour=10.0, confidence=0) == 0.3


def test_tune_calibrated_chooses_the_logic_that_detects_on_validation():
    """Normal hour: floor 0.1 with ten one-second spikes of 0.8. Disturbed validation mission: floor
    0.1, and 0.5 for t = 110..119 inside its window [100, 220). At once (1 of 1) the budget of 1/h
    forces the threshold up to 0.8 (ten episodes above anything lower): the event is missed. With 2 of
    3 or 3 of 5 a lone spike never alarms, so 0.1 meets the budget and the event is caught, after 1 s
    (2 of 3: t = 111) or 2 s (3 of 5: t = 112); the shorter delay wins."""
    normal = np.full(3600, 0.1)
    normal[100:1001:100] = 0.8
    normal = pd.DataFrame({"mission": 0, "t": np.arange(3600.0), "score": normal})
    dist = np.full(400, 0.1)
    dist[110:120] = 0.5
    disturbed = pd.DataFrame({"mission": 7, "t": np.arange(400.0), "score": dist})
    dec = tune_calibrated(normal, disturbed, {7: (100.0, 220.0)}, per_hour=1.0,
                          candidates=(AlarmLogic(), AlarmLogic(3, 5), AlarmLogic(2, 3)))
    assert dec == Decision("calibrated", 0.1, AlarmLogic(2, 3), 1.0)
    only_at_once = tune_calibrated(normal, disturbed, {7: (100.0, 220.0)}, 1.0, (AlarmLogic(),))
    assert only_at_once.threshold == 0.8 and only_at_once.logic == AlarmLogic()
    # without disturbed validation missions there is nothing to choose by: the first candidate
    assert tune_calibrated(normal, disturbed.iloc[:0], {}, 1.0).logic == AlarmLogic()
    assert "2 of 3 s" in dec.describe() and Decision.from_dict("calibrated", dec.to_dict()) == dec


def _spikes(heights, every: int = 60, width: int = 1) -> pd.DataFrame:
    """One mission: a floor of -1 with a spike of each height every ``every`` s, ``width`` s wide."""
    score = np.full(every * len(heights), -1.0)
    for i, h in enumerate(heights):
        score[i * every + every // 2: i * every + every // 2 + width] = h
    return pd.DataFrame({"mission": 0, "t": np.arange(score.size, dtype=float), "score": score})


def _exponential_sample(n: int) -> np.ndarray:
    """n spike heights at the mid-quantiles of Exp(1), shuffled: a sample with no sampling noise."""
    return np.random.default_rng(0).permutation(-np.log((np.arange(n) + 0.5) / n))


def test_the_tail_is_extrapolated_to_where_episodes_are_as_rare_as_three_hours_allow():
    """0.75 h with a spike every 60 s, heights Exp(1): above u they come at 60 e^-u per hour. The rate
    the empirical rule allows on the 2.996 h it needs (no episode in them) is 1 / 2.996 per hour, so the
    true level is ln(60 x 2.996) = 5.19; the largest of the 45 validation spikes is only 4.50."""
    s = _spikes(_exponential_sample(45))
    assert normal_hours(s) == 0.75
    assert calibrated_threshold(s, 1.0, tail=False) == pytest.approx(-np.log(0.5 / 45))       # the largest
    assert calibrated_threshold(s, 1.0) == pytest.approx(np.log(60 * 2.996), abs=0.35)
    assert tail_threshold(s, 1.0) == pytest.approx(np.log(60 * 2.996), abs=0.35)
    # a budget of 2/h allows twice the rate: the level drops by ln 2
    assert tail_threshold(s, 2.0) == pytest.approx(np.log(60 * 2.996 / 2), abs=0.35)
    # two-second spikes under 2 of 3: the same episodes, the same level
    assert tail_threshold(_spikes(_exponential_sample(45), width=2), 1.0, AlarmLogic(2, 3)) == pytest.approx(
        np.log(60 * 2.996), abs=0.35)


def test_the_tail_is_not_used_where_validation_is_long_enough_or_too_thin():
    # 3 h of spikes: the empirical rule can fit the budget (no episode in 3 h), no extrapolation
    s = _spikes(_exponential_sample(180))
    assert calibrated_threshold(s, 1.0) == calibrated_threshold(s, 1.0, tail=False) == pytest.approx(
        -np.log(0.5 / 180))
    # under 10 episodes at any level: nothing to fit, the largest score stands
    few = _spikes(_exponential_sample(8), every=300)
    assert np.isnan(tail_threshold(few, 1.0))
    assert calibrated_threshold(few, 1.0) == pytest.approx(-np.log(0.5 / 8))


def test_the_tail_threshold_keeps_the_budget_on_unseen_hours():
    """Twenty draws of 0.75 validation hours of Exp(1) spikes (one a minute), each threshold judged on
    30 unseen hours of the same: the empirical rule (the largest validation spike) gives about
    60 / 46 = 1.3 episodes per hour, over the budget; the extrapolated tail stays within it."""
    rng = np.random.default_rng(1)
    tail, empirical = [], []
    for _ in range(20):
        val = _spikes(rng.exponential(1.0, 45))
        unseen = rng.exponential(1.0, 1800)
        tail.append((unseen > calibrated_threshold(val, 1.0)).sum() / 30)
        empirical.append((unseen > calibrated_threshold(val, 1.0, tail=False)).sum() / 30)
    assert np.median(empirical) > 1.0
    assert np.median(tail) <= 1.0 and np.mean(tail) <= 1.0


def test_a_tail_decision_says_so_and_keeps_it():
    s = _spikes(_exponential_sample(45))
    dec = tune_calibrated(s, s.iloc[:0], {}, 1.0)
    assert dec.tail and "the tail extrapolated" in dec.describe()
    assert Decision.from_dict("calibrated", dec.to_dict()) == dec
    assert not tune_calibrated(s, s.iloc[:0], {}, 1.0, tail=False).tail
    assert "tail" not in Decision("calibrated", 1.0).to_dict()
