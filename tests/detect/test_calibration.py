"""A twin's calibration file: decisions per rule and mode, and the envelope, fitted once and kept."""
import json
import shutil

import numpy as np
import pytest

import oddit.eval.calibration as C
from oddit.sim.scenario import make_plan
from oddit.sim.simulate import simulate
from oddit.twin.detectors import make_detector
from oddit.twin import DigitalTwin
from oddit.twin.alarms import AlarmLogic
from oddit.twin.installed import twins_dir
from oddit.twin.thresholds import Decision

DETS = ("oddit", "dtm-r", "dtm-e", "reactive")


@pytest.fixture
def otter(tmp_path):
    folder = tmp_path / "otter-waypoint"
    shutil.copytree(twins_dir() / "otter-waypoint", folder)
    (folder / C.CALIBRATION_FILE).unlink(missing_ok=True)
    return folder, DigitalTwin.load(folder)


def test_paper_decisions_fit_once_per_twin(otter, monkeypatch):
    folder, twin = otter
    first = C.stored_decisions(twin, folder, ("causal",), rule="paper")
    assert first == C.fit_decisions(twin, modes=("causal",))
    assert set(first) == {(d, "causal") for d in DETS}
    assert first[("oddit", "causal")] == Decision("paper", pytest.approx(twin.threshold_))
    assert all(d.logic == AlarmLogic() for d in first.values())          # the paper: every exceedance alarms

    calls = []

    def fake(tw, dets, modes, seed, rule, per_hour, states=None):
        calls.append((modes, seed, rule))
        return {(d, m): Decision(rule, 1.0, AlarmLogic(3, 5), per_hour) for d in dets for m in modes}

    monkeypatch.setattr(C, "fit_decisions", fake)
    assert C.stored_decisions(twin, folder, ("causal",), rule="paper") == first and not calls   # read back
    C.stored_decisions(twin, folder, ("causal", "recorded"), rule="paper")
    assert calls == [(("recorded",), 0, "paper")]                                             # only the missing mode
    C.stored_decisions(twin, folder, ("causal",), seed=1, rule="paper")
    assert calls[-1] == (("causal",), 1, "paper")                                            # another seed: refitted
    man = folder / "manifest.json"
    man.write_text(man.read_text().replace('"seed"', '"seed" ', 1))                          # another twin: refitted
    C.stored_decisions(twin, folder, ("causal",), seed=1, rule="paper")
    assert len(calls) == 3
    # the calibrated rule is kept beside the paper one, under its budget, with its alarm logic
    cal = C.stored_decisions(twin, folder, ("causal",), seed=1, rule="calibrated")
    assert len(calls) == 4 and C.stored_decisions(twin, folder, ("causal",), seed=1, rule="calibrated") == cal
    assert cal[("oddit", "causal")].logic == AlarmLogic(3, 5)
    saved = json.loads((folder / C.CALIBRATION_FILE).read_text())
    assert {"paper", "calibrated_1_per_hour"} <= set(saved)
    C.stored_decisions(twin, folder, ("causal",), seed=1, rule="calibrated", per_hour=0.5)
    assert len(calls) == 5                                                                   # another budget: its own


def test_envelope_is_kept_and_read_back(otter, monkeypatch):
    folder, twin = otter
    env = C.stored_envelope(twin, folder)
    assert (env.lower_ < env.upper_).all() and "psi" not in env.features
    monkeypatch.setattr("oddit.sim.simulate.simulate", lambda *a, **k: pytest.fail("the envelope was refitted"))
    again = C.stored_envelope(twin, folder)
    assert again.lower_.tolist() == env.lower_.tolist() and again.upper_.tolist() == env.upper_.tolist()


def test_bad_rule_or_budget(otter):
    folder, twin = otter
    with pytest.raises(Exception, match="calibrated, paper|paper, calibrated"):
        C.stored_decisions(twin, folder, rule="quantile")
    with pytest.raises(Exception, match="episodes per hour >= 0"):
        C.stored_decisions(twin, folder, rule="calibrated", per_hour=-1)
    (folder / C.CALIBRATION_FILE).write_text('{"paper": {"causal": {"oddit": {"threshold": "high"}}}}')
    # a foreign or stale file (no matching manifest hash) is ignored and refitted, never trusted
    assert C.stored_decisions(twin, folder, ("causal",), rule="paper")[("oddit", "causal")].threshold == \
        pytest.approx(twin.threshold_)


def _small_plan(monkeypatch):
    """The twin's plan with 3 short training and validation paths (the statistics' path, not their size)."""
    def plan(twin, seed):
        return make_plan("rq1", twin.vessel, seed=seed, n_train=3, n_val=1, n_val_normal=3, duration=900.0)
    monkeypatch.setattr(C, "_plan", plan)
    return plan


def test_scorer_statistics_are_fitted_on_the_training_plan_and_kept(otter, monkeypatch):
    folder, twin = otter
    small = _small_plan(monkeypatch)(twin, 0)
    states = C.stored_states(twin, folder, ("oddit", "oddit-norm"), ("causal",))
    assert list(states) == [("oddit-norm", "causal")]                    # the paper's detectors need none
    direct = make_detector("oddit-norm", twin, "causal").fit(simulate(small.train))
    np.testing.assert_allclose(states[("oddit-norm", "causal")]["step_mean"], direct.step_mean_, rtol=1e-12)
    np.testing.assert_allclose(states[("oddit-norm", "causal")]["step_std"], direct.step_std_, rtol=1e-12)
    assert len(direct.step_mean_) == twin.horizon
    monkeypatch.setattr("oddit.sim.simulate.simulate", lambda *a, **k: pytest.fail("the statistics were refitted"))
    assert C.stored_states(twin, folder, ("oddit-norm",), ("causal",)) == states
    saved = json.loads((folder / C.CALIBRATION_FILE).read_text())
    assert set(saved["scorers"]["causal"]) == {"oddit-norm"}


def test_a_scorer_is_calibrated_beside_the_paper_four_without_refitting_them(otter, monkeypatch):
    folder, twin = otter
    _small_plan(monkeypatch)
    four = C.stored_decisions(twin, folder, ("causal",), rule="paper")
    fitted = []
    real = C.fit_decisions
    monkeypatch.setattr(C, "fit_decisions", lambda tw, dets, *a, **k: fitted.append(dets) or real(tw, dets, *a, **k))
    five = C.stored_decisions(twin, folder, ("causal",), rule="paper", detectors=("oddit", "oddit-norm"))
    assert fitted == [("oddit-norm",)] and five[("oddit", "causal")] == four[("oddit", "causal")]
    # normalised errors have mean 0 and spread 1 on the training plan, so mean + 3 std is 3 by construction
    assert five[("oddit-norm", "causal")].threshold == pytest.approx(3.0, abs=1e-3)
    cal = C.stored_decisions(twin, folder, ("causal",), rule="calibrated", detectors=("oddit-norm",))
    assert fitted[-1] == ("oddit-norm",) and cal[("oddit-norm", "causal")].rule == "calibrated"
    assert cal[("oddit-norm", "causal")].threshold > 0
    with pytest.raises(Exception, match="unknown detector 'lof'.*oddit-norm, innovation"):
        C.stored_decisions(twin, folder, detectors=("lof",))
