"""AppTest of every page through app.py's st.navigation, each test on its own DuckDB file.

AppTest has no clock, so the live scenario is advanced by calling the session's step function
(``LiveSession.advance``, what the page's fragment calls every tick) and rerunning the script.
"""
import json
import re
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from streamlit.testing.v1 import AppTest

from oddit.detect.calibration import recommendation
from oddit.detect.recommend import recommended_twin
from oddit.sim.instruments import APP_WORLD
from oddit.sim.scenario import valid_disturbances
from oddit.eval.store import RunRecord, Store
from oddit.vessels import VESSELS

ROOT = Path(__file__).resolve().parents[1]
APP = str(ROOT / "app.py")
PAGES = ["views/home.py", "views/live.py", "views/experiments.py", "views/compare.py", "views/twins.py"]
ALARM = "the twin expects abnormal motion within the next"
WARNED = "Warned before the vessel left its normal motion?"


@pytest.fixture
def db(tmp_path, monkeypatch):
    path = tmp_path / "app.duckdb"
    monkeypatch.setenv("ODDIT_DB", str(path))
    monkeypatch.setenv("ODDIT_JOBS_WORKERS", "1")
    return path


def _page(page: str, params: dict | None = None) -> AppTest:
    at = AppTest.from_file(APP, default_timeout=240)
    for k, v in (params or {}).items():
        at.query_params[k] = v
    at.switch_page(page)
    return at.run()


def _click_at_clock(at: AppTest, key: str, k: int) -> AppTest:
    """The browser's click on the instant button ``key`` with the clock on screen at ``k`` samples: what
    ``livepage.instant``'s listener (a custom component, which AppTest does not run) sends."""
    from streamlit.components.v2.bidi_component.main import _make_trigger_id

    [listener] = [n for n in at.main if getattr(n, "type", None) == "bidi_component"]
    states = at._tree.get_widget_states()
    trigger = states.widgets.add()
    trigger.id = _make_trigger_id(listener.proto.id, "events")
    trigger.json_trigger_value = json.dumps([{"event": "clicked", "value": {"key": key, "k": int(k)}}])
    return at._run(states)


def _ok(at: AppTest) -> None:
    assert not at.exception, [e.message for e in at.exception]


def _figure(at: AppTest, title: str) -> dict:
    titles = []
    for chart in at.get("plotly_chart"):
        spec = json.loads(chart.proto.spec)
        titles.append(spec.get("layout", {}).get("title", {}).get("text"))
        if titles[-1] == title:
            return spec
    raise AssertionError(f"no plotly chart titled {title!r} on the page; there are {titles}")


def _visible_text(at: AppTest) -> str:
    """Every text element the page shows (titles, markdown, captions, alerts)."""
    kinds = ("title", "header", "subheader", "markdown", "caption", "info", "warning", "success", "error")
    return "\n".join(str(e.value) for k in kinds for e in getattr(at, k))


@pytest.mark.parametrize("page", PAGES)
def test_every_page_renders(db, page):
    at = _page(page)
    _ok(at)
    assert at.title and not at.error, [e.value for e in at.error]
    assert db.exists() or page in ("views/home.py", "views/live.py", "views/twins.py")
    text = _visible_text(at)                    # no server path on any page
    assert str(ROOT) not in text and str(db.parent) not in text and "/tmp/" not in text


def test_the_replay_intro_names_no_server_path(db, tmp_path, monkeypatch):
    monkeypatch.setenv("ODDIT_UPLOADS", str(tmp_path / "no-logs-yet"))
    at = _page("views/live.py", {"source": "Replay a log"})
    _ok(at)
    text = _visible_text(at)
    assert "Replay a log" in text and str(ROOT) not in text and str(db.parent) not in text


def test_live_offers_only_valid_combinations(db):
    at = _page("views/live.py")
    _ok(at)
    for vessel in sorted(VESSELS):
        at.selectbox(key="vessel").set_value(vessel).run()
        _ok(at)
        maneuvers = at.selectbox(key="maneuver").options
        assert maneuvers == list(VESSELS[vessel].maneuvers)
        for maneuver in maneuvers:
            at.selectbox(key="maneuver").set_value(maneuver).run()
            _ok(at)
            offered = [o.split()[0].replace("ocean-current", "current") for o in at.selectbox(key="disturbance").options]
            assert tuple(offered) == valid_disturbances(vessel, maneuver)
            assert all(vessel in opt for opt in at.selectbox(key="twin").options)


def test_live_realistic_world_offers_its_own_twins_only(db):
    at = _page("views/live.py", {"vessel": "otter", "maneuver": "waypoint", "world": "realistic",
                                 "disturbance": "thruster", "seed": "3"})
    _ok(at)
    live = at.session_state["live"]
    assert live.scenario.world == "realistic" and live.twin.world == "realistic"
    assert live.scenario.disturbance.kind == "thruster"
    assert at.selectbox(key="twin").options and all(o.endswith("-realistic") for o in at.selectbox(key="twin").options)
    assert any("realistic world" in c.value for c in at.caption)


