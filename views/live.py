"""Live twin: play a scenario and watch the twin forecast, score and warn before the vessel goes OOD.

Every scenario widget is bound to the URL's query parameters, so a link reproduces the scenario
(``livepage.sidebar``).  The view is a fragment that reruns itself every TICK seconds while running
(no loops).  Two views over the same session: the tester's (``livepage.tester``) and the trainer's
presenter screen (``livepage.trainer``); ``livepage.widgets`` holds what they share.
"""
from __future__ import annotations

import streamlit as st

from livepage import tester, trainer, widgets as W
from livepage.session import captions, open_session
from livepage.sidebar import sidebar

ss = st.session_state
if "link_asked" not in ss:          # the link this session was opened with, checked once below
    ss.link_asked = {k: st.query_params.get(k) for k in st.query_params}

top = st.container()                # the main area's first lines (the sidebar's code may write here)
c = sidebar(top)
if c.trainer:
    trainer.style()
else:
    st.title("Live twin")
run = open_session(c)
L = run.L                           # an oddit.app.live.LiveSession
captions(c, L)


@st.fragment(run_every=W.TICK if ss.get("running") else None)
def live_view() -> None:
    """One instant, drawn whole: the buttons, the status, the plots and (paused or finished) the run's
    metrics all come from the session at the same k. A click on a button here reruns only this view
    and preempts a tick in progress; Pause, Acknowledge and Inject say the instant the browser showed
    (``livepage.instant``) and act there."""
    if ss.pop("timer_change", False):
        st.rerun()              # the whole page: starts or stops this view's timer
    running = ss.get("running", False)
    if running:
        W.play_tick(L, c.speed)
        if L.done:
            ss.running = False
            st.rerun()          # the whole page: stops the timer and shows the run's metrics
    if c.trainer:
        trainer.title(c)
    save_clicked = W.controls(L, c, run.fault)
    W.status_line(L, c)
    # what is there only at times sits in a slot drawn every time: the elements below keep their places
    # (one moved up or down is a new element to the browser, and every chart after it is drawn again)
    speed_note, brief = st.empty(), st.empty()
    if running and c.speed != "max":
        got, asked = W.achieved_speed(L), float(c.speed.rstrip("x"))
        if got is not None and abs(got / asked - 1.0) > 0.1:
            speed_note.caption(f"Playing at {got:.0f}x (asked {c.speed}): this machine draws the page more slowly than "
                               "that, so the playback slows rather than skips")
    if c.trainer and L.k == 0:
        with brief:
            trainer.brief(L, c, run.waypoints)
    W.banner(L)
    W.plots(L, c, run.waypoints)
    if not c.trainer:
        W.alert_timeline(L)
    if not running and len(L.scores) and L.k > 0:
        if c.trainer:
            trainer.debrief_panel(L)
        else:
            tester.run_metrics(L, c, save_clicked)


live_view()
tester.how_to_read(L, c)
if not c.trainer:
    st.multiselect("States to plot", list(L.twin.state_features),
                   default=[f for f in c.v.plot_states if f in L.twin.state_features],
                   format_func=lambda f: W.shown_name(c.v, f), key="states")
