"""Bridge alerts from the twin's alarm timeline, after IMO MSC.302(87) (bridge alert management).

The priority at the present is the highest that applies:

- **alarm**: the alarm logic of the session's decision (``Decision.logic``) holds the alarm on: the
  twin forecasts an out-of-distribution state. It must be acknowledged; until it is, it sounds
  again every ``REANNUNCIATE_S`` seconds (re-annunciation);
- **warning**: the score is above the threshold, but the alarm logic has not (yet) confirmed it
  (its k of n seconds); with the paper's rule every exceedance is an alarm at once;
- **caution**: the score is above ``CAUTION_FRACTION`` of the threshold (approaching it), or the
  last alarm has cleared without being acknowledged.

One alert per situation: alarm spans that the logic's ``min_gap`` joins are one situation, with one
acknowledgement. Times are simulated seconds: a replay runs at up to 120x, and 30 wall seconds
there would be an hour of voyage.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Situation", "AlertState", "situations", "alert_state", "LEVELS", "REANNUNCIATE_S", "CAUTION_FRACTION"]

LEVELS = ("none", "caution", "warning", "alarm")    # lowest to highest priority
REANNUNCIATE_S = 30.0        # an unacknowledged alarm sounds again after this many seconds [s]
CAUTION_FRACTION = 0.8       # a score above this share of the threshold is a caution: approaching it


@dataclass
class Situation:
    """One alarm situation: its alarm spans joined by the logic's minimum gap."""

    start: float                          # first alarm second [s]
    end: float                            # last alarm second so far [s]
    active: bool                          # the alarm is on at the present
    acknowledged: float | None = None     # when it was acknowledged [s], None: not (yet)
    annunciations: list[float] = field(default_factory=list)   # when it sounded: at start, then every 30 s

    @property
    def unacknowledged(self) -> bool:
        return self.acknowledged is None


@dataclass(frozen=True)
class AlertState:
    """The alert at the present: its level (``LEVELS``), the latest situation, and whether the alarm
    is sounding this second (raised or re-annunciated) and waits for an acknowledgement."""

    level: str
    situation: Situation | None
    sounding: bool
    needs_ack: bool


def situations(t, alarm, min_gap: float = 0.0, acks=(), now: float | None = None) -> list[Situation]:
    """The alarm situations of a timeline ``t`` [s] with 0/1 ``alarm`` up to ``now`` (default the last
    t): alarm spans joined when at most ``min_gap`` quiet seconds part them; ``acks``: the times the
    operator pressed Acknowledge (each acknowledges the unacknowledged situation alarmed at or before it)."""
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
        stop = min(sit.acknowledged if sit.acknowledged is not None else np.inf, sit.end if not sit.active else now)
        n = int(np.floor((stop - sit.start) / REANNUNCIATE_S + 1e-9)) + 1
        sit.annunciations = [sit.start + i * REANNUNCIATE_S for i in range(max(n, 1))
                             if sit.acknowledged is None or sit.start + i * REANNUNCIATE_S < sit.acknowledged]
    return out


def alert_state(score: float | None, threshold: float, alarm_now: bool, now: float,
                sits: list[Situation]) -> AlertState:
    """The level at the present second ``now`` from its score and alarm and the situations so far."""
    last = sits[-1] if sits else None
    if alarm_now and last is not None and last.active:
        return AlertState("alarm", last, now in last.annunciations, last.unacknowledged)
    if score is not None and score > threshold:
        return AlertState("warning", last, False, False)
    if (score is not None and score > CAUTION_FRACTION * threshold) or (last is not None and last.unacknowledged):
        return AlertState("caution", last, False, last is not None and last.unacknowledged)
    return AlertState("none", last, False, False)
