"""Closed-loop and open-loop simulation: disturbances, seeds, batches, scenarios, plans, bad input."""
from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pandas as pd
import pytest

from oddit.errors import ConfigError, DataError
from oddit.sim.scenario import ZIGZAG_RUDDER_LIMIT, Disturbance, Scenario, make_plan, valid_disturbances
from oddit.sim.simulate import simulate, simulate_open_loop
from oddit.vessels import VESSELS, get_vessel
from tests.conftest import MSS_DATA

ONSET, WINDOW = 200.0, 120.0


def _in_window(df: pd.DataFrame, onset: float, duration: float) -> np.ndarray:
    t = df["t"].to_numpy()
    return (t >= onset) & (t < onset + duration)


# ---------------------------------------------------------------- fixtures (each simulated once)
@pytest.fixture(scope="module")
def otter_clean():
    return simulate(Scenario("otter", "waypoint", duration=600.0, seed=3))


@pytest.fixture(scope="module")
def otter_noisy():
    sc = Scenario("otter", "waypoint", duration=600.0, seed=3,
                  disturbance=Disturbance("sensor", 8.0, onset=ONSET, duration=WINDOW))
    return simulate(sc)


@pytest.fixture(scope="module")
def remus_fault():
    sc = Scenario("remus100", "zigzag", duration=400.0, seed=1,
                  disturbance=Disturbance("actuator", math.radians(45.0), onset=150.0, duration=WINDOW))
    return simulate(sc)


@pytest.fixture(scope="module")
def otter_spike():
    sc = Scenario("otter", "waypoint", duration=600.0, seed=5,
                  disturbance=Disturbance("current", 0.65, onset=ONSET, duration=WINDOW))
    return simulate(sc)


# ---------------------------------------------------------------- 1. disturbances
def test_ood_label_is_exactly_the_window(otter_noisy, remus_fault, otter_spike, otter_clean):
    for df, onset in ((otter_noisy, ONSET), (remus_fault, 150.0), (otter_spike, ONSET)):
        assert df["t"].iloc[-1] > onset + WINDOW  # the mission outlives the window
        expected = _in_window(df, onset, WINDOW).astype(np.int8)
        np.testing.assert_array_equal(df["ood"].to_numpy(), expected)
        assert df["ood"].sum() == WINDOW  # 1 s records
    assert (otter_clean["ood"] == 0).all()
    assert set(otter_noisy["disturbance"]) == {"sensor"} and set(otter_clean["disturbance"]) == {"none"}


def test_sensor_noise_changes_only_what_guidance_sees(otter_clean, otter_noisy):
    a, b = otter_clean, otter_noisy
    assert len(a) == len(b)
    before = a["t"] < ONSET
    cols = [c for c in a.columns if c not in ("ood", "disturbance")]
    pd.testing.assert_frame_equal(a.loc[before, cols], b.loc[before, cols])
    # the guidance reacted: the true path departs from the clean one after the onset
    after = ~before
    dev = np.hypot(a.loc[after, "x"] - b.loc[after, "x"], a.loc[after, "y"] - b.loc[after, "y"])
    assert dev.max() > 1.0
    # ... but the recorded positions are the true, smooth ones: no jumps of the noise size (8 m)
    for df in (a, b):
        step = np.hypot(np.diff(df["x"]), np.diff(df["y"]))
        assert step.max() < 2.5  # m per 1 s record; the Otter cruises below 2 m/s
        jerk = np.hypot(np.diff(df["x"], 2), np.diff(df["y"], 2))
        assert jerk.max() < 1.0


