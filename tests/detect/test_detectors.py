"""One contract for every detector (the paper's four, our scorers, checks, holds): fit/score/predict,
NotFittedError, shapes, OOD scores higher, seeds; and each scorer worked out by hand."""
import math

import numpy as np
import pytest

from oddit.detect import registry as R
from oddit.detect.detector import make_detector
from oddit.detect.registry import PAPER
from oddit.errors import ConfigError, NotFittedError
from oddit.twin import DigitalTwin


@pytest.fixture(scope="module", params=PAPER)
def fitted(request, twin, zigzag_data):
    det = make_detector(request.param, twin)
    with pytest.raises(NotFittedError):
        det.score(zigzag_data[1])
    assert det.fit(zigzag_data[0]) is det
    return det


def test_contract(fitted, zigzag_data):
    s = fitted.score(zigzag_data[1])
    assert {"mission", "t", "score", "threshold", "alarm", "ood", "detector"} <= set(s.columns)
    scores = fitted.decision_function(zigzag_data[1])
    assert scores.shape == (len(s),) and np.isfinite(scores).all()
    np.testing.assert_array_equal(fitted.predict(zigzag_data[1]), (scores > fitted.threshold_).astype(int))
    assert fitted.threshold_ > 0


def test_threshold_rule(fitted, twin):
    """Every detector, ODDIT included: mean + 3 std of its own training scores (ODDIT's are the
    twin's training step errors, so its threshold is the twin's)."""
    s = np.asarray(fitted.train_scores_, dtype=float)
    assert s.size > 100 and fitted.threshold_ == pytest.approx(s.mean() + 3 * s.std())
    assert (fitted.name != "oddit") or fitted.threshold_ == twin.threshold_


def test_disturbed_scores_higher(fitted, zigzag_data):
    s = fitted.score(zigzag_data[1])
    assert s.loc[s.ood == 1, "score"].mean() > s.loc[(s.ood == 0) & (s.t < 300), "score"].mean()


def test_same_seed_same_scores(fitted, zigzag_data):
    other = make_detector(fitted.name, DigitalTwin("mariner", profile="test", seed=0)).fit(zigzag_data[0])
    np.testing.assert_allclose(other.decision_function(zigzag_data[1]), fitted.decision_function(zigzag_data[1]),
                               rtol=1e-5)


def test_unknown_detector(twin):
    with pytest.raises(ConfigError, match="oddit, dtm-r, dtm-e, reactive"):
        make_detector("lof", twin)


def test_recorded_mode_gets_its_own_threshold(twin, zigzag_data):
    det = make_detector("oddit", twin, mode="recorded").fit(zigzag_data[0])
    assert det.threshold_ != twin.threshold_
    assert det.threshold_ == pytest.approx(det.train_scores_.mean() + 3 * det.train_scores_.std())
    s = det.score(zigzag_data[1])
    assert (s["mode"] == "recorded").all()


def test_dtm_e_decides_per_state_and_is_no_multiple_of_dtm_r(twin, zigzag_data):
    """DTM-E = largest Euclidean distance of a predicted state from the true one (threshold on the
    per-state distances); DTM-R = RMSE over the whole forecast. Before, DTM-E was sqrt(H n) DTM-R."""
    r = make_detector("dtm-r", twin).fit(zigzag_data[0])
    e = make_detector("dtm-e", twin).fit(zigzag_data[0])
    sr, se = r.score(zigzag_data[1]), e.score(zigzag_data[1])
    assert np.array_equal(sr["t"], se["t"])
    ratio = se["score"].to_numpy() / sr["score"].to_numpy()
    assert ratio.std() > 0.01 * ratio.mean()                          # not a constant multiple any more
    # the largest per-state distance is at least the RMSE over states and steps ...
    assert (se["score"].to_numpy() >= sr["score"].to_numpy() * np.sqrt(len(twin.state_features)) - 1e-9).all()
    # ... and its threshold comes from one value per predicted state: H per scored window
    rows = len(make_detector("dtm-r", twin).fit(zigzag_data[0]).train_scores_)
    assert len(e.train_scores_) == rows * twin.horizon


