"""A twin's calibration file: fitted once by ``oddit.eval.calibrate`` (it simulates), read by
``oddit.detect.calibration`` (it never does), with the recommended detector chosen on validation."""
import json
import shutil

import numpy as np
import pytest
from sklearn.metrics import roc_auc_score

import oddit.eval.calibrate as C
import oddit.eval.missions as missions
from oddit.detect.calibration import CALIBRATION_FILE, read_calibration, recommendation
from oddit.detect.decision import AlarmLogic, Decision
from oddit.detect.detector import make_detector
from oddit.errors import ConfigError, NotCalibratedError
from oddit.sim.scenario import make_plan
from oddit.sim.simulate import simulate
from oddit.twin import DigitalTwin
from oddit.twin.installed import twins_dir

DETS = ("oddit", "dtm-r", "dtm-e", "reactive")


@pytest.fixture
def otter(tmp_path, monkeypatch):
    """A copy of the shipped quick Otter twin without its calibration, on a small plan (3 short training
    and validation paths: the statistics' path, not their size)."""
    folder = tmp_path / "otter-waypoint-quick"
    shutil.copytree(twins_dir() / "otter-waypoint-quick", folder)
    (folder / CALIBRATION_FILE).unlink(missing_ok=True)

    def plan(twin, seed):
        return make_plan("rq1", twin.vessel, seed=seed, n_train=3, n_val=1, n_val_normal=3, duration=900.0)
    monkeypatch.setattr("oddit.eval.missions._plan", plan)
    return folder, DigitalTwin.load(folder)


def _no_simulation(monkeypatch):
    monkeypatch.setattr("oddit.sim.simulate.simulate", lambda *a, **k: pytest.fail("reading simulated"))


def test_an_uncalibrated_twin_says_how_to_calibrate_it(otter):
    folder, twin = otter
    with pytest.raises(NotCalibratedError, match=f"no calibration yet.*oddit calibrate --twin {folder}"):
        read_calibration(twin, folder)


def test_paper_decisions_are_fitted_once_and_read_back(otter, monkeypatch):
    folder, twin = otter
    cal = C.calibrate(twin, folder, DETS, ("causal",), ("paper",), recommend=False)
    assert set(cal.decisions) == {("paper", d, "causal") for d in DETS}
    assert cal.decisions[("paper", "oddit", "causal")] == Decision("paper", pytest.approx(twin.threshold_))
    assert all(d.logic == AlarmLogic() for d in cal.decisions.values())      # the paper: every exceedance alarms
    calls = []
    real = C.fit_decisions
    monkeypatch.setattr(C, "fit_decisions", lambda tw, dets, modes, *a, **k: calls.append((dets, modes))
                        or real(tw, dets, modes, *a, **k))
    assert C.calibrate(twin, folder, DETS, ("causal",), ("paper",), recommend=False).decisions == cal.decisions
    assert not calls                                                           # nothing new: nothing fitted
    C.calibrate(twin, folder, ("oddit", "oddit-norm"), ("causal", "recorded"), ("paper",), recommend=False)
    assert calls == [(("oddit-norm",), ("causal",)), (("oddit", "oddit-norm"), ("recorded",))]   # only the missing
    _no_simulation(monkeypatch)
    got = read_calibration(twin, folder, ("causal", "recorded"), ("paper",), detectors=("oddit", "oddit-norm"))
    assert got.decisions[("paper", "oddit", "causal")] == cal.decisions[("paper", "oddit", "causal")]
    # normalised errors have mean 0 and spread 1 on the training plan, so mean + 3 std is 3 by construction
    assert got.decisions[("paper", "oddit-norm", "causal")].threshold == pytest.approx(3.0, abs=1e-3)
    with pytest.raises(NotCalibratedError, match="holds no paper decision of dtm-r in recorded mode.*--detectors dtm-r"):
        read_calibration(twin, folder, ("recorded",), ("paper",), detectors=("dtm-r",))
    with pytest.raises(NotCalibratedError, match="calibrated decisions"):
        read_calibration(twin, folder, ("causal",), ("calibrated",))