@pytest.mark.parametrize("rate_hz", [None, 1.0])
def test_the_log_holds_the_position_the_guidance_measured(rate_hz):
    """x_meas/y_meas/z_meas: the true position plus the noise sample the guidance got at that instant
    (stream 1 of the scenario, sigma * N(0, 1) per axis, a sample per 0.05 s step or per fix)."""
    sigma, onset = 6.0, 200.0
    sc = Scenario("otter", "waypoint", duration=500.0, seed=9,
                  disturbance=Disturbance("sensor", sigma, onset=onset, duration=WINDOW, rate_hz=rate_hz))
    df = simulate(sc)
    rate = 20.0 if rate_hz is None else rate_hz
    n = int(np.ceil(WINDOW * rate)) + 1
    draws = sigma * sc.rng(1).standard_normal((n, 3))
    on = df["ood"].to_numpy() == 1
    k = np.round((df.loc[on, "t"].to_numpy() - onset) * rate).astype(int)
    meas = df[["x_meas", "y_meas", "z_meas"]].to_numpy() - df[["x", "y", "z"]].to_numpy()
    np.testing.assert_allclose(meas[on], draws[k], atol=1e-9)
    assert (meas[~on] == 0).all() and on.sum() == WINDOW
    clean = simulate(Scenario("mariner", "waypoint", duration=200.0, seed=9))
    assert "z_meas" not in clean and (clean[["x_meas", "y_meas"]].to_numpy() == clean[["x", "y"]].to_numpy()).all()


def test_actuator_fault_exceeds_zigzag_limit_only_in_window(remus_fault):
    df = remus_fault
    win = _in_window(df, 150.0, WINDOW)
    rudder = df["delta_r"].abs().to_numpy()
    assert (rudder[win] > ZIGZAG_RUDDER_LIMIT).all()
    np.testing.assert_allclose(rudder[win], math.radians(45.0))
    assert rudder[~win].max() <= ZIGZAG_RUDDER_LIMIT + 1e-12
    assert rudder[~win].max() > math.radians(15.0)  # the zigzag itself ran outside the window


def test_a_servo_rudders_fault_leaves_its_onset_sample_as_the_clean_missions():
    """The Mariner's rudder is a servo state: at the fault's onset sample (labelled OOD) it has not
    moved yet, so the log up to that sample is the clean mission's, bit for bit, and no causal
    detector can tell that sample from normal (docs/evaluation.md, RQ2)."""
    fault = Scenario("mariner", "zigzag", duration=400.0, seed=1, zigzag_delta=math.radians(20),
                     disturbance=Disturbance("actuator", math.radians(45.0), onset=150.0, duration=WINDOW))
    a, b = simulate(fault), simulate(dataclasses.replace(fault, disturbance=Disturbance()))
    cols = [c for c in b.select_dtypes("number").columns if c not in ("mission", "ood")]   # the log, not its labels
    upto = a["t"] <= 150.0
    assert a.loc[a["t"] == 150.0, "ood"].item() == 1
    pd.testing.assert_frame_equal(a.loc[upto, cols], b.loc[b["t"] <= 150.0, cols])
    after = (a["delta_r"] - b["delta_r"]).abs()[a["t"].between(151.0, 170.0)]
    assert after.max() > math.radians(5.0)          # then it runs off at the servo's 5 deg/s


def test_current_spike_only_in_window(otter_spike):
    df = otter_spike
    win = _in_window(df, ONSET, WINDOW)
    # the measured current: the true 0.65 / 0.5 m/s plus 0.004 m/s noise (never more than 6 sigma off)
    assert (abs(df.loc[win, "Vc"] - 0.65) < 0.024).all() and (abs(df.loc[~win, "Vc"] - 0.5) < 0.024).all()
    assert abs(df.loc[win, "Vc"].mean() - 0.65) < 0.002 and abs(df.loc[~win, "Vc"].mean() - 0.5) < 0.001


# ---------------------------------------------------------------- 2. seeds and batches
def test_same_seed_reproduces_bit_for_bit():
    sc = Scenario("otter", "waypoint", duration=400.0, seed=11, disturbance=Disturbance("sensor", 4.0))
    pd.testing.assert_frame_equal(simulate(sc), simulate(sc))
    twin = Scenario("otter", "waypoint", duration=400.0, seed=11, disturbance=Disturbance("sensor", 4.0))
    pd.testing.assert_frame_equal(simulate(sc), simulate(twin))


def test_different_seeds_give_different_onsets():
    scs = [Scenario("otter", "waypoint", duration=900.0, waypoints=[[0, 0], [300, 0], [300, 300], [0, 300]],
                    seed=s, disturbance=Disturbance("current", 0.65)) for s in range(6)]
    onsets = [sc.onset() for sc in scs]
    assert len(set(onsets)) > 1
    assert onsets[0] != onsets[1]
    for o in onsets:
        assert 120.0 <= o <= scs[0].expected_duration() - 120.0 - 60.0
    # the drawn onset is the one the simulator labels
    df = simulate(scs[1])
    assert df.loc[df["ood"] == 1, "t"].min() == onsets[1]


