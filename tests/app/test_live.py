"""LiveSession (the Live twin page's library side) against batch scoring, on a shipped twin."""
import numpy as np
import pandas as pd
import pytest
from sklearn.metrics import roc_auc_score

from oddit.app.live import LiveSession
from oddit.detect.calibration import TwinCalibration
from oddit.detect.decision import AlarmLogic, Decision
from oddit.detect.detector import Detector, make_detector
from oddit.detect.envelope import StateEnvelope
from oddit.detect.registry import ODDIT, REACTIVE, make_scorer
from oddit.detect.scorers import Scorer, score_frame
from oddit.errors import ConfigError, DataError, TwinMismatchError
from oddit.sim.scenario import Disturbance, Scenario, generate_waypoints, make_plan
from oddit.sim.simulate import simulate
from oddit.twin import DigitalTwin
from oddit.twin.installed import twins_dir

PATH = generate_waypoints("otter", 1, seed=3)[0]          # a path whose current spike the vessel's state shows
SCENARIO = Scenario("otter", "waypoint", seed=3, duration=700.0, waypoints=PATH,
                    disturbance=Disturbance("current", 1.0, onset=300.0, duration=200.0))


@pytest.fixture(scope="module")
def twin():
    return DigitalTwin.load(twins_dir() / "otter-waypoint-quick")


def paper_oddit(twin, mode, threshold, logic=AlarmLogic(), rule="paper"):
    """The paper's ODDIT deciding at ``threshold`` with ``logic``."""
    return Detector(make_scorer(ODDIT, twin, mode)).set_decision(Decision(rule, threshold, logic))


class Given(Scorer):
    """Scores set by the test (1 inside the given spans of t, else 0), to drive alarms by hand."""

    spans: tuple = ()

    def score(self, missions, forecasts=None):
        g = self.twin.check(missions)
        rows = np.arange(self.twin.window - 1, len(g))
        t = g["t"].to_numpy()[rows]
        return score_frame(0, g, rows, sum(((t >= a) & (t <= b)).astype(float) for a, b in self.spans) + 0 * t)


def given(twin, *spans):
    sc = Given(twin, "causal")
    sc.name, sc.spans = "given", spans
    return Detector(sc).set_decision(Decision("paper", 0.5))


@pytest.mark.parametrize("mode", ["causal", "recorded"])
def test_streamed_scores_equal_batch_scores(twin, mode):
    thr = 0.4                                       # any threshold: in recorded mode the twin's is not valid
    live = LiveSession(SCENARIO, twin, mode, detector=paper_oddit(twin, mode, thr))
    assert live.status().score is None and live.forecast() is None          # nothing revealed yet
    for steps in (1, 7, 59, 3, 240, 1000):                                     # uneven ticks, then the rest
        live.advance(steps)
    assert live.done and live.advance(10) == 0
    batch = paper_oddit(twin, mode, thr).score(live.mission)
    got = live.scores
    assert np.array_equal(got["t"].to_numpy(), batch["t"].to_numpy())
    np.testing.assert_allclose(got["score"].to_numpy(), batch["score"].to_numpy(), rtol=1e-5, atol=1e-7)
    assert np.array_equal(got["alarm"].to_numpy(), batch["alarm"].to_numpy())
    assert got["t"].iat[0] == twin.window - 1 and got["t"].is_monotonic_increasing


def test_status_forecast_and_alarms(twin):
    live = LiveSession(SCENARIO, twin, "causal")
    live.advance(200)
    s = live.status()
    assert s.t == 199.0 and s.score is not None and not s.ood_now
    fc = live.forecast()
    assert list(fc["t"]) == [200.0 + i for i in range(twin.horizon)]
    assert list(fc.columns[:-1]) == list(twin.state_features)
    c = live.contributions()
    assert list(c.index) == list(twin.features) and c.sum() == pytest.approx(1.0)
    live.advance(10_000)
    fa = live.first_alarm()
    assert fa is not None and live.onset <= fa <= live.end, "the quick otter twin flags a 1 m/s current spike"
    eps = live.alarm_episodes()
    assert any(a <= fa <= b for a, b in eps)
    assert all(a <= b for a, b in eps) and all(b1 < a2 for (_, b1), (a2, _) in zip(eps, eps[1:]))
    alarms = live.scores.set_index("t")["alarm"]
    assert all(alarms.loc[a] and alarms.loc[b] for a, b in eps)
    live.reset()
    assert live.k == 0 and live.scores.empty and live.first_alarm() is None