def test_a_retrained_twin_is_never_read_with_the_old_calibration(otter, monkeypatch):
    folder, twin = otter
    C.calibrate(twin, folder, ("oddit",), ("causal",), ("paper",), recommend=False)
    man = folder / "manifest.json"
    man.write_text(man.read_text().replace('"seed"', '"seed" ', 1))          # another manifest
    with pytest.raises(NotCalibratedError, match="belongs to another manifest"):
        read_calibration(twin, folder, ("causal",), ("paper",))
    C.calibrate(twin, folder, ("oddit",), ("causal",), ("paper",), recommend=False)     # refitted for it
    assert read_calibration(twin, folder, ("causal",), ("paper",)).detectors == ("oddit",)


def test_statistics_of_an_older_oddit_are_fitted_again_with_their_decisions(otter):
    """A file from before the current check had statistics of its own: reading it says to calibrate again,
    and calibrating fits that detector's statistics and decisions again, keeping the others'."""
    folder, twin = otter
    C.calibrate(twin, folder, ("oddit", "oddit-norm+cur"), ("causal",), ("paper",), recommend=False)
    path = folder / CALIBRATION_FILE
    saved = json.loads(path.read_text())
    assert len(saved["scorers"]["causal"]["oddit-norm+cur"]["current_state"]["worst"]) == 2
    del saved["scorers"]["causal"]["oddit-norm+cur"]["current_state"]
    saved["paper"]["causal"]["oddit-norm+cur"]["threshold"] = 123.0          # marks the old decision
    path.write_text(json.dumps(saved))
    old = read_calibration(twin, folder, ("causal",), ("paper",))
    with pytest.raises(NotCalibratedError, match="calibrate the twin again"):
        old.detector("oddit-norm+cur", twin, "causal")
    kept = old.decisions[("paper", "oddit", "causal")]
    again = C.calibrate(twin, folder, ("oddit", "oddit-norm+cur"), ("causal",), ("paper",), recommend=False)
    assert again.decisions[("paper", "oddit", "causal")] == kept
    assert again.decisions[("paper", "oddit-norm+cur", "causal")].threshold != 123.0
    assert again.detector("oddit-norm+cur", twin, "causal").scorer.check.worst_.shape == (2,)


def test_other_normal_validation_missions_refit_every_calibrated_decision(otter, monkeypatch):
    """A calibration fitted on other normal validation missions than the twin's calibration now takes (a file from
    before ``CALIBRATION_SCALE``) gets every calibrated decision it held fitted again, those of detectors the call
    did not name too, under each budget it held; the paper rule's, fitted on the training missions, stay."""
    folder, twin = otter
    first = C.calibrate(twin, folder, ("oddit", "oddit-norm"), ("causal",), ("paper", "calibrated"), recommend=False)
    C.calibrate(twin, folder, ("oddit",), ("causal",), ("calibrated",), per_hour=2.0, recommend=False)
    assert json.loads((folder / CALIBRATION_FILE).read_text())["validation_basis"] == {"folds": 1, "normal_missions": 3}

    def more(tw, seed):
        return make_plan("rq1", tw.vessel, seed=seed, n_train=3, n_val=1, n_val_normal=4, duration=900.0)
    monkeypatch.setattr("oddit.eval.missions._plan", more)
    calls = []
    real = C.fit_decisions
    monkeypatch.setattr(C, "fit_decisions", lambda tw, dets, modes, seed, rule, budget, *a, **k: calls.append((rule, budget, dets))
                        or real(tw, dets, modes, seed, rule, budget, *a, **k))
    again = C.calibrate(twin, folder, ("oddit",), ("causal",), ("paper",), recommend=False)
    assert sorted(calls) == [("calibrated", 1.0, ("oddit", "oddit-norm")), ("calibrated", 2.0, ("oddit", "oddit-norm"))]
    assert again.decisions[("paper", "oddit", "causal")] == first.decisions[("paper", "oddit", "causal")]
    saved = json.loads((folder / CALIBRATION_FILE).read_text())
    assert saved["validation_basis"] == {"folds": 1, "normal_missions": 4}
    assert set(saved["calibrated_1_per_hour"]["causal"]) == set(saved["calibrated_2_per_hour"]["causal"]) == {"oddit", "oddit-norm"}


