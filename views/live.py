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
from oddit.detect import registry as R
from oddit.detect.decision import RULES
from oddit.errors import OdditError
from oddit.eval.plots import (KNOTS_PER_MS, bridge_figure, bridge_instruments, compass_figure, contribution_figure,
                              timeline_figure, trajectory_figure)
from oddit.sim.instruments import APP_WORLD, WORLDS, log_world
from oddit.sim.scenario import (FIDELITIES, KINDS, ZIGZAG_ANGLES, Disturbance, free_scenario, magnitude_of,
                                valid_disturbances)
from oddit.sim.simulate import simulate
from oddit import logs
from oddit.cards import CardVessel, builtin_card
from oddit.inject import KINDS as INJECT_KINDS
from oddit.app.presets import load_presets
from oddit.vessels import UNITS, VESSEL_NAMES, get_vessel

TICK = 0.5                      # wall seconds between updates while running
MAX_STEPS = 600                 # samples per tick at the fastest playback
STEP = 10                       # samples per press of Step
FOLLOW_S = 300                  # seconds of the past in follow mode
SPEEDS = ["1x", "5x", "10x", "30x", "60x", "120x", "max"]
DEFAULT_VESSEL = "remus100"                                                  # what a fresh page shows
MAGNITUDE_KEY = {"sensor": "sigma", "actuator": "angle", "current": "vc", "gnss-jump": "jump", "gnss-drift": "drift",
                 "rudder-rate": "rate_fraction", "rudder-offset": "offset", "thruster": "thrust"}  # URL parameter of each magnitude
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
PRESETS = {p["name"]: p for p in sorted(load_presets(), key=lambda p: p.get("world", "paper") != APP_WORLD)}  # the app's world first
OWN = "(your own scenario)"
SOURCES = ["Simulate", "Replay a log"]


def _magnitude_key(kind: str, world: str) -> str:
    """The URL parameter of a kind's magnitude (the realistic sensor's, a multiple of nominal, has its own)."""
    return MAGNITUDE_KEY[kind] + ("_k" if magnitude_of(kind, world) is not KINDS[kind].magnitude else "")


def _apply_preset() -> None:
    """A demo preset sets the scenario widgets (they carry it into the URL)."""
    p = PRESETS.get(ss.get("preset"))
    if p is None:
        return
    ss.vessel, ss.maneuver, ss.disturbance, ss.world = p["vessel"], p["maneuver"], p["disturbance"], p.get("world", "paper")
    if p["disturbance"] in MAGNITUDE_KEY:                 # rudder-stuck and gnss-freeze take none
        ss[_magnitude_key(p["disturbance"], ss.world)] = float(p["magnitude"])
    ss.random_onset, ss.onset, ss.seed = False, float(p["onset"]), float(p["seed"])


def log_sidebar():
    """Upload a log or pick a kept one (a simulated vessel's, or a card vessel's from the Twins page),
    and its mission: (LogInfo, the mission's frame, the card vessel or None); (None, None, None) while
    no log is kept."""
    st.subheader("Mission log")
    appkit.log_upload("log")
    kept = {i.name: i.describe() for i in logs.stored_logs()}
    kept |= {n: f"{n.split('/', 1)[1]}: {n[len(logs.CARD_LOG):].split('/')[0]} (vessel card)" for n in logs.card_logs()}
    if not kept:
        return None, None, None
    _keep_valid("log", list(kept))
    name = st.selectbox("Log", list(kept), format_func=kept.get, key="log", bind="query-params",
                        help="logs kept here, and the logs of the vessels of your own kept on the Twins page "
                             "(read through their vessel card)")
    card = None
    if name.startswith(logs.CARD_LOG):
        info, frame, card = appkit.card_log(name)
    else:
        info, frame = appkit.mission_log(name)
    missions = list(pd.unique(frame["mission"]))
    pick = missions[0]
    if len(missions) > 1:
        labels = [str(m) for m in missions]
        _keep_valid("log_mission", labels)
        pick = missions[labels.index(st.selectbox("Mission", labels, key="log_mission", bind="query-params"))]
    one = frame[frame["mission"] == pick].reset_index(drop=True)
    one.attrs["vessel"] = info.vessel
    return info, one, card