def test_result_matches_experiment_metrics(twin):
    train = simulate(make_plan("rq1", "otter", seed=0).train[:2])
    thresholds = {(d, "causal"): make_detector(d, twin, "causal").fit(train).threshold_ for d in (ODDIT, REACTIVE)}
    before = simulate([SCENARIO])
    env = StateEnvelope("otter", margin=0.0).fit(before[before.t < 300].drop(columns="ood"))   # this mission's normal part
    cal = TwinCalibration({("paper", d, m): Decision("paper", v) for (d, m), v in thresholds.items()},
                          {}, tuple(env.lower_), tuple(env.upper_))
    live_paper = paper_oddit(twin, "causal", thresholds[(ODDIT, "causal")])
    live = LiveSession(SCENARIO, twin, "causal", twin_path="data/twins/otter-waypoint-quick", envelope=env,
                       detector=live_paper)
    live.advance(450)                                       # paused inside the disturbance window
    recs = live.result(cal, (ODDIT, REACTIVE))
    assert [r.detector for r in recs] == [ODDIT, REACTIVE] and all(r.mode == "causal" for r in recs)
    oddit, reactive = recs
    assert oddit.trace is not None and oddit.trace["t"].max() == 449.0          # only what was revealed
    assert oddit.metrics["n_rows"] == len(live.scores)
    assert oddit.experiment_id is None and oddit.twin == "data/twins/otter-waypoint-quick"
    # expectations computed here from the scores themselves, not by the code under test
    s = live.scores
    first_o = s.loc[(s.t >= live.onset) & (s.alarm == 1), "t"].min()
    react = make_detector(REACTIVE, twin, "causal").set_decision(Decision("paper", thresholds[(REACTIVE, "causal")]))
    rs = react.score(live.revealed)
    first_r = rs.loc[(rs.t >= live.onset) & (rs.alarm == 1), "t"].min()
    ev_o, ev_r = oddit.events[0], reactive.events[0]
    assert ev_o["detected"] and ev_r["detected"]                 # a 1 m/s current spike: both see it
    assert (ev_o["first_alarm"], ev_r["first_alarm"]) == (first_o, first_r)
    assert oddit.metrics["lead"] == first_r - first_o and oddit.metrics["delay"] == first_o - live.onset
    assert oddit.metrics["auroc"] == pytest.approx(roc_auc_score(s["ood"], s["score"]))
    assert np.isfinite(oddit.metrics["false_alarms_per_hour"])
    # OOD arrival: the first revealed second at or after the onset whose state is outside the bands
    X = live.revealed[list(env.features)].to_numpy()
    out = ((X < env.lower_) | (X > env.upper_)).any(axis=1) & (live.revealed["t"].to_numpy() >= live.onset)
    arrival = live.revealed["t"].to_numpy()[out][0]
    assert ev_o["arrival"] == arrival == live.arrival and ev_o["lead_before_arrival"] == arrival - first_o
    assert oddit.metrics["left_envelope"] == 1.0 and oddit.metrics["lead_before_arrival"] == arrival - first_o
    assert oddit.rule == "paper" and oddit.metrics["threshold"] == thresholds[(ODDIT, "causal")]


def test_twin_that_does_not_fit_the_scenario(twin):
    with pytest.raises(TwinMismatchError, match="twin is for vessel 'otter'.*'remus100'.*pick a remus100 twin"):
        LiveSession(Scenario("remus100", "waypoint", duration=300.0), twin)
    twin_zz = DigitalTwin.load(twins_dir() / "remus100-zigzag-quick")
    with pytest.raises(TwinMismatchError, match="trained on 'zigzag' missions.*'waypoint' mission"):
        LiveSession(Scenario("remus100", "waypoint", duration=300.0), twin_zz)