def test_live_opens_in_the_realistic_world_and_names_a_missing_twin(db, tmp_path, monkeypatch):
    """A link without world= plays APP_WORLD with its twin; a vessel without one of that world says so."""
    at = _page("views/live.py", {"vessel": "mariner", "maneuver": "waypoint", "disturbance": "sensor", "seed": "1"})
    _ok(at)
    live = at.session_state["live"]
    assert APP_WORLD == "realistic" and at.radio(key="world").value == APP_WORLD
    assert live.scenario.world == APP_WORLD and live.twin.world == APP_WORLD
    import shutil
    monkeypatch.setenv("ODDIT_TWINS", str(tmp_path / "twins"))
    shutil.copytree(ROOT / "data" / "twins" / "container-zigzag-quick", tmp_path / "twins" / "container-zigzag-quick")
    none = _page("views/live.py", {"vessel": "container", "maneuver": "zigzag"})
    _ok(none)
    assert any("No twin of the realistic world is installed for" in e.value for e in none.error)
    paper = _page("views/live.py", {"vessel": "container", "maneuver": "zigzag", "world": "paper"})
    _ok(paper)
    assert not paper.error and paper.session_state["live"].twin.world == "paper"


def test_live_seeded_scenario_alarms_inside_the_window_and_saves(db):
    at = _page("views/live.py", {"world": "paper", "vessel": "otter", "maneuver": "waypoint", "disturbance": "current",
                                 "vc": "1.0", "random_onset": "false", "onset": "600", "seed": "3"})
    _ok(at)
    live = at.session_state["live"]
    assert live.scenario.disturbance.kind == "current" and live.onset == 600.0
    assert "t = 0 s" in " ".join(m.value for m in at.markdown)
    while live.first_alarm() is None and not live.done:        # the page's step function, a tick at a time
        live.advance(20)
    assert live.first_alarm() is not None, "no alarm in the disturbance window"
    live.rewind(int((live.mission["t"] <= live.first_alarm()).sum()))    # the first alarm second: a warning
    at.run()
    _ok(at)
    assert any(e.value.startswith("Warning: " + ALARM) for e in at.warning), "no warning at the first alarm"
    for _ in range(60):                 # the ladder: an alarm once the warning has held 10 s
        if live.alert().level == "alarm":
            break
        live.advance(1)
    at.run()
    _ok(at)
    assert any(e.value.startswith("Alarm: " + ALARM) for e in at.error), "no alarm banner while the twin alarms"
    shapes = _figure(at, "The twin's score and forecast, on one time axis")["layout"].get("shapes", [])
    [threshold] = [s for s in shapes if s.get("name") == "threshold"]
    assert threshold["y0"] == pytest.approx(live.threshold) and live.decision.rule == "calibrated"
    window = [s for s in shapes if s.get("name") == "disturbance active"]
    alarms = [s for s in shapes if s.get("name") == "alarm episode"]
    assert window and alarms, shapes
    fa = live.first_alarm()
    assert window[0]["x0"] <= fa <= window[0]["x1"]
    assert any(a["x0"] <= fa <= a["x1"] for a in alarms), "the first alarm in the window is not marked"
    # the recommended detector alarms by default, and the page says which and why
    rec = recommendation(live.twin_path)["detector"]
    assert live.detector.name == rec and any(f"Alarms come from {rec}: validation AUROC" in c.value for c in at.caption)
    # paused: the run's metrics, then Save run writes the paper's four and the recommended to this test's database
    [save] = [b for b in at.button if b.label == "Save run"]
    save.click().run()
    _ok(at)
    with Store(db) as st:
        runs = st.runs()
        assert len(runs) == 10 and runs["experiment_id"].isna().all()              # 5 detectors x 2 rules
        assert set(runs.detector) == {"oddit", "dtm-r", "dtm-e", "reactive", rec} and set(runs["mode"]) == {"causal"}
        assert set(runs["rule"]) == {"calibrated", "paper"}
        shown = int(runs.loc[(runs.detector == rec) & (runs["rule"] == "calibrated"), "run_id"].iloc[0])
        assert len(st.trace(shown)) > 0 and st.runs_with_traces(runs["run_id"]) == set(
            runs.loc[runs.detector.isin(["oddit", rec]), "run_id"])        # the paper's ODDIT and the shown one
        m = st.metrics(run_ids=[shown]).set_index("name")["value"]
        assert m["partial"] == 1.0 and m["run_end_t"] == live.t and m["recommended"] == 1.0   # saved while paused
    assert any(f"run {shown} is the run you played ({rec}, calibrated rule, causal" in s.value for s in at.success)
    # Save is idempotent: the button is off for this instant (the page also refuses a second save of it)
    [save] = [b for b in at.button if b.label == "Save run"]
    assert save.disabled and any("Saved with" in s.value and "paused" in s.value for s in at.success)
    at.run()
    assert len(Store(db).runs()) == 10
    oddit = shown
    # Compare, opened by the page's link ?run=N: that run first, named, with seed and onset; no server paths
    cmp = _page("views/compare.py", {"run": str(oddit)})
    _ok(cmp)
    assert any(f"Run {oddit} (from the link" in i.value and "seed 3" in i.value for i in cmp.info), \
        [i.value for i in cmp.info]
    table = cmp.dataframe[0].value
    assert int(table["run_id"].iloc[0]) == oddit and bool(table["linked"].iloc[0])
    assert {"seed", "onset", "saved"} <= set(table.columns) and table["onset"].iloc[0] == 600.0
    assert not table["twin"].astype(str).str.contains("/").any()