def test_batch_equals_missions_one_by_one():
    scs = [
        Scenario("otter", "waypoint", duration=500.0, seed=1, disturbance=Disturbance("sensor", 6.0, duration=60.0)),
        Scenario("remus100", "zigzag", duration=300.0, seed=2,
                 disturbance=Disturbance("actuator", math.radians(40.0), onset=130.0)),
        Scenario("otter", "waypoint", duration=300.0, seed=3, disturbance=Disturbance("current", 0.65, onset=150.0)),
        Scenario("mariner", "zigzag", duration=200.0, seed=4),
        Scenario("otter", "waypoint", duration=400.0, seed=5, disturbance=Disturbance("sensor", 3.0, onset=130.0)),
        Scenario("otter", "waypoint", duration=350.0, seed=6),
    ]
    batch = simulate(scs)
    assert sorted(batch["mission"].unique()) == list(range(len(scs)))
    for i, sc in enumerate(scs):
        got = batch[batch["mission"] == i].dropna(axis=1, how="all").reset_index(drop=True)
        got["mission"] = 0
        alone = simulate(sc)
        assert set(got.columns) == set(alone.columns)
        pd.testing.assert_frame_equal(got[alone.columns], alone)


# ---------------------------------------------------------------- 3. scenarios and plans
def test_scenario_json_round_trip():
    sc = Scenario("remus100", "zigzag", duration=300.0, zigzag_delta=math.radians(15.0), initial={"u": 1.4},
                  seed=9, disturbance=Disturbance("actuator", math.radians(50.0), onset=140.0))
    back = Scenario.from_json(sc.to_json())
    assert back == sc
    pd.testing.assert_frame_equal(simulate(back), simulate(sc))
    wp = Scenario("otter", "waypoint", duration=300.0, seed=4, disturbance=Disturbance("sensor", 5.0))
    assert Scenario.from_json(wp.to_json()) == wp
    assert Scenario.from_dict(wp.to_dict()).onset() == wp.onset()


@pytest.mark.parametrize("plan, vessel", [("rq1", "otter"), ("rq2", "mariner"), ("rq3", "remus100")])
def test_make_plan_deterministic_and_clean_training(plan, vessel):
    kw = dict(n_train=3, n_test=2) if plan != "rq2" else dict(zigzag_runs=2, zigzag_tests=1)
    p1, p2 = make_plan(plan, vessel, seed=7, **kw), make_plan(plan, vessel, seed=7, **kw)
    assert p1 == p2
    assert p1.train and p1.test
    assert all(s.disturbance.kind == "none" for s in p1.train)
    expected = {"rq1": "sensor", "rq2": "actuator", "rq3": "current"}[plan]
    assert all(s.disturbance.kind == expected for s in p1.test)
    assert make_plan(plan, vessel, seed=8, **kw) != p1
    if plan != "rq2":
        train_paths = {tuple(map(tuple, s.waypoints)) for s in p1.train}
        test_paths = {tuple(map(tuple, s.waypoints)) for s in p1.test}
        assert len(train_paths) == 3 and len(test_paths) == 2
        assert not train_paths & test_paths


def test_rq1_has_ten_test_paths_times_seven_sigmas():
    plan = make_plan("rq1", "otter", seed=0)
    assert len(plan.train) == 20 and len(plan.test) == 70
    by_path: dict = {}
    for s in plan.test:
        by_path.setdefault(tuple(map(tuple, s.waypoints)), []).append(s.disturbance.magnitude)
    assert len(by_path) == 10
    for sigmas in by_path.values():
        assert sorted(sigmas) == [2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]


@pytest.mark.parametrize("plan, vessel, valid, invalid", [
    ("rq2", "otter", ("container", "mariner", "remus100"), ("npsauv", "otter")),
    ("rq3", "mariner", ("npsauv", "otter", "remus100"), ("container", "mariner")),
])
def test_invalid_plan_vessel_combination(plan, vessel, valid, invalid):
    with pytest.raises(ConfigError) as e:
        make_plan(plan, vessel)
    msg = str(e.value)
    valid_part = msg.split("expected one of")[-1]
    assert "expected one of" in msg and plan in msg and vessel in msg.split("expected one of")[0]
    for name in valid:
        assert name in valid_part
    for name in invalid:
        assert name not in valid_part