# ---------------------------------------------------------------- our scorers (SCORERS)
def test_step_normalized_scores_are_odditys_step_errors_in_z_units(twin, zigzag_data):
    train, fault, _ = zigzag_data
    det = make_detector("oddit-norm", twin).fit(train)
    e_train = np.stack(twin.forecasts(train).frame()["step_errors"].to_numpy())
    mu, sd = e_train.mean(axis=0), e_train.std(axis=0)      # per horizon step, by hand
    np.testing.assert_allclose(det.scorer.step_mean_, mu, rtol=1e-6)
    e = np.stack(twin.forecasts(fault).frame()["step_errors"].to_numpy())
    np.testing.assert_allclose(det.score(fault)["score"].to_numpy(), ((e - mu) / sd).max(axis=1), rtol=1e-5, atol=1e-6)
    z = (e_train - mu) / sd
    assert det.threshold_ == pytest.approx(z.mean() + 3 * z.std(), rel=1e-6)


def test_innovation_cusum_by_hand():
    from oddit.detect.scorers import InnovationScorer

    np.testing.assert_allclose(InnovationScorer._cusum(np.array([0.5, 2.0, 2.0, 0.0, 0.0, 3.0]), 1.0),
                               [0.0, 1.0, 2.0, 1.0, 0.0, 2.0], rtol=0, atol=1e-12)      # worked by hand
    det = InnovationScorer.__new__(InnovationScorer)
    det.mean_, det.precision_ = np.zeros(2), np.diag([1.0, 4.0])
    np.testing.assert_allclose(det._chi2(np.array([[1.0, 1.0], [2.0, 0.0]])), [(1 + 4) / 2, 4 / 2])


def test_innovation_scores_the_one_step_forecast_against_the_next_state(twin, zigzag_data):
    train, fault, clean = zigzag_data
    det = make_detector("innovation", twin).fit(train)
    inn = det.scorer
    fc = twin.forecasts(fault)
    (mf,) = fc.missions
    e = mf.Y[mf.rows[:-1] + 1] - mf.pred[:-1, 0]              # the forecast made at t - 1 against the state at t
    d = e - inn.mean_
    chi = np.einsum("ni,ij,nj->n", d, inn.precision_, d) / e.shape[1]
    g, want = 0.0, []
    for v in chi:
        g = max(0.0, g + v - inn.k_)
        want.append(g)
    got = det.score(fault, fc)
    np.testing.assert_allclose(got["score"].to_numpy(), want, rtol=1e-6, atol=1e-9)
    assert got["t"].iloc[0] == fault["t"].iloc[mf.rows[0] + 1]
    # a fault makes the innovations large: the CUSUM climbs far above anything seen on the clean run
    assert got.loc[got.t.between(300, 420), "score"].max() > 3 * det.score(clean)["score"].max()


def test_scorers_refuse_to_score_before_fit(twin, zigzag_data):
    from oddit.errors import NotFittedError
    for name in ("oddit-norm", "innovation"):
        with pytest.raises(NotFittedError, match="fit\\(normal missions\\) first"):
            make_detector(name, twin).scorer.score(zigzag_data[1])


@pytest.fixture(scope="module")
def sensor_mission():
    """A mariner waypoint mission with 6 m position-sensor noise from 200 s for 120 s, and its scenario."""
    from oddit.sim.scenario import Disturbance, Scenario
    from oddit.sim.simulate import simulate

    sc = Scenario("mariner", "waypoint", duration=600.0, seed=4,
                  disturbance=Disturbance("sensor", 6.0, onset=200.0, duration=120.0))
    return simulate(sc), sc


def test_position_residuals_are_the_noise_the_guidance_got(sensor_mission):
    from oddit.detect.checks import position_residuals

    df, sc = sensor_mission
    d = position_residuals(df)
    t = df["t"].to_numpy()[1:]
    draws = 6.0 * sc.rng(1).standard_normal((121 * 20 + 1, 3))[:, :2]     # one per 0.05 s step (the paper's noise)
    noise = np.zeros((len(df), 2))
    on = df["ood"].to_numpy() == 1
    noise[on] = draws[np.round((df["t"].to_numpy()[on] - 200.0) * 20).astype(int)]
    want = np.linalg.norm(np.diff(noise, axis=0), axis=1)          # the dead-reckoned motion is exact to cm
    np.testing.assert_allclose(d, want, atol=0.01)
    assert d[(t < 200) | (t > 321)].max() < 0.01 and np.median(d[(t > 201) & (t < 320)]) > 6.0


def test_position_check_needs_the_measured_positions(twin, sensor_mission):
    from oddit.errors import DataError

    df, _ = sensor_mission
    with pytest.raises(DataError, match="needs the measured positions x_meas, y_meas.*lacks y_meas"):
        make_detector("position-check", twin).fit(df.drop(columns=["y_meas"]))