def test_a_saved_run_is_the_record_of_what_was_played(db):
    """Played under the paper rule with the paper's ODDIT: the run the page names (and links) is the
    paper rule's ODDIT record, not the calibrated one beside it."""
    at = _page("views/live.py", {"world": "paper", "vessel": "otter", "maneuver": "waypoint", "disturbance": "current",
                                 "vc": "1.0", "random_onset": "false", "onset": "300", "seed": "3", "rule": "paper",
                                 "detector": "oddit"})
    at.session_state["live"].advance(400)
    at.run()
    [save] = [b for b in at.button if b.label == "Save run"]
    save.click().run()
    _ok(at)
    [msg] = [s.value for s in at.success if "is the run you played" in s.value]
    played = int(re.search(r"run (\d+) is the run you played \(oddit, paper rule, causal", msg).group(1))
    with Store(db) as st:
        runs = st.runs().set_index("run_id")
    assert (runs.loc[played, "detector"], runs.loc[played, "rule"], runs.loc[played, "mode"]) == ("oddit", "paper", "causal")
    assert set(runs["rule"]) == {"paper", "calibrated"}               # both were stored; the link names the played one


def test_live_step_moves_on_without_scoring_every_detector(db):
    """Step redraws the twin's own scores only; the run's metrics (all detectors, both rules) come on
    request, on Pause or at the end."""
    at = _page("views/live.py", {"world": "paper",
                                 "vessel": "otter", "maneuver": "waypoint", "disturbance": "current", "vc": "1.0",
                                 "random_onset": "false", "onset": "300", "seed": "3"})
    at.session_state["live"].advance(100)
    [step] = [b for b in at.button if b.label == "Step"]
    step.click().run()
    _ok(at)
    assert at.session_state["live"].k == 110 and at.session_state["result"] is None
    labels = {m.label for m in at.metric}
    assert "Detection delay" not in labels and WARNED in _debrief(at)     # the debrief, not every detector
    [score] = [b for b in at.button if b.label == "Score the run so far"]
    score.click().run()                  # 110 s: too short for the residual detectors, and the page says so
    _ok(at)
    assert any("cannot be scored yet" in i.value and "W + H = 120 s" in i.value for i in at.info)
    at.session_state["live"].advance(100)
    [step] = [b for b in at.button if b.label == "Step"]
    step.click().run()
    [score] = [b for b in at.button if b.label == "Score the run so far"]
    score.click().run()
    _ok(at)
    assert at.session_state["result"] is not None and {m.label for m in at.metric} >= {"Detection delay",
                                                                                        "False alarms / h"}


def test_live_bad_link_values_are_named(db):
    at = _page("views/live.py", {"world": "paper",
                                 "vessel": "mariner", "maneuver": "waypoint", "disturbance": "current",
                                 "sigma": "99", "seed": "-5"})
    _ok(at)
    [note] = [c.value for c in at.caption if c.value.startswith("From the link")]
    assert "disturbance=current is not possible here; showing disturbance=sensor" in note
    assert "sigma=99" in note and "seed=-5 is not possible here; showing seed=0" in note
    good = _page("views/live.py", {"world": "paper",
                                   "vessel": "otter", "disturbance": "current", "vc": "1.0", "seed": "3"})
    assert not [c for c in good.caption if c.value.startswith("From the link")]


def test_live_bad_link_parameters_fall_back(db):
    at = _page("views/live.py", {"world": "paper",
                                 "vessel": "submarine", "maneuver": "zigzag", "disturbance": "current",
                                 "twin": "otter-waypoint", "speed": "1000x"})
    _ok(at)
    assert at.selectbox(key="vessel").value == "remus100"
    assert at.session_state["live"].twin.vessel == "remus100"
    at = _page("views/live.py", {"world": "paper",
                                 "vessel": "mariner", "disturbance": "current", "twin": "otter-waypoint"})
    _ok(at)
    assert at.selectbox(key="disturbance").value in valid_disturbances("mariner", at.selectbox(key="maneuver").value)
    assert at.session_state["live"].twin.vessel == "mariner"


def test_live_out_of_range_link_numbers_are_refused(db):
    at = _page("views/live.py", {"world": "paper",
                                 "vessel": "otter", "disturbance": "sensor", "sigma": "99", "seed": "-5"})
    _ok(at)
    sigma = at.number_input(key="sigma").value
    assert 0.5 <= sigma <= 10.0 and at.number_input(key="seed").value >= 0
    assert at.session_state["live"].scenario.disturbance.magnitude == sigma


def test_live_impossible_onset_is_explained(db):
    at = _page("views/live.py", {"world": "paper", "vessel": "mariner", "maneuver": "zigzag", "disturbance": "actuator",
                                 "random_onset": "false", "onset": "3000"})
    _ok(at)
    assert any("not possible" in e.value and "valid onsets are 0 to 1080 s" in e.value for e in at.error), \
        [e.value for e in at.error]


def test_live_accepts_an_onset_past_the_estimated_end(db):
    """Otter seed 0 reaches its last waypoint at about 1560 s; an onset of 1000 s is valid (it was refused
    as 'after about 920 s' by a length estimate), and the window is in the mission."""
    at = _page("views/live.py", {"world": "paper", "vessel": "otter", "maneuver": "waypoint", "disturbance": "current",
                                 "vc": "1.0", "random_onset": "false", "onset": "1000", "seed": "0"})
    _ok(at)
    assert not at.error, [e.value for e in at.error]
    live = at.session_state["live"]
    assert live.onset == 1000.0 and live.mission.loc[live.mission["ood"] == 1, "t"].min() == 1000.0