# ---------------------------------------------------------------- 4. bad input
@pytest.mark.parametrize("make, pattern", [
    (lambda: Scenario("oter", "waypoint"),
     r"unknown vessel 'oter'; expected one of container, mariner, npsauv, otter, remus100"),
    (lambda: Scenario("otter", "zigzag"), r"'otter' does not support maneuver 'zigzag'; expected one of waypoint"),
    (lambda: Scenario("mariner", "zigzag", disturbance=Disturbance("current", 0.65)),
     r"'mariner' has no ocean current.*npsauv, otter, remus100"),
    (lambda: Scenario("otter", "waypoint", duration=-10.0), r"duration must be in \(0, 86400\] s; got -10 s"),
    (lambda: Scenario("otter", "waypoint", duration=300.0, disturbance=Disturbance("sensor", 5.0, onset=400.0)),
     r"window \(400 s \+ 120 s\) must end within the mission.s time limit of 300 s: valid onsets are 0 to 180 s"),
    (lambda: Scenario("remus100", "zigzag", initial={"speed": 1.0}), r"unknown initial value.*'speed'.*u, v, w"),
])
def test_bad_scenario_raises_config_error(make, pattern):
    with pytest.raises(ConfigError, match=pattern):
        make()


def test_get_vessel_lists_valid_names():
    with pytest.raises(ConfigError, match="oter.*" + ", ".join(sorted(VESSELS))):
        get_vessel("oter")


@pytest.mark.parametrize("controls, pattern", [
    (pd.DataFrame({"time": [0.0, 10.0], "delta_r": [0.0, 0.1]}), r"'t' column.*delta_r, delta_s, n"),
    (pd.DataFrame({"t": [0.0, 10.0], "rudder": [0.0, 0.1]}), r"none of remus100's controls.*got t, rudder"),
    (pd.DataFrame({"t": [0.0, 10.0], "delta_r": ["zero", "ten"]}), r"t, delta_r must be numeric"),
    (pd.DataFrame({"t": [0.0, 10.0], "delta_r": [0.0, np.nan]}), r"NaN"),
])
def test_bad_controls_raise_data_error(controls, pattern):
    with pytest.raises(DataError, match=pattern):
        simulate_open_loop("remus100", controls)


# ---------------------------------------------------------------- 5. open loop vs MSS
def _reference(name: str) -> pd.DataFrame:
    path = MSS_DATA / name
    assert path.is_file(), f"MSS reference {path} is missing (it is part of the tests' data)"
    return pd.read_csv(path)


def _assert_matches(df: pd.DataFrame, ref: pd.DataFrame, tol: float = 1e-6) -> None:
    assert len(df) == len(ref)
    for c in ref.columns:
        err = np.abs(df[c].to_numpy() - ref[c].to_numpy()).max()
        assert err < tol, f"column {c}: max abs error {err:.3g}"


def test_open_loop_remus100_matches_mss():
    ref = _reference("remus100_open_loop.csv")
    # 10 deg exactly: the MSS case uses deg2rad(10) (0.174533 rounded would cost ~1e-4 m in x)
    controls = pd.DataFrame({"t": [0.0, 20.0], "delta_r": [0.0, math.radians(10.0)],
                             "delta_s": [0.0, 0.0], "n": [1300.0, 1300.0]})
    df = simulate_open_loop("remus100", controls, initial={"u": 1.5, "z": 10.0}, duration=200.0)
    _assert_matches(df, ref)


def test_open_loop_otter_matches_mss():
    ref = _reference("otter_open_loop.csv")
    rpm = 60.0 / (2.0 * math.pi)  # our n columns are rpm, the MSS reference is rad/s
    controls = pd.DataFrame({"t": [0.0, 100.0], "n_left": [80.0 * rpm, 80.0 * rpm],
                             "n_right": [80.0 * rpm, 50.0 * rpm]})
    df = simulate_open_loop("otter", controls, duration=300.0)
    ref[["n_left", "n_right"]] *= rpm
    _assert_matches(df, ref)


