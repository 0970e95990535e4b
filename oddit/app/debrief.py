"""The debrief of a Live twin run: one story, whose verdicts never contradict each other.

Every alarm situation (``oddit.app.alerts.Situation``) is counted once: a *false alarm* (it ended
before the disturbance could be foreseen), *the detection* (the one holding the first alarm inside
the disturbance's window), *during the disturbance* (a later one in the window) or *after the
disturbance*.  The window opens at ``detect_from``: the onset, or in ``recorded`` mode the onset
less the twin's horizon, since a twin that reads the recorded controls ahead forecasts the fault
before it starts (the onset it predicts).  The experiments' metrics keep the paper's counting: a
situation that began before the onset and ran into it is a false alarm there and the detection here.

No Streamlit here: the page shows ``Debrief.lines()``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from .alerts import Situation

__all__ = ["Debrief", "Episode", "debrief"]

FALSE, DETECTION, DURING, AFTER, UNKNOWN = ("false alarm", "the detection", "during the disturbance",
                                            "after the disturbance", "not known (unlabelled log)")


@dataclass(frozen=True)
class Episode:
    """One alarm situation [s] and what it was."""

    start: float
    end: float
    verdict: str


@dataclass(frozen=True)
class Debrief:
    """The run so far.  Times in simulated seconds; None where the run cannot say (yet).

    ``disturbance``: none | scheduled | active | over | unlabelled.  ``envelope``: did the twin warn
    before the vessel's state left its normal envelope: yes | no | never left | not yet |
    no disturbance | not known.  ``lead``: arrival - first alarm (positive: warned before).
    ``reactive_lead``: the reactive check's first alarm - the twin's (positive: the twin first).
    """

    disturbance: str
    onset: float | None
    first_alarm: float | None
    arrival: float | None
    envelope: str
    lead: float | None
    reactive_alarm: float | None
    reactive_lead: float | None
    delay: float | None
    false_alarms: int | None
    episodes: tuple[Episode, ...]
    acknowledged_after: float | None

    @property
    def detection(self) -> str:
        """The detection in words: no disturbance, not yet, missed, or how long after (before) the onset."""
        if self.disturbance in ("none", "unlabelled"):
            return "no disturbance" if self.disturbance == "none" else "not known (unlabelled log)"
        if self.delay is None:
            return "missed" if self.disturbance == "over" else "not yet"
        if self.delay < 0:
            return f"{-self.delay:.0f} s before the onset (foreseen from the recorded controls)"
        return f"{self.delay:.0f} s after the onset"

    @property
    def reactive(self) -> str:
        """The twin against the reactive check (the paper's DTC on the present state: what an alarm on the
        motion as it is, not as it is forecast, gives) in words a class reads."""
        if self.disturbance in ("none", "unlabelled", "scheduled") and self.first_alarm is None:
            return "—"
        if self.first_alarm is None:
            return ("the check on the present motion alarmed, the twin did not" if self.reactive_alarm is not None
                    else "neither has alarmed")
        if self.reactive_alarm is None:
            return "the twin alarmed, the check on the present motion has not"
        d = self.reactive_lead
        it = "the check on the present motion"
        return (f"at the same second as {it}" if abs(d) < 0.5 else
                f"{d:.0f} s before {it}" if d > 0 else f"{-d:.0f} s after {it}")

    @property
    def warned(self) -> str:
        """Warned before the vessel left its normal envelope, in words."""
        if self.envelope == "yes":
            return f"yes, {self.lead:.0f} s before" if self.lead is not None else "yes"
        if self.envelope == "no":
            return (f"no: {-self.lead:.0f} s after it left" if self.lead is not None else
                    "no: it left without an alarm")
        if self.envelope == "not yet":
            return "its motion has not left its normal range yet" + ("; the twin has warned" if self.first_alarm is not None else "")
        return {"never left": "its motion never left its normal range",
                "no disturbance": "no disturbance", "not known": "not known (unlabelled log)"}[self.envelope]

    def lines(self) -> list[tuple[str, str]]:
        """The scorecard as (question, answer) pairs, in the order a debrief tells it."""
        out = [("Warned before the vessel left its normal motion?", self.warned),
               ("The twin against a check on the present motion", self.reactive),
               ("Detection", self.detection),
               ("False alarms", "not known (unlabelled log)" if self.false_alarms is None else
                f"{self.false_alarms}")]
        out.append(("Time to acknowledge", "—" if self.acknowledged_after is None else
                    f"{self.acknowledged_after:.0f} s"))
        return out


def debrief(sits: list[Situation], *, now: float, onset: float, end: float, detect_from: float,
            first_alarm: float | None, arrival: float | None, labelled: bool, done: bool,
            reactive_alarm: float | None = None) -> Debrief:
    """The debrief at ``now`` [s] from the run's situations and times: ``onset``/``end`` of the
    disturbance (NaN: none), ``detect_from`` (see the module), ``first_alarm`` (the first alarm second
    in [detect_from, end)), ``arrival`` (when the state left its envelope, if it has by now),
    ``reactive_alarm`` (the reactive check's first alarm in [onset, end)); ``done``: the run ended."""
    if not labelled:
        eps = tuple(Episode(x.start, x.end, UNKNOWN) for x in sits)
        return Debrief("unlabelled", None, None, None, "not known", None, None, None, None, None, eps, None)
    has = math.isfinite(onset)
    state = ("none" if not has else "scheduled" if now < onset else "active" if now < end and not done else "over")
    eps, found = [], None
    for x in sits:
        if not has or x.end < detect_from:
            verdict = FALSE
        elif first_alarm is not None and found is None and x.start <= first_alarm <= x.end:
            verdict, found = DETECTION, x
        elif x.start >= end:
            verdict = AFTER
        else:
            verdict = DURING
        eps.append(Episode(x.start, x.end, verdict))
    if not has:
        envelope = "no disturbance"
    elif arrival is not None:
        envelope = "yes" if first_alarm is not None and first_alarm <= arrival else "no"
    else:
        envelope = "never left" if state == "over" else "not yet"
    lead = arrival - first_alarm if arrival is not None and first_alarm is not None else None
    r_lead = reactive_alarm - first_alarm if reactive_alarm is not None and first_alarm is not None else None
    acked = (found.acknowledged - found.start if found is not None and found.acknowledged is not None else None)
    return Debrief(state, onset if has else None, first_alarm, arrival, envelope, lead, reactive_alarm, r_lead,
                   None if first_alarm is None else first_alarm - onset,
                   sum(e.verdict == FALSE for e in eps), tuple(eps), acked)
