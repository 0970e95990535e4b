"""Alarm logic on hand-made exceedance sequences (expected alarms worked out by hand)."""
import numpy as np
import pandas as pd
import pytest

from oddit.errors import ConfigError
from oddit.eval.metrics import alarm_episodes, alarm_spans
from oddit.detect.decision import AlarmLogic


def _on(logic, x):
    return logic.apply(np.array(x, dtype=bool)).tolist()


def test_default_is_the_paper_decision():
    x = [0, 1, 1, 0, 1, 0]
    assert _on(AlarmLogic(), x) == x


def test_k_of_n_on_delay():
    # k = 2 of n = 3: rises where two of the last three seconds exceed; clears at the first quiet second
    assert _on(AlarmLogic(k=2, n=3), [1, 0, 1, 0, 0, 1, 1, 1, 0, 0]) == [0, 0, 1, 0, 0, 0, 1, 1, 0, 0]
    assert _on(AlarmLogic(k=3, n=3), [1, 1, 0, 1, 1, 0]) == [0, 0, 0, 0, 0, 0]     # never 3 in a row


def test_a_cleared_alarm_needs_fresh_evidence():
    """The seconds that raised an alarm do not raise it again once it cleared, and it never rises
    on a quiet second: one burst is one alarm."""
    assert _on(AlarmLogic(k=5, n=10), [1] * 6 + [0] * 12) == [0, 0, 0, 0, 1, 1] + [0] * 12
    assert _on(AlarmLogic(k=3, n=5), [1, 1, 1, 0, 0]) == [0, 0, 1, 0, 0]
    assert _on(AlarmLogic(k=3, n=5), [1, 1, 1, 0, 1, 1, 1]) == [0, 0, 1, 0, 0, 0, 1]   # three new ones


def test_off_delay_holds_the_alarm():
    assert _on(AlarmLogic(off_delay=2), [1, 0, 0, 0, 1, 0]) == [1, 1, 1, 0, 1, 1]


def test_min_gap_joins_episodes_when_counting_and_never_rewrites_the_past():
    x = [1, 0, 0, 1, 0, 0, 0, 1]
    logic = AlarmLogic(min_gap=2)
    assert _on(logic, x) == x                               # the alarm column stays causal
    assert logic.episodes(np.array(x)) == 2                 # a gap of 2 s is joined, one of 3 s is not
    assert AlarmLogic().episodes(np.array(x)) == 3
    t = np.arange(len(x), dtype=float)
    assert len(alarm_spans(t, np.array(x))) == 3
    assert alarm_episodes(t, np.array(x), join_s=2) == 2 and alarm_episodes(t, np.array(x)) == 3


def test_frame_applies_per_mission():
    df = pd.DataFrame({"mission": [0, 0, 0, 1, 1, 1], "t": [0, 1, 2, 0, 1, 2],
                       "score": [0.9, 0.1, 0.9, 0.9, 0.9, 0.1]})
    # k = 2 of n = 2 must not count mission 0's last second with mission 1's first
    assert AlarmLogic(k=2, n=2).apply_frame(df, 0.5).tolist() == [0, 0, 0, 0, 1, 0]


@pytest.mark.parametrize("kw, match", [({"k": 3, "n": 2}, "k <= n"), ({"k": 0}, "k must be an integer >= 1"),
                                       ({"off_delay": -1}, "off_delay must be an integer >= 0"),
                                       ({"min_gap": 1.5}, "min_gap must be an integer")])
def test_bad_settings_are_refused(kw, match):
    with pytest.raises(ConfigError, match=match):
        AlarmLogic(**kw).apply([True])


def test_python_and_compiled_state_machines_agree():
    """Without Numba loaded (a CLI score) the alarm logic runs as Python; it must decide as compiled."""
    from oddit.detect import decision as alarms

    rng = np.random.default_rng(0)
    for _ in range(200):
        x = rng.random(int(rng.integers(1, 300))) < rng.random()
        k = int(rng.integers(1, 6))
        n, off = k + int(rng.integers(0, 5)), int(rng.integers(0, 8))
        py, jit = np.zeros(x.size, np.int8), np.zeros(x.size, np.int8)
        alarms._alarm(x, k, n, off, py)
        alarms._compiled(alarms._alarm)(x, k, n, off, jit)
        assert np.array_equal(py, jit)
        gap = int(rng.integers(0, 30))
        assert alarms._count_episodes(py, gap) == alarms._compiled(alarms._count_episodes)(py, gap)