def test_live_mss_closed_loop_from_a_link(db):
    """?fidelity=mss runs the MSS closed loop (the scenario says so) and warns that the shipped twin was
    trained on the robust one."""
    at = _page("views/live.py", {"world": "paper", "vessel": "npsauv", "maneuver": "waypoint", "disturbance": "sensor",
                                 "fidelity": "mss", "seed": "2"})
    _ok(at)
    live = at.session_state["live"]
    assert live.scenario.fidelity == "mss" and live.scenario.vertical_current() == 0.1
    assert any("trained on missions of the robust closed loop" in w.value for w in at.warning), \
        [w.value for w in at.warning]
    robust = _page("views/live.py", {"world": "paper",
                                     "vessel": "npsauv", "maneuver": "waypoint", "disturbance": "sensor", "seed": "2"})
    assert robust.session_state["live"].scenario.fidelity == "robust"
    assert not any("closed loop" in w.value for w in robust.warning)


def _record(experiment_id, mission, detector, n=120):
    t = np.arange(n, dtype=float)
    trace = pd.DataFrame({"t": t, "score": np.linspace(0, 2, n), "threshold": 1.0, "alarm": (t > 70).astype(int),
                          "ood": (t >= 60).astype(int)})
    return RunRecord(experiment_id, mission, "otter", "waypoint", "current", 1.0, detector, "causal",
                     "data/twins/otter-waypoint-quick", "quick", mission, {"vessel": "otter"},
                     metrics={"auroc": 0.9, "tnr_at_tpr95": 0.5, "lead": 4.0, "delay": 11.0,
                              "false_alarms_per_hour": 0.0, "detected": 1.0},
                     events=[{"onset": 60.0, "end": 119.0, "first_alarm": 71.0, "delay": 11.0, "lead": 4.0,
                              "detected": True}], trace=trace if detector == "oddit" else None)


def test_compare_follows_the_link_and_explains_unknown_ids(db):
    with Store(db) as st:
        live_ids = st.save_runs([_record(None, 0, "oddit"), _record(None, 0, "reactive")])
        exp = st.create_experiment("sweep from a test", "sweep", {})
        st.save_runs([_record(exp, m, d) for m in range(3) for d in ("oddit", "reactive")])
        st.finish_experiment(exp)
    at = _page("views/compare.py")                      # default: the live runs
    _ok(at)
    assert at.selectbox(key="experiment").value == 0
    shown = at.dataframe[0].value
    assert sorted(shown["run_id"]) == sorted(live_ids) and set(shown["detector"]) == {"oddit", "reactive"}
    assert [b.label for b in at.get("download_button")][:1] == ["Download runs as CSV"]
    at = _page("views/compare.py", {"experiment": str(exp), "run": "3"})
    _ok(at)
    assert at.selectbox(key="experiment").value == exp and len(at.dataframe[0].value) == 6
    titles = [json.loads(c.proto.spec)["layout"].get("title", {}).get("text", "") for c in at.get("plotly_chart")]
    # the boxplot names the detectors it shows, the future-controls mode and the threshold rule
    assert any(t.startswith("auroc per mission of oddit, reactive (causal") for t in titles), titles
    at = _page("views/compare.py", {"experiment": "42"})
    _ok(at)
    assert any("No stored experiment '42'" in w.value for w in at.warning)
    assert at.selectbox(key="experiment").value == 0


def test_twins_page_lists_a_twin_the_moment_its_training_ends(db, tmp_path, monkeypatch):
    import shutil

    from appkit import get_jobs
    from oddit.app.jobs import Job

    monkeypatch.setenv("ODDIT_TWINS", str(tmp_path / "twins"))
    (tmp_path / "twins").mkdir()
    at = _page("views/twins.py")
    _ok(at)
    assert at.session_state["trained_seen"] == set()
    shutil.copytree(ROOT / "data" / "twins" / "otter-waypoint-quick", tmp_path / "twins" / "otter-new")
    get_jobs()._jobs[999] = Job(999, "train", "train otter-waypoint (test)", status="done",
                                result=str(tmp_path / "twins" / "otter-new"))
    at.run()                             # the jobs fragment sees the finished job and redraws the whole page
    _ok(at)
    assert 999 in at.session_state["trained_seen"]
    assert "otter-new" in set(at.dataframe[0].value["twin"])
    assert any("it is listed above" in s.value for s in at.success)


def test_twins_page_offers_valid_training_only_and_trains_in_background(db, tmp_path, monkeypatch):
    at = _page("views/twins.py")
    _ok(at)
    assert set(at.dataframe[0].value["twin"]) >= {"otter-waypoint-quick", "remus100-zigzag-standard"}
    for vessel in sorted(VESSELS):
        at.selectbox(key="train_vessel").set_value(vessel).run()
        assert at.selectbox(key="train_maneuver").options == list(VESSELS[vessel].maneuvers)
    at.selectbox(key="train_vessel").set_value("otter").run()
    train = [b for b in at.button if b.label == "Train"][0]
    at.text_input(key="train_name").set_value("Bad Name!")
    train.click().run()
    _ok(at)
    assert any("lower-case letters" in e.value for e in at.error)
    at.text_input(key="train_name").set_value("otter-waypoint-quick")
    [b for b in at.button if b.label == "Train"][0].click().run()
    assert any("exists already" in e.value for e in at.error)
    # a real (test-profile) training job into a temporary twins folder; the form opens in the app's world,
    # and this job trains in the paper one, whose missions simulate fastest
    assert at.radio(key="train_world").value == APP_WORLD
    at.radio(key="train_world").set_value("paper").run()
    monkeypatch.setenv("ODDIT_TWINS", str(tmp_path / "twins"))
    _train_test_twin(at, "train", "Train", "otter-try")
    manifest = json.loads((tmp_path / "twins" / "otter-try" / "manifest.json").read_text())
    assert manifest["current"] == "unobserved" and "Vc" not in manifest["control_features"]
    assert manifest["world"] == "paper"