def log_fault_sidebar(card):
    """The fault an instructor may inject into a replayed log (``oddit.inject``: a sensor fault, not the
    motion): (kind, magnitude in metres or the control's canonical unit, control) or None."""
    kind = st.selectbox("Fault to inject", ["none", *INJECT_KINDS], key="log_fault", bind="query-params",
                        help="written into the log from the moment you press 'Inject the fault now': what the "
                             "instruments report changes, not the motion (docs/cards.md)")
    if kind == "none":
        return None
    st.caption(INJECT_KINDS[kind])
    control, magnitude = None, 0.0
    if kind.startswith("control"):
        control = st.selectbox("Control", list(card.controls), key="log_fault_control", format_func=CardVessel.describe)
    if kind.startswith("gnss") and kind != "gnss-freeze":
        magnitude = st.number_input("Magnitude [m]", 0.1, 1000.0, max(0.1, round(0.1 * card.length_m, 1)), key="log_fault_m",
                                    help=f"metres; 0.1 ship length = {0.1 * card.length_m:g} m")
    elif kind in ("control-bias", "control-drift"):
        angle = UNITS.get(control) == "rad"
        unit = "deg" if angle else UNITS.get(control, "")
        value = st.number_input(f"Magnitude [{unit}{' per min' if kind == 'control-drift' else ''}]", -1000.0,
                                1000.0, 10.0, key="log_fault_bias")
        magnitude = math.radians(value) if angle else value
    return kind, magnitude, control


top = st.container()                # the main area's first lines (the sidebar's code below may write here)
with st.sidebar:
    source = st.radio("Source", SOURCES, key="source", bind="query-params", horizontal=True,
                      help="a scenario simulated here, or a mission log of your own (CSV or Parquet with the "
                           "canonical columns) replayed with a twin")
    replaying = source == SOURCES[1]
    if replaying:
        log_info, log, log_card = log_sidebar()
    if replaying and log_info is None:
        top.title("Live twin")
        top.info(f"Replay a log: upload one in the sidebar ({logs.LIMITS}). The canonical columns are those "
                "`oddit simulate` writes; docs/dashboard.md lists them. Logs are kept in the data folder only "
                f"(`{logs.uploads_dir()}`).", icon=":material/upload_file:")
        st.stop()
    if replaying:
        vessel, maneuver = log_info.vessel, None
        v = CardVessel(log_card) if log_card is not None else get_vessel(vessel)
        kind, mag, magnitude, rate, zz, seed, fidelity, onset = "none", None, 0.0, None, None, None, None, None
        world = log_world(log)
        log_fault = log_fault_sidebar(log_card or builtin_card(vessel))
    else:
        if PRESETS:
            st.selectbox("Demo preset", [OWN, *PRESETS], key="preset", on_change=_apply_preset,
                         help="scenarios where the twin warned early, chosen by their outcome (bench/studies/"
                              "presets.py, on paths of no plan): demonstrations, not an evaluation")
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
        world = st.radio("World", list(WORLDS), index=WORLDS.index(APP_WORLD), key="world", bind="query-params", horizontal=True,
                         help="paper: the paper's clean world (exact instruments, a constant current). realistic: "
                              "every logged value through the vessel's instruments (GNSS or USBL, gyro, speed log "
                              "or DVL, ...), a random-walk current, a gusting wind on the surface vessels, "
                              "the pilot steering on the measurements; "
                              "docs/simulator.md")
        kinds = list(valid_disturbances(vessel, maneuver))
        _keep_valid("disturbance", kinds, kinds[1] if len(kinds) > 1 else kinds[0])
        kind = st.selectbox("Disturbance", kinds, index=1 if len(kinds) > 1 else 0, key="disturbance",
                            bind="query-params", help="; ".join(f"{k}: {KINDS[k].label}" for k in kinds))
        st.caption(KINDS[kind].label)
        magnitude, mag = 0.0, magnitude_of(kind, world)
        if mag is not None:
            magnitude = st.number_input(f"{mag.label} [{mag.unit}]", mag.lo, mag.hi, mag.default, mag.step,
                                        key=_magnitude_key(kind, world), bind="query-params")
        rate = None
        if kind == "sensor" and world == "paper":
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
        seed = int(round(st.number_input("Seed", 0.0, SEED_MAX, 0.0, 1.0, format="%.0f", key="seed",
                                         bind="query-params")))
        fidelity = st.radio("Closed loop", list(FIDELITIES), key="fidelity", bind="query-params", horizontal=True,
                            help="robust (ours, the default): heading anti-windup, 10 m switching radius for the AUVs, "
                                 "propellers at speed from the start. mss: every closed-loop choice as the MSS SIM "
                                 "scripts (vertical current 0.1 m/s for the AUVs); see docs/simulator.md")
    st.subheader("Twin")
    mode = st.radio("Future controls", ["causal", "recorded"], key="mode", bind="query-params", horizontal=True,
                    help="causal: the twin holds the last control over the horizon (deployable). "
                         "recorded: it reads the logged next controls (the paper's set-up; sees the future).")
    twins = appkit.twins_for(vessel, maneuver, columns=log.columns if replaying else None, world=world)
    if not twins:
        st.error(f"No twin of the {world} world is installed for {v.title} ({maneuver}). Train one on the Twins "
                 "page, run `make twins`, or choose the other world." if not replaying else
                 f"No installed {v.title} twin takes the columns of this log (a twin that takes the measured "
                 "current needs a Vc column). Train one on it on the Twins page.")
        st.stop()
    names = [p.rstrip("/").split("/")[-1] for _, p in twins]
    _keep_valid("twin", names)
    twin_name = st.selectbox("Twin", names, key="twin", bind="query-params")
    twin_path = dict(zip(names, (p for _, p in twins)))[twin_name]
    st.caption(dict(zip(names, (lab for lab, _ in twins)))[twin_name])
    # bound radios show their raw values: the URL carries exactly what the widget shows
    choice = st.radio("Detector", [R.RECOMMENDED, R.ODDIT], key="detector", bind="query-params", horizontal=True,
                      help=f"{R.RECOMMENDED}: the detector chosen for this twin on its validation missions (best "
                           f"AUROC, then event recall; never the test missions). {R.ODDIT}: the paper's ODDIT, the "
                           "autoencoder on the forecast alone")
    rule = st.radio("Alarm rule", list(RULES), key="rule", bind="query-params", horizontal=True,
                    help="calibrated: threshold and alarm logic fitted on validation missions for at most 1 false "
                         "alarm per hour. paper: mean + 3 std of the training errors, every exceedance an alarm "
                         "(the paper's rule; far more false alarms). The run's table shows both.")
    speed = st.select_slider("Playback speed", SPEEDS, "60x", key="speed", bind="query-params",
                             help="simulated seconds per wall second; max = as fast as this machine goes")
    st.subheader("View")
    trainer = st.toggle("Trainer mode", value=False, key="trainer", bind="query-params",
                        help="a presenter's layout for 1280x720 (collapse this sidebar): large type, the bridge "
                             "chart and instruments, the instructor injects the fault, a debrief scorecard")
    instructor = replaying and log_fault is not None
    if trainer and kind != "none" and not replaying:
        instructor = st.toggle("The instructor injects the fault", value=True, key="inject", bind="query-params",
                               help="the mission starts calm; press 'Inject the fault now' at the moment you choose")
    follow = st.toggle("Follow the present", value=True, key="follow", bind="query-params",
                       help=f"plots show the last {FOLLOW_S // 60} minutes and the twin's {60} s forecast ahead; "
                            "off: the whole mission so far")

