"""The Live twin's sidebar: the scenario or log, the twin, the detector, the view; every widget bound
to the URL's query parameters, so a link reproduces the scenario.  ``sidebar()`` returns the choices."""
from __future__ import annotations

import math
from dataclasses import dataclass

import pandas as pd
import streamlit as st

import appkit
from oddit import logs
from oddit.app.presets import load_presets
from oddit.cards import CardVessel, builtin_card
from oddit.detect import registry as R
from oddit.detect.calibration import calibrated_modes
from oddit.detect.decision import RULES
from oddit.inject import KINDS as INJECT_KINDS
from oddit.sim.instruments import APP_WORLD, WORLDS, log_world
from oddit.sim.scenario import FIDELITIES, KINDS, ZIGZAG_ANGLES, magnitude_of, valid_disturbances
from oddit.vessels import UNITS, VESSEL_NAMES, get_vessel

SPEEDS = ["1x", "5x", "10x", "30x", "60x", "120x", "max"]
DEFAULT_VESSEL = "remus100"                                                  # what a fresh page shows
MAGNITUDE_KEY = {"sensor": "sigma", "actuator": "angle", "current": "vc", "gnss-jump": "jump", "gnss-drift": "drift",
                 "rudder-rate": "rate_fraction", "rudder-offset": "offset", "thruster": "thrust"}  # URL parameter of each magnitude
# seed and onset are whole numbers held by float widgets: Streamlit's int widgets raise on a link with
# seed=1e400 (OverflowError in its URL binding); a float widget clamps such a value into its range
SEED_MAX, ONSET_RANGE = 1_000_000.0, (120.0, 3000.0)
OWN = "(your own scenario)"
SOURCES = ["Simulate", "Replay a log"]
FOLLOW_S = 300                  # seconds of the past in follow mode
ss = st.session_state


@dataclass
class Choice:
    """What the sidebar says: the scenario (or the log), the twin and how the run is shown."""

    replaying: bool
    vessel: str
    v: object                               # the vessel (a module's class, or a CardVessel)
    maneuver: str | None
    world: str
    mode: str = "causal"
    kind: str = "none"
    mag: object = None                      # the kind's Magnitude (how it is entered), None: none
    magnitude: float = 0.0                  # as entered, in mag.unit
    rate: float | None = None
    onset: float | None = None
    zz: int | None = None
    seed: int | None = None
    fidelity: str | None = None
    log_info: object = None
    log: pd.DataFrame | None = None
    log_card: object = None
    log_fault: tuple | None = None          # (kind, magnitude, control) to inject into a replayed log
    twin_name: str = ""
    twin_path: str = ""
    twin_label: str = ""
    detector: str = R.RECOMMENDED
    rule: str = "calibrated"
    speed: str = "60x"
    trainer: bool = False
    instructor: bool = False
    follow: bool = True


def keep_valid(key: str, options: list, default=None) -> None:
    """A value from an old link or another vessel that is no longer offered falls back to the default."""
    if key in ss and ss[key] not in options:
        st.toast(f"{key} {ss[key]!r} is not available here; using {default if default is not None else options[0]!r}")
        ss[key] = default if default is not None else options[0]


def link_notices(asked: dict[str, str]) -> list[str]:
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


def presets() -> dict:
    """The demo presets by name, the app's world first."""
    return {p["name"]: p for p in sorted(load_presets(), key=lambda p: p.get("world", "paper") != APP_WORLD)}


def magnitude_key(kind: str, world: str) -> str:
    """The URL parameter of a kind's magnitude (the realistic sensor's, a multiple of nominal, has its own)."""
    return MAGNITUDE_KEY[kind] + ("_k" if magnitude_of(kind, world) is not KINDS[kind].magnitude else "")


