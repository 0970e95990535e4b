"""Bridge alerts from the twin's alarm timeline, after IMO MSC.302(87) (bridge alert management).

The priority at the present is the highest that applies:

- **alarm**: the alarm logic of the session's decision (``Decision.logic``) has held the alarm on
  for at least ``WARNING_MIN_S`` seconds: the twin forecasts an out-of-distribution state. It must
  be acknowledged; until it is, it sounds again every ``REANNUNCIATE_S`` seconds (re-annunciation);
- **warning**: the score is above the threshold, but the alarm logic has not (yet) confirmed it (its
  k of n seconds), or it has for less than ``WARNING_MIN_S`` seconds: every situation opens with a
  warning that a class can see (most calibrated decisions confirm at the first second, 1 of 1);
  a situation that clears within it stays a warning and needs no acknowledgement;
- **caution**: the score is above ``CAUTION_FRACTION`` of the threshold (approaching it), or the
  last alarm has cleared without being acknowledged.

One alert per situation: alarm spans that the logic's ``min_gap`` joins are one situation, with one
acknowledgement (which may come during its warning). The detector's alarm times (its metrics, the
debrief's "warned at") are the situation's start: the ladder changes what the bridge sounds, not
when the twin warned. Times are simulated seconds: a replay runs at up to 120x, and 30 wall seconds
there would be an hour of voyage.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Situation", "AlertState", "situations", "alert_state", "LEVELS", "REANNUNCIATE_S", "CAUTION_FRACTION",
           "WARNING_MIN_S"]

LEVELS = ("none", "caution", "warning", "alarm")    # lowest to highest priority
REANNUNCIATE_S = 30.0        # an unacknowledged alarm sounds again after this many seconds [s]
CAUTION_FRACTION = 0.8       # a score above this share of the threshold is a caution: approaching it
WARNING_MIN_S = 10.0         # every situation is a warning for at least its first 10 s before it is an alarm [s]


@dataclass
class Situation:
    """One alarm situation: its alarm spans joined by the logic's minimum gap."""

    start: float                          # first alarm second [s]: when the twin warned
    end: float                            # last alarm second so far [s]
    active: bool                          # the alarm is on at the present
    acknowledged: float | None = None     # when it was acknowledged [s], None: not (yet)
    annunciations: list[float] = field(default_factory=list)   # when the alarm sounded: at alarm_at, then every 30 s
    alarm_at: float | None = None         # when the warning became an alarm [s]; None: it has not (or never did)

    @property
    def unacknowledged(self) -> bool:
        return self.acknowledged is None

    @property
    def escalated(self) -> bool:
        """The warning became an alarm (it lasted ``WARNING_MIN_S``)."""
        return self.alarm_at is not None


@dataclass(frozen=True)
class AlertState:
    """The alert at the present: its level (``LEVELS``), the latest situation, and whether the alarm
    is sounding this second (raised or re-annunciated) and waits for an acknowledgement."""

    level: str
    situation: Situation | None
    sounding: bool
    needs_ack: bool


def situations(t, alarm, min_gap: float = 0.0, acks=(), now: float | None = None,
               warning_s: float = WARNING_MIN_S) -> list[Situation]:
    """The alarm situations of a timeline ``t`` [s] with 0/1 ``alarm`` up to ``now`` (default the last
    t): alarm spans joined when at most ``min_gap`` quiet seconds part them; ``acks``: the times the
    operator pressed Acknowledge (each acknowledges the unacknowledged situation alarmed at or before it);
    ``warning_s``: how long a situation is a warning before it is an alarm [s]."""
    t = np.asarray(t, dtype=float)
    a = np.asarray(alarm).astype(bool)
    if now is None:
        now = float(t[-1]) if t.size else 0.0
    keep = t <= now
    t, a = t[keep], a[keep]
    dt = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    edges = np.diff(np.r_[0, a.astype(int), 0])
    spans = [(float(t[i]), float(t[j - 1])) for i, j in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1))]
    out: list[Situation] = []
    for s, e in spans:
        if out and s - out[-1].end - dt <= min_gap + 1e-9:
            out[-1].end = e
        else:
            out.append(Situation(s, e, False))
    if out and a.size and a[-1]:
        out[-1].active = True
    pending = sorted(float(x) for x in acks if x <= now)
    for k, sit in enumerate(out):
        nxt = out[k + 1].start if k + 1 < len(out) else np.inf
        mine = [x for x in pending if sit.start <= x < nxt]
        sit.acknowledged = mine[0] if mine else None
        last = sit.end if not sit.active else now
        sit.alarm_at = sit.start + warning_s if last >= sit.start + warning_s - 1e-9 else None
        if sit.alarm_at is None:
            continue                    # a warning only: nothing sounded
        stop = min(sit.acknowledged if sit.acknowledged is not None else np.inf, last)
        n = int(np.floor((stop - sit.alarm_at) / REANNUNCIATE_S + 1e-9)) + 1
        sit.annunciations = [sit.alarm_at + i * REANNUNCIATE_S for i in range(max(n, 1))
                             if sit.acknowledged is None or sit.alarm_at + i * REANNUNCIATE_S < sit.acknowledged]
    return out


def alert_state(score: float | None, threshold: float, alarm_now: bool, now: float,
                sits: list[Situation]) -> AlertState:
    """The level at the present second ``now`` from its score and alarm and the situations so far."""
    last = sits[-1] if sits else None
    if alarm_now and last is not None and last.active:
        if last.escalated and now >= last.alarm_at:
            return AlertState("alarm", last, now in last.annunciations, last.unacknowledged)
        return AlertState("warning", last, False, False)
    if score is not None and score > threshold:
        return AlertState("warning", last, False, False)
    cleared = last is not None and last.escalated and last.unacknowledged     # an alarm ended, not acknowledged
    if (score is not None and score > CAUTION_FRACTION * threshold) or cleared:
        return AlertState("caution", last, False, cleared)
    return AlertState("none", last, False, False)
