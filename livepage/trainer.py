"""The trainer's Live twin view: one presenter screen at 1280x720 (the sidebar collapsed, nothing
under Streamlit's header), bridge language, the brief before the run and the debrief as its own panel."""
from __future__ import annotations

import math

import streamlit as st

from oddit.app.words import fault_name, knots, log_fault_name
from oddit.vessels import UNITS

from .sidebar import Choice
from .widgets import debrief_table

ss = st.session_state
HEADER_PX = 60                      # Streamlit's header, above the page's first line

# presenter type: numbers a class reads at >= 24 px; the first line below the header
CSS = ("<style>.stMainBlockContainer{padding-top:" + str(HEADER_PX + 6) + "px;padding-bottom:0.3rem;font-size:1.2rem}"
       ".stMainBlockContainer h1{font-size:1.4rem;line-height:1.4;padding:0 0 0.25rem 0}"
       "[data-testid='stMetricValue']{font-size:2rem}"
       "[data-testid='stMetricLabel'] p{font-size:1.1rem}"
       "[data-testid='stAlert'] p{font-size:1.5rem;font-weight:600;line-height:1.2}[data-testid='stAlert']>div{padding:0.45rem 0.8rem}"
       ".oddit-big{font-size:1.5rem;font-weight:600;line-height:1.3}"
       ".oddit-debrief{font-size:1.5rem;border:none}.oddit-debrief td{padding:0.15rem 1.2rem 0.15rem 0;border:none}"
       "[data-testid='stVerticalBlock']{gap:0.45rem}"
       # plots stay crisp while the next instant is computed (Streamlit fades what is being redrawn)
       "[data-stale='true']{opacity:1 !important;transition:none !important}</style>")


def style() -> None:
    st.html(CSS)


def title(c: Choice) -> None:
    """One line: the vessel and the manoeuvre, at presenter size (the clock is the status line's)."""
    st.title(f"Live twin · {c.v.title} · {c.maneuver or 'log replay'}")


def _fault(L, c: Choice) -> str:
    """The fault to come, in a crew's words (its side, for a jammed rudder, is known once it happens)."""
    if c.replaying:
        if c.log_fault is None:
            return "the log's own labels" if math.isfinite(L.onset) else "no fault"
        kind, magnitude, control = c.log_fault
        return log_fault_name(kind, magnitude, control, UNITS.get(control, ""))
    magnitude = c.mag.to_si(c.magnitude) if c.mag is not None else 0.0
    return fault_name(c.kind, magnitude, c.world, c.vessel)


def brief(L, c: Choice, waypoints) -> None:
    """The brief before the run: the vessel, its route, the fault to come, what to watch (knots, degrees)."""
    row = L.mission.iloc[0]
    start = (f"heading {math.degrees(float(row['psi'])) % 360:03.0f}°, speed "
             f"{knots(math.hypot(float(row['u']), float(row['v'])))}")
    if c.replaying:
        mission = f"a logged voyage of {L.n / 60:.0f} min"
    else:
        mission = (f"a {len(waypoints)}-waypoint route" if waypoints else
                   f"a {c.zz}° zigzag" if c.zz else f"a {c.maneuver} manoeuvre")
    when = ("the instructor injects it when you choose" if c.instructor else
            f"at t = {L.onset:.0f} s" if math.isfinite(L.onset) else "")
    fault = _fault(L, c)
    st.info(f"**Brief.** The {c.v.title} sails {mission}, starting at {start}. The fault: {fault}"
            + (f", {when}" if when and fault != "no fault" else "") + f". The twin watches the last {L.twin.window} s "
            f"of motion and forecasts the next {L.twin.horizon} s: watch for its warning, and whether it comes before "
            "the vessel's motion leaves its normal range. Press Run.", icon=":material/school:")


def debrief_panel(L) -> None:
    """The debrief, its own panel after the run (or on Pause): one story, in words a class reads."""
    with st.container(border=True, key="debrief"):
        st.markdown("<div class='oddit-big'>Debrief" + ("" if L.done else f" (paused at t = {L.t:.0f} s)") + "</div>",
                    unsafe_allow_html=True)
        debrief_table(L)
        if math.isfinite(L.onset):
            st.markdown(f"The fault: **{L.fault_words()}**, from t = {L.onset:.0f} s to {L.end:.0f} s.")