def _train_test_twin(at: AppTest, prefix: str, button: str, name: str, timeout_s: float = 300.0):
    """Train a test-profile twin without the measured current from the Twins page's form whose widget
    keys start with ``prefix``; returns the job once it has ended (polled with a generous limit), which
    must have succeeded."""
    at.selectbox(key=f"{prefix}_profile").set_value("test")
    at.radio(key=f"{prefix}_current").set_value("unobserved")
    at.text_input(key=f"{prefix}_name").set_value(name)
    [b for b in at.button if b.label == button][0].click().run()
    _ok(at)
    assert not at.error, [e.value for e in at.error]
    return _finished_job("train", timeout_s)


def _finished_job(kind: str, timeout_s: float = 300.0):
    """The app's first background job of ``kind``, once it has ended (polled with a generous limit), which
    must have succeeded."""
    from appkit import get_jobs

    job = next(j for j in get_jobs().jobs() if j.kind == kind)
    deadline = time.monotonic() + timeout_s
    while job.running and time.monotonic() < deadline:
        time.sleep(0.5)
    assert job.status == "done", job.error
    return job


def _by_label(widgets, label):
    return next(w for w in widgets if w.label == label)


def test_experiments_page_runs_a_sweep_in_the_background(db):
    at = _page("views/experiments.py")
    _ok(at)
    assert any("No experiment started" in c.value for c in at.caption)
    at.selectbox(key="plan").set_value("sweep").run()
    _by_label(at.selectbox, "Vessel").set_value("otter").run()
    assert _by_label(at.selectbox, "Disturbance").options == ["sensor", "gnss-jump", "gnss-drift", "current", "thruster"]
    _by_label(at.selectbox, "Disturbance").set_value("current").run()
    _by_label(at.text_input, "Values (comma separated)").set_value("0.8, x").run()
    _ok(at)
    assert any("must be numbers" in e.value for e in at.error)
    _by_label(at.text_input, "Values (comma separated)").set_value("0.8").run()
    _by_label(at.number_input, "Paths per value").set_value(1).run()
    # the cost before Start: the mission count, and minutes from the measured seconds per mission
    spm = json.loads((ROOT / "bench" / "results" / "reproduce.json").read_text())["seconds_per_mission"]
    assert any(c.value.startswith("1 mission; about 1 min") and f"{spm:.2f} s per mission" in c.value
               for c in at.caption), [c.value for c in at.caption]
    _by_label(at.multiselect, "Detectors").set_value(["oddit", "reactive"])
    _by_label(at.button, "Start").click().run()
    _ok(at)
    assert not at.error, [e.value for e in at.error]
    job = _finished_job("experiment")
    with Store(db) as st:
        runs = st.runs(experiment_id=job.result)
        assert len(runs) == 4 and set(runs.detector) == {"oddit", "reactive"} and set(runs["mode"]) == {"causal"}
        assert set(runs["rule"]) == {"calibrated", "paper"}                 # both rules by default
    # a cancelled job's card offers Resume at once (no rerun of the page needed), which stores the rest
    from appkit import get_jobs
    from oddit.eval.experiments import ExperimentSpec

    sweep = {"vessel": "otter", "maneuver": "waypoint", "disturbance": "current", "parameter": "magnitude",
             "values": [0.8], "n_paths": 1}
    stopped = get_jobs().start_experiment(ExperimentSpec("stopped", "sweep", detectors=("oddit",), sweep=sweep))
    stopped.cancel()                                    # before its first mission: nothing stored
    deadline = time.monotonic() + 300
    while stopped.running and time.monotonic() < deadline:
        time.sleep(0.2)
    assert stopped.status == "cancelled"
    at.run()
    [resume] = [b for b in at.button if b.label == "Resume" and b.key == f"resume-job-{stopped.id}"]
    resume.click().run()
    _ok(at)
    resumed = next(j for j in get_jobs().jobs() if j.label.startswith(f"resume #{stopped.result}"))
    while resumed.running and time.monotonic() < deadline:
        time.sleep(0.5)
    assert resumed.status == "done", resumed.error
    with Store(db) as st:
        assert st.experiment(stopped.result)["status"] == "done" and len(st.runs(experiment_id=stopped.result)) == 2