def _apply_preset() -> None:
    """A demo preset sets the scenario widgets (they carry it into the URL)."""
    p = presets().get(ss.get("preset"))
    if p is None:
        return
    ss.vessel, ss.maneuver, ss.disturbance, ss.world = p["vessel"], p["maneuver"], p["disturbance"], p.get("world", "paper")
    if p["disturbance"] in MAGNITUDE_KEY:                 # rudder-stuck and gnss-freeze take none
        ss[magnitude_key(p["disturbance"], ss.world)] = float(p["magnitude"])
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
    keep_valid("log", list(kept))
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
        keep_valid("log_mission", labels)
        pick = missions[labels.index(st.selectbox("Mission", labels, key="log_mission", bind="query-params"))]
    one = frame[frame["mission"] == pick].reset_index(drop=True)
    one.attrs["vessel"] = info.vessel
    return info, one, card


def log_fault_sidebar(card):
    """The fault an instructor may inject into a replayed log (``oddit.inject``: a sensor fault, not the
    motion): (kind, magnitude in metres or the control's canonical unit, control) or None."""
    kind = st.selectbox("Fault to inject", ["none", *INJECT_KINDS], key="log_fault", bind="query-params",
                        help="written into the log from the instant on screen when you press 'Inject the fault "
                             "now': what the instruments report changes, not the motion (docs/cards.md)")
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


def _scenario(top) -> Choice | None:
    """The simulated scenario's widgets."""
    table = presets()
    if table:
        st.selectbox("Demo preset", [OWN, *table], key="preset", on_change=_apply_preset,
                     help="scenarios where the twin warned early, chosen by their outcome (bench/studies/"
                          "presets.py, on paths of no plan): demonstrations, not an evaluation")
    st.subheader("Scenario")
    vessels = sorted(VESSEL_NAMES)          # only the chosen vessel's module is loaded
    keep_valid("vessel", vessels, DEFAULT_VESSEL)
    # bound selectboxes show their raw values: the URL carries exactly what the widget shows
    vessel = st.selectbox("Vessel", vessels, index=vessels.index(DEFAULT_VESSEL), key="vessel", bind="query-params")
    v = get_vessel(vessel)
    st.caption(v.title)
    maneuvers = list(v.maneuvers)
    keep_valid("maneuver", maneuvers)
    maneuver = st.selectbox("Manoeuvre", maneuvers, key="maneuver", bind="query-params")
    world = st.radio("World", list(WORLDS), index=WORLDS.index(APP_WORLD), key="world", bind="query-params", horizontal=True,
                     help="paper: the paper's clean world (exact instruments, a constant current). realistic: "
                          "every logged value through the vessel's instruments (GNSS or USBL, gyro, speed log "
                          "or DVL, ...), a random-walk current, a gusting wind on the surface vessels, "
                          "the pilot steering on the measurements; docs/simulator.md")
    kinds = list(valid_disturbances(vessel, maneuver))
    keep_valid("disturbance", kinds, kinds[1] if len(kinds) > 1 else kinds[0])
    kind = st.selectbox("Disturbance", kinds, index=1 if len(kinds) > 1 else 0, key="disturbance",
                        bind="query-params", help="; ".join(f"{k}: {KINDS[k].label}" for k in kinds))
    st.caption(KINDS[kind].label)
    magnitude, mag = 0.0, magnitude_of(kind, world)
    if mag is not None:
        magnitude = st.number_input(f"{mag.label} [{mag.unit}]", mag.lo, mag.hi, mag.default, mag.step,
                                    key=magnitude_key(kind, world), bind="query-params")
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
    return Choice(False, vessel, v, maneuver, world, kind=kind, mag=mag, magnitude=magnitude, rate=rate, onset=onset,
                  zz=zz, seed=seed, fidelity=fidelity)


def _log(top) -> Choice:
    """The replayed log's widgets (the page stops while no log is kept)."""
    info, log, card = log_sidebar()
    if info is None:
        top.title("Live twin")
        top.info(f"Replay a log: upload one in the sidebar ({logs.LIMITS}). The canonical columns are those "
                 "`oddit simulate` writes; docs/dashboard.md lists them. Uploaded logs are kept in this "
                 "server's data folder only.", icon=":material/upload_file:")
        st.stop()
    vessel = info.vessel
    v = CardVessel(card) if card is not None else get_vessel(vessel)
    fault = log_fault_sidebar(card or builtin_card(vessel))
    return Choice(True, vessel, v, None, log_world(log), log_info=info, log=log, log_card=card, log_fault=fault)