def test_position_check_and_guarded_oddit_norm(twin, zigzag_data, sensor_mission):
    train, fault, _ = zigzag_data
    df, _ = sensor_mission
    pos = make_detector("position-check", twin).fit(train)
    s = pos.score(df)
    window = s["t"].between(201, 319)
    assert s.loc[window, "alarm"].all() and s.loc[s["t"] < 200, "score"].max() < 0.01     # metres
    guard = make_detector("oddit-norm+pos", twin).fit(train)
    norm = make_detector("oddit-norm", twin).fit(train)
    assert guard.threshold_ == norm.threshold_ and guard.scorer.scale_ == 0.1     # the tolerance: normal is finer
    g, n = guard.score(df), norm.score(df)
    assert g.loc[g["t"].between(201, 319), "alarm"].all()
    assert (g["score"].to_numpy() >= n["score"].to_numpy() - 1e-12).all()
    # an actuator fault is oddit-norm's: positions stay consistent to millimetres, within the tolerance
    np.testing.assert_array_equal(guard.score(fault)["score"], norm.score(fault)["score"])
    again = make_detector("oddit-norm+pos", twin).set_decision(guard.decision_)
    again.scorer.with_state(guard.scorer.state())
    np.testing.assert_allclose(again.score(df)["score"], g["score"], rtol=1e-6)    # kept as JSON float64


def test_position_rms_check_is_the_residuals_rms_over_its_window(twin, sensor_mission):
    """By hand: at row k the RMS of the position residuals of rows k - 29 .. k (each spans a row and
    the one before); with the paper's 6 m noise from 200 s, 30 s later the whole window is noisy."""
    from oddit.detect.checks import RMS_WINDOW, position_residuals

    df, _ = sensor_mission
    d = position_residuals(df)
    s = make_detector("position-rms", twin).scorer.score(df)
    t = df["t"].to_numpy()
    k = 400                                                         # a row well past the first full window
    want = math.sqrt(sum(x * x for x in d[k - RMS_WINDOW:k]) / RMS_WINDOW)
    assert s.loc[s["t"] == t[k], "score"].item() == pytest.approx(want, rel=1e-9)
    assert s["t"].iloc[0] == t[max(twin.window - 1, RMS_WINDOW)]    # a full window behind its first score
    assert s.loc[s["t"] < 200, "score"].max() < 0.01 and s.loc[s["t"].between(231, 320), "score"].min() > 6.0
    guard = make_detector("oddit-norm+pos+rms", twin)
    assert guard.name == "oddit-norm+pos+rms" and R.parse("oddit-norm+rms+pos").name == "oddit-norm+pos+rms"


def test_the_rms_check_folds_in_at_the_base_s_normal_peak(twin, zigzag_data, sensor_mission):
    """+rms maps its worst normal residual to the base's largest normal score (not its paper threshold,
    as +pos does), and leaves the paper threshold the base's."""
    train, _, _ = zigzag_data
    df, _ = sensor_mission
    base = make_detector("oddit-norm", twin).fit(train)
    rms = make_detector("oddit-norm+rms", twin).fit(train)
    pos = make_detector("oddit-norm+pos", twin).fit(train)
    peak = base.score(train)["score"].max()
    assert rms.scorer.weight_ == pytest.approx(peak, rel=1e-9) and pos.scorer.weight_ == base.threshold_
    assert rms.threshold_ == base.threshold_ and peak > base.threshold_
    s, b = rms.score(df), base.score(df)
    noisy = s["t"].between(231, 320)
    assert (s.loc[noisy, "score"] > peak).all() and (s["score"].to_numpy() >= b["score"].to_numpy() - 1e-12).all()


# ---------------------------------------------------------------- the steering check ("+steer" scorers)
SERVO_RATE = np.radians(5.0)       # the Mariner's steering gear: at most 5 deg/s (Fossen's mariner.m)


def test_steering_check_sees_the_stuck_rudder_one_second_after_the_fault(twin, zigzag_data, zigzag_scenarios):
    """A healthy steering gear (the servo law on the replayed pilot's commands) is where the logged
    rudder is, to a fraction of a degree.  After the fault (45 deg, commanded 20) the rudder runs at
    the servo's rate the wrong way: one servo second (5 deg) off at the first sample after the onset,
    45 - 20 = 25 deg off once it is there; it is back within 0.3 deg 10 s after the fault ends."""
    train, fault, clean = zigzag_data
    det = make_detector("steering-check", twin).fit(train, twin.forecasts(train, None, zigzag_scenarios[0]))
    s = det.score(fault, twin.forecasts(fault, None, zigzag_scenarios[1]))
    c = det.score(clean, twin.forecasts(clean, None, zigzag_scenarios[2]))
    quarter = np.radians(0.3)
    assert det.train_scores_.max() < quarter and c["score"].max() < quarter
    assert s.loc[s["t"] <= 300, "score"].max() < quarter          # the onset sample too: nothing has moved yet
    assert s.loc[s["t"] == 301, "score"].item() == pytest.approx(SERVO_RATE, rel=1e-3)
    assert s["score"].max() == pytest.approx(np.radians(45 - 20), rel=1e-3)
    on = s["t"].between(301, 419)
    assert (s.loc[on, "score"] > np.radians(1.0)).mean() >= 0.97      # all but where it swings across 20 deg
    assert s.loc[s["t"] >= 430, "score"].max() < quarter