def test_a_recorded_session_alarms_on_its_own_threshold(twin):
    """The page passes the mode's stored decision: plot, banner and alarms all use it."""
    with pytest.raises(ConfigError, match="needs a detector decided for that mode"):
        LiveSession(SCENARIO, twin, "recorded")          # the causal twin's own threshold is not recorded mode's
    with pytest.raises(ConfigError, match="scores with another twin or in 'causal' mode"):
        LiveSession(SCENARIO, twin, "recorded", detector=paper_oddit(twin, "causal", 0.123))
    live = LiveSession(SCENARIO, twin, "recorded", detector=paper_oddit(twin, "recorded", 0.123))
    live.advance(200)
    s = live.scores
    assert live.status().threshold == 0.123
    assert (s["alarm"].to_numpy() == (s["score"].to_numpy() > 0.123)).all()


def test_streamed_alarms_follow_the_decisions_logic(twin):
    """A calibrated decision's on-delay looks back over earlier ticks: streamed in uneven pieces, the
    alarm equals the logic applied to the whole run's exceedances (3 of 5, worked out here)."""
    thr = float(make_scorer(ODDIT, twin).score(simulate([SCENARIO]))["score"].quantile(0.9))
    live = LiveSession(SCENARIO, twin, "causal", detector=paper_oddit(twin, "causal", thr, AlarmLogic(3, 5), "calibrated"))
    for steps in (61, 2, 3, 5, 150, 1000):
        live.advance(steps)
    s = live.scores
    above = (s["score"].to_numpy() > thr).astype(int)
    assert above.sum() > 20
    expected, on, since_end = np.zeros(len(above), dtype=int), False, 0
    for i in range(len(above)):        # no off-delay: rises at an exceedance with 3 of the last 5 since the
        if on:                         # last alarm ended, holds while above
            on = bool(above[i])
            since_end = i + 1 if not on else since_end
        else:
            on = bool(above[i]) and above[max(i - 4, since_end):i + 1].sum() >= 3
        expected[i] = on
    assert np.array_equal(s["alarm"].to_numpy(), expected) and expected.sum() < above.sum()


def test_banner_says_what_the_twin_knows_in_plain_words(twin):
    """Warming up while the window fills; an alarm says whether a disturbance has started (a threshold
    of 0 makes every second an alarm, so the one before the onset is a false alarm); after an alarm
    the message keeps what happened instead of reading 'normal'."""
    live = LiveSession(SCENARIO, twin, "causal", detector=paper_oddit(twin, "causal", 0.0))
    live.advance(20)
    b = live.banner()
    assert b.level == "warming" and f"in {twin.window - 20} s" in b.text
    live.advance(200)                                   # t = 219 s, before the onset at 300 s
    b = live.banner()
    assert b.level == "alarm" and "abnormal motion within the next 60 s" in b.text and "a false alarm" in b.text
    live.advance(150)                                   # inside the disturbance window
    b = live.banner()
    assert b.level == "alarm" and "false alarm" not in b.text and "the warning is ahead of it" in b.text
    quiet = LiveSession(SCENARIO, twin, "causal", detector=paper_oddit(twin, "causal", 1e9))
    quiet.advance(300)
    assert quiet.banner().level == "ok"
    after = LiveSession(SCENARIO, twin, "causal", detector=given(twin, (59, 80)))   # an alarm from 59 to 80 s
    after.advance(100)                                  # the alarm stopped: what happened stays said
    b = after.banner()
    assert b.level == "caution" and "the last alarm ran from t = 59 to 80 s (1 alarm episode so far)" in b.text
    assert "not acknowledged" in b.text and b.text.startswith("Back to normal")
    brief = LiveSession(SCENARIO, twin, "causal", detector=given(twin, (59, 63)))   # shorter than a warning's 10 s
    brief.advance(100)
    assert brief.banner().level == "ok" and "not acknowledged" not in brief.banner().text


