"""The Live twin's session: the scenario simulated (or the log read) and the twin loaded once per
choice, kept in ``st.session_state.live`` (an ``oddit.app.live.LiveSession``)."""
from __future__ import annotations

import json
import math
from dataclasses import dataclass

import pandas as pd
import streamlit as st

import appkit
from oddit.detect import registry as R
from oddit.errors import OdditError
from oddit.eval.plots import bridge_figure
from oddit.sim.scenario import KINDS, Disturbance, free_scenario
from oddit.sim.simulate import simulate

from .sidebar import Choice, link_notices

ss = st.session_state


@dataclass
class Run:
    """The session and what the page draws it with."""

    L: object                       # oddit.app.live.LiveSession
    fault: Disturbance | None       # the scenario's disturbance (the instructor's, to inject), None for a log
    waypoints: list | None


def _link_notes() -> None:
    """Once per session: what the link asked for that was replaced, and why."""
    if "link_asked" not in ss:
        return
    if ss.link_asked:
        ss.link_notes = link_notices(ss.link_asked)
        for note in ss.link_notes:
            st.toast(f"Link: {note}", icon=":material/link_off:")
        ss.link_asked = {}
    if ss.get("link_notes"):
        st.caption("From the link: " + "; ".join(ss.link_notes) + " (the sidebar lists what this vessel and "
                   "manoeuvre offer).")


def _detectors(c: Choice, cal, tw):
    """The session's detector and the reactive check beside it, decided for the mode and rule."""
    name = cal.recommended if c.detector == R.RECOMMENDED and cal.recommended else R.ODDIT
    ss.detector_note = None
    if c.replaying and R.needs_plan(name):             # a log has no plan to replay its pilot on
        ss.detector_note = (f"The recommended detector, {name}, replays the vessel's pilot on the mission's "
                            f"plan, which a log does not hold: the paper's {R.ODDIT} alarms instead.")
        name = R.ODDIT
    try:
        reference = cal.detector(R.REACTIVE, tw, c.mode, c.rule)
    except OdditError:                  # a calibration without the reactive check: the debrief says "—"
        reference = None
    return name, reference


def open_session(c: Choice) -> Run:
    """The session for the sidebar's choice: a new one when the choice changed (the run starts again)."""
    _link_notes()
    fault = (Disturbance(c.kind, c.mag.to_si(c.magnitude) if c.mag is not None else 0.0, onset=c.onset,
                         rate_hz=c.rate) if not c.replaying else None)
    scenario = None
    if not c.replaying:
        try:
            scenario = free_scenario(c.vessel, c.maneuver, c.seed, duration=3600.0 if c.maneuver == "waypoint" else 1200.0,
                                     disturbance=Disturbance() if c.instructor else fault, fidelity=c.fidelity,
                                     world=c.world, **({"zigzag_delta": math.radians(c.zz)} if c.zz else {}))
        except OdditError as e:     # e.g. an onset whose window does not fit the time limit (names the valid range)
            st.error(f"This scenario is not possible: {e}")
            st.stop()
    waypoints = scenario.waypoints if scenario is not None else None
    what = (json.dumps(scenario.to_dict(), sort_keys=True) if scenario is not None
            else (c.log_info.name, str(c.log["mission"].iat[0])))
    key = (what, c.twin_path, c.mode, c.rule, c.instructor, c.detector)
    if ss.get("live_key") != key:
        if "live" in ss and ss.live.k > 0:
            st.toast(f"The {'scenario' if not c.replaying else 'log'} changed, so the run starts again at t = 0 (the "
                     f"last one stopped at t = {ss.live.t:.0f} s{'; it was saved' if ss.get('saved') else ', unsaved'})",
                     icon=":material/restart_alt:")
        try:
            _load(c, scenario, waypoints)
        except OdditError as e:
            st.error(str(e))
            st.stop()
        ss.live_key, ss.running, ss.saved, ss.result = key, False, None, None
    return Run(ss.live, fault, waypoints)


def _load(c: Choice, scenario, waypoints) -> None:
    # the planned route at once (it needs no simulation: on a fresh machine the simulator may
    # still be compiling), then the mission and the twin load beneath it
    preview = st.empty()
    mission = None
    if scenario is not None:
        route = bridge_figure(pd.DataFrame(columns=["t", "x", "y", "psi", "ood"]), 0, waypoints)
        preview.plotly_chart(route.update_layout(title="Planned route (the mission is being prepared)"),
                             key="fig_preview")
        with st.spinner("Simulating the mission…"):
            mission = simulate([scenario])
    with st.spinner("Loading the twin…"):
        from oddit.app.live import LiveSession

        tw = appkit.twin(c.twin_path)
        cal = appkit.twin_calibration(c.twin_path, c.mode)     # this mode's decisions, both rules
        name, reference = _detectors(c, cal, tw)
        envelope = cal.envelope(tw)
        args = dict(twin_path=c.twin_path, envelope=envelope, reference=reference)
        if scenario is not None:
            ss.live = LiveSession(scenario, tw, c.mode, mission=mission, detector=cal.detector(name, tw, c.mode, c.rule),
                                  **args)
        else:
            try:
                ss.live = LiveSession.replay(c.log, tw, c.mode, detector=cal.detector(name, tw, c.mode, c.rule), **args)
            except OdditError as e:                  # e.g. a log without the measured positions
                if name == R.ODDIT:
                    raise
                ss.detector_note = (f"The recommended detector, {name}, cannot score this log ({e}): the "
                                    f"paper's {R.ODDIT} alarms instead.")
                name = R.ODDIT
                ss.live = LiveSession.replay(c.log, tw, c.mode, detector=cal.detector(name, tw, c.mode, c.rule), **args)
        ss.live_why = cal.why() if name == cal.recommended else (
            f"the paper's {R.ODDIT}: the autoencoder on the forecast alone; the twin's recommended detector is "
            f"{cal.recommended}" if cal.recommended else f"the paper's {R.ODDIT}")
    preview.empty()


def captions(c: Choice, L) -> None:
    """The tester's one-line summary of what is played (the presenter's screen keeps only what the room needs)."""
    if not c.replaying and L.twin.fidelity != c.fidelity:
        st.warning(f"Twin {c.twin_name} was trained on missions of the {L.twin.fidelity} closed loop; this one runs "
                   f"the {c.fidelity} closed loop, so the twin's alarms were not calibrated for it.", icon=":material/info:")
    if not c.trainer:
        if c.replaying:
            dist = (f"labelled disturbance from t = {L.onset:.0f} s" if math.isfinite(L.onset) else
                    "no labelled disturbance" if L.labelled else "unlabelled")
            st.caption(f"{c.v.title} · log {c.log_info.original} (mission {c.log['mission'].iat[0]}, {L.n} s) · "
                       f"{dist} · twin {c.twin_name} · **{c.mode}** future controls · **{c.rule}** alarm rule · "
                       f"detector **{L.detector.name}**")
        else:
            dist = (KINDS[c.kind].label + (f" · {c.magnitude:g} {c.mag.unit}" if c.mag is not None else "")
                    + (" · injected by the instructor" if c.instructor else ""))
            st.caption(f"{c.v.title} · {c.maneuver} · {dist} · seed {c.seed} · twin {c.twin_name} · **{c.mode}** "
                       f"future controls · **{c.rule}** alarm rule · detector **{L.detector.name}**"
                       + (" · MSS closed loop" if c.fidelity == "mss" else ""))
        st.caption(f"Alarms come from {ss.get('live_why') or L.detector.name}.")
    if ss.get("detector_note"):
        st.info(ss.detector_note, icon=":material/info:")