def test_steering_check_is_causal(twin, zigzag_data, zigzag_scenarios):
    """Every sample after t0 changed: no steering residual up to t0 changes."""
    _, fault, _ = zigzag_data
    det = make_detector("steering-check", twin)
    changed = fault.copy()
    after = changed["t"] > 400
    changed.loc[after, ["delta_r", "psi"]] = -changed.loc[after, ["delta_r", "psi"]]
    a, b = (det.scorer.score(f, twin.forecasts(f, None, zigzag_scenarios[1])) for f in (fault, changed))
    upto = a["t"] <= 400
    np.testing.assert_array_equal(a.loc[upto, "score"], b.loc[upto, "score"])
    assert not np.array_equal(a.loc[~upto, "score"], b.loc[~upto, "score"])


def test_steered_oddit_norm_is_oddit_norm_until_the_rudder_disobeys(twin, zigzag_data, zigzag_scenarios):
    train, fault, clean = zigzag_data
    ft, ff, fc = (twin.forecasts(d, None, sc) for d, sc in zip(zigzag_data, zigzag_scenarios))
    norm = make_detector("oddit-norm", twin).fit(train, ft)
    steer = make_detector("oddit-norm+steer", twin).fit(train, ft)
    assert steer.threshold_ == norm.threshold_ and steer.scorer.scale_ == pytest.approx(np.radians(1.0))  # the tolerance
    np.testing.assert_array_equal(steer.score(clean, fc)["score"], norm.score(clean, fc)["score"])
    g, n = steer.score(fault, ff), norm.score(fault, ff)
    on = g["t"].between(301, 419)
    assert g.loc[on, "alarm"].mean() >= 0.97 and n.loc[on, "alarm"].mean() < g.loc[on, "alarm"].mean()
    np.testing.assert_array_equal(g.loc[g["t"] <= 300, "score"], n.loc[n["t"] <= 300, "score"])
    # 5 deg off against a 1 deg scale: five thresholds at the first sample after the onset
    assert g.loc[g["t"] == 301, "score"].item() >= 0.99 * 5 * steer.threshold_
    kept = __import__("json").loads(__import__("json").dumps(steer.scorer.state()))
    held = make_detector("oddit-norm+steer+hold", twin).scorer.with_state(kept).score(fault, ff)
    np.testing.assert_allclose(held["score"].max(), g["score"].max(), rtol=1e-6)      # kept as JSON floats
    held = make_detector("oddit+steer+hold", twin).fit(train, ft)
    assert held.threshold_ == twin.threshold_ and held.scorer.state()["steering_weight"] == twin.threshold_


def test_steering_check_needs_the_plan_and_a_rudder_pilot(twin, zigzag_data, zigzag_scenarios):
    from oddit.detect.registry import CANDIDATES, applicable, needs_plan
    from oddit.errors import ConfigError

    train, fault, _ = zigzag_data
    with pytest.raises(ConfigError, match="needs the missions' plans"):
        make_detector("steering-check", twin).scorer.score(fault)
    with pytest.raises(ConfigError, match="needs the missions' plans"):
        make_detector("oddit-norm+steer", twin).fit(train)
    steered = {"oddit+steer", "oddit-norm+steer", "oddit+steer+hold", "oddit-norm+steer+hold"}
    assert {n for n in CANDIDATES if needs_plan(n)} == steered and needs_plan("steering-check")
    assert applicable(CANDIDATES, "mariner", "zigzag") == CANDIDATES
    assert applicable(CANDIDATES, "remus100", "zigzag") == CANDIDATES
    for vessel, maneuver in (("remus100", "waypoint"), ("otter", "waypoint"), ("npsauv", "waypoint")):
        assert set(applicable(CANDIDATES, vessel, maneuver)) == set(CANDIDATES) - steered
    auv = __import__("copy").copy(twin)
    auv.vessel, auv.maneuver = "remus100", "waypoint"
    with pytest.raises(ConfigError, match="runs for mariner waypoint, mariner zigzag, container zigzag, remus100 "
                                          "zigzag, not a remus100 waypoint twin"):
        make_detector("steering-check", auv).scorer.score(fault, twin.forecasts(fault, None, zigzag_scenarios[1]))


