"""Live twin: play a scenario and watch the twin forecast, score and warn before the vessel goes OOD.

Every scenario widget is bound to the URL's query parameters, so a link reproduces the scenario.
The view is a fragment that reruns itself every TICK seconds while running (no loops).
"""
from __future__ import annotations

import json
import math
import time

import pandas as pd
import streamlit as st

import appkit
from oddit.twin.detectors import DETECTORS
from oddit.errors import OdditError
from oddit.eval.plots import contribution_figure, score_figure, states_figure, trajectory_figure
from oddit.sim.scenario import FIDELITIES, KINDS, ZIGZAG_ANGLES, Disturbance, Scenario, valid_disturbances
from oddit.sim.simulate import simulate
from oddit.twin.thresholds import RULES
from oddit.vessels import VESSEL_NAMES, get_vessel

TICK = 0.5                      # wall seconds between updates while running
MAX_STEPS = 600                 # samples per tick at the fastest playback
STEP = 10                       # samples per press of Step
SPEEDS = ["1x", "5x", "10x", "30x", "60x", "120x", "max"]
DEFAULT_VESSEL = "remus100"                                                  # what a fresh page shows
MAGNITUDE_KEY = {"sensor": "sigma", "actuator": "angle", "current": "vc"}    # URL parameter of each magnitude
ss = st.session_state


def _keep_valid(key: str, options: list, default=None) -> None:
    """A value from an old link or another vessel that is no longer offered falls back to the default."""
    if key in ss and ss[key] not in options:
        st.toast(f"{key} {ss[key]!r} is not available here; using {default if default is not None else options[0]!r}")
        ss[key] = default if default is not None else options[0]


def _link_notices(asked: dict[str, str]) -> list[str]:
    """What a shared link asked for that the page could not show (an option this vessel lacks, a number
    out of range), compared with what the widgets hold now: one line per replaced value."""
    out = []
    for key, want in asked.items():
        if key not in ss:
            continue
        have = ss[key]
        try:
            same = (float(want) == float(have)) if isinstance(have, (int, float)) and not isinstance(have, bool) \
                else (str(want).lower() == str(have).lower())
        except ValueError:
            same = False
        if not same:
            shown = int(have) if isinstance(have, float) and have.is_integer() else have
            out.append(f"{key}={want} is not possible here; showing {key}={shown}")
    return out


# ---------------------------------------------------------------- scenario (sidebar, bound to the URL)
if "link_asked" not in ss:          # the link this session was opened with, checked once below
    ss.link_asked = {k: st.query_params.get(k) for k in st.query_params}