def test_alert_levels_acknowledgement_and_re_annunciation(twin):
    """Threshold 0 raises the detector's alarm at the first score (t = 59 s): a warning for 10 s, then
    the alarm (69 s); unacknowledged it sounds again 30 s later; an acknowledgement silences it; a
    3-of-5 logic shows a warning before it confirms (59-60 s), and its situation (from 61 s) is a
    warning for 10 s more."""
    live = LiveSession(SCENARIO, twin, "causal", detector=paper_oddit(twin, "causal", 0.0))
    live.advance(60)
    a = live.alert()
    assert a.level == "warning" and not a.needs_ack and a.situation.start == 59.0
    assert live.banner().level == "warning" and "an alarm in 10 s if it holds" in live.banner().text
    live.advance(10)                                    # t = 69 s: the alarm
    a = live.alert()
    assert a.level == "alarm" and a.sounding and a.needs_ack and live.banner().level == "alarm"
    live.advance(30)                                    # t = 99 s: the first re-annunciation
    assert live.alert().sounding and live.situations()[0].annunciations == [69.0, 99.0]
    live.acknowledge()
    live.advance(40)
    a = live.alert()
    assert a.level == "alarm" and not a.needs_ack and not a.sounding
    assert live.situations()[0].acknowledged == 99.0 and live.situations()[0].annunciations == [69.0]
    slow = LiveSession(SCENARIO, twin, "causal", detector=paper_oddit(twin, "causal", 0.0, AlarmLogic(3, 5), "calibrated"))
    slow.advance(60)
    assert slow.alert().level == "warning" and slow.banner().level == "warning" and not len(slow.situations())
    slow.advance(2)
    assert slow.alert().level == "warning" and slow.situations()[0].start == 61.0
    slow.advance(10)
    assert slow.alert().level == "alarm"


def test_debrief_counts_false_alarms_and_the_lead(twin):
    """Scorecard, on hand-set alarms: one before the onset (false), the first true one at 320 s, and
    the vessel leaving its envelope at 360 s: warned first by 40 s."""
    live = LiveSession(SCENARIO, twin, "causal", detector=given(twin, (100, 110), (320, 400)))
    live.advance(500)
    live.arrival = 360.0
    live.acks = [330.0]
    d = live.debrief()
    assert d.false_alarms == 1 and d.first_alarm == 320.0 and d.envelope == "yes" and d.lead == 40.0
    assert d.acknowledged_after == 10.0 and d.onset == 300.0 and d.delay == 20.0
    assert [e.verdict for e in d.episodes] == ["false alarm", "the detection"] and d.disturbance == "active"
    assert dict(d.lines())["Warned before the vessel left its normal motion?"] == "yes, 40 s before"


def test_an_episode_is_counted_once(twin):
    """An alarm from 280 s running past the onset (300 s) is the detection, not also a false alarm;
    the same alarm ending before the onset is a false alarm, and the run then missed."""
    across = LiveSession(SCENARIO, twin, "causal", detector=given(twin, (280, 350)))
    across.advance(600)
    d = across.debrief()
    assert d.false_alarms == 0 and d.first_alarm == 300.0 and [e.verdict for e in d.episodes] == ["the detection"]
    early = LiveSession(SCENARIO, twin, "causal", detector=given(twin, (280, 290)))
    early.advance(600)
    d = early.debrief()
    assert d.false_alarms == 1 and d.first_alarm is None and d.disturbance == "over" and d.detection == "missed"


def test_recorded_mode_judges_a_warning_against_the_onset_it_predicts(twin):
    """With the recorded controls of the next 60 s, an alarm from 250 s foresees the onset at 300 s:
    the detection, 50 s before the onset, not a false alarm (banner and debrief agree); the causal
    twin's same alarm is a false alarm."""
    sc = Given(twin, "recorded")
    sc.name, sc.spans = "given", ((250, 290),)
    seen = LiveSession(SCENARIO, twin, "recorded", detector=Detector(sc).set_decision(Decision("paper", 0.5)))
    seen.advance(261)
    assert seen.detect_from == 240.0 and "foresees it" in seen.banner().text and "false alarm" not in seen.banner().text
    seen.advance(400)
    d = seen.debrief()
    assert d.false_alarms == 0 and d.delay == -50.0 and d.detection.startswith("50 s before the onset")
    blind = LiveSession(SCENARIO, twin, "causal", detector=given(twin, (250, 290)))
    blind.advance(261)
    assert "a false alarm" in blind.banner().text
    blind.advance(400)
    assert blind.debrief().false_alarms == 1