def sidebar(top) -> Choice:
    """Every sidebar widget; the page stops (with a message in ``top``) where nothing can be played."""
    with st.sidebar:
        source = st.radio("Source", SOURCES, key="source", bind="query-params", horizontal=True,
                          help="a scenario simulated here, or a mission log of your own (CSV or Parquet with the "
                               "canonical columns) replayed with a twin")
        c = _log(top) if source == SOURCES[1] else _scenario(top)
        st.subheader("Twin")
        twins = appkit.twins_for(c.vessel, c.maneuver, columns=c.log.columns if c.replaying else None, world=c.world)
        if not twins:
            st.error(f"No twin of the {c.world} world is installed for {c.v.title} ({c.maneuver}). Train one on the "
                     "Twins page, run `make twins`, or choose the other world." if not c.replaying else
                     f"No installed {c.v.title} twin takes the columns of this log (a twin that takes the measured "
                     "current needs a Vc column). Train one on it on the Twins page.")
            st.stop()
        names = [p.rstrip("/").split("/")[-1] for _, p in twins]
        keep_valid("twin", names)
        c.twin_name = st.selectbox("Twin", names, key="twin", bind="query-params")
        c.twin_path = dict(zip(names, (p for _, p in twins)))[c.twin_name]
        c.twin_label = dict(zip(names, (lab for lab, _ in twins)))[c.twin_name]
        st.caption(c.twin_label)
        modes = [m for m in calibrated_modes(c.twin_path) if m != "plan" or not c.replaying] or ["causal"]
        keep_valid("mode", modes)
        c.mode = st.radio("Future controls", modes, key="mode", bind="query-params", horizontal=True,
                          help="causal: the twin holds the last control over the horizon (deployable). "
                               "recorded: it reads the logged next controls (the paper's set-up; sees the future). "
                               "plan (where the twin is calibrated for it): the vessel's pilot replayed on the "
                               "mission's plan over the forecast. Only the modes this twin is calibrated in.")
        # bound radios show their raw values: the URL carries exactly what the widget shows
        c.detector = st.radio("Detector", [R.RECOMMENDED, R.ODDIT], key="detector", bind="query-params", horizontal=True,
                              help=f"{R.RECOMMENDED}: the detector chosen for this twin on its validation missions "
                                   f"(best AUROC, then event recall; never the test missions). {R.ODDIT}: the "
                                   "paper's ODDIT, the autoencoder on the forecast alone")
        c.rule = st.radio("Alarm rule", list(RULES), key="rule", bind="query-params", horizontal=True,
                          help="calibrated: threshold and alarm logic fitted on validation missions for at most 1 "
                               "false alarm per hour. paper: mean + 3 std of the training errors, every exceedance "
                               "an alarm (the paper's rule; far more false alarms). The run's table shows both.")
        c.speed = st.select_slider("Playback speed", SPEEDS, "60x", key="speed", bind="query-params",
                                   help="simulated seconds per wall second; max = as fast as this machine goes. A "
                                        "machine that cannot keep up plays slower and says so")
        st.subheader("View")
        c.trainer = st.toggle("Trainer mode", value=False, key="trainer", bind="query-params",
                              help="a presenter's screen for 1280x720 (the sidebar collapses): large type, the "
                                   "bridge chart and instruments, the instructor injects the fault, a debrief")
        c.instructor = c.replaying and c.log_fault is not None
        if c.trainer and c.kind != "none" and not c.replaying:
            c.instructor = st.toggle("The instructor injects the fault", value=True, key="inject", bind="query-params",
                                     help="the mission starts calm; press 'Inject the fault now' at the moment you "
                                          "choose: it starts at the instant on screen")
        c.follow = st.toggle("Follow the present", value=True, key="follow", bind="query-params",
                             help=f"plots show the last {FOLLOW_S // 60} minutes and the twin's {60} s forecast "
                                  "ahead; off: the whole mission so far")
    return c