# seed and onset are whole numbers held by float widgets: Streamlit's int widgets raise on a link with
# seed=1e400 (OverflowError in its URL binding); a float widget clamps such a value into its range
SEED_MAX, ONSET_RANGE = 1_000_000.0, (120.0, 3000.0)
with st.sidebar:
    st.subheader("Scenario")
    vessels = sorted(VESSEL_NAMES)          # only the chosen vessel's module is loaded
    _keep_valid("vessel", vessels, DEFAULT_VESSEL)
    # bound selectboxes show their raw values: the URL carries exactly what the widget shows
    vessel = st.selectbox("Vessel", vessels, index=vessels.index(DEFAULT_VESSEL), key="vessel", bind="query-params")
    v = get_vessel(vessel)
    st.caption(v.title)
    maneuvers = list(v.maneuvers)
    _keep_valid("maneuver", maneuvers)
    maneuver = st.selectbox("Manoeuvre", maneuvers, key="maneuver", bind="query-params")
    kinds = list(valid_disturbances(vessel, maneuver))
    _keep_valid("disturbance", kinds, kinds[1] if len(kinds) > 1 else kinds[0])
    kind = st.selectbox("Disturbance", kinds, index=1 if len(kinds) > 1 else 0, key="disturbance",
                        bind="query-params", help="; ".join(f"{k}: {KINDS[k].label}" for k in kinds))
    st.caption(KINDS[kind].label)
    magnitude, mag = 0.0, KINDS[kind].magnitude
    if mag is not None:
        magnitude = st.number_input(f"{mag.label} [{mag.unit}]", mag.lo, mag.hi, mag.default, mag.step,
                                    key=MAGNITUDE_KEY[kind], bind="query-params")
    rate = None
    if kind == "sensor":
        held = st.toggle("GNSS-like fixes at 1 Hz", value=False, key="fixes_1hz", bind="query-params",
                         help="off (the paper's): a fresh noise sample at every 0.05 s step; on: one fix per "
                              "second, held in between (moves the vessel more, easier to detect)")
        rate = 1.0 if held else None
    random_onset = st.toggle("Random onset (from the seed)", value=True, key="random_onset", bind="query-params",
                             disabled=kind == "none")
    onset = None
    if not random_onset and kind != "none":
        onset = float(round(st.number_input("Onset [s]", *ONSET_RANGE, 600.0, 10.0, format="%.0f", key="onset",
                                            bind="query-params")))
    zz = None
    if maneuver == "zigzag":
        zz = st.select_slider("Zigzag rudder angle [deg]", [round(math.degrees(a)) for a in ZIGZAG_ANGLES], 20,
                              key="zigzag", bind="query-params")
    seed = int(round(st.number_input("Seed", 0.0, SEED_MAX, 0.0, 1.0, format="%.0f", key="seed", bind="query-params")))
    fidelity = st.radio("Closed loop", list(FIDELITIES), key="fidelity", bind="query-params", horizontal=True,
                        help="robust (ours, the default): heading anti-windup, 10 m switching radius for the AUVs, "
                             "propellers at speed from the start. mss: every closed-loop choice as the MSS SIM "
                             "scripts (vertical current 0.1 m/s for the AUVs); see docs/simulator.md")
    st.subheader("Twin")
    mode = st.radio("Future controls", ["causal", "recorded"], key="mode", bind="query-params", horizontal=True,
                    help="causal: the twin holds the last control over the horizon (deployable). "
                         "recorded: it reads the logged next controls (the paper's set-up; sees the future).")
    twins = appkit.twins_for(vessel, maneuver)
    if not twins:
        st.error(f"No twin is installed for {v.title} ({maneuver}). Train one on the Twins page "
                 "or run `make twins`.")
        st.stop()
    names = [p.rstrip("/").split("/")[-1] for _, p in twins]
    _keep_valid("twin", names)
    twin_name = st.selectbox("Twin", names, key="twin", bind="query-params")
    twin_path = dict(zip(names, (p for _, p in twins)))[twin_name]
    st.caption(dict(zip(names, (lab for lab, _ in twins)))[twin_name])
    rule = st.radio("Alarm rule", list(RULES), key="rule", bind="query-params", horizontal=True,
                    help="calibrated: threshold and alarm logic fitted on validation missions for at most 1 false "
                         "alarm per hour. paper: mean + 3 std of the training errors, every exceedance an alarm "
                         "(the paper's rule; far more false alarms). The run's table shows both.")
    speed = st.select_slider("Playback speed", SPEEDS, "60x", key="speed", bind="query-params",
                             help="simulated seconds per wall second; max = as fast as this machine goes")

# ---------------------------------------------------------------- the session
st.title("Live twin")
if ss.link_asked:                   # once per session: what the link asked for that was replaced, and why
    ss.link_notes = _link_notices(ss.link_asked)
    for note in ss.link_notes:
        st.toast(f"Link: {note}", icon=":material/link_off:")
    ss.link_asked = {}
if ss.get("link_notes"):
    st.caption("From the link: " + "; ".join(ss.link_notes) + " (the sidebar lists what this vessel and "
               "manoeuvre offer).")
st.caption(f"{v.title} · {maneuver} · {KINDS[kind].label}"
           + (f" · {magnitude:g} {mag.unit}" if mag is not None else "")
           + f" · seed {seed} · twin {twin_name} · **{mode}** future controls · **{rule}** alarm rule"
           + (" · MSS closed loop" if fidelity == "mss" else ""))
mag_si = mag.to_si(magnitude) if mag is not None else 0.0
try:
    scenario = Scenario(vessel, maneuver, seed=seed, duration=3600.0 if maneuver == "waypoint" else 1200.0,
                        disturbance=Disturbance(kind, mag_si, onset=onset, rate_hz=rate), fidelity=fidelity,
                        **({"zigzag_delta": math.radians(zz)} if zz else {}))
except OdditError as e:         # e.g. an onset whose window does not fit the time limit (names the valid range)
    st.error(f"This scenario is not possible: {e}")
    st.stop()

key = (json.dumps(scenario.to_dict(), sort_keys=True), twin_path, mode, rule)
if ss.get("live_key") != key:
    if "live" in ss and ss.live.k > 0:
        st.toast(f"The scenario changed, so the run starts again at t = 0 (the last one stopped at t = "
                 f"{ss.live.t:.0f} s{'; it was saved' if ss.get('saved') else ', unsaved'})", icon=":material/restart_alt:")
    try:
        with st.spinner("Simulating the mission…"):
            mission = simulate([scenario])
        preview = st.empty()      # the track at once; the twin (its weights) loads meanwhile
        preview.plotly_chart(trajectory_figure(mission, 0, scenario.waypoints, v.underwater and "z" in mission),
                             key="fig_preview")
        with st.spinner("Loading the twin…"):
            from oddit.app.live import LiveSession

            tw = appkit.twin(twin_path)
            cal = appkit.twin_calibration(twin_path, mode)     # this mode's decisions, both rules
            ss.live = LiveSession(scenario, tw, mode, twin_path=twin_path, mission=mission,
                                  decision=cal.decisions[(rule, "oddit", mode)], envelope=cal.envelope(vessel))
        preview.empty()
    except OdditError as e:
        st.error(str(e))
        st.stop()
    ss.live_key, ss.running, ss.saved, ss.result = key, False, None, None