def test_steering_check_on_a_zigzag_without_a_servo_is_how_far_the_rudder_passes_its_angle():
    """Remus 100's fins have no servo (MSS), so a stuck fin is at the fault's 45 deg from the onset
    sample on; its zigzag (20 deg) never passes 20 deg: the residual is 45 - 20 = 25 deg at every fault
    sample and 0 on every other."""
    import math

    from oddit.sim.scenario import Disturbance, Scenario
    from oddit.sim.simulate import simulate
    from oddit.detect.checks import steering_residuals

    sc = Scenario("remus100", "zigzag", duration=400.0, seed=1, zigzag_delta=math.radians(20),
                  disturbance=Disturbance("actuator", math.radians(45.0), onset=150.0, duration=120.0))
    g = simulate(sc)
    d, on = steering_residuals(g, sc), g["ood"].to_numpy() == 1
    np.testing.assert_allclose(d[on], math.radians(25.0), rtol=1e-9)
    assert (d[~on] == 0).all() and on.sum() == 120


# ---------------------------------------------------------------- the peak hold ("+hold" scorers)
def _naive_trailing_max(t, s, h):
    return np.array([max(s[j] for j in range(len(t)) if t[i] - h <= t[j] <= t[i]) for i in range(len(t))])


def test_trailing_max_is_the_largest_of_the_last_seconds():
    from oddit.detect.combine import trailing_max

    rng = np.random.default_rng(3)
    t = np.cumsum(rng.choice([1.0, 1.0, 2.0, 0.5], 300))           # an uneven clock too
    s = rng.gamma(1.0, size=300)
    for h in (0.0, 1.0, 2.5, 15.0):
        np.testing.assert_array_equal(trailing_max(t, s, h), _naive_trailing_max(t, s, h))
    np.testing.assert_array_equal(trailing_max(np.arange(6.0), np.array([0, 0, 5, 0, 0, 0.]), 2.0), [0, 0, 5, 5, 5, 0])


def test_held_scorer_holds_its_base_per_mission(twin, zigzag_data):
    """"oddit-norm+hold" = oddit-norm's score held over the last HOLD_S s, mission by mission (a peak
    never crosses into the next mission); threshold and statistics are oddit-norm's."""
    from oddit.detect.registry import HOLD_S

    train, fault, clean = zigzag_data
    two = __import__("pandas").concat([fault, clean.assign(mission=1)], ignore_index=True)
    base = make_detector("oddit-norm", twin).fit(train)
    held = make_detector("oddit-norm+hold", twin).fit(train)
    assert held.name == "oddit-norm+hold" and held.threshold_ == base.threshold_
    assert held.scorer.state() == base.scorer.state()
    b, h = base.score(two), held.score(two)
    assert (h["detector"] == "oddit-norm+hold").all()
    for m in (0, 1):
        bm, hm = b[b.mission == m], h[h.mission == m]
        want = _naive_trailing_max(bm["t"].to_numpy(), bm["score"].to_numpy(), HOLD_S)
        np.testing.assert_allclose(hm["score"].to_numpy(), want, rtol=0, atol=0)
    # the stuck rudder's swing through the normal range: the held score stays up where the base dips
    during = b["t"].between(300, 420) & (b.mission == 0)
    assert h.loc[during, "score"].min() > b.loc[during, "score"].min()
    again = make_detector("oddit-norm+hold", twin).scorer.with_state(held.scorer.state())
    np.testing.assert_allclose(again.score(two)["score"], h["score"], rtol=1e-6)


def test_held_scorer_is_causal(twin, zigzag_data):
    """Every sample after t0 changed: no held score up to t0 changes."""
    _, fault, _ = zigzag_data
    held = make_detector("oddit+hold", twin).fit(zigzag_data[0])
    changed = fault.copy()
    after = changed["t"] > 400
    changed.loc[after, "delta_r"] = -changed.loc[after, "delta_r"]
    changed.loc[after, "r"] = 3 * changed.loc[after, "r"]
    a, b = held.score(fault), held.score(changed)
    upto = a["t"] <= 400
    np.testing.assert_array_equal(a.loc[upto, "score"], b.loc[upto, "score"])
    assert not np.array_equal(a.loc[~upto, "score"], b.loc[~upto, "score"])