# ---------------------------------------------------------------- the session
if trainer:                         # presenter type: large, one screen at 1280x720
    st.html("<style>.stMainBlockContainer{padding-top:0.6rem;padding-bottom:0.5rem;font-size:1.15rem}"
            ".stMainBlockContainer h1{font-size:1.6rem;padding:0}"
            "[data-testid='stMetricValue']{font-size:1.9rem}"
            "[data-testid='stAlert'] p{font-size:1.3rem;font-weight:600}</style>")
st.title("Live twin" if not trainer else f"Live twin · {v.title} · {maneuver}")
if ss.link_asked:                   # once per session: what the link asked for that was replaced, and why
    ss.link_notes = _link_notices(ss.link_asked)
    for note in ss.link_notes:
        st.toast(f"Link: {note}", icon=":material/link_off:")
    ss.link_asked = {}
if ss.get("link_notes"):
    st.caption("From the link: " + "; ".join(ss.link_notes) + " (the sidebar lists what this vessel and "
               "manoeuvre offer).")
mag_si = mag.to_si(magnitude) if mag is not None else 0.0
fault = Disturbance(kind, mag_si, onset=onset, rate_hz=rate) if not replaying else None
scenario, waypoints = None, None
if not replaying:
    try:
        scenario = free_scenario(vessel, maneuver, seed, duration=3600.0 if maneuver == "waypoint" else 1200.0,
                                 disturbance=Disturbance() if instructor else fault, fidelity=fidelity, world=world,
                                 **({"zigzag_delta": math.radians(zz)} if zz else {}))
    except OdditError as e:     # e.g. an onset whose window does not fit the time limit (names the valid range)
        st.error(f"This scenario is not possible: {e}")
        st.stop()
    waypoints = scenario.waypoints