def test_a_run_without_a_disturbance_says_so(twin):
    calm = Scenario("otter", "waypoint", seed=3, duration=400.0, waypoints=PATH)
    live = LiveSession(calm, twin, "causal", detector=given(twin, (100, 130)))
    live.advance(1000)
    d = live.debrief()
    assert d.detection == "no disturbance" and d.envelope == "no disturbance" and d.false_alarms == 1
    assert dict(d.lines())["Detection"] == "no disturbance"


def test_the_twin_against_the_reactive_check(twin):
    """The reference alarms at 330 s, the twin at 320 s: 10 s before it; a reference at 310 s: 10 s
    after it.  Never left: the disturbance is over and the state never left its envelope."""
    for ref, words in (((330, 400), "10 s before the check on the present motion"),
                       ((310, 400), "10 s after the check on the present motion")):
        live = LiveSession(SCENARIO, twin, "causal", detector=given(twin, (320, 400)), reference=given(twin, ref))
        live.advance(600)
        live.arrival = np.nan
        d = live.debrief()
        assert d.reactive == words and d.envelope == "never left"
        assert dict(d.lines())["Warned before the vessel left its normal motion?"] == \
            "its motion never left its normal range"
    with pytest.raises(ConfigError, match="reference scores with another twin or in 'recorded' mode"):
        LiveSession(SCENARIO, twin, "causal", detector=given(twin), reference=paper_oddit(twin, "recorded", 0.5))


def test_not_back_to_normal_while_the_fault_is_active(twin):
    """An alarm from 310 to 330 s under a current spike active to 500 s: at 350 s the banner says the
    fault is still active, in a crew's words, and not 'back to normal'; after the window, it is."""
    live = LiveSession(SCENARIO, twin, "causal", detector=given(twin, (310, 330)))
    live.advance(351)
    b = live.banner()
    assert b.level == "caution" and "not back to normal" in b.text and "current surge to 1.9 kn" in b.text
    assert "150 s" in b.text                            # 500 - 350
    live.advance(200)
    assert live.banner().text.startswith("Back to normal")


def test_injected_fault_starts_now_and_keeps_the_past(twin):
    """The instructor's fault starts at the next second; the revealed past is what a fresh simulation
    of the faulted scenario gives up to then (the simulator is deterministic before the onset)."""
    calm = Scenario("otter", "waypoint", seed=3, duration=700.0, waypoints=PATH)
    live = LiveSession(calm, twin, "causal", detector=paper_oddit(twin, "causal", 0.4))
    live.advance(250)
    before = live.scores.copy()
    live.inject(Disturbance("current", 1.0, duration=200.0))
    assert live.onset == 250.0 and live.end == 450.0 and live.scenario.disturbance.kind == "current"
    fresh = simulate([Scenario("otter", "waypoint", seed=3, duration=700.0, waypoints=PATH,
                               disturbance=Disturbance("current", 1.0, onset=250.0, duration=200.0))])
    num = [c for c in fresh.columns if c != "disturbance"]
    assert np.array_equal(live.mission[num].to_numpy(), fresh[num].to_numpy())
    assert live.scores["score"].tolist() == before["score"].tolist()
    live.advance(100)
    assert live.mission["ood"].iloc[250:300].eq(1).all()
    with pytest.raises(ConfigError, match="already"):
        live.inject(Disturbance("current", 1.0))


def test_rewind_is_as_if_advanced_to_there(twin):
    """Pause stops at the instant on screen: a session rewound to k equals one advanced to k."""
    thr = 0.4
    a = LiveSession(SCENARIO, twin, "causal", detector=paper_oddit(twin, "causal", thr))
    for steps in (30, 100, 60, 60):
        a.advance(steps)
    a.rewind(215)
    b = LiveSession(SCENARIO, twin, "causal", detector=paper_oddit(twin, "causal", thr))
    b.advance(215)
    assert a.k == b.k == 215 and a.t == b.t
    assert a.scores["score"].tolist() == b.scores["score"].tolist()
    # the present's window is forecast in a batch of one either way; compared to float32 round-off
    # (BLAS kernels differ between CPUs), 1e-5 relative
    np.testing.assert_allclose(a.forecast().to_numpy(), b.forecast().to_numpy(), rtol=1e-5, atol=1e-6)
    a.rewind(190)
    b2 = LiveSession(SCENARIO, twin, "causal", detector=paper_oddit(twin, "causal", thr))
    b2.advance(190)
    assert a.scores["t"].tolist() == b2.scores["t"].tolist()
    np.testing.assert_allclose(a.forecast().to_numpy(), b2.forecast().to_numpy(), rtol=1e-5, atol=1e-6)
    a.rewind(30)                                         # before the first forecast
    assert a.k == 30 and not len(a.scores) and a.status().score is None


