"""Experiments: start the paper's RQ1–RQ4 or a custom sweep in the background, watch it, cancel or resume it."""
from __future__ import annotations

from pathlib import Path

import pandas as pd
import streamlit as st

import appkit
from oddit.detect import registry as R
from oddit.detect.decision import RULES
from oddit.errors import OdditError
from oddit.eval.experiments import DEFAULT_DETECTORS, SWEEP_PARAMETERS, ExperimentSpec, plan_tasks, plan_vessels
from oddit.sim.instruments import APP_WORLD, WORLDS
from oddit.sim.scenario import magnitude_of, valid_disturbances
from oddit.twin.installed import installed_twins, profile_twins
from oddit.vessels import VESSELS

PLAN_LABEL = {"rq1": "RQ1 sensor noise (sigma 2..8 m)", "rq2": "RQ2 actuator fault (zigzag, 40/45/50 deg)",
              "rq3": "RQ3 ocean-current spike", "rq4": "RQ4 ODDIT vs DTM-R vs DTM-E vs reactive (RQ1–RQ3 data)",
              "sweep": "Custom sweep over one scenario parameter"}
SWEEP_DEFAULTS = {"magnitude": "0.5, 1, 2, 4, 6, 8, 10", "onset": "200, 400, 600, 800", "Vc": "0.55, 0.65, 0.8, 1.0"}

st.title("Experiments")
st.caption("Runs go to a background worker: this page, and everyone else's, stays usable. Results land in the "
           "results database and open in *Compare runs*.")

plan = st.selectbox("Plan", list(PLAN_LABEL), format_func=PLAN_LABEL.get, key="plan")
c = st.columns(3)
name = c[0].text_input("Name", value=f"{plan} from the app", max_chars=80)
RECOMMENDED_TWINS = "recommended"
profiles = [RECOMMENDED_TWINS, *sorted({m["profile"]["name"] for _, m in installed_twins() if m})]
profile = c[1].selectbox("Twins", profiles, help="recommended: for each vessel and manoeuvre the installed twin "
                                                "validation ranks best; a profile: its installed twins, the best "
                                                "ones where it has none")
seed = int(c[2].number_input("Seed", 0, 1_000_000, 0))
world = st.radio("World", list(WORLDS), index=WORLDS.index(APP_WORLD), horizontal=True, key="world",
                 help="paper: the paper's clean world; realistic: every logged value through the vessel's instruments, "
                      "a random-walk current, wind on the surface vessels, faults inside the normal range "
                      "(docs/simulator.md). The twins must be "
                      "of the same world")
c = st.columns(3)
OFFERED = [*R.GROUPS, R.RECOMMENDED, *R.expand(R.GROUPS)]
detectors = c[0].multiselect("Detectors", OFFERED, default=list(DEFAULT_DETECTORS),
                             help=f"detectors and groups: {R.RECOMMENDED} = each twin's own, chosen on its validation "
                                  f"missions; {', '.join(R.GROUPS)} stand for several. A detector is {R.grammar()} "
                                  "(docs/detectors.md)")
modes = c[1].multiselect("Future controls", ["causal", "recorded"], default=["causal"])
rules = c[2].multiselect("Threshold rules", list(RULES), default=list(RULES),
                         help="calibrated: threshold and alarm logic fitted on validation missions for 1 false alarm "
                              "per hour (the headline); paper: mean + 3 std of the training errors")

sweep = None
if plan == "sweep":
    c = st.columns(4)
    vessel = c[0].selectbox("Vessel", sorted(VESSELS), format_func=lambda n: VESSELS[n].title)
    maneuver = c[1].selectbox("Manoeuvre", VESSELS[vessel].maneuvers)
    kinds = [k for k in valid_disturbances(vessel, maneuver) if magnitude_of(k, world) is not None]   # swept kinds
    kind = c[2].selectbox("Disturbance", kinds)
    params = [p for p in SWEEP_PARAMETERS if p != "Vc" or VESSELS[vessel].supports_current]
    parameter = c[3].selectbox("Parameter", params, help="magnitude: sigma [m] / rudder angle [deg] / current [m/s]")
    c = st.columns([3, 1])
    text = c[0].text_input("Values (comma separated)", SWEEP_DEFAULTS[parameter])
    n_paths = int(c[1].number_input("Paths per value", 1, 20, 3))
    try:
        values = [float(x) for x in text.replace(";", ",").split(",") if x.strip()]
    except ValueError:
        st.error(f"Values must be numbers separated by commas, like {SWEEP_DEFAULTS[parameter]}")
        st.stop()
    sweep = {"vessel": vessel, "maneuver": maneuver, "disturbance": kind, "parameter": parameter,
             "values": values, "n_paths": n_paths}
    vessels: tuple[str, ...] = (vessel,)
    n_test, zz, currents = 10, 3, ["observed"]
else:
    ok = list(plan_vessels(plan))
    vessels = tuple(st.multiselect("Vessels", ok, default=ok, format_func=lambda n: VESSELS[n].title))
    c = st.columns(3)
    n_test = int(c[0].number_input("Test paths per vessel (RQ1/RQ3)", 1, 50, 10))
    zz = int(c[1].number_input("Fault runs per angle pair (RQ2)", 1, 10, 3))
    currents = c[2].multiselect("RQ3 twins", ["observed", "unobserved"], default=["observed", "unobserved"],
                                disabled=plan not in ("rq3", "rq4"),
                                help="observed: the twin reads the measured current Vc (the paper's); unobserved: "
                                     "the <vessel>-waypoint-unobserved twin, which must notice the current itself")

