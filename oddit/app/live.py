"""A live digital twin: a mission played forward in simulated time, scored by the twin as it goes.

The mission is simulated once up front (deterministic, ~0.1 s per simulated hour) and revealed one
1 s sample at a time.  The session's ``Detector`` (by default the twin's recommended one, with its
calibrated decision) scores the whole mission once, as a batch would, and each revealed second
shows its score and alarm: every scorer is causal (a score at t reads nothing after t; tested), so
what is shown at the present is what the detector could know then, and equal to batch scoring by
construction.  In ``causal`` mode the twin sees nothing after the present; in ``recorded`` mode it
also reads the logged controls of the next H seconds.  The twin's forecast of the present (the
plots' horizon) is made for the present's window alone.

A session may also replay a user's log (``LiveSession.replay``, ``oddit.logs``): the same playback and
scoring, dated by the log's ``ood`` labels where it has them; a log cannot be re-simulated, so the
instructor's fault there is an instrument fault written into it (``inject_log_fault``), and its
false alarms are those before its labelled onset.  The alert ladder, the banner's words and the
debrief's verdicts are ``oddit.app.alerts``, ``oddit.app.words`` and ``oddit.app.debrief``.

The library side of the dashboard's *Live twin* page (no Streamlit here).
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from ..detect.decision import Decision
from ..detect.detector import Detector
from ..detect.envelope import StateEnvelope, arrival_time
from ..detect.registry import ODDIT, make_scorer
from ..errors import ConfigError, DataError, TwinMismatchError
from ..eval import metrics as M
from ..eval.store import RunRecord
from ..sim.mission import MissionPlan
from ..sim.scenario import Disturbance, Scenario
from ..sim.simulate import simulate
from ..twin import DigitalTwin
from .alerts import WARNING_MIN_S, AlertState, Situation, alert_state, situations
from .debrief import Debrief, debrief
from .words import fault_name, log_fault_name, side

__all__ = ["LiveSession", "LiveStatus", "Banner"]


@dataclass(frozen=True)
class LiveStatus:
    """What the twin says at the present: time [s], score, alarm, and the first horizon step [s]
    whose forecast the autoencoder rejects (None without an alarm)."""

    t: float
    score: float | None
    threshold: float
    alarm: bool
    ood_in: float | None
    ood_now: bool


@dataclass(frozen=True)
class Banner:
    """What the page says about the twin right now: level ok | warming | caution | warning | alarm
    (``oddit.app.alerts``), and the words."""

    level: str
    text: str


class LiveSession:
    """One scenario with one twin and one detector, advanced by ``advance(n)``; bounded by the mission's length.

    Attributes: ``mission`` (the simulated frame), ``k`` (samples revealed), ``detector`` (whose score
    and alarm are shown), ``scores`` (a frame of t, score, alarm, ood for every scored present so far).
    """

    def __init__(self, scenario: Scenario | None, twin: DigitalTwin, mode: str = "causal", twin_path: str = "",
                 mission: pd.DataFrame | None = None, detector: Detector | None = None,
                 envelope: StateEnvelope | None = None, plan: MissionPlan | None = None,
                 reference: Detector | None = None):
        """``mission``: ``simulate([scenario])`` if the caller has it already (the page draws its track
        while the twin loads); otherwise it is simulated here.  ``scenario`` None: ``mission`` is a
        log (use ``replay``).  ``detector``: whose score and alarm the session shows, decided (the
        twin's calibration, ``oddit.detect.calibration``); default the paper's ODDIT with the twin's own
        threshold, right for its own mode.  ``envelope``: the vessel's normal state envelope, to date the
        OOD arrival (None: not shown).  ``plan``: a log's mission plan, for a detector that replays it.
        ``reference``: the reactive check the debrief compares the twin with (decided like ``detector``;
        None: not compared)."""
        vessel = scenario.vessel if scenario is not None else (mission.attrs.get("vessel") if mission is not None
                                                               else None)
        if scenario is None and mission is None:
            raise ConfigError("a live session needs a scenario or a log to replay")
        if vessel is not None and twin.vessel != vessel:
            raise TwinMismatchError(f"the twin is for vessel {twin.vessel!r} but the "
                                    f"{'scenario' if scenario is not None else 'log'} is for {vessel!r}; "
                                    f"pick a {vessel} twin")
        if scenario is not None and twin.maneuver not in (None, scenario.maneuver):
            raise TwinMismatchError(f"the twin was trained on {twin.maneuver!r} missions, the scenario is a "
                                    f"{scenario.maneuver!r} mission; pick a {scenario.vessel}-{scenario.maneuver} twin")
        if detector is None:
            if mode != twin.future_controls:
                raise ConfigError(f"the twin's own threshold belongs to its {twin.future_controls!r} mode; a session "
                                  f"in {mode!r} mode needs a detector decided for that mode (the twin's calibration)")
            detector = Detector(make_scorer(ODDIT, twin, mode)).set_decision(Decision("paper", float(twin.threshold_)))
        for role, d in (("detector", detector), ("reference", reference)):
            if d is not None and (d.scorer.twin is not twin or d.mode != mode):
                raise ConfigError(f"the session's {role} scores with another twin or in {d.mode!r} mode; give "
                                  f"one of this twin in {mode!r} mode")
        self.scenario, self.twin, self.mode, self.twin_path = scenario, twin, mode, twin_path
        self.vessel, self.detector, self.plan, self.reference = twin.vessel, detector, plan, reference
        self.mission = (simulate([scenario]) if mission is None else mission).reset_index(drop=True)
        self.mission.attrs["vessel"] = self.vessel
        self.labelled = scenario is not None or "ood" in self.mission.columns
        if scenario is None:                # a log: one mission, checked by oddit.logs; unlabelled = no ood known
            if "mission" in self.mission and self.mission["mission"].nunique() != 1:
                raise DataError(f"a replay plays one mission; the log has {self.mission['mission'].nunique()}: "
                                "choose one first")
            if "ood" not in self.mission.columns:
                self.mission["ood"] = np.int8(0)
            self.twin.check(self.mission)           # missing columns, NaN, time: named before any playback
        self.envelope = envelope
        self.k = 0
        self.acks: list[float] = []     # when Acknowledge was pressed [s]
        self.injected: tuple | None = None     # a fault injected into a replayed log: (kind, magnitude, control)
        self._present: tuple[int, pd.DataFrame | None] | None = None
        self._all: pd.DataFrame | None = None          # the detector's scores of the whole mission, once needed
        self._ref: pd.DataFrame | None = None          # the reference's alarms of the whole mission, with _all
        self._dated()
        head = self.mission.iloc[: twin.window + twin.horizon + 1]
        if len(head) >= twin.window:                   # what the detector lacks (columns, a plan) is said now
            self.detector.scorer.score(head.assign(mission=0), twin.forecasts(
                head.assign(mission=0), mode, None if self._plan() is None else [self._plan()]))

    @classmethod
    def replay(cls, log: pd.DataFrame, twin: DigitalTwin, mode: str = "causal", twin_path: str = "",
               detector: Detector | None = None, envelope: StateEnvelope | None = None,
               plan: MissionPlan | None = None, reference: Detector | None = None) -> "LiveSession":
        """Play one mission of a user's log (``oddit.logs.check_log``'s canonical frame) with ``twin``."""
        return cls(None, twin, mode, twin_path=twin_path, mission=log, detector=detector, envelope=envelope,
                   plan=plan, reference=reference)

    @property
    def decision(self) -> Decision:
        """The detector's decision: its rule, threshold and alarm logic."""
        return self.detector.decision_

    @property
    def threshold(self) -> float:
        return self.detector.threshold_

    @property
    def is_log(self) -> bool:
        return self.scenario is None

    def _plan(self) -> MissionPlan | None:
        """The mission's plan: the scenario's, or the one given with a log."""
        return self.scenario.plan if self.scenario is not None else self.plan

    def _scored(self) -> pd.DataFrame:
        """The detector's scores and alarms of the whole mission (see the module docstring), made the
        first time a present has a score (a page that only opens the session waits for none)."""
        if self._all is None:
            missions, plan = self.mission.assign(mission=0), self._plan()
            fc = self.twin.forecasts(missions, self.mode, None if plan is None else [plan])
            self._all = self.detector.score(missions, fc)[["t", "score", "alarm", "ood"]].reset_index(drop=True)
            if self.reference is not None:          # the same forecasts, so that none is kept
                self._ref = self.reference.score(missions, fc)[["t", "alarm"]].reset_index(drop=True)
        return self._all

    def reference_first_alarm(self) -> float | None:
        """The reference (reactive) check's first alarm in the disturbance window so far [s] (None: none
        yet, no reference, or no disturbance)."""
        if self.reference is None or not np.isfinite(self.onset) or self.k < self.twin.window:
            return None
        self._scored()
        r = self._ref[self._ref["t"] <= self.t]
        fa = M.first_alarm(r["t"], r["alarm"], self.onset, self.end)
        return None if np.isnan(fa) else fa

    def _dated(self) -> None:
        """Onset, end and OOD arrival [s] of the scenario's disturbance (NaN: none); for a log, the
        first run of seconds its ``ood`` labels mark."""
        if self.scenario is not None:
            self.onset = self.scenario.onset()
            self.end = self.onset + self.scenario.disturbance.duration
        else:
            t, ood = self.mission["t"].to_numpy(), self.mission["ood"].to_numpy() == 1
            on = np.flatnonzero(ood)
            if len(on):
                off = np.flatnonzero(~ood[on[0]:])
                self.onset = float(t[on[0]])
                last = t[on[0] + off[0] - 1] if len(off) else t[-1]
                self.end = float(last) + 1.0    # as a scenario's onset + duration: the first second after it
            else:
                self.onset = self.end = np.nan
        env = self.envelope
        self.arrival = (arrival_time(self.mission["t"], env.outside(self.mission), self.onset, self.end)
                        if env is not None and np.isfinite(self.onset) else np.nan)

    # ------------------------------------------------------------------ time
    @property
    def n(self) -> int:
        """Samples in the mission (1 s each)."""
        return len(self.mission)

    @property
    def done(self) -> bool:
        return self.k >= self.n

    @property
    def t(self) -> float:
        """Present simulated time [s] (the last revealed sample)."""
        return self.t_at(self.k)

    def t_at(self, k: int) -> float:
        """Simulated time [s] of the instant with ``k`` samples revealed (its last sample)."""
        return float(self.mission["t"].iat[min(max(int(k) - 1, 0), self.n - 1)])

    def advance(self, steps: int) -> int:
        """Reveal up to ``steps`` more samples; returns how many were revealed."""
        k0, self.k = self.k, min(self.k + max(int(steps), 0), self.n)
        return self.k - k0

    def rewind(self, k: int) -> None:
        """Back to ``k`` samples revealed (``k`` <= ``self.k``): the session is as if it had been advanced
        to ``k`` (the page's Pause uses it to stop at the instant on screen, not at a tick still in progress)."""
        self.k = min(max(int(k), 0), self.k)

    def reset(self) -> None:
        self.k, self.acks = 0, []

    def inject(self, disturbance: Disturbance) -> None:
        """The instructor's fault, from the next second on: the mission is simulated again with
        ``disturbance`` starting at t + 1 s (its ``onset`` is replaced) and scored again.  The revealed
        past does not change (the simulation is deterministic up to the onset; it is kept as it was),
        nor do the scores so far (every scorer is causal).  Raises the scenario's error when the
        disturbance no longer fits the mission."""
        if self.scenario is None:
            raise ConfigError("a log cannot be simulated again, so no fault can be injected into it; "
                              "choose a simulated scenario to inject one")
        if np.isfinite(self.onset) and self.onset <= self.t:
            raise ConfigError(f"a disturbance started at t = {self.onset:.0f} s already; reset the run to inject another")
        scenario = replace(self.scenario, disturbance=replace(disturbance, onset=float(self.t) + 1.0))
        new = simulate([scenario]).reset_index(drop=True)
        self.mission = pd.concat([self.mission.iloc[:self.k], new.iloc[self.k:]], ignore_index=True)
        self.mission["disturbance"] = new["disturbance"]
        self.mission.attrs["vessel"] = scenario.vessel
        self.scenario = scenario
        self._dated()
        self._all = self._present = self._ref = None

    def log_card(self):
        """The card of the replayed log's frame (canonical columns and units): the card twin's own, or
        the simulated vessel's (``oddit.cards.builtin_card``); positions as measured where the log has them."""
        from ..cards import builtin_card
        from ..vessels.columns import MEASURED

        card = self.twin.card or builtin_card(self.twin.vessel, self.twin.current)
        cols = {c: c for c in ("mission", *card.columns)}
        cols.update({c: MEASURED[c] for c in card.positions if MEASURED.get(c) in self.mission.columns})
        return replace(card, columns=cols, units={})

    def inject_log_fault(self, kind: str, magnitude: float = 0.0, control: str | None = None, seed: int = 0) -> None:
        """The instructor's fault in a replayed log, from the next second on (``oddit.inject``): what the
        instruments report changes, not the motion (a GNSS fix noisy, jumped or frozen; a control reading
        frozen, biased or drifting).  ``magnitude`` in metres for the GNSS kinds, in the control's
        canonical unit (rad, rpm) for the control kinds.  The revealed past and its scores do not change
        (every scorer is causal); the rows from the onset are labelled ood."""
        from ..inject import inject

        if self.scenario is not None:
            raise ConfigError("a simulated scenario's fault is a disturbance of the simulation: use inject")
        if np.isfinite(self.onset) and self.onset <= self.t:
            raise ConfigError(f"a fault started at t = {self.onset:.0f} s already; reset the run to inject another")
        if self.done:
            raise ConfigError("the log has ended; reset the run to inject a fault")
        t0 = float(self.mission["t"].iat[0])
        out = inject(self.mission, self.log_card(), kind, onset=self.t + 1.0 - t0, magnitude=magnitude,
                     control=control, seed=seed)
        out.attrs["vessel"] = self.vessel
        self.mission, self.labelled, self.injected = out, True, (kind, magnitude, control)
        self._dated()
        self._all = self._present = self._ref = None

    # ------------------------------------------------------------------ what the page shows
    @property
    def scores(self) -> pd.DataFrame:
        """Every scored present so far: t, score, alarm (the decision's logic over the whole run: an
        on-delay looks back, a minimum gap joins an alarm to the last one), ood."""
        if self.k < self.twin.window:                   # the first score is at the end of the first window
            return pd.DataFrame({"t": [], "score": [], "alarm": [], "ood": []})
        s = self._scored()
        return s[s["t"] <= self.t]

    def arrival_so_far(self) -> float | None:
        """When the true state left its normal envelope [s], once the present has reached it."""
        return float(self.arrival) if np.isfinite(self.arrival) and self.arrival <= self.t else None

    @property
    def revealed(self) -> pd.DataFrame:
        """The mission up to the present."""
        return self.mission.iloc[: self.k]

    def _present_frame(self) -> pd.DataFrame | None:
        """The twin's forecast, contributions and step errors at the present, from its window alone
        (None before the window is full or where the present has no score)."""
        if self._present is None or self._present[0] != self.k:
            W, H = self.twin.window, self.twin.horizon
            s, row = self.scores, None
            if self.k >= W and len(s) and s["t"].iat[-1] == self.t:
                chunk = self.mission.iloc[self.k - W: self.k if self.mode == "causal" else min(self.n, self.k + H)]
                plan = self._plan()
                plans = None if plan is None or self.mode != "plan" else [plan]
                f = self.twin.forecasts(chunk.assign(mission=0), self.mode, plans).frame()
                row = f[f["t"] == self.t]
            self._present = (self.k, row if row is not None and len(row) else None)
        return self._present[1]

    def status(self) -> LiveStatus:
        thr = self.threshold
        ood_now = bool(self.k and self.mission["ood"].iat[self.k - 1])
        s = self.scores
        if not len(s) or s["t"].iat[-1] != self.t:
            return LiveStatus(self.t, None, thr, False, None, ood_now)
        row, present = s.iloc[-1], self._present_frame()
        values = None if present is None else self.detector.scorer.step_values(present["step_errors"].iat[0])
        over = np.flatnonzero(np.asarray(values) > thr) if values is not None else np.array([], dtype=int)
        return LiveStatus(self.t, float(row["score"]), thr, bool(row["alarm"]),
                          float(over[0] + 1) if len(over) else None, ood_now)

    def forecast(self) -> pd.DataFrame | None:
        """The forecast made at the present: t+1..t+H [s] and the predicted states (original units)."""
        present = self._present_frame()
        if present is None:
            return None
        fc = np.asarray(present["forecast"].iat[0])
        return pd.DataFrame(fc, columns=list(self.twin.state_features)).assign(
            t=self.t + np.arange(1, self.twin.horizon + 1, dtype=float))

    def contributions(self) -> pd.Series | None:
        """Share of the present reconstruction error per feature (sums to 1)."""
        present = self._present_frame()
        if present is None:
            return None
        return pd.Series(np.asarray(present["contrib"].iat[0]), index=list(self.twin.dtc_features))

    # ------------------------------------------------------------------ alerts
    def acknowledge(self, at: float | None = None) -> None:
        """The operator acknowledges the alarm at the present, or at ``at`` [s] (the instant on screen,
        where the page has drawn ahead of it) (``oddit.app.alerts``)."""
        when = self.t if at is None else min(float(at), self.t)
        if when not in self.acks:
            self.acks.append(when)

    def situations(self) -> list[Situation]:
        """The alarm situations so far, with their acknowledgements and annunciations."""
        s = self.scores
        return situations(s["t"], s["alarm"], self.decision.logic.min_gap, self.acks, self.t) if len(s) else []

    def alert(self) -> AlertState:
        """The bridge alert at the present: none, caution, warning or alarm."""
        st = self.status()
        return alert_state(st.score, st.threshold, st.alarm, st.t, self.situations())

    def debrief(self) -> Debrief:
        """The scorecard of the run so far (``oddit.app.debrief``: each situation counted once)."""
        arrived = self.arrival_so_far()
        return debrief(self.situations(), now=self.t, onset=float(self.onset), end=float(self.end),
                       detect_from=float(self.detect_from), first_alarm=self.first_alarm(), arrival=arrived,
                       labelled=self.labelled, done=self.done, reactive_alarm=self.reference_first_alarm())

    def fault_words(self) -> str:
        """The disturbance of the run as a crew names it (``oddit.app.words``): the scenario's, the
        instructor's fault in a log, or the log's labelled one."""
        if self.scenario is not None:
            d = self.scenario.disturbance
            turning = None
            if d.kind in ("actuator", "rudder-stuck") and np.isfinite(self.onset) and self.onset < self.t:
                m = self.mission
                r = m.loc[(m["t"] >= self.onset) & (m["t"] <= self.t), "r"]
                turning = side(float(r.mean())) if len(r) else None
            return fault_name(d.kind, d.magnitude, getattr(self.scenario, "world", "paper"), self.vessel, turning)
        if self.injected is not None:
            from ..vessels import UNITS

            kind, magnitude, control = self.injected
            return log_fault_name(kind, magnitude, control, UNITS.get(control, ""))
        return "the log's labelled disturbance"

    def fault_active(self) -> bool:
        """A known disturbance is active at the present."""
        return bool(self.labelled and np.isfinite(self.onset) and self.onset <= self.t < self.end)

    def state_normal(self) -> bool | None:
        """The vessel's present state lies inside its normal envelope (None: no envelope)."""
        if self.envelope is None or not self.k:
            return None
        return not bool(self.envelope.outside(self.mission.iloc[[self.k - 1]])[0])

    def banner(self) -> Banner:
        """The twin's message at the present, in a bridge's words: warming up while its window fills; a
        warning, then an alarm (``oddit.app.alerts``), saying whether a disturbance has started (before
        the window opens: a false alarm) and whether the vessel's motion has left its normal envelope
        yet (not yet: the warning is ahead of it); back to normal only once the forecast and the
        present state are both normal, and never while a known fault is still active."""
        st, W, H = self.status(), self.twin.window, self.twin.horizon
        if st.score is None:
            left = max(W - self.k, 0)
            return Banner("warming", f"Twin warming up: its first forecast comes in {left} s (it needs {W} s of "
                                     "the vessel's recent motion)")
        alert = self.alert()
        if st.alarm:
            sit = alert.situation
            since = sit.start if sit is not None else st.t
            ahead = f" (from {st.ood_in:.0f} s ahead)" if st.ood_in is not None else ""
            if alert.level == "alarm":
                text = f"Alarm: the twin expects abnormal motion within the next {H} s{ahead}; warned since t = {since:.0f} s"
            else:
                grow = max(since + WARNING_MIN_S - st.t, 0.0)
                text = (f"Warning: the twin expects abnormal motion within the next {H} s{ahead}; an alarm in "
                        f"{grow:.0f} s if it holds")
            if not self.labelled:
                text += ". The log has no labels, so whether a fault is behind it is not known"
            elif not np.isfinite(self.onset) or st.t < self.detect_from:
                text += (". No fault has started: a false alarm" if self.scenario is not None else
                         ". The log labels no fault before now: a false alarm")
            elif st.t < self.onset:
                text += (f". The recorded controls ahead already show the fault that starts at t = "
                         f"{self.onset:.0f} s: the twin foresees it")
            else:
                arrived, fa = self.arrival_so_far(), self.first_alarm()
                text += (". The vessel's motion is still normal: the warning is ahead of it" if arrived is None else
                         f". The vessel's motion left its normal range at t = {arrived:.0f} s, "
                         + (f"{arrived - fa:.0f} s after the twin warned" if fa is not None and fa <= arrived
                            else "before the twin warned"))
            if alert.needs_ack:
                text += ". Acknowledge the alarm" + (" (sounding again)" if len(sit.annunciations) > 1
                                                     and alert.sounding else "")
            return Banner(alert.level, text)
        if alert.level == "warning":
            return Banner("warning", f"Warning: the twin's forecast is above its threshold; the alarm rises if it "
                                     f"stays there ({self.decision.logic.describe()})")
        spans = self.alarm_episodes()
        fault, normal = self.fault_active(), self.state_normal()
        active = (f"the fault is still active for {self.end - st.t:.0f} s ({self.fault_words()})" if fault else "")
        if spans:                   # after an alarm: back to normal only once nothing says otherwise
            a, b = spans[-1]
            n = len(spans)
            last = (f"the last alarm ran from t = {a:.0f} to {b:.0f} s ({n} alarm episode{'s' if n > 1 else ''} "
                    "so far)" + ("; it was not acknowledged" if alert.needs_ack else ""))
            if fault:
                return Banner("caution", f"The forecast is below the threshold, but {active}: not back to normal; {last}")
            if normal is False:
                return Banner("caution", "The forecast is below the threshold, but the vessel's motion is still "
                                         f"outside its normal range: not back to normal; {last}")
            return Banner("caution" if alert.needs_ack else "ok",
                          f"Back to normal: the forecast and the vessel's motion are normal; {last}")
        if alert.level == "caution":
            return Banner("caution", "Caution: the twin's forecast is approaching its threshold ("
                                     f"{100 * st.score / st.threshold:.0f} % of it)" + (f"; {active}" if fault else ""))
        if normal is False:
            return Banner("caution", "The twin expects normal motion, but the vessel's motion is outside its normal "
                                     "range" + (f"; {active}" if fault else ""))
        return Banner("ok", f"The twin expects normal motion for the next {H} s" + (f"; {active}" if fault else ""))

    def alarm_episodes(self) -> list[tuple[float, float]]:
        """(start, end) [s] of every run of consecutive alarms so far."""
        return M.alarm_spans(self.scores["t"], self.scores["alarm"])

    @property
    def detect_from(self) -> float:
        """The first second an alarm is about the disturbance [s] (NaN: none): its onset, or in
        ``recorded`` mode the onset less the horizon, since the twin then reads the recorded controls
        of the next H seconds and foresees the fault (the onset it predicts)."""
        return self.onset - self.twin.horizon if self.mode == "recorded" else self.onset

    def first_alarm(self) -> float | None:
        """Time [s] of the first alarm in the disturbance window [detect_from, end)."""
        s = self.scores
        if not len(s) or not np.isfinite(self.onset):
            return None
        fa = M.first_alarm(s["t"], s["alarm"], self.detect_from, self.end)
        return None if np.isnan(fa) else fa

    # ------------------------------------------------------------------ after the run
    def result(self, calibration, detectors: tuple[str, ...]) -> list[RunRecord]:
        """Metrics of the run so far for every detector (ODDIT first) under every rule of
        ``calibration`` (``experiments.twin_calibration`` for this twin and mode), as RunRecords.

        Scores the revealed part of the mission (and, for false alarms per hour, the same mission
        without its disturbance) exactly as an experiment would."""
        from ..eval.experiments import score_mission

        if self.scenario is None:
            raise ConfigError("a log's run has no undisturbed counterpart to simulate, so it is not scored as an "
                              "experiment run; its summary is LiveSession.log_summary()")
        upto = self.t
        clean = simulate([replace(self.scenario, disturbance=Disturbance())])
        clean = clean[clean["t"] <= upto].reset_index(drop=True)
        clean.attrs["vessel"] = self.scenario.vessel
        mission = self.revealed.reset_index(drop=True)
        mission.attrs["vessel"] = self.scenario.vessel
        records = score_mission(self.twin, self.scenario, mission, clean, detectors, (self.mode,), calibration,
                                twin_path=self.twin_path)
        for r in records:           # a run saved while paused says how far it went
            r.metrics["run_end_t"] = float(upto)
            r.metrics["partial"] = 0.0 if self.done else 1.0
        return records

    def log_summary(self) -> dict[str, float]:
        """The replayed log so far, the session's detector: alarm seconds and episodes;
        where the log is labelled, the first alarm in its disturbance window, the delay, the false-alarm
        episodes before the onset, the lead before the OOD arrival and this run's AUROC."""
        s = self.scores
        t, a = s["t"].to_numpy(dtype=float), s["alarm"].to_numpy().astype(bool)
        out = {"scored_s": float(len(s)), "alarm_s": float(a.sum()),
               "alarm_episodes": float(M.alarm_episodes(t, a, self.decision.logic.min_gap))}
        if not self.labelled:
            return out
        y = self.mission.set_index("t")["ood"].reindex(t).to_numpy()
        out["auroc"] = M.auroc(y, s["score"].to_numpy(dtype=float))
        ev = M.event_metrics(t, a, self.onset, self.end, join_s=self.decision.logic.min_gap) \
            if np.isfinite(self.onset) else {"delay": np.nan, "false_alarms_before_onset":
                                             M.alarm_episodes(t, a, self.decision.logic.min_gap)}
        out["delay"] = float(ev["delay"])
        out["false_alarms_before_onset"] = float(ev["false_alarms_before_onset"])
        arrived = self.arrival_so_far()
        fa = self.first_alarm()
        out["lead_before_arrival"] = (arrived - fa) if arrived is not None and fa is not None else np.nan
        return out