what = json.dumps(scenario.to_dict(), sort_keys=True) if not replaying else (log_info.name, str(log["mission"].iat[0]))
key = (what, twin_path, mode, rule, instructor, choice)
if ss.get("live_key") != key:
    if "live" in ss and ss.live.k > 0:
        st.toast(f"The {'scenario' if not replaying else 'log'} changed, so the run starts again at t = 0 (the last "
                 f"one stopped at t = {ss.live.t:.0f} s{'; it was saved' if ss.get('saved') else ', unsaved'})",
                 icon=":material/restart_alt:")
    try:
        # the planned route at once (it needs no simulation: on a fresh machine the simulator may
        # still be compiling), then the mission and the twin load beneath it
        preview = st.empty()
        if not replaying:
            route = bridge_figure(pd.DataFrame(columns=["t", "x", "y", "psi", "ood"]), 0, waypoints)
            preview.plotly_chart(route.update_layout(title="Planned route (the mission is being prepared)"),
                                 key="fig_preview")
            with st.spinner("Simulating the mission…"):
                mission = simulate([scenario])
        with st.spinner("Loading the twin…"):
            from oddit.app.live import LiveSession

            tw = appkit.twin(twin_path)
            cal = appkit.twin_calibration(twin_path, mode)     # this mode's decisions, both rules
            name = cal.recommended if choice == R.RECOMMENDED and cal.recommended else R.ODDIT
            if replaying and R.needs_plan(name):             # a log has no plan to replay its pilot on
                ss.detector_note = (f"The recommended detector, {name}, replays the vessel's pilot on the mission's "
                                    f"plan, which a log does not hold: the paper's {R.ODDIT} alarms instead.")
                name = R.ODDIT
            else:
                ss.detector_note = None
            envelope = cal.envelope(tw)
            if not replaying:
                ss.live = LiveSession(scenario, tw, mode, twin_path=twin_path, mission=mission,
                                      detector=cal.detector(name, tw, mode, rule), envelope=envelope)
            else:
                try:
                    ss.live = LiveSession.replay(log, tw, mode, twin_path=twin_path,
                                                 detector=cal.detector(name, tw, mode, rule), envelope=envelope)
                except OdditError as e:                  # e.g. a log without the measured positions
                    if name == R.ODDIT:
                        raise
                    ss.detector_note = (f"The recommended detector, {name}, cannot score this log ({e}): the "
                                        f"paper's {R.ODDIT} alarms instead.")
                    name = R.ODDIT
                    ss.live = LiveSession.replay(log, tw, mode, twin_path=twin_path,
                                                 detector=cal.detector(name, tw, mode, rule), envelope=envelope)
            ss.live_why = cal.why() if name == cal.recommended else (
                f"the paper's {R.ODDIT}: the autoencoder on the forecast alone; the twin's recommended detector is "
                f"{cal.recommended}" if cal.recommended else f"the paper's {R.ODDIT}")
        preview.empty()
    except OdditError as e:
        st.error(str(e))
        st.stop()
    ss.live_key, ss.running, ss.saved, ss.result, ss.shown_k = key, False, None, None, None
L = ss.live                     # an oddit.app.live.LiveSession
if not replaying and L.twin.fidelity != fidelity:
    st.warning(f"Twin {twin_name} was trained on missions of the {L.twin.fidelity} closed loop; this one runs the "
               f"{fidelity} closed loop, so the twin's alarms were not calibrated for it.", icon=":material/info:")
if replaying:
    dist_words = ("labelled disturbance from t = " f"{L.onset:.0f} s" if math.isfinite(L.onset) else
                  "no labelled disturbance" if L.labelled else "unlabelled")
    if not trainer:
        st.caption(f"{v.title} · log {log_info.original} (mission {log['mission'].iat[0]}, {L.n} s) · {dist_words} · "
                   f"twin {twin_name} · **{mode}** future controls · **{rule}** alarm rule · detector **{L.detector.name}**")
else:
    dist_words = (f"{KINDS[kind].label}" + (f" · {magnitude:g} {mag.unit}" if mag is not None else "")
                  + (" · injected by the instructor" if instructor else ""))
    if not trainer:                 # the presenter's screen keeps only what the room needs
        st.caption(f"{v.title} · {maneuver} · {dist_words} · seed {seed} · twin {twin_name} · **{mode}** future "
                   f"controls · **{rule}** alarm rule · detector **{L.detector.name}**"
                   + (" · MSS closed loop" if fidelity == "mss" else ""))
if not trainer:
    st.caption(f"Alarms come from {ss.get('live_why') or L.detector.name}.")
if ss.get("detector_note"):
    st.info(ss.detector_note, icon=":material/info:")


# ---------------------------------------------------------------- what the buttons do (callbacks run first)
def advance(steps: int) -> None:
    """Move the session on by ``steps`` samples (the page's step function; tests call it directly)."""
    L.advance(steps)
    ss.result = None


def run():
    if L.done:
        L.reset()
    ss.running, ss.last_tick, ss.carry, ss.saved, ss.timer_change = True, time.perf_counter(), 0.0, None, True
    ss.played = []