@pytest.mark.parametrize("name", ["remus100-waypoint-unobserved-quick-realistic", "container-zigzag-quick-realistic"])
def test_a_realistic_twin_is_calibrated_on_twice_the_plans_normal_validation_missions(name):
    """The realistic world's budget is fitted on twice the plan's normal validation missions (60 paths; 16 zigzag
    runs per rudder angle): the plan's own first (the same paths, runs and seeds), then more of the validation
    stream, none a training or test mission; a paper twin on the plan's own."""
    twin = DigitalTwin.load(twins_dir() / name)
    zigzag = twin.maneuver == "zigzag"
    own = make_plan("rq2" if zigzag else "rq1", twin.vessel, seed=0, fidelity=twin.fidelity, world="realistic")
    more = missions._plan(twin, 0)
    assert len(own.validation_normal) == (32 if zigzag else 30)                 # 8 runs x 4 angles; 30 paths
    assert len(more.validation_normal) == 2 * len(own.validation_normal)
    if zigzag:                                                                  # per angle: the plan's 8 first
        per = len(more.validation_normal) // 4
        assert all(more.validation_normal[a * per:a * per + 8] == own.validation_normal[a * 8:(a + 1) * 8] for a in range(4))
    else:
        assert more.validation_normal[:30] == own.validation_normal
    seeds = {s.seed for s in more.validation_normal}
    assert len(seeds) == len(more.validation_normal)
    assert not seeds & {s.seed for s in own.train + own.test}
    assert more.train == own.train and more.validation_disturbed == own.validation_disturbed
    paper = DigitalTwin.load(twins_dir() / name.removesuffix("-realistic"))
    assert missions._plan(paper, 0).validation_normal == make_plan(
        "rq2" if zigzag else "rq1", twin.vessel, seed=0, fidelity=paper.fidelity).validation_normal


def test_scorer_statistics_come_from_the_training_plan(otter, monkeypatch):
    folder, twin = otter
    small = missions._plan(twin, 0)
    C.calibrate(twin, folder, ("oddit-norm",), ("causal",), ("paper",), recommend=False)
    stored = json.loads((folder / CALIBRATION_FILE).read_text())["scorers"]["causal"]["oddit-norm"]
    direct = make_detector("oddit-norm", twin, "causal").fit(simulate(small.train)).scorer
    np.testing.assert_allclose(stored["step_mean"], direct.step_mean_, rtol=1e-12)
    np.testing.assert_allclose(stored["step_std"], direct.step_std_, rtol=1e-12)


def test_the_recommendation_is_the_best_validation_auroc_then_recall(otter, monkeypatch):
    folder, twin = otter
    C.calibrate(twin, folder, ("oddit",), ("causal",), per_hour=2.0)     # a run at another budget comes first
    first = recommendation(folder)
    assert first["per_hour"] == 1.0                 # the choice is made at 1/h whatever budget is asked
    assert ("calibrated", "oddit", "causal") in read_calibration(twin, folder, ("causal",), ("calibrated",), 2.0,
                                                                 detectors=("oddit",)).decisions
    cal = C.calibrate(twin, folder, ("oddit",), ("causal",))
    rec = recommendation(folder)
    assert rec == first                             # chosen once: the 1/h run finds it made
    with pytest.raises(NotCalibratedError, match=r"--detectors oddit --modes causal --per-hour 3`"):
        read_calibration(twin, folder, ("causal",), ("calibrated",), 3.0, detectors=("oddit",))
    assert cal.recommended == rec["detector"] and rec["mode"] == "causal" and rec["rule"] == "calibrated"
    assert rec["candidates"] == ["oddit", "oddit-norm", "innovation", "oddit+hold", "oddit-norm+hold",
                                 "oddit-norm+pos", "oddit-norm+pos+hold"]    # no steering check on the Otter
    v = rec["validation"]
    best = max(rec["candidates"], key=lambda d: (round(v[d]["auroc"], 3), v[d]["recall"]))
    assert rec["detector"] == best
    # ODDIT's validation AUROC, recomputed here with scikit-learn on its own scores
    data = C._Missions(twin, 0)
    det = cal.detector("oddit", twin, "causal", "calibrated")
    rn, rd = (det.scorer.score(d) for d in (data.normal, data.disturbed))
    y, s = np.r_[rd["ood"], np.zeros(len(rn))], np.r_[rd["score"], rn["score"]]
    assert v["oddit"]["auroc"] == pytest.approx(roc_auc_score(y, s), abs=1e-9)
    assert "validation AUROC" in cal.why() and rec["detector"] in cal.why()