L = ss.live                     # an oddit.app.live.LiveSession
if L.twin.fidelity != fidelity:
    st.warning(f"Twin {twin_name} was trained on missions of the {L.twin.fidelity} closed loop; this one runs the "
               f"{fidelity} closed loop, so the twin's alarms were not calibrated for it.", icon=":material/info:")


def advance(steps: int) -> None:
    """Move the session on by ``steps`` samples (the page's step function; tests call it directly)."""
    L.advance(steps)
    ss.result = None


def run():
    if L.done:
        L.reset()
    ss.running, ss.last_tick, ss.carry, ss.saved = True, time.perf_counter(), 0.0, None


def pause():
    ss.running, ss.score_now = False, True      # paused on purpose: the run so far is scored


def step():
    """Step moves on without scoring every detector (seconds of work per press): only the twin's own
    scores, which the plots show; the run's metrics come on Pause, at the end, or on request."""
    advance(STEP)
    ss.score_now = False


def reset():
    L.reset()
    ss.running, ss.saved, ss.result = False, None, None


b = st.columns([1, 1, 1, 1, 1, 3])
b[0].button("Run", on_click=run, type="primary", disabled=ss.get("running", False), width="stretch")
b[1].button("Pause", on_click=pause, disabled=not ss.get("running", False), width="stretch")
b[2].button("Step", on_click=step, disabled=ss.get("running", False) or L.done,
            help=f"advance {STEP} s (the run's metrics: press Score the run so far, or Pause)", width="stretch")
b[3].button("Reset", on_click=reset, width="stretch")
saved_here = bool(ss.get("saved")) and ss.get("saved_at") == L.k          # this instant is stored already
save_clicked = b[4].button("Save run", disabled=ss.get("running", False) or not len(L.scores) or saved_here,
                           width="stretch", help="store this run (all four detectors) in the results database; "
                                                 "once per instant (a paused run is stored with its end time)")


def _steps_this_tick() -> int:
    if speed == "max":
        return MAX_STEPS
    # at most two ticks' worth per update: on a loaded machine playback slows down rather than jumps
    # (a jump of minutes would skip what the trainees should see, an alarm among them)
    rate = float(speed.rstrip("x"))
    now = time.perf_counter()
    ss.carry = min(ss.get("carry", 0.0) + rate * (now - ss.get("last_tick", now)), 2 * rate * TICK)
    ss.last_tick = now
    n = int(ss.carry)
    ss.carry -= n
    return n


def draw() -> None:
    s = L.status()
    fa = L.first_alarm()
    c = st.columns([2, 2, 2, 3])
    c[0].markdown(f"**t = {s.t:.0f} s** of {L.n - 1} s")
    c[1].markdown(f"score **{s.score:.3f}** / threshold {s.threshold:.3f}" if s.score is not None
                  else f"filling the twin's {L.twin.window} s window…")
    if math.isfinite(L.onset):
        if s.t < L.onset:
            c[2].info(f"Disturbance scheduled in {L.onset - s.t:.0f} s", icon=":material/timer:")
        elif s.t <= L.end:
            c[2].warning(f"Disturbance active for {L.end - s.t:.0f} s more", icon=":material/warning:")
        else:
            c[2].markdown("disturbance over")
    notes = []
    if fa is not None:
        notes.append(f"first alarm in the window at t = {fa:.0f} s ({fa - L.onset:+.0f} s after the onset)")
    arrival = L.arrival_so_far()
    if arrival is not None:
        lead = "" if fa is None else (f", {arrival - fa:.0f} s after the twin's alarm" if fa <= arrival
                                      else f", {fa - arrival:.0f} s before the twin's alarm")
        notes.append(f"the vessel's state left its normal envelope at t = {arrival:.0f} s{lead}")
    if notes:
        c[3].markdown("; ".join(notes))
    say = L.banner()
    {"alarm": lambda m: st.error(m, icon=":material/crisis_alert:"),
     "caution": lambda m: st.warning(m, icon=":material/history:"),
     "warming": lambda m: st.info(m, icon=":material/hourglass_top:"),
     "ok": lambda m: st.success(m, icon=":material/check_circle:")}[say.level](say.text)
    left, right = st.columns([1, 1])
    three_d = v.underwater and "z" in L.mission.columns
    left.plotly_chart(trajectory_figure(L.mission, L.k, scenario.waypoints, three_d, fa), key="fig_track")
    window = (L.onset, L.end) if math.isfinite(L.onset) and L.onset <= s.t else None
    right.plotly_chart(score_figure(L.scores, s.threshold, window, L.alarm_episodes()), key="fig_score")
    cols = st.columns([3, 1])
    feats = [f for f in ss.get("states") or v.plot_states if f in L.mission]
    cols[0].plotly_chart(states_figure(L.revealed, L.forecast(), feats), key="fig_states")
    contrib = L.contributions()
    if contrib is not None:
        cols[1].plotly_chart(contribution_figure(contrib), key="fig_contrib")