def pause():
    """Stops at the instant on screen: the next run of the view sees running = False before it could
    advance, and a tick that was still being drawn when the click came is taken back."""
    if ss.get("shown_k") is not None:
        L.rewind(ss.shown_k)
    ss.running, ss.score_now, ss.timer_change = False, True, True


def step():
    """Step moves on without scoring every detector (seconds of work per press): only the twin's own
    scores, which the plots show; the run's metrics come on Pause, at the end, or on request."""
    advance(STEP)
    ss.score_now = False


def reset():
    L.reset()
    ss.shown_k = None
    ss.running, ss.saved, ss.result, ss.timer_change, ss.inject_error = False, None, None, True, None


def inject():
    try:
        if replaying:
            L.inject_log_fault(*log_fault)
        else:
            L.inject(fault)
        ss.inject_error = None
    except OdditError as e:
        ss.inject_error = str(e)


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


def _achieved_speed() -> float | None:
    """Simulated seconds per wall second over the last 10 wall seconds of play (None: too early)."""
    played = ss.get("played") or []
    played.append((time.perf_counter(), L.t))
    while len(played) > 2 and played[-1][0] - played[0][0] > 10.0:
        played.pop(0)
    ss.played = played
    (w0, t0), (w1, t1) = played[0], played[-1]
    return (t1 - t0) / (w1 - w0) if w1 - w0 >= 3.0 else None


# ---------------------------------------------------------------- drawing one instant
def controls() -> bool:
    """The buttons; returns whether Save run was pressed."""
    running = ss.get("running", False)
    alert = L.alert()
    b = st.columns([1, 1, 1, 1, 1.2, 1.4] + ([1.8] if instructor else []))
    b[0].button("Run", on_click=run, type="primary", disabled=running, width="stretch")
    b[1].button("Pause", on_click=pause, disabled=not running, width="stretch")
    b[2].button("Step", on_click=step, disabled=running or L.done,
                help=f"advance {STEP} s (the run's metrics: press Score the run so far, or Pause)", width="stretch")
    b[3].button("Reset", on_click=reset, width="stretch")
    saved_here = bool(ss.get("saved")) and ss.get("saved_at") == L.k          # this instant is stored already
    save = b[4].button("Save run", disabled=running or replaying or not len(L.scores) or saved_here, width="stretch",
                       help="store this run (the paper's four detectors and the recommended one, both rules) in the "
                            "results database; once per instant "
                            "(a paused run is stored with its end time). A replayed log is not stored: download "
                            "its scores below")
    b[5].button("Acknowledge", on_click=L.acknowledge, disabled=not alert.needs_ack, width="stretch",
                type="primary" if alert.needs_ack else "secondary",
                help="acknowledge the alarm: it stops sounding again every 30 s (bridge alert management)")
    if instructor:
        done = math.isfinite(L.onset) and (not replaying or L.injected is not None or L.onset <= L.t)
        b[6].button("Inject the fault now" if not done else f"Fault {'injected' if not replaying or L.injected else 'labelled'}"
                    f" at {L.onset:.0f} s", on_click=inject,
                    disabled=done or L.done, type="primary", width="stretch",
                    help=f"{INJECT_KINDS[log_fault[0]] if replaying else KINDS[kind].label} from the next second on")
    if ss.get("inject_error"):
        st.error(f"The fault cannot be injected now: {ss.inject_error}")
    return save


BANNER = {"alarm": lambda m: st.error(m, icon=":material/crisis_alert:"),
          "warning": lambda m: st.warning(m, icon=":material/warning:"),
          "caution": lambda m: st.warning(m, icon=":material/history:"),
          "warming": lambda m: st.info(m, icon=":material/hourglass_top:"),
          "ok": lambda m: st.success(m, icon=":material/check_circle:")}


def brief() -> None:
    """The trainer's brief, before the run: the vessel, its mission, the fault to come, what to watch."""
    if replaying:
        st.info(f"**Brief.** A {v.title} log, {log_info.original}: {L.n} s, {dist_words}. The twin watches the last "
                f"{L.twin.window} s of motion and forecasts the next {L.twin.horizon} s. Press Run.",
                icon=":material/school:")
        return
    mission = (f"a {len(waypoints)}-waypoint route" if waypoints else
               f"a {zz}° zigzag" if zz else f"a {maneuver} manoeuvre")
    fault = (f"the instructor will inject {KINDS[kind].label}" if instructor else
             f"{KINDS[kind].label} at t = {L.onset:.0f} s" if math.isfinite(L.onset) else "no disturbance")
    st.info(f"**Brief.** The {v.title} sails {mission}; {fault}"
            + (f" ({magnitude:g} {mag.unit})" if mag is not None and kind != "none" else "")
            + f". The twin watches the last {L.twin.window} s of motion and forecasts the next {L.twin.horizon} s: "
            "watch the alert and whether it comes before the vessel leaves its normal envelope. Press Run.",
            icon=":material/school:")