def test_live_recorded_mode_alarms_on_the_recorded_threshold(db):
    """Before, a recorded session plotted the causal twin's threshold and tabled another."""
    at = _page("views/live.py", {"world": "paper",
                                 "vessel": "otter", "maneuver": "waypoint", "disturbance": "current", "vc": "1.0",
                                 "mode": "recorded", "seed": "1"})
    _ok(at)
    live = at.session_state["live"]
    stored = json.loads((Path(live.twin_path) / "calibration.json").read_text())
    rec = stored["recommended"]["detector"]
    cal = stored["calibrated_1_per_hour"]["recorded"][rec]           # the default rule: calibrated
    assert live.mode == "recorded" and live.threshold == cal["threshold"] and live.decision.rule == "calibrated"
    assert live.decision.logic.to_dict() == cal["logic"] and live.detector.name == rec
    at = _page("views/live.py", {"world": "paper",
                                 "vessel": "otter", "maneuver": "waypoint", "disturbance": "current", "vc": "1.0",
                                 "mode": "recorded", "seed": "1", "rule": "paper", "detector": "oddit"})
    _ok(at)
    live = at.session_state["live"]
    assert live.threshold == stored["paper"]["recorded"]["oddit"]["threshold"] and live.detector.name == "oddit"
    assert live.threshold != live.twin.threshold_


def _debrief(at) -> dict[str, str]:
    """The trainer's debrief panel as {question: answer}."""
    text = " ".join(m.value for m in at.markdown if "oddit-debrief" in m.value)
    return dict(re.findall(r"<tr><td>(.*?)</td><td><b>(.*?)</b></td></tr>", text))


def test_live_trainer_mode_in_the_realistic_world(db):
    """The app's world in front of a class: a realistic sensor fault (a multiple of the GNSS noise) is
    briefed in its own unit, injected at the instant shown and debriefed."""
    at = _page("views/live.py", {"vessel": "mariner", "maneuver": "waypoint", "disturbance": "sensor",
                                 "sigma_k": "4", "seed": "3", "trainer": "true"})
    _ok(at)
    live = at.session_state["live"]
    assert (live.scenario.world, live.twin.world, live.scenario.disturbance.kind) == (APP_WORLD, APP_WORLD, "none")
    assert any("Brief." in i.value and "GNSS position noisy (4x its usual error)" in i.value for i in at.info)
    live.advance(200)
    at.run()                            # t = 199 s on screen
    assert any("class='oddit-clock' data-k='200'>t = 199 s" in m.value for m in at.markdown)   # the clock says its k
    live.advance(30)
    at.run()                            # the server draws t = 229 s, which the loaded browser has not drawn yet
    live.advance(30)                    # and a tick still being drawn when the click comes
    _click_at_clock(at, "inject_button", 200)         # the click, with the clock at t = 199 s (200 samples)
    live = at.session_state["live"]
    assert live.onset == 200.0 and (live.scenario.disturbance.kind, live.scenario.disturbance.magnitude) == ("sensor", 4.0)
    live.advance(400)
    at.session_state["running"] = True
    at.run()
    [b for b in at.button if b.label == "Pause"][0].click().run()
    _ok(at)
    assert not at.error and _debrief(at)[WARNED]
    assert not at.dataframe and not at.metric                    # tables and AUROC are the tester's


def test_live_trainer_mode_injects_the_fault_and_debriefs(db):
    """Trainer mode: the mission starts calm, the instructor's button starts the fault at the present,
    the alarm asks for an acknowledgement, the debrief says whether the twin warned first."""
    at = _page("views/live.py", {"world": "paper",
                                 "vessel": "otter", "maneuver": "waypoint", "disturbance": "current", "vc": "1.0",
                                 "seed": "3", "trainer": "true", "rule": "paper"})
    _ok(at)
    live = at.session_state["live"]
    assert live.scenario.disturbance.kind == "none" and not np.isfinite(live.onset)
    dials = [json.loads(c.proto.spec) for c in at.get("plotly_chart")
             if any(t.get("type") == "indicator" for t in json.loads(c.proto.spec)["data"])]
    assert len(dials) == 1                                                         # the bridge instruments
    assert [t["title"]["text"] for t in dials[0]["data"] if t["type"] == "indicator"] == [
        "Port prop. [rpm]", "Stbd prop. [rpm]"]
    heading = dials[0]["layout"]["annotations"][0]["text"]
    assert re.fullmatch(r"Heading \d{3}° · \d+\.\d kn", heading), heading                # a room reads knots
    assert dials[0]["layout"]["annotations"][0]["font"]["size"] >= 24
    brief = next(i.value for i in at.info if "Brief." in i.value)
    assert "current surge to 1.9 kn" in brief and "the instructor injects it" in brief and re.search(r"heading \d{3}°", brief)
    live.advance(200)
    at.run()                            # the page draws t = 199 s: the instant the instructor clicks at
    [inject] = [b for b in at.button if b.label == "Inject the fault now"]
    inject.click().run()
    _ok(at)
    live = at.session_state["live"]
    assert live.onset == 200.0 and live.scenario.disturbance.kind == "current"
    assert [b for b in at.button if b.label == "Fault injected at 200 s"][0].disabled
    while not live.alert().needs_ack and not live.done:
        live.advance(10)
    at.run()
    [ack] = [b for b in at.button if b.label == "Acknowledge"]
    assert not ack.disabled
    ack.click().run()
    _ok(at)
    assert at.session_state["live"].acks and not at.session_state["live"].alert().needs_ack
    live.advance(300)
    at.session_state["running"] = True                            # playing, then Pause: the scorecard
    at.run()
    [pause] = [b for b in at.button if b.label == "Pause"]
    pause.click().run()
    _ok(at)
    labels = _debrief(at)
    assert re.match(r"yes|no|its motion never left|its motion has not left", labels[WARNED]) and \
        labels["False alarms"].isdigit()
    assert any("How to read this" in e.label for e in at.expander)


