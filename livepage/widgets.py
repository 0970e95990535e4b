"""What both Live twin views share: playback, the buttons, the status line, the banner, the bridge
chart and instruments, the timeline and the alert list.  Every function takes the session ``L``
(``oddit.app.live.LiveSession``) and the sidebar's ``Choice`` ``c``; the decisions (alert level,
banner words, debrief verdicts) are ``oddit.app``'s."""
from __future__ import annotations

import math
import time

import pandas as pd
import streamlit as st

from oddit.app.alerts import WARNING_MIN_S
from oddit.errors import OdditError
from oddit.eval.plots import (BRIDGE_MARGIN, KNOTS_PER_MS, bridge_figure, bridge_instruments, compass_figure,
                              contribution_figure, display_values, timeline_figure)
from oddit.inject import KINDS as INJECT_KINDS
from oddit.sim.scenario import KINDS

from .instant import InstantButtons, clock
from .sidebar import FOLLOW_S, Choice

TICK = 0.5                      # wall seconds between updates while running
MAX_STEPS = 600                 # samples per tick at the fastest playback
STEP = 10                       # samples per press of Step
WARNING_TICK_S = int(WARNING_MIN_S // 5)   # simulated seconds per tick while a warning stands
ss = st.session_state


def shown_name(v, column: str) -> str:
    """A state's name with the unit it is plotted in (angles in degrees)."""
    unit = display_values(column, [0.0])[1]
    name = v.describe(column).rsplit(" [", 1)[0]
    return f"{name} [{unit}]" if unit else name


# ---------------------------------------------------------------- what the buttons do (callbacks run first)
def run(L) -> None:
    if L.done:
        L.reset()
    ss.running, ss.last_tick, ss.carry, ss.saved, ss.timer_change = True, time.perf_counter(), 0.0, None, True
    ss.played = []


def pause(k: int, L) -> None:
    """Stops at the instant on screen (``k`` samples revealed, ``livepage.instant``): the ticks the server
    drew after it are taken back, and the next run of the view sees running = False before it could advance."""
    L.rewind(k)
    ss.running, ss.score_now, ss.timer_change = False, True, True


def step(L) -> None:
    """Step moves on without scoring every detector (seconds of work per press): only the twin's own
    scores, which the plots show; the run's metrics come on Pause, at the end, or on request."""
    L.advance(STEP)
    ss.result, ss.score_now = None, False


def reset(L) -> None:
    L.reset()
    ss.running, ss.saved, ss.result, ss.timer_change, ss.inject_error = False, None, None, True, None


def inject(k: int, L, c: Choice, fault) -> None:
    """The instructor's fault, from the instant on screen (not from a tick drawn after it)."""
    L.rewind(k)
    try:
        if c.replaying:
            L.inject_log_fault(*c.log_fault)
        else:
            L.inject(fault)
        ss.inject_error = None
    except OdditError as e:
        ss.inject_error = str(e)


def acknowledge(k: int, L) -> None:
    """Acknowledged at the instant on screen (playback goes on)."""
    L.acknowledge(at=L.t_at(k))


def _steps_this_tick(speed: str) -> int:
    if speed == "max":
        return MAX_STEPS
    # at most one tick's worth per update: on a loaded machine playback slows down rather than jumps
    # (a jump of minutes would skip what the trainees should see, an alarm among them); the page
    # says the speed it achieves
    rate = float(speed.rstrip("x"))
    now = time.perf_counter()
    ss.carry = min(ss.get("carry", 0.0) + rate * (now - ss.get("last_tick", now)), rate * TICK)
    ss.last_tick = now
    n = int(ss.carry)
    ss.carry -= n
    return n


def play_tick(L, speed: str) -> None:
    """One tick of playback.  It never jumps over a warning: a tick that would run past the start of a
    new alarm situation stops at its first second, and a warning plays at most WARNING_TICK_S per
    tick (its 10 s then last at least 5 ticks, 2.5 wall seconds), so the class sees the warning before
    the alarm at any speed."""
    n = _steps_this_tick(speed)
    before = len(L.situations())
    if L.alert().level == "warning":
        n = min(n, WARNING_TICK_S)
    L.advance(n)
    sits = L.situations()
    if len(sits) > before:
        start = sits[before].start
        k = int((L.mission["t"] <= start).sum())           # samples revealed up to its first second
        if k < L.k:
            L.rewind(k)
            ss.carry = 0.0
    ss.result = None


def achieved_speed(L) -> float | None:
    """Simulated seconds per wall second over the last 10 wall seconds of play (None: too early)."""
    played = ss.get("played") or []
    played.append((time.perf_counter(), L.t))
    while len(played) > 2 and played[-1][0] - played[0][0] > 10.0:
        played.pop(0)
    ss.played = played
    (w0, t0), (w1, t1) = played[0], played[-1]
    return (t1 - t0) / (w1 - w0) if w1 - w0 >= 3.0 else None


# ---------------------------------------------------------------- drawing one instant
def controls(L, c: Choice, fault) -> bool:
    """The buttons; returns whether Save run was pressed."""
    running = ss.get("running", False)
    alert = L.alert()
    b = st.columns([1, 1, 1, 1, 1.2, 1.4] + ([1.8] if c.instructor else []))
    at_shown = InstantButtons()             # Pause, Acknowledge and Inject act at the clock on screen
    b[0].button("Run", on_click=run, args=(L,), type="primary", disabled=running, width="stretch")
    at_shown.button(b[1], "Pause", key="pause_button", k=L.k, on_click=pause, args=(L,), disabled=not running,
                    width="stretch")
    b[2].button("Step", on_click=step, args=(L,), disabled=running or L.done,
                help=f"advance {STEP} s (the run's metrics: press Score the run so far, or Pause)", width="stretch")
    b[3].button("Reset", on_click=reset, args=(L,), width="stretch")
    saved_here = bool(ss.get("saved")) and ss.get("saved_at") == L.k          # this instant is stored already
    save = b[4].button("Save run", disabled=running or c.replaying or not len(L.scores) or saved_here, width="stretch",
                       help="store this run (the paper's four detectors and the recommended one, both rules) in the "
                            "results database; once per instant (a paused run is stored with its end time). A "
                            "replayed log is not stored: download its scores below")
    at_shown.button(b[5], "Acknowledge", key="acknowledge_button", k=L.k, on_click=acknowledge, args=(L,),
                    disabled=not alert.needs_ack, width="stretch", type="primary" if alert.needs_ack else "secondary",
                    help="acknowledge the alarm: it stops sounding again every 30 s (bridge alert management)")
    if c.instructor:
        done = math.isfinite(L.onset) and (not c.replaying or L.injected is not None or L.onset <= L.t)
        label = ("Inject the fault now" if not done else
                 f"Fault {'injected' if not c.replaying or L.injected else 'labelled'} at {L.onset:.0f} s")
        at_shown.button(b[6], label, key="inject_button", k=L.k, on_click=inject, args=(L, c, fault),
                        disabled=done or L.done, type="primary", width="stretch",
                        help=f"{INJECT_KINDS[c.log_fault[0]] if c.replaying else KINDS[c.kind].label}, from the instant "
                             "on screen")
    at_shown.listen()
    note = st.empty()           # always drawn: the elements below keep their places (a shift redraws every chart)
    if ss.get("inject_error"):
        note.error(f"The fault cannot be injected now: {ss.inject_error}")
    return save


BANNER = {"alarm": lambda m: st.error(m, icon=":material/crisis_alert:"),
          "warning": lambda m: st.warning(m, icon=":material/warning:"),
          "caution": lambda m: st.warning(m, icon=":material/history:"),
          "warming": lambda m: st.info(m, icon=":material/hourglass_top:"),
          "ok": lambda m: st.success(m, icon=":material/check_circle:")}


def banner(L) -> None:
    say = L.banner()
    with st.container(key="banner"):
        BANNER[say.level](say.text)


def _fault_status(L, c: Choice, t: float) -> str | None:
    """Where the fault stands at ``t`` [s], in words (None: nothing to say)."""
    if math.isfinite(L.onset):
        if t < L.onset:
            return f"Fault scheduled in {L.onset - t:.0f} s"
        if t < L.end:
            return f"Fault active for {L.end - t:.0f} s more: {L.fault_words()}"
        return "fault over"
    return "Calm so far: the instructor injects the fault" if c.instructor else None


def status_line(L, c: Choice) -> None:
    s, fa = L.status(), L.first_alarm()
    if c.trainer:                   # one line at presenter size (24 px): the clock, the score, the fault
        parts = [clock(L.k, f"t = {s.t:.0f} s of {L.n - 1} s"),
                 f"score {s.score:.2f} / threshold {s.threshold:.2f}" if s.score is not None
                 else f"filling the twin's {L.twin.window} s window…", _fault_status(L, c, s.t)]
        st.markdown("<div class='oddit-big'>" + " · ".join(p for p in parts if p) + "</div>", unsafe_allow_html=True)
        return
    col = st.columns([2, 2, 2, 3])
    col[0].markdown(clock(L.k, f"t = {s.t:.0f} s", "strong") + f" of {L.n - 1} s", unsafe_allow_html=True)
    col[1].markdown(f"score **{s.score:.3f}** / threshold {s.threshold:.3f}" if s.score is not None
                    else f"filling the twin's {L.twin.window} s window…")
    said = _fault_status(L, c, s.t)
    if L.fault_active():
        col[2].warning(said)
    elif said == "fault over":
        col[2].markdown(said)
    elif said is not None:                  # scheduled, or the instructor's still to come
        col[2].info(said)
    notes = []
    if fa is not None:
        notes.append(f"first alarm in the window at t = {fa:.0f} s ({fa - L.onset:+.0f} s after the onset)")
    arrival = L.arrival_so_far()
    if arrival is not None:
        lead = "" if fa is None else (f", {arrival - fa:.0f} s after the twin's alarm" if fa <= arrival
                                      else f", {fa - arrival:.0f} s before the twin's alarm")
        notes.append(f"the vessel's state left its normal envelope at t = {arrival:.0f} s{lead}")
    if notes:
        col[3].markdown("; ".join(notes))


def instruments(L, c: Choice, now) -> None:
    """Heading in degrees, speed in knots beside m/s, rudder and propellers, as a bridge shows them."""
    v = c.v
    U = math.hypot(float(now["u"]), float(now["v"]))
    props = [p for p in ("n", "n_left", "n_right") if p in now]
    if c.trainer:                   # the room sees dials: compass, rudder, propellers
        gauges = []
        if "delta_r" in now:
            lim = math.degrees(v.limits.get("delta_r", math.radians(35.0)))
            gauges.append(("Rudder [°]", math.degrees(float(now["delta_r"])), -lim, lim))
        for p in props:
            top = float(v.limits.get(p) or max(float(L.mission[p].abs().max()), 1.0))
            low = -top if p in ("n_left", "n_right") else 0.0       # the Otter's propellers reverse
            gauges.append(({"n": "Propeller", "n_left": "Port prop.", "n_right": "Stbd prop."}[p] + " [rpm]",
                           float(now[p]), low, top))
        st.plotly_chart(bridge_instruments(float(now["psi"]), U, gauges, 200, large=True), key="fig_instruments")
        if v.underwater and "z" in now:
            st.markdown(f"<div class='oddit-big'>Depth {float(now['z']):.1f} m</div>", unsafe_allow_html=True)
        return
    hdg = math.degrees(float(now["psi"])) % 360.0
    parts = [f"Heading **{hdg:03.0f}°**", f"Speed **{U * KNOTS_PER_MS:.1f} kn** ({U:.2f} m/s)"]
    if v.underwater and "z" in now:
        parts.append(f"Depth **{float(now['z']):.1f} m**")
    if "delta_r" in now:
        parts.append(f"Rudder **{math.degrees(float(now['delta_r'])):+.1f}°**")
    parts += [f"{v.describe(p).split(f' {p}')[0].capitalize()} **{float(now[p]):.0f} rpm**" for p in props]
    st.caption(" · ".join(parts))


def alert_timeline(L) -> None:
    """Every alarm situation so far, with what it was (``Debrief.episodes``): stays listed after it ended."""
    d = L.debrief()
    sits = L.situations()
    if not sits:
        return
    if ss.get("running"):               # a grid is heavy to redraw every tick: one line while playing
        last = sits[-1]
        st.caption(f"Alarm situations so far: {len(sits)}; the last from t = {last.start:.0f} s"
                   + (" (on)" if last.active else f" to {last.end:.0f} s") + ". The full list shows on Pause.")
        return
    rows = [{"from t [s]": x.start, "to t [s]": x.end, "now": "on" if x.active else "ended",
             "became an alarm": "no (a warning)" if x.alarm_at is None else f"at {x.alarm_at:.0f} s",
             "sounded": len(x.annunciations),
             "acknowledged": "no" if x.acknowledged is None else f"after {x.acknowledged - x.start:.0f} s",
             "what it was": e.verdict}
            for x, e in zip(sits, d.episodes)]
    st.dataframe(pd.DataFrame(rows), hide_index=True, width="stretch", key="tbl_alerts")


def debrief_table(L) -> None:
    """The debrief (``oddit.app.debrief``) as question and answer rows: one story, each alarm situation
    counted once (the trainer's type makes it large)."""
    rows = "".join(f"<tr><td>{q}</td><td><b>{a}</b></td></tr>" for q, a in L.debrief().lines())
    st.markdown(f"<table class='oddit-debrief'>{rows}</table>", unsafe_allow_html=True)


def plots(L, c: Choice, waypoints) -> None:
    v = c.v
    fa = L.first_alarm()
    s = L.status()
    three_d = v.underwater and "z" in L.mission.columns
    feats = [f for f in ss.get("states") or v.plot_states if f in L.mission]
    if c.trainer:
        feats = feats[:1]
    spread = L.twin.metrics_.get("forecast_rmse") if hasattr(L.twin, "metrics_") else None
    window = (L.onset, L.end) if math.isfinite(L.onset) and L.onset <= s.t else None
    timeline = timeline_figure(L.scores, L.revealed, L.forecast(), feats, s.threshold, window, L.alarm_episodes(),
                               L.twin.horizon, FOLLOW_S if c.follow else None, spread, v.describe)
    if c.trainer:
        timeline.update_layout(height=235, title=None, showlegend=False, margin=dict(l=10, r=10, t=10, b=10),
                               font=dict(size=16))
        timeline.update_xaxes(tickfont_size=16).update_yaxes(tickfont_size=16)
    left, right = st.columns([1, 1] if not c.trainer else [0.9, 1.1])
    chart = bridge_figure(L.mission, L.k, waypoints, fa, 420, glyph=44 if c.trainer else None)   # plan view, north up
    if c.trainer:
        chart.update_layout(showlegend=False, title=None, margin={**BRIDGE_MARGIN, "t": 10}, height=440,
                            font=dict(size=16))
        chart.update_xaxes(tickfont_size=16).update_yaxes(tickfont_size=16)
    left.plotly_chart(chart, key="fig_track")
    now = L.mission.iloc[max(L.k - 1, 0)]               # before the start: the initial state
    if c.trainer:
        with right:
            instruments(L, c, now)
            st.plotly_chart(timeline, key="fig_timeline")
        return
    with right:
        instruments(L, c, now)
        contrib = L.contributions()
        if contrib is not None:
            st.plotly_chart(contribution_figure(contrib.rename(index=lambda f: v.describe(f).split(" [")[0])),
                            key="fig_contrib")
        elif L.k:
            st.plotly_chart(compass_figure(float(L.mission["psi"].iat[L.k - 1])), key="fig_compass")
    st.plotly_chart(timeline, key="fig_timeline")
    if three_d and not ss.get("running"):     # WebGL in 3-D is too heavy to redraw every tick: shown while paused
        from oddit.eval.plots import trajectory_figure

        st.plotly_chart(trajectory_figure(L.mission, L.k, waypoints, True, fa), key="fig_track3d")