def _kept_log(mission, tmp_path, monkeypatch, name="log.csv"):
    from oddit import logs

    monkeypatch.setenv("ODDIT_UPLOADS", str(tmp_path / "uploads"))
    info = logs.save_log(mission.to_csv(index=False).encode(), name)
    return logs.load_log(info.name)[1]


def test_a_replayed_log_plays_as_the_scenario_it_was_simulated_from(twin, tmp_path, monkeypatch):
    """The log's path (CSV, checks, the uploads folder) changes nothing: same scores, alarms, onset and debrief."""
    sim = LiveSession(SCENARIO, twin, "causal", detector=paper_oddit(twin, "causal", 0.4))
    log = LiveSession.replay(_kept_log(sim.mission, tmp_path, monkeypatch), twin, "causal",
                             detector=paper_oddit(twin, "causal", 0.4))
    assert log.is_log and log.labelled and (log.onset, log.end) == (sim.onset, sim.end) == (300.0, 500.0)
    for steps in (50, 250, 400):
        sim.advance(steps)
        log.advance(steps)
    np.testing.assert_allclose(log.scores["score"].to_numpy(), sim.scores["score"].to_numpy(), rtol=1e-6)
    assert np.array_equal(log.scores["alarm"].to_numpy(), sim.scores["alarm"].to_numpy())
    assert log.debrief() == sim.debrief() and log.banner() == sim.banner()
    summary = log.log_summary()
    assert summary["alarm_s"] == sim.scores["alarm"].sum() and summary["delay"] == sim.first_alarm() - 300.0
    with pytest.raises(ConfigError, match="cannot be simulated again"):
        log.inject(Disturbance("current", 1.0))
    with pytest.raises(ConfigError, match="no undisturbed counterpart"):
        log.result(None, (ODDIT,))


def test_an_unlabelled_log_never_calls_an_alarm_false(twin, tmp_path, monkeypatch):
    mission = LiveSession(SCENARIO, twin, "causal").mission.drop(columns=["ood", "disturbance"])
    live = LiveSession.replay(_kept_log(mission, tmp_path, monkeypatch), twin, "causal",
                              detector=paper_oddit(twin, "causal", 0.0))          # every second an alarm
    live.advance(200)
    assert not live.labelled and not np.isfinite(live.onset)
    text = live.banner().text
    assert live.banner().level == "alarm" and "false alarm" not in text and "no labels" in text
    assert live.debrief().false_alarms is None and live.debrief().envelope == "not known"
    assert set(live.log_summary()) == {"scored_s", "alarm_s", "alarm_episodes"}


def test_a_log_that_does_not_fit_the_twin(twin, tmp_path, monkeypatch):
    mission = LiveSession(SCENARIO, twin, "causal").mission
    log = _kept_log(mission.drop(columns=["Vc", "beta_c"]), tmp_path, monkeypatch)
    with pytest.raises(TwinMismatchError, match="lacks column.*Vc"):
        LiveSession.replay(log, twin, "causal")
    remus = simulate([Scenario("remus100", "waypoint", seed=1, duration=300.0)])
    with pytest.raises(TwinMismatchError, match="the twin is for vessel 'otter' but the log is for 'remus100'"):
        LiveSession.replay(_kept_log(remus, tmp_path, monkeypatch, "r.csv"), twin, "causal")
    two = pd.concat([mission, mission.assign(mission=1)], ignore_index=True)
    two.attrs["vessel"] = "otter"
    with pytest.raises(DataError, match="one mission; the log has 2"):
        LiveSession.replay(two, twin, "causal")