def test_live_demo_preset_sets_the_scenario(db):
    """A demo preset fills the scenario widgets; playing it as the page does gives what the preset
    file says was measured (the twin warns first, no false alarm)."""
    from oddit.app.presets import load_presets

    presets = load_presets()
    assert {p["vessel"] for p in presets} == set(VESSELS), "a vessel without a demo preset"
    p = next(p for p in presets if p["vessel"] == "otter" and p.get("world", "paper") == APP_WORLD)
    at = _page("views/live.py")
    at.selectbox(key="preset").select(p["name"]).run()
    _ok(at)
    live = at.session_state["live"]
    assert (live.scenario.vessel, live.scenario.maneuver, live.scenario.seed) == (p["vessel"], p["maneuver"], p["seed"])
    assert live.scenario.disturbance.kind == p["disturbance"] and live.onset == p["onset"]
    live.advance(live.n)
    d = live.debrief()
    assert d.envelope == "yes" and d.false_alarms == 0 and d.lead == p["lead_s"]


def test_compare_threshold_studio_recomputes_over_stored_runs(db):
    """Three stored ODDIT runs whose score ramps 0 -> 2 over 120 s, the onset at 60 s: at threshold 1.0
    each alarms from t = 60 s (score 1.008 > 1), so recall 100 % and delay 0 s; a budget of 0 false
    alarms per hour keeps the threshold above every pre-onset score (< 1)."""
    with Store(db) as st:
        exp = st.create_experiment("studio", "sweep", {})
        st.save_runs([_record(exp, m, d) for m in range(3) for d in ("oddit", "reactive")])
        st.finish_experiment(exp)
    at = _page("views/compare.py", {"experiment": str(exp)})
    _ok(at)
    at.radio(key="studio_by").set_value("threshold").run()
    at.number_input(key="studio_threshold").set_value(1.0).run()
    _ok(at)
    m = {x.label: x.value for x in at.metric}
    assert m["Recall"] == "100 %" and m["Median delay"] == "0 s" and m["False alarms / h"] == "0.00"
    assert any("3 runs (causal), recomputed in" in c.value for c in at.caption)
    at.radio(key="studio_by").set_value("false-alarm budget").run()
    at.number_input(key="studio_budget").set_value(0.0).run()
    _ok(at)
    m = {x.label: x.value for x in at.metric}
    assert float(m["Threshold"]) >= 2 * 59 / 119 and m["False alarms / h"] == "0.00"
    assert any("cannot be replayed" in i.value for i in at.info)   # these stored scenarios are not complete


@pytest.fixture
def uploads(tmp_path, monkeypatch):
    folder = tmp_path / "uploads"
    monkeypatch.setenv("ODDIT_UPLOADS", str(folder))
    return folder


def test_live_replays_a_kept_log_with_a_chosen_twin(db, uploads):
    from oddit import logs
    from oddit.sim.scenario import Disturbance, Scenario
    from oddit.sim.simulate import simulate

    at = _page("views/live.py", {"source": "Replay a log"})
    _ok(at)
    assert any("upload one in the sidebar" in i.value for i in at.info)         # nothing kept yet: what to do
    mission = simulate([Scenario("otter", "waypoint", seed=3, duration=700.0,
                                 disturbance=Disturbance("current", 1.0, onset=300.0))])
    info = logs.save_log(mission.to_csv(index=False).encode(), "sea trial.csv")
    at = _page("views/live.py", {"source": "Replay a log", "log": info.name})
    _ok(at)
    assert not at.error, [e.value for e in at.error]
    live = at.session_state["live"]
    assert live.is_log and live.n == len(mission) and live.onset == 300.0
    assert any("log sea trial.csv" in c.value and "labelled disturbance from t = 300 s" in c.value for c in at.caption)
    from oddit.twin.installed import twins_dir
    otters = sorted(m.parent.name for m in twins_dir().glob("otter-waypoint*/manifest.json")    # every one of the
                    if json.loads(m.read_text()).get("world", "paper") == "paper")               # log's world fits it
    assert {"otter-waypoint-quick", "otter-waypoint-unobserved-quick"} <= set(otters)
    assert sorted(at.selectbox(key="twin").options) == otters
    assert at.selectbox(key="twin").options[0] == recommended_twin("otter-waypoint").name     # the best one first
    at.session_state["live"].advance(400)
    [step] = [b for b in at.button if b.label == "Step"]
    step.click().run()
    _ok(at)
    labels = {m.label: m.value for m in at.metric}
    assert {"Alarm episodes", "Detection delay", "AUROC of this run"} <= set(labels)
    assert [b for b in at.button if b.label == "Save run"][0].disabled        # a log is not an experiment run
    assert any(b.label == "Download the scores (CSV)" for b in at.get("download_button"))


def test_twins_page_trains_a_twin_on_uploaded_logs(db, uploads, tmp_path, monkeypatch):
    from oddit import logs
    from oddit.sim.scenario import Scenario
    from oddit.sim.simulate import simulate

    calm = logs.save_log(simulate([Scenario("otter", "waypoint", seed=s, duration=400.0) for s in (5, 6)])
                         .to_csv(index=False).encode(), "calm.csv")
    at = _page("views/twins.py")
    _ok(at)
    monkeypatch.setenv("ODDIT_TWINS", str(tmp_path / "twins"))
    at.multiselect(key="log_pick").set_value([calm.name]).run()
    assert "on uploaded logs" in _train_test_twin(at, "log", "Train on the logs", "otter-trial").label
    manifest = json.loads((tmp_path / "twins" / "otter-trial" / "manifest.json").read_text())
    assert manifest["trained_on"].startswith(f"uploaded logs {calm.name} (2 missions")
    assert manifest["metrics"]["train_missions"] == 2 and "Vc" not in manifest["control_features"]