def status_line(s) -> None:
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
    elif instructor:
        c[2].info("Calm so far: the instructor injects the fault", icon=":material/touch_app:")
    notes = []
    if fa is not None:
        notes.append(f"first alarm in the window at t = {fa:.0f} s ({fa - L.onset:+.0f} s after the onset)")
    arrival = L.arrival_so_far()
    if arrival is not None:
        lead = "" if fa is None else (f", {arrival - fa:.0f} s after the twin's alarm" if fa <= arrival
                                      else f", {fa - arrival:.0f} s before the twin's alarm")
        notes.append(f"the vessel's state left its normal envelope at t = {arrival:.0f} s{lead}")
    if notes and not trainer:       # the presenter's debrief says it after the run
        c[3].markdown("; ".join(notes))


def instruments(now) -> None:
    """Heading in degrees, speed in knots beside m/s, rudder and propellers, as a bridge shows them."""
    U = math.hypot(float(now["u"]), float(now["v"]))
    props = [c for c in ("n", "n_left", "n_right") if c in now]
    if trainer:                     # the room sees dials: compass, rudder, propellers
        gauges = []
        if "delta_r" in now:
            lim = math.degrees(v.limits.get("delta_r", math.radians(35.0)))
            gauges.append(("Rudder [°]", math.degrees(float(now["delta_r"])), -lim, lim))
        for c in props:
            top = float(v.limits.get(c) or max(float(L.mission[c].abs().max()), 1.0))
            low = -top if c in ("n_left", "n_right") else 0.0       # the Otter's propellers reverse
            gauges.append(({"n": "Propeller", "n_left": "Port prop.", "n_right": "Stbd prop."}[c] + " [rpm]",
                           float(now[c]), low, top))
        st.plotly_chart(bridge_instruments(float(now["psi"]), U, gauges, 190), key="fig_instruments")
        if v.underwater and "z" in now:
            st.caption(f"Depth **{float(now['z']):.1f} m**")
        return
    hdg = math.degrees(float(now["psi"])) % 360.0
    parts = [f"Heading **{hdg:03.0f}°**", f"Speed **{U * KNOTS_PER_MS:.1f} kn** ({U:.2f} m/s)"]
    if v.underwater and "z" in now:
        parts.append(f"Depth **{float(now['z']):.1f} m**")
    if "delta_r" in now:
        parts.append(f"Rudder **{math.degrees(float(now['delta_r'])):+.1f}°**")
    parts += [f"{v.describe(c).split(f' {c}')[0].capitalize()} **{float(now[c]):.0f} rpm**" for c in props]
    st.caption(" · ".join(parts))


def alert_timeline() -> None:
    """Every alarm situation so far: stays listed after it has ended."""
    sits = L.situations()
    if not sits:
        return
    if ss.get("running"):               # a grid is heavy to redraw every tick: one line while playing
        last = sits[-1]
        st.caption(f"Alarm situations so far: {len(sits)}; the last from t = {last.start:.0f} s"
                   + (" (on)" if last.active else f" to {last.end:.0f} s") + ". The full list shows on Pause.")
        return
    rows = [{"from t [s]": x.start, "to t [s]": x.end, "now": "on" if x.active else "ended",
             "sounded": len(x.annunciations),
             "acknowledged": "no" if x.acknowledged is None else f"after {x.acknowledged - x.start:.0f} s",
             "when": ("before the disturbance: a false alarm" if not math.isfinite(L.onset) or x.start < L.onset
                      else "during the disturbance" if x.start <= L.end else "after the disturbance")}
            for x in sits]
    st.dataframe(pd.DataFrame(rows), hide_index=True, width="stretch", key="tbl_alerts")


