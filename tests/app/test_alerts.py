"""Bridge alert levels, acknowledgement and re-annunciation (expected values worked out by hand)."""
import numpy as np

from oddit.app.alerts import CAUTION_FRACTION, WARNING_MIN_S, alert_state, situations


def _timeline(on: list[tuple[int, int]], n: int = 300):
    t = np.arange(n, dtype=float)
    a = np.zeros(n, dtype=int)
    for s, e in on:
        a[s:e + 1] = 1
    return t, a


def test_spans_within_the_gap_are_one_situation():
    t, a = _timeline([(100, 110), (140, 150), (250, 255)])
    assert [(s.start, s.end) for s in situations(t, a, min_gap=60)] == [(100.0, 150.0), (250.0, 255.0)]
    assert [(s.start, s.end) for s in situations(t, a, min_gap=0)] == [(100.0, 110.0), (140.0, 150.0), (250.0, 255.0)]


def test_an_unacknowledged_alarm_sounds_again_every_30_s():
    t, a = _timeline([(100, 299)])
    (s,) = situations(t, a, now=175.0, warning_s=0.0)
    assert s.active and s.unacknowledged
    assert s.annunciations == [100.0, 130.0, 160.0]
    st = alert_state(2.0, 1.0, True, 160.0, [s])
    assert st.level == "alarm" and st.sounding and st.needs_ack
    assert not alert_state(2.0, 1.0, True, 161.0, [s]).sounding


def test_acknowledging_silences_it_and_only_that_situation():
    t, a = _timeline([(100, 200), (280, 299)])
    first, second = situations(t, a, acks=[135.0], now=299.0, warning_s=0.0)
    assert first.acknowledged == 135.0 and first.annunciations == [100.0, 130.0]
    assert second.unacknowledged and second.annunciations == [280.0]
    st = alert_state(2.0, 1.0, True, 299.0, [first, second])
    assert st.level == "alarm" and st.needs_ack and st.situation is second


def test_a_cleared_unacknowledged_alarm_stays_a_caution():
    t, a = _timeline([(100, 120)])
    sits = situations(t, a, now=200.0, warning_s=0.0)
    assert not sits[0].active and sits[0].annunciations == [100.0]
    assert alert_state(0.1, 1.0, False, 200.0, sits).level == "caution"
    acked = situations(t, a, acks=[205.0], now=210.0, warning_s=0.0)
    assert acked[0].acknowledged == 205.0
    assert alert_state(0.1, 1.0, False, 210.0, acked).level == "none"


def test_levels_below_the_alarm():
    assert alert_state(1.2, 1.0, False, 50.0, []).level == "warning"      # above, not confirmed by k of n
    assert alert_state(CAUTION_FRACTION + 0.01, 1.0, False, 50.0, []).level == "caution"
    assert alert_state(0.5, 1.0, False, 50.0, []).level == "none"
    assert alert_state(None, 1.0, False, 50.0, []).level == "none"


def test_every_situation_opens_with_a_warning():
    """An alarm confirmed at its first second (1 of 1) is a warning for its first WARNING_MIN_S = 10 s,
    then an alarm that sounds (from 110 s, again at 140 s); one that clears sooner stays a warning:
    nothing sounds, nothing waits for an acknowledgement, and no caution is left behind."""
    assert WARNING_MIN_S == 10.0
    t, a = _timeline([(100, 299)])
    (s,) = situations(t, a, now=105.0)
    assert s.start == 100.0 and s.alarm_at is None and s.annunciations == []
    st = alert_state(2.0, 1.0, True, 105.0, [s])
    assert st.level == "warning" and not st.needs_ack and not st.sounding
    (s,) = situations(t, a, now=145.0)
    assert s.alarm_at == 110.0 and s.annunciations == [110.0, 140.0]
    assert alert_state(2.0, 1.0, True, 110.0, [s]).sounding
    assert alert_state(2.0, 1.0, True, 110.0, [s]).level == "alarm"
    t, a = _timeline([(100, 105)])
    (short,) = situations(t, a, now=200.0)
    assert not short.escalated and short.annunciations == []
    assert alert_state(0.1, 1.0, False, 200.0, [short]).level == "none"


def test_an_acknowledgement_during_the_warning_holds_for_the_alarm():
    t, a = _timeline([(100, 299)])
    (s,) = situations(t, a, acks=[104.0], now=150.0)
    assert s.acknowledged == 104.0 and s.alarm_at == 110.0 and s.annunciations == []
    st = alert_state(2.0, 1.0, True, 150.0, [s])
    assert st.level == "alarm" and not st.needs_ack and not st.sounding