def test_twins_page_trains_a_vessel_of_your_own_on_its_logs(db, uploads, tmp_path, monkeypatch):
    """A card vessel's logs kept with a drafted card (oddit.logs.save_card_logs), trained from the page in
    the background, listed with its validation hours and false alarms."""
    from oddit import logs
    from oddit.sim.scenario import free_scenario
    from oddit.sim.simulate import simulate

    runs = simulate([free_scenario("mariner", "zigzag", seed=700 + k, duration=600.0, world="realistic")
                     for k in range(3)])
    files = [(f"trial{k}.csv", g.drop(columns=["mission"]).rename(columns={"psi": "heading", "delta_r": "rudder"})
              .to_csv(index=False).encode()) for k, (_, g) in enumerate(runs.groupby("mission"))]
    from oddit.errors import DataError

    with pytest.raises(DataError, match="trial9.csv"):                          # a refused file keeps nothing
        logs.save_card_logs([*files, ("trial9.csv", b"t,heading\n0,0\n")], name="my-ship")
    assert not logs.card_vessels()
    card, folder, notes = logs.save_card_logs(files, name="my-ship")
    assert card.columns["psi"] == "heading" and card.columns["delta_r"] == "rudder"
    assert any("card drafted from trial0.csv" in n for n in notes)
    at = _page("views/twins.py")
    _ok(at)
    assert at.selectbox(key="card_pick").value == "my-ship"
    # the drafted card corrected in the form: the length (the drafter cannot know it), saved once every log reads
    at.number_input(key="card_length_my-ship").set_value(160.0)
    [b for b in at.button if b.label == "Save the card"][0].click().run()
    _ok(at)
    assert not at.error, [e.value for e in at.error]
    assert logs.card_vessels()[0][0].length_m == 160.0
    assert any("card saved" in c.value for c in at.caption)
    from dataclasses import replace

    from oddit.errors import DataError
    wrong = replace(logs.card_vessels()[0][0], columns={**card.columns, "u": "speed"})    # no such column in the logs
    with pytest.raises(DataError, match="trial0.csv"):
        logs.replace_card(wrong)
    assert logs.card_vessels()[0][0].columns["u"] == card.columns["u"]                 # refused: the card kept
    monkeypatch.setenv("ODDIT_TWINS", str(tmp_path / "twins"))
    at.selectbox(key="card_profile").set_value("test")
    at.text_input(key="card_name").set_value("my-ship-try")
    [b for b in at.button if b.label == "Train on its logs"][0].click().run()
    _ok(at)
    assert not at.error, [e.value for e in at.error]
    job = _finished_job("train", 600.0)
    assert "on its own logs" in job.label
    man = json.loads((tmp_path / "twins" / "my-ship-try" / "manifest.json").read_text())
    assert man["card"]["name"] == "my-ship" and "2 training mission(s)" in man["trained_on"]
    at = _page("views/twins.py")
    _ok(at)
    table = at.dataframe[0].value
    row = table[table["twin"] == "my-ship-try"].iloc[0]
    # 10 min of validation is too short for the budget: all three trials are validated out of fold (cross-fitted)
    assert row["vessel"] == "my-ship" and row["validation h"] == pytest.approx(3 * 600 / 3600, abs=0.01)
    assert row["validation FA/h"] >= 0
    # the card vessel's log replayed on the Live twin with its card twin, a GNSS fault injected at the instant shown
    name = f"{logs.CARD_LOG}my-ship/trial2.csv"
    assert name in logs.card_logs()
    at = _page("views/live.py", {"source": "Replay a log", "log": name, "log_fault": "gnss-noise"})
    _ok(at)
    assert not at.error, [e.value for e in at.error]
    live = at.session_state["live"]
    assert live.is_log and live.twin.card is not None and live.twin.card.name == "my-ship"
    assert live.twin.card.length_m == 160.0                               # trained with the corrected card
    assert at.selectbox(key="twin").options == ["my-ship-try"]
    assert any("my-ship (your vessel card" in c.value for c in at.caption)
    before = live.mission[["x_meas", "y_meas"]].to_numpy().copy()
    live.advance(200)
    at.run()                                                                 # drawn at t = 199 s
    [inject] = [b for b in at.button if b.label == "Inject the fault now"]
    inject.click().run()
    _ok(at)
    live = at.session_state["live"]
    assert live.onset == pytest.approx(live.t + 1.0) and live.injected[0] == "gnss-noise"
    after = live.mission[["x_meas", "y_meas"]].to_numpy()
    k = live.k                                                               # rows revealed: untouched
    np.testing.assert_array_equal(after[:k], before[:k])
    assert (live.mission["ood"].iloc[k:] == 1).all() and (live.mission["ood"].iloc[:k] == 0).all()
    moved = np.hypot(*(after[k:] - before[k:]).T)               # sigma 0.1 L on each axis: median 1.18 sigma
    assert np.median(moved) == pytest.approx(0.1 * live.twin.card.length_m * np.sqrt(2 * np.log(2)), rel=0.15)
    assert [b for b in at.button if b.label.startswith("Fault injected at")]