POSITION = ("sensor", "gnss-jump", "gnss-freeze", "gnss-drift")
RUDDER = ("actuator", "rudder-stuck", "rudder-rate", "rudder-offset")
MAGNITUDE = {"sensor": 4.0, "actuator": 0.6, "current": 0.65, "gnss-jump": 5.0, "gnss-freeze": 0.0,
             "gnss-drift": 0.1, "rudder-stuck": 0.0, "rudder-rate": 0.3, "rudder-offset": 0.05, "thruster": 0.5}


@pytest.mark.parametrize("vessel, maneuver, kinds", [
    ("mariner", "waypoint", ("none", *POSITION, *RUDDER)),
    ("mariner", "zigzag", ("none", *RUDDER)),
    ("otter", "waypoint", ("none", *POSITION, "current", "thruster")),
    ("remus100", "zigzag", ("none", *RUDDER, "current", "thruster")),
    ("npsauv", "waypoint", ("none", *POSITION, *RUDDER, "current", "thruster")),
])
def test_valid_disturbances_agree_with_scenario_validation(vessel, maneuver, kinds):
    assert valid_disturbances(vessel, maneuver) == kinds
    for kind, magnitude in MAGNITUDE.items():
        make = lambda: Scenario(vessel, maneuver, disturbance=Disturbance(kind, magnitude))  # noqa: E731
        if kind in kinds:
            make()
        else:
            with pytest.raises(ConfigError):
                make()


@pytest.mark.parametrize("plan, vessel", [("rq1", "otter"), ("rq2", "mariner"), ("rq3", "remus100")])
def test_plans_have_three_disjoint_sets(plan, vessel):
    p = make_plan(plan, vessel, seed=4)
    assert p.validation_normal and p.validation_disturbed
    assert all(s.disturbance.kind == "none" for s in p.train)
    seeds = {name: {s.seed for s in scs} for name, scs in (("train", p.train), ("val", p.validation),
                                                              ("test", p.test))}
    assert not (seeds["train"] & seeds["val"]) and not (seeds["val"] & seeds["test"]) and not (seeds["train"] & seeds["test"])
    if plan != "rq2":            # waypoint plans: validation flies paths of its own
        paths = {name: {json.dumps(s.waypoints) for s in scs} for name, scs in (("train", p.train),
                                                                                 ("val", p.validation), ("test", p.test))}
        assert not (paths["val"] & paths["train"]) and not (paths["val"] & paths["test"])
        assert len(p.validation_normal) == 30 and len(p.validation_disturbed) == 7
        hours = sum(len(simulate(s)) for s in p.validation_normal[:3]) / 3 * 30 / 3600
        assert hours > 7.0                          # hours of normal sailing for a budget of 1 false alarm/h
    else:
        assert len(p.validation_normal) == 32 and len(p.validation_disturbed) == 12
    onsets = [s.onset() for s in p.validation_disturbed]
    assert len(set(onsets)) > 1                                    # their own random onsets
    again = make_plan(plan, vessel, seed=4)
    assert again.validation == p.validation and again.train == p.train and again.test == p.test
    # the split leaves train and test as they were without it
    bare = make_plan(plan, vessel, seed=4, n_val=0, zigzag_val=0, n_val_normal=0)
    assert bare.train == p.train and bare.test == p.test and bare.validation == []


def test_zigzag_test_runs_are_not_copies_of_training_runs():
    """Test and validation zigzags start at other headings and speeds and switch at other headings
    (psi_sw != delta); each delta keeps one paper run (heading 0, psi_sw = delta) in training."""
    p = make_plan("rq2", "container", seed=0)
    paper = [s for s in p.train if s.zigzag_psi_sw is None]
    assert len(paper) == 4 and all(s.initial_state().get("psi", 0.0) == 0.0 for s in paper)
    for part in (p.test, p.validation):
        psi0 = np.array([s.initial_state().get("psi", 0.0) for s in part])
        ratio = np.array([s.psi_sw / s.zigzag_delta for s in part])
        assert np.ptp(psi0) > math.pi and (np.abs(psi0) <= math.pi).all()
        assert (ratio >= 0.75).all() and (ratio <= 1.25).all() and (np.abs(ratio - 1) > 0.01).mean() > 0.9
    train_keys = {(s.zigzag_delta, s.psi_sw, s.initial["u"], s.initial_state().get("psi", 0.0)) for s in p.train}
    assert not train_keys & {(s.zigzag_delta, s.psi_sw, s.initial["u"], s.initial_state().get("psi", 0.0)) for s in p.test}
    # a zigzag from another heading is the same manoeuvre turned: rudder and yaw rate as from heading 0
    a = simulate(Scenario("container", "zigzag", duration=300.0))
    b = simulate(Scenario("container", "zigzag", duration=300.0, initial={"psi": 2.0}))
    np.testing.assert_allclose(b["delta_r"], a["delta_r"], atol=1e-9)
    np.testing.assert_allclose(b["psi"] - 2.0, a["psi"], atol=1e-9)