# The installed twins of the chosen profile (the spec names them, so a stored experiment says what it used).
# RQ3 runs both current variants: the twin that reads the measured current and the one that does not.
twins = {} if profile == RECOMMENDED_TWINS else {k: str(p) for k, p in profile_twins(profile, world=world).items()}
SECONDS_PER_MISSION = appkit.measured_seconds_per_mission()   # bench/results/reproduce.json, 2 modes, 2 rules
spec = ExperimentSpec(name.strip() or plan, plan, vessels=vessels, detectors=tuple(detectors),
                      modes=tuple(modes), seed=seed, n_test=n_test, zigzag_tests=zz, twins=twins, sweep=sweep,
                      rules=tuple(r for r in RULES if r in rules),
                      currents=tuple(c for c in ("observed", "unobserved") if c in currents) or ("observed",),
                      world=world)
problem = OdditError("this choice makes no missions (no installed twin for any of them)")
try:
    tasks = plan_tasks(spec)
except OdditError as e:
    tasks, problem = [], e          # Start below says what is wrong
if tasks:
    n_missions = len(tasks)
    est = "" if SECONDS_PER_MISSION is None else (
        f"; about {max(1, round(n_missions * SECONDS_PER_MISSION * max(len(modes), 1) / 2 / 60))} min on this machine "
        f"({SECONDS_PER_MISSION:.2f} s per mission measured for the full reproduction with 2 modes, scaled to "
        f"{max(len(modes), 1)} mode{'s' if len(modes) > 1 else ''})")
    st.caption(f"{n_missions} mission{'s' if n_missions != 1 else ''}{est}.")
if st.button("Start", type="primary",
             disabled=not detectors or not modes or not rules or (plan != "sweep" and not vessels)):
    try:
        if not tasks:
            raise problem
        missing = sorted({Path(t.twin).name for t in tasks if not Path(t.twin, "manifest.json").exists()})
        if missing:
            raise OdditError(f"no installed {profile} twin for {', '.join(missing)}; train it on the Twins page "
                             "(the -unobserved ones with 'Measured current Vc: unobserved'), or leave out that RQ3 "
                             "variant")
        job = appkit.get_jobs().start_experiment(spec)
        st.toast(f"Started job {job.id}: {job.label}")
    except OdditError as e:
        st.error(f"Cannot start: {e}")


def _resume(experiment_id: int) -> None:
    try:
        appkit.get_jobs().start_experiment(resume=experiment_id)
    except OdditError as e:
        st.session_state.resume_error = str(e)


def _open_in_compare(job, cols) -> None:
    if job.result:
        cols[1].page_link("views/compare.py", label="Compare", icon=":material/compare:",
                          query_params={"experiment": str(job.result)})
    if job.status == "cancelled" and job.result:        # stopped: its missions so far are stored, go on from there
        cols[1].button("Resume", key=f"resume-job-{job.id}", on_click=_resume, args=(int(job.result),),
                       help="run the missions this experiment has not stored yet")


@st.fragment(run_every=1.0)
def job_list() -> None:
    jobs = [j for j in appkit.get_jobs().jobs() if j.kind == "experiment"]
    st.subheader("Jobs")
    if not jobs:
        st.caption("No experiment started in this app yet.")
    for j in jobs:
        appkit.job_card(j, "{done} / {total} missions", _open_in_compare)
    if st.session_state.get("resume_error"):
        st.error(st.session_state.pop("resume_error"))


job_list()

st.subheader("Stored experiments")


@st.fragment(run_every=3.0)
def stored_table() -> None:
    """From the store itself, so a sweep started elsewhere (`oddit experiment` in a terminal) shows its
    progress here too; refreshed every few seconds."""
    try:
        exps = appkit.get_store().experiments()
    except OdditError as e:
        st.error(str(e))
        return
    if exps.empty:
        st.caption("None yet.")
        return
    st.dataframe(exps[["experiment_id", "name", "plan", "status", "n_missions", "n_runs", "last_stored", "created"]],
                 hide_index=True, width="stretch")
    for r in exps[exps.status == "running"].itertuples():
        st.caption(f"#{r.experiment_id} {r.name}: being written, {r.n_missions} missions stored so far"
                   + (f", the last at {pd.Timestamp(r.last_stored):%H:%M:%S}" if pd.notna(r.last_stored) else ""))


stored_table()
exps = appkit.get_store().experiments()
if not exps.empty:
    unfinished = exps[exps.status.isin(["partial", "cancelled", "running", "failed"])]
    running = {j.result for j in appkit.get_jobs().jobs() if j.running}
    unfinished = unfinished[~unfinished.experiment_id.isin(running)]
    if len(unfinished):
        c = st.columns([3, 1])
        rid = c[0].selectbox("Resume an unfinished experiment", unfinished.experiment_id.tolist(),
                             format_func=lambda i: f"#{i} {exps.set_index('experiment_id').loc[i, 'name']}")
        if c[1].button("Resume"):
            try:
                appkit.get_jobs().start_experiment(resume=int(rid))
            except OdditError as e:
                st.error(str(e))