def test_choose_by_hand():
    figs = {"oddit": {"auroc": 0.9004, "recall": 1.0}, "b": {"auroc": 0.9001, "recall": 0.5},
            "c": {"auroc": 0.8996, "recall": 1.0}}
    assert C.choose(figs) == "oddit"               # 0.900 all three: recall, then the earlier candidate
    figs["b"]["recall"] = 1.0
    assert C.choose(figs) == "oddit"
    figs["c"]["auroc"] = 0.9006
    assert C.choose(figs) == "c"                   # 0.901 beats 0.900


def test_a_card_twin_is_recommended_no_detector_worse_than_chance():
    figs = {"oddit": {"auroc": 0.48, "recall": 0.0}, "response": {"auroc": 0.44, "recall": 0.22},
            "rms": {"auroc": 0.62, "recall": 0.11}}
    assert C.choose(figs, card=True) == "rms"      # recall first, but the response check ranks worse than chance
    figs["rms"]["auroc"] = 0.5
    assert C.choose(figs, card=True) == "oddit"    # none better than chance: the paper's
    assert C.choose({"response": {"auroc": 0.44, "recall": 0.22}}, card=True) == "response"


def test_bad_rule_budget_or_detector(otter):
    folder, twin = otter
    with pytest.raises(ConfigError, match="expected one of calibrated, paper"):
        C.calibrate(twin, folder, ("oddit",), rules=("quantile",))
    with pytest.raises(ConfigError, match="episodes per hour >= 0"):
        C.calibrate(twin, folder, ("oddit",), per_hour=-1)
    with pytest.raises(ConfigError, match="unknown detector 'lof'"):
        C.calibrate(twin, folder, ("lof",))
    with pytest.raises(ConfigError, match="cannot score a otter waypoint twin: the steering check runs for"):
        C.calibrate(twin, folder, ("oddit+steer",))
    (folder / CALIBRATION_FILE).write_text('{"paper": {"causal": {"oddit": {"threshold": "high"}}}}')
    with pytest.raises(NotCalibratedError):                 # a foreign file is never trusted
        read_calibration(twin, folder, ("causal",), ("paper",))


def test_calibrated_modes_are_the_ones_the_file_holds(tmp_path):
    """The Live page offers the modes a twin is calibrated in: a copy of a shipped twin holds causal and
    recorded; with plan decisions added to its file, plan too (in the twin's order)."""
    import json
    import shutil

    from oddit.detect.calibration import CALIBRATION_FILE, calibrated_modes, decision_key
    from oddit.twin.installed import twins_dir

    folder = tmp_path / "twin"
    shutil.copytree(twins_dir() / "mariner-zigzag-quick", folder)
    assert calibrated_modes(folder) == ("causal", "recorded")
    data = json.loads((folder / CALIBRATION_FILE).read_text())
    key = decision_key("calibrated", 1.0)
    data[key] = {"plan": data[key]["causal"], **data[key]}
    (folder / CALIBRATION_FILE).write_text(json.dumps(data))
    assert calibrated_modes(folder) == ("causal", "recorded", "plan")