def test_sensor_noise_every_step_by_default_or_held_fixes():
    """The paper draws position noise at every integration step (the default); 1 Hz fixes held in
    between (GNSS-like) are an option. Averaged by the vessel's inertia, per-step noise moves the
    vessel less than held fixes of the same sigma do."""
    base = dict(vessel="otter", maneuver="waypoint", duration=500.0, seed=3)
    clean = simulate(Scenario(**base))
    dev = {}
    for rate in (None, 1.0):
        d = Disturbance("sensor", 8.0, onset=200.0, rate_hz=rate)
        df = simulate(Scenario(**base, disturbance=d))
        assert df.equals(simulate(Scenario(**base, disturbance=d)))                 # seeded
        n = min(len(df), len(clean))
        dev[rate] = np.hypot(df["x"][:n] - clean["x"][:n], df["y"][:n] - clean["y"][:n]).max()
    assert Disturbance("sensor", 8.0).rate_hz is None
    assert 0.05 < dev[None] < dev[1.0]
    with pytest.raises(ConfigError, match=r"rate_hz must be in \(0, 1000\] Hz; got 0 Hz"):
        Scenario(**base, disturbance=Disturbance("sensor", 8.0, rate_hz=0.0))
    with pytest.raises(ConfigError, match="share rate_hz; got 1 Hz, every step"):
        simulate([Scenario(**base, disturbance=Disturbance("sensor", 8.0)),
                  Scenario(**base, disturbance=Disturbance("sensor", 8.0, rate_hz=1.0))])


def test_measured_current_is_noisy_and_the_physics_sees_the_true_one():
    sc = Scenario("remus100", "waypoint", duration=900.0, seed=2)
    noisy, exact = simulate(sc), simulate(dataclasses.replace(sc, vc_noise=0.0))
    assert (exact["Vc"] == 0.5).all()
    e = noisy["Vc"] - 0.5
    assert abs(e.std() - 0.004) < 0.0004 and abs(e.mean()) < 0.0004 and e.nunique() == len(e)
    pd.testing.assert_frame_equal(noisy.drop(columns="Vc"), exact.drop(columns="Vc"))   # the motion is the same
    with pytest.raises(ConfigError, match="vc_noise is the std of the measured current"):
        Scenario("remus100", "waypoint", vc_noise=float("nan"))


@pytest.mark.parametrize("plan, vessel", [("rq1", "otter"), ("rq2", "mariner"), ("rq3", "remus100")])
def test_evaluation_seeds_draw_fresh_test_missions_and_keep_the_rest(plan, vessel):
    p = make_plan(plan, vessel, seed=4)
    assert make_plan(plan, vessel, seed=4, eval_seed=0) == p
    e1, e2 = make_plan(plan, vessel, seed=4, eval_seed=1), make_plan(plan, vessel, seed=4, eval_seed=2)
    for e in (e1, e2):
        assert e.train == p.train and e.validation == p.validation
        assert len(e.test) == len(p.test)
        assert [s.disturbance for s in e.test] == [s.disturbance for s in p.test]       # the same cells
    seen = {s.seed for s in (*p.train, *p.validation, *p.test)}
    assert not ({s.seed for s in e1.test} & seen) and not ({s.seed for s in e1.test} & {s.seed for s in e2.test})
    if plan != "rq2":                                      # new paths too, none of them trained on
        fresh = {json.dumps(s.waypoints) for s in e1.test}
        assert not (fresh & {json.dumps(s.waypoints) for s in (*p.train, *p.validation, *p.test)})
    with pytest.raises(ConfigError, match="eval_seed"):
        make_plan(plan, vessel, eval_seed=-1)
