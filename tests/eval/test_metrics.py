"""Metrics against scikit-learn and hand-made cases; event metrics on synthetic alarm sequences."""
import math

import numpy as np
import pytest
from sklearn.metrics import roc_auc_score

from oddit.eval import metrics as M
from oddit.errors import DataError


def test_auroc_matches_sklearn_on_random_data():
    rng = np.random.default_rng(0)
    y = rng.integers(0, 2, 500)
    s = rng.normal(size=500) + y
    assert M.auroc(y, s) == pytest.approx(roc_auc_score(y, s))


def test_auroc_perfect_inverted_constant():
    y = np.array([0, 0, 1, 1])
    assert M.auroc(y, [0.1, 0.2, 0.8, 0.9]) == 1.0
    assert M.auroc(y, [0.9, 0.8, 0.2, 0.1]) == 0.0
    assert M.auroc(y, [0.5, 0.5, 0.5, 0.5]) == 0.5        # a constant score really is chance


def test_tnr_at_tpr95():
    # by hand: 20 positives (1 at 0.5, 19 at 0.9), 20 negatives (16 at 0.1, 4 at 0.95). The ROC point
    # at threshold 0.9 has TPR 19/20 = 0.95 exactly and FPR 4/20, so TNR@TPR95 = 0.8.
    y = [1] * 20 + [0] * 20
    s = [0.5] + [0.9] * 19 + [0.1] * 16 + [0.95] * 4
    assert M.tnr_at_tpr(y, s) == pytest.approx(0.8)
    # ties: at tpr = 0.5 the points (TPR 0.25, FPR 0.25), (0.25, 0.5) and (0.75, 0.5) are all 0.25 away;
    # the rule takes the lowest FPR, so TNR = 0.75 (another tie-break would give 0.5)
    y = [1, 1, 1, 1, 0, 0, 0, 0]
    s = [0.9, 0.6, 0.6, 0.3, 0.95, 0.7, 0.1, 0.1]
    assert M.tnr_at_tpr(y, s, tpr=0.5) == pytest.approx(0.75)
    assert M.tnr_at_tpr([0, 0, 1, 1], [0.1, 0.2, 0.8, 0.9]) == 1.0
    assert M.tnr_at_tpr([0, 0, 1, 1], [0.9, 0.8, 0.2, 0.1]) == 0.0


def test_degenerate_inputs_are_never_a_silent_half():
    assert math.isnan(M.auroc([0, 0, 0], [0.1, 0.2, 0.3]))
    with pytest.raises(M.MetricUndefined, match="all 3 labels are 1"):
        M.auroc([1, 1, 1], [0.1, 0.2, 0.3], strict=True)
    with pytest.raises(DataError, match="NaN"):
        M.auroc([0, 1], [0.1, float("nan")])
    with pytest.raises(DataError, match="no samples"):
        M.tnr_at_tpr([], [])
    with pytest.raises(DataError, match="same length"):
        M.auroc([0, 1, 1], [0.1, 0.2])


def test_event_metrics_on_synthetic_alarms():
    t = np.arange(0, 600.0)
    alarm = np.zeros(600, int)
    alarm[[50, 51, 52, 400, 401, 450]] = 1          # a false alarm episode, then the event
    ref = np.zeros(600, int)
    ref[[420, 421]] = 1
    assert M.first_alarm(t, alarm, 300, 420) == 400
    assert M.detection_delay(t, alarm, 300, 420) == 100
    assert math.isnan(M.detection_delay(t, alarm, 460, 580))       # missed
    assert M.lead_time(t, alarm, t, ref, 300, 500) == 20           # reactive fired 20 s later
    assert M.lead_time(t, alarm, t, np.zeros(600), 300, 420) == 20  # reference missed: lower bound to the end
    assert M.alarm_episodes(t, alarm) == 3
    assert M.alarm_spans(t, alarm) == [(50.0, 52.0), (400.0, 401.0), (450.0, 450.0)]
    assert M.alarm_spans([], []) == [] and M.alarm_episodes([0.0, 1.0], [1, 1]) == 1
    assert M.false_alarms_per_hour(t, alarm) == pytest.approx(3 / (600 / 3600))
    ev = M.event_metrics(t, alarm, 300, 420, t, ref)
    assert ev["detected"] and ev["delay"] == 100 and ev["false_alarms_before_onset"] == 1 and ev["lead"] == 20