def how_to_read() -> None:
    with st.expander("How to read this", icon=":material/help:"):
        st.markdown(
            f"- The **twin** watches the last {L.twin.window} s of the vessel's motion and forecasts the next "
            f"{L.twin.horizon} s. Its **score** says how unlike normal voyages that forecast is; above the red dashed "
            "**threshold** the future looks out of the ordinary.\n"
            "- **Alerts**, as on a bridge: *caution* (the score is close to the threshold, or an alarm ended "
            "unacknowledged), *warning* (above the threshold, not yet confirmed by the alarm rule), *alarm* "
            "(confirmed). An alarm sounds again every 30 s until someone presses **Acknowledge**.\n"
            "- **Shaded bands**: orange = the disturbance is active (what the twin should catch); red = an alarm "
            "episode; purple = the forecast horizon ahead of now, with the twin's forecast and its usual error.\n"
            "- **Lead**: how long before the vessel's state left its normal envelope (what a reactive check would "
            "see) the twin warned. A warning before any disturbance is a false alarm.\n"
            f"- **{mode}** future controls: "
            + ("the twin assumes the helm stays as it is now (it knows nothing of the future)." if mode == "causal"
               else "the twin reads the logged next controls (the paper's set-up: it sees the future).")
            + f" **{rule}** alarm rule: " + ("threshold and rule fitted for at most 1 false alarm per hour."
                                            if rule == "calibrated" else "the paper's mean + 3 std, every second above."))


def plots(s, fa) -> None:
    three_d = v.underwater and "z" in L.mission.columns
    feats = [f for f in ss.get("states") or v.plot_states if f in L.mission]
    if trainer:
        feats = feats[:1]
    spread = L.twin.metrics_.get("forecast_rmse") if hasattr(L.twin, "metrics_") else None
    window = (L.onset, L.end) if math.isfinite(L.onset) and L.onset <= s.t else None
    timeline = timeline_figure(L.scores, L.revealed, L.forecast(), feats, s.threshold, window, L.alarm_episodes(),
                               L.twin.horizon, FOLLOW_S if follow else None, spread, v.describe)
    if trainer:
        timeline.update_layout(height=200 + 110 * len(feats), title=None, showlegend=False,
                               margin=dict(l=10, r=10, t=10, b=10))
    left, right = st.columns([1, 1] if not trainer else [1.05, 1])
    chart = bridge_figure(L.mission, L.k, waypoints, fa, 400 if trainer else 420)   # plan view, north up
    if trainer:
        chart.update_layout(showlegend=False, title=None, margin=dict(l=10, r=10, t=10, b=10))
    left.plotly_chart(chart, key="fig_track")
    now = L.mission.iloc[max(L.k - 1, 0)]               # before the start: the initial state
    if trainer:
        with right:
            instruments(now)
            right.plotly_chart(timeline, key="fig_timeline")
        return
    with right:
        instruments(now)
        contrib = L.contributions()
        if contrib is not None:
            st.plotly_chart(contribution_figure(contrib.rename(index=lambda c: v.describe(c).split(" [")[0])),
                            key="fig_contrib")
        elif L.k:
            st.plotly_chart(compass_figure(float(L.mission["psi"].iat[L.k - 1])), key="fig_compass")
    st.plotly_chart(timeline, key="fig_timeline")
    if three_d and not ss.get("running"):     # WebGL in 3-D is too heavy to redraw every tick: shown while paused
        st.plotly_chart(trajectory_figure(L.mission, L.k, waypoints, True, fa), key="fig_track3d")


def log_metrics() -> None:
    """A replayed log: the twin's alarms so far (and, where the log is labelled, delay, false alarms
    and AUROC), and its scores to download."""
    m = L.log_summary()
    k = st.columns(5)
    k[0].metric("Alarm episodes", f"{m['alarm_episodes']:.0f}", help=f"runs of alarms ({rule} rule)")
    k[1].metric("Alarm seconds", f"{m['alarm_s']:.0f} of {m['scored_s']:.0f}")
    if L.labelled:
        k[2].metric("Detection delay", "missed" if pd.isna(m["delay"]) else f"{m['delay']:.0f} s",
                    help="first alarm in the labelled disturbance minus its onset")
        k[3].metric("False alarms before onset", f"{m['false_alarms_before_onset']:.0f}")
        k[4].metric("AUROC of this run", "n/a" if pd.isna(m["auroc"]) else f"{100 * m['auroc']:.1f} %",
                    help="the score against the log's ood labels (needs both labels in the part played)")
    else:
        k[2].caption("The log has no ood column, so delay, false alarms and AUROC cannot be measured.")
    s = L.scores
    out = s[["t", "score", "alarm"]].assign(threshold=L.threshold, mode=mode, rule=rule, twin=twin_name)
    st.download_button("Download the scores (CSV)", out.to_csv(index=False), f"{log_info.name}-scores.csv",
                       "text/csv", help="t, the twin's score, its threshold and alarm per second; a log's run is "
                                        "not stored in the results database (it has no undisturbed counterpart)")


