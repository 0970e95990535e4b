"""Plan mode: the vessel's own pilot run on the twin's forecast (oddit.twin.plan)."""
import dataclasses
import math

import numpy as np
import pytest
import torch

from oddit.detect.registry import ODDIT, make_scorer
from oddit.errors import ConfigError, DataError, TwinMismatchError
from oddit.sim.scenario import Disturbance, Scenario, make_plan
from oddit.sim.simulate import simulate
from oddit.twin import DigitalTwin
from oddit.twin.plan import PlanRollout
from oddit.twin.windows import windows
from oddit.vessels import get_vessel


def _scores(twin, missions, plans=None, mode=None):
    """The paper's ODDIT scores of ``missions`` in ``mode`` (plan mode: with the missions' plans)."""
    return make_scorer(ODDIT, twin, mode).score(missions, twin.forecasts(missions, mode, plans))


@pytest.fixture(scope="module")
def plan_twin(zigzag_data):
    """A test-profile plan twin on the conftest's mariner zigzags, with their scenarios."""
    plan = make_plan("rq2", "mariner", seed=0, duration=700.0, zigzag_runs=1)
    again = [dataclasses.replace(s, initial={"u": round(s.initial["u"] * 0.95, 4)}, seed=s.seed + 1) for s in plan.train]
    scenarios = plan.train + again
    return DigitalTwin("mariner", "zigzag", profile="test", future_controls="plan", seed=0).fit(
        zigzag_data[0], plans=scenarios)


@pytest.fixture(scope="module")
def clean_zigzag():
    sc = Scenario("mariner", "zigzag", duration=700.0, zigzag_delta=math.radians(20), seed=5)
    return sc, simulate([sc])


@pytest.mark.parametrize("vessel,plan_name,factor", [("mariner", "rq1", 0.35), ("mariner", "rq2", 0.35),
                                                     ("container", "rq2", 0.35), ("otter", "rq1", 0.95)])
def test_the_pilot_on_the_true_states_gives_the_logged_controls(vessel, plan_name, factor):
    """Fed the states the vessel really had, the replayed pilot's controls over the next 60 s are the
    simulator's logged ones, closer than the held control (the causal mode's guess): Mariner and
    container by a factor of 3 or more, the Otter only by 11-17 % in the mean (measured): its yaw loop
    (1.5 rad/s) is fast against the 1 s the forecast state is held."""
    sc = make_plan(plan_name, vessel, seed=0).train[0]
    g = simulate([sc])
    v = get_vessel(vessel)
    S, C = g[list(v.feature_states)].to_numpy(), g[list(v.controls)].to_numpy()
    idx = np.arange(60, len(g) - 61, 5)
    batch = PlanRollout(sc, g).start(idx)
    plan_err, held_err = [], []
    for k in range(1, 61):
        u = batch.advance(S[idx + k - 1], v.feature_states)
        plan_err.append(np.abs(u - C[idx + k]))
        held_err.append(np.abs(C[idx] - C[idx + k]))
    spread = np.ptp(C, axis=0) + 1e-9                     # each control's range in the mission
    plan_mean, held_mean = (np.mean(e, axis=(0, 1)) / spread for e in (plan_err, held_err))
    moving = held_mean > 1e-6                             # controls that change at all (not a constant propeller)
    assert moving.any()
    assert (plan_mean[moving] < factor * held_mean[moving]).all(), (plan_mean, held_mean)
    assert (plan_mean < 0.025).all(), plan_mean


def test_plan_controls_never_read_the_future(clean_zigzag):
    """Perturbing the log after t0 changes no plan control of a window that ends at or before t0."""
    sc, g = clean_zigzag
    t0 = 400
    future = g.copy()
    future.loc[future.t > t0, ["x", "y", "u", "v", "r", "psi", "delta_r"]] *= 1.7
    v = get_vessel("mariner")
    idx = np.arange(100, t0 + 1, 50)
    outs = []
    for frame in (g, future):
        b = PlanRollout(sc, frame).start(idx)
        states = frame[list(v.feature_states)].to_numpy()[idx]
        outs.append(np.stack([b.advance(states, v.feature_states).copy() for _ in range(60)], axis=1))
    np.testing.assert_array_equal(outs[0], outs[1])


def test_plan_scores_never_read_the_future(plan_twin, clean_zigzag):
    sc, g = clean_zigzag
    t0 = 400
    future = g.copy()
    future.loc[future.t > t0, ["x", "y", "u", "v", "r", "psi", "delta_r"]] *= 1.7
    a, b = _scores(plan_twin, g, [sc]), _scores(plan_twin, future, [sc])
    upto = a.t <= t0
    assert upto.sum() > 300
    np.testing.assert_array_equal(a.loc[upto, "score"].to_numpy(), b.loc[upto, "score"].to_numpy())