@st.fragment(run_every=TICK if ss.get("running") else None)
def live_view() -> None:
    if ss.get("running"):
        advance(_steps_this_tick())
        if L.done:
            ss.running = False
            st.rerun()          # the whole page: stops the timer and shows the run's metrics
    draw()


live_view()
st.multiselect("States to plot", list(L.twin.state_features),
               default=[f for f in v.plot_states if f in L.twin.state_features],
               format_func=v.describe, key="states")

# ---------------------------------------------------------------- after a run: metrics and saving
if not ss.get("running") and len(L.scores) and L.k > 0:
    st.subheader("This run" + (" (finished)" if L.done else f" so far (paused at t = {L.t:.0f} s)"))
    if ss.get("result") is None and not (L.done or ss.get("score_now") or save_clicked):
        if st.button("Score the run so far", help="every detector under both rules, as an experiment would "
                                                  "(a few seconds)"):
            ss.score_now = True
            st.rerun()
        st.stop()
    if ss.get("result") is None:
        with st.spinner("Scoring the run with every detector…"):
            try:
                ss.result = L.result(appkit.twin_calibration(twin_path, mode), DETECTORS)
            except OdditError as e:     # e.g. paused before the residual detectors have a full horizon
                st.info(f"The run so far cannot be scored yet: {e}.")
                st.stop()
    recs = ss.result
    every = pd.DataFrame([{"detector": r.detector, "rule": r.rule, **r.metrics} for r in recs])
    table = every[every["rule"] == rule].set_index("detector")
    m = table.loc["oddit"]
    k = st.columns(6)
    k[0].metric("Detection delay", "missed" if pd.isna(m.get("delay")) else f"{m['delay']:.0f} s",
                help="first alarm at or after the onset minus the onset")
    k[1].metric("Lead over the reactive detector", "n/a" if pd.isna(m.get("lead", float("nan")))
                else f"{m['lead']:+.0f} s", help="positive = the twin warned earlier")
    k[2].metric("False alarms / h", f"{m['false_alarms_per_hour']:.1f}",
                help="alarm episodes per hour on the same mission without its disturbance")
    k[3].metric("False alarms before onset", f"{m['false_alarms_before_onset']:.0f}")
    left = m.get("left_envelope", 0.0) == 1.0
    k[4].metric("Lead before OOD arrival", "no arrival" if not left else "missed" if pd.isna(m["lead_before_arrival"])
                else f"{m['lead_before_arrival']:+.0f} s",
                help="when the vessel's true state left its normal envelope minus the first alarm "
                     "(positive = warned before the vessel got there; 'no arrival': the state never left it)")
    k[5].metric("AUROC of this run", "n/a" if pd.isna(m["auroc"]) else f"{100 * m['auroc']:.1f} %")
    cols = [c for c in ("rule", "auroc", "tnr_at_tpr95", "detected", "delay", "lead", "lead_before_arrival",
                        "false_alarms_per_hour", "false_alarms_before_onset", "threshold") if c in every]
    chosen_first = every.assign(other=every["rule"] != rule).sort_values(["other", "detector"], kind="stable")
    st.dataframe(chosen_first.set_index("detector")[cols].rename_axis(f"detector ({mode})"), width="stretch")
    if save_clicked and not (ss.get("saved") and ss.get("saved_at") == L.k):    # idempotent: one save per instant
        ss.saved, ss.saved_at = appkit.get_store().save_runs(recs), L.k
        st.rerun()                  # redraw with the button off for this instant and the message below
    if ss.get("saved"):
        upto = "the whole mission" if L.done else f"the mission up to t = {L.t:.0f} s (paused)"
        st.success(f"Saved as run {ss.saved[0]} (ODDIT, {recs[0].rule} rule) with {upto}; with the baselines and "
                   f"the other rule, runs {ss.saved[0]} to {ss.saved[-1]}.")
        st.page_link("views/compare.py", label="Open it in Compare runs", icon=":material/compare:",
                     query_params={"run": str(ss.saved[0])})