def run_metrics(save_clicked: bool) -> None:
    """After a run or on Pause: every detector under both rules, the debrief, saving."""
    st.subheader("This run" + (" (finished)" if L.done else f" so far (paused at t = {L.t:.0f} s)"))
    d = L.debrief()
    card = st.columns(4)
    card[0].metric("Warned first?", "—" if d.warned_first is None else "yes" if d.warned_first else "no",
                   help="did the twin's alarm come before the vessel's state left its normal envelope?")
    card[1].metric("Lead before OOD arrival", "—" if d.lead is None else f"{d.lead:+.0f} s",
                   help="when the state left its envelope minus the first alarm (positive = warned before)")
    card[2].metric("False alarms", "—" if d.false_alarms is None else f"{d.false_alarms}",
                   help="alarm situations raised before any disturbance (an unlabelled log cannot say)")
    card[3].metric("Acknowledged after", "—" if d.acknowledged_after is None else f"{d.acknowledged_after:.0f} s",
                   help="seconds from the first true alarm to its acknowledgement")
    if replaying:
        log_metrics()
        return
    if ss.get("result") is None and not (L.done or ss.get("score_now") or save_clicked):
        if st.button("Score the run so far", help="every detector under both rules, as an experiment would "
                                                  "(a few seconds)"):
            ss.score_now = True
            st.rerun()
        return
    if ss.get("result") is None:
        with st.spinner("Scoring the run with every detector…"):
            try:
                from oddit.eval.experiments import DEFAULT_DETECTORS, detectors_of

                cal = appkit.twin_calibration(twin_path, mode)
                ss.result = L.result(cal, detectors_of(DEFAULT_DETECTORS, cal, vessel, maneuver))
            except OdditError as e:     # e.g. paused before the residual detectors have a full horizon
                st.info(f"The run so far cannot be scored yet: {e}.")
                return
    recs = ss.result
    every = pd.DataFrame([{"detector": r.detector, "rule": r.rule, **r.metrics} for r in recs])
    table = every[every["rule"] == rule].set_index("detector")
    m = table.loc[L.detector.name]
    k = st.columns(6)
    k[0].metric("Detection delay", "missed" if pd.isna(m.get("delay")) else f"{m['delay']:.0f} s",
                help="first alarm at or after the onset minus the onset")
    k[1].metric("Lead over the reactive detector", "n/a" if pd.isna(m.get("lead", float("nan")))
                else f"{m['lead']:+.0f} s", help="positive = the twin warned earlier")
    k[2].metric("False alarms / h", f"{m['false_alarms_per_hour']:.1f}",
                help="alarm episodes per hour on the same mission without its disturbance")
    k[3].metric("False alarms before onset", f"{m['false_alarms_before_onset']:.0f}")
    left = m.get("left_envelope", 0.0) == 1.0
    k[4].metric("Lead before OOD arrival (all rules)", "no arrival" if not left else "missed"
                if pd.isna(m["lead_before_arrival"]) else f"{m['lead_before_arrival']:+.0f} s",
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
        st.success(f"Saved as runs {ss.saved[0]} to {ss.saved[-1]} ({', '.join(dict.fromkeys(r.detector for r in recs))}; "
                   f"{', '.join(dict.fromkeys(r.rule for r in recs))} rules) with {upto}.")
        st.page_link("views/compare.py", label="Open it in Compare runs", icon=":material/compare:",
                     query_params={"run": str(next((i for i, r in zip(ss.saved, recs) if r.detector == L.detector.name
                                                    and r.rule == rule), ss.saved[0]))})


@st.fragment(run_every=TICK if ss.get("running") else None)
def live_view() -> None:
    """One instant, drawn whole: the buttons, the status, the plots and (paused or finished) the run's
    metrics all come from the session at the same k. A click on a button here reruns only this view
    and preempts a tick in progress, so Pause acts within one tick."""
    if ss.pop("timer_change", False):
        st.rerun()              # the whole page: starts or stops this view's timer
    running = ss.get("running", False)
    if running:
        advance(_steps_this_tick())
        if L.done:
            ss.running = False
            st.rerun()          # the whole page: stops the timer and shows the run's metrics
    save_clicked = controls()
    s = L.status()
    status_line(s)
    if running and speed != "max":
        got = _achieved_speed()
        asked = float(speed.rstrip("x"))
        if got is not None and abs(got / asked - 1.0) > 0.1:
            st.caption(f"Playing at {got:.0f}x (asked {speed}): this machine draws the page more slowly than that")
    if trainer and L.k == 0:
        brief()
    say = L.banner()
    BANNER[say.level](say.text)
    plots(s, L.first_alarm())
    alert_timeline()
    ss.shown_k = L.k            # this instant is drawn whole: Pause stops here at the latest
    if not running and len(L.scores) and L.k > 0:
        run_metrics(save_clicked)


live_view()
how_to_read()
st.multiselect("States to plot", list(L.twin.state_features),
               default=[f for f in v.plot_states if f in L.twin.state_features],
               format_func=v.describe, key="states")