def test_rollout_with_the_recorded_controls_is_the_forward_pass(plan_twin, zigzag_data):
    m, g, Y, U = next(plan_twin.normalised(zigzag_data[0]))
    _, yw, uw, uf = windows(Y, U, 60, 60, "recorded")
    yw, uw, uf = (torch.from_numpy(a[:40]) for a in (yw, uw, uf))
    with torch.no_grad():
        whole = plan_twin.relinet_(yw, uw, uf)
        stepped, used = plan_twin.relinet_.rollout(yw, uw, 60, lambda k, y: uf[:, k])
    np.testing.assert_allclose(stepped.numpy(), whole.numpy(), atol=1e-6)
    np.testing.assert_array_equal(used.numpy(), uf.numpy())


def test_a_plan_twin_scores_streamed_as_whole_and_survives_save(plan_twin, clean_zigzag, tmp_path):
    sc, g = clean_zigzag
    (*_, streamed), = plan_twin.step_errors(g, plans=[sc])
    whole = plan_twin.forecasts(g, plans=[sc]).missions[0].step_errors
    np.testing.assert_allclose(streamed, whole.astype(np.float32), rtol=1e-6, atol=1e-9)   # the same chunks
    back = DigitalTwin.load(plan_twin.save(tmp_path / "tw"))
    assert back.future_controls == "plan" and back.threshold_ == plan_twin.threshold_
    np.testing.assert_allclose(next(back.step_errors(g, plans=[sc]))[3], streamed, rtol=1e-6, atol=1e-9)
    # the plan twin's threshold is mean + 3 std of its *plan* forecasts' step errors on the training windows
    assert plan_twin.threshold_ == pytest.approx(plan_twin.train_errors_.mean() + 3 * plan_twin.train_errors_.std())


def test_plan_mode_needs_each_missions_plan(plan_twin, twin, clean_zigzag):
    sc, g = clean_zigzag
    with pytest.raises(ConfigError, match="needs each mission's plan: pass plans="):
        plan_twin.forecasts(g)
    with pytest.raises(ConfigError, match="plan of mission 0"):
        plan_twin.forecasts(g, plans={3: sc})
    other = Scenario("container", "zigzag", duration=700.0, seed=5)
    with pytest.raises(TwinMismatchError, match="flown by a container zigzag plan"):
        plan_twin.forecasts(g, plans=[other])
    with pytest.raises(DataError, match=r"needs column\(s\) x, y"):
        plan_twin.forecasts(g.drop(columns=["x", "y"]), plans=[sc])
    with pytest.raises(ConfigError, match="pass plans="):   # fitting a plan twin checks before training
        DigitalTwin("mariner", "zigzag", profile="test", future_controls="plan").fit(g)
    auv = DigitalTwin("remus100", "waypoint", profile="test", future_controls="plan")
    with pytest.raises(ConfigError, match="plan mode is not available for the remus100 waypoint pilot"):
        auv.fit(simulate([make_plan("rq1", "remus100", seed=0, duration=300.0).train[0]]))
    # a causal twin scores in plan mode too
    s = _scores(twin, g, [sc], mode="plan")
    assert np.isfinite(s["score"]).all()


def test_plan_mode_sees_the_fault_coming_no_earlier_than_it_happens(plan_twin, zigzag_data):
    """An actuator fault is not in the plan: unlike recorded mode, plan mode cannot see it before onset
    (the forecasts of windows ending before 300 s are those of the clean run)."""
    fault, clean = zigzag_data[1], zigzag_data[2]
    sc_f = Scenario("mariner", "zigzag", duration=700.0, zigzag_delta=math.radians(20), seed=5,
                    disturbance=Disturbance("actuator", math.radians(45), onset=300.0))
    sc_c = dataclasses.replace(sc_f, disturbance=Disturbance())
    a = _scores(plan_twin, fault, [sc_f])
    b = _scores(plan_twin, clean, [sc_c])
    before = a.t < 300
    # causal: the same forecasts of the same rows before the fault (1e-12: BLAS may round a batch differently)
    np.testing.assert_allclose(a.loc[before, "score"].to_numpy(), b.loc[before, "score"].to_numpy(), rtol=0, atol=1e-12)
    assert a.loc[(a.t >= 300) & (a.t < 420), "score"].max() > b.loc[(b.t >= 300) & (b.t < 420), "score"].max()


def test_an_experiment_scores_a_mission_in_plan_mode(plan_twin, zigzag_data, tmp_path):
    """score_mission (the experiments' worker) passes each frame's plan to plan mode."""
    from oddit.detect.calibration import TwinCalibration
    from oddit.detect.decision import Decision
    from oddit.eval.experiments import score_mission

    sc = Scenario("mariner", "zigzag", duration=700.0, zigzag_delta=math.radians(20), seed=5,
                  disturbance=Disturbance("actuator", math.radians(45), onset=300.0))
    cal = TwinCalibration({("paper", ODDIT, "plan"): Decision("paper", plan_twin.threshold_)})
    (rec,) = score_mission(plan_twin, sc, zigzag_data[1], zigzag_data[2], (ODDIT,), ("plan",), cal,
                           twin_path=str(tmp_path))
    want = _scores(plan_twin, zigzag_data[1], [sc])
    assert rec.mode == "plan" and rec.metrics["n_rows"] == len(want)
    on = want.t.between(300, 419)
    assert rec.metrics["detected"] == float((want.loc[on, "score"] > plan_twin.threshold_).any())
