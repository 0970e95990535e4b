"""The two worlds: the realistic world's instruments, random-walk current and new disturbances.

Expected values come from the instrument datasheet figures docs/simulator.md gives (typed here, not
read from oddit.sim.instruments), and from physics: a servo commanded to where it is stays there.
Statistical checks use thousands of samples and tolerances of several standard errors.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from oddit.errors import ConfigError
from oddit.sim.instruments import log_world
from oddit.sim.scenario import Disturbance, Scenario, make_plan
from oddit.sim.simulate import simulate
from oddit.vessels import get_vessel

DEG = math.pi / 180
ONSET, WINDOW = 300.0, 120.0


def _window(df, onset=ONSET, duration=WINDOW):
    t = df["t"].to_numpy()
    return (t >= onset) & (t < onset + duration)


@pytest.fixture(scope="module")
def otter_real():
    return simulate(Scenario("otter", "waypoint", duration=1800.0, seed=4, world="realistic",
                             stop_at_last_waypoint=False))


@pytest.fixture(scope="module")
def mariner_zigzag_pair():
    """A realistic Mariner zigzag, clean and with each rudder fault at 300 s (same seed)."""
    base = dict(vessel="mariner", maneuver="zigzag", duration=700.0, zigzag_delta=20 * DEG, seed=9, world="realistic")
    faults = {"none": Disturbance(), "rudder-stuck": Disturbance("rudder-stuck", 0.0, onset=ONSET),
              "rudder-rate": Disturbance("rudder-rate", 0.25, onset=ONSET),
              "rudder-offset": Disturbance("rudder-offset", 5 * DEG, onset=ONSET)}
    frames = simulate([Scenario(**base, disturbance=d) for d in faults.values()])
    return {k: frames[frames["mission"] == i].reset_index(drop=True) for i, k in enumerate(faults)}


# ---------------------------------------------------------------- the world setting
def test_paper_is_the_default_and_logs_no_true_columns():
    df = simulate(Scenario("otter", "waypoint", duration=120.0, seed=1))
    assert set(df["world"]) == {"paper"}
    assert not [c for c in df.columns if c.endswith("_true")]
    assert log_world(df) == "paper"


def test_realistic_logs_true_states_apart(otter_real):
    v = get_vessel("otter")
    assert set(otter_real["world"]) == {"realistic"}
    for c in (*v.outputs, "Vc", "beta_c"):
        assert f"{c}_true" in otter_real.columns
    # the logged values are the instruments', not the truth
    assert (otter_real["psi"] != otter_real["psi_true"]).mean() > 0.99
    assert np.array_equal(otter_real["x_meas"], otter_real["x"])          # the position the guidance used


def test_unknown_world_and_paper_only_options_are_refused():
    with pytest.raises(ConfigError, match="unknown world 'sea'.*paper, realistic"):
        Scenario("otter", "waypoint", world="sea")
    with pytest.raises(ConfigError, match="rate_hz is the paper world's"):
        Scenario("otter", "waypoint", world="realistic", disturbance=Disturbance("sensor", 4.0, rate_hz=1.0))
    with pytest.raises(ConfigError, match="noise_rate_hz is the paper world's"):
        make_plan("rq1", "otter", world="realistic", noise_rate_hz=1.0)


def test_a_log_of_two_worlds_is_refused():
    a = simulate([Scenario("otter", "waypoint", duration=60.0, seed=1),
                  Scenario("otter", "waypoint", duration=60.0, seed=1, world="realistic")])
    with pytest.raises(ConfigError, match="names paper, realistic"):
        log_world(a)


# ---------------------------------------------------------------- instruments (datasheet figures)
@pytest.mark.parametrize("column, sigma", [("psi", 0.3 * DEG), ("theta", 0.2 * DEG), ("u", 0.05), ("v", 0.05)])
def test_otter_instrument_noise_has_its_datasheet_sigma(otter_real, column, sigma):
    err = (otter_real[column] - otter_real[f"{column}_true"]).to_numpy()
    assert abs(err.mean()) < 4 * sigma / math.sqrt(len(err))
    assert err.std() == pytest.approx(sigma, rel=0.08)


def test_otter_gnss_fix_sigma_and_current_sensor(otter_real):
    ex = (otter_real["x"] - otter_real["x_true"]).to_numpy()
    assert ex.std() == pytest.approx(0.5, rel=0.08)                      # GNSS 0.5 m per axis
    ec = (otter_real["Vc"] - otter_real["Vc_true"]).to_numpy()
    assert ec.std() == pytest.approx(0.02, rel=0.08)                     # current sensor 0.02 m/s


def test_rate_gyro_has_a_bias_that_wanders(otter_real):
    err = (otter_real["r"] - otter_real["r_true"]).to_numpy()
    # white noise 0.1 deg/s per sample; a bias random walk makes the half-hour means differ from 0 by a
    # little more than white noise alone would (its standard error over 900 samples is 0.003 deg/s)
    assert err.std() == pytest.approx(0.1 * DEG, rel=0.1)


def test_random_walk_current_wanders_within_its_bounds(otter_real):
    vc = otter_real["Vc_true"].to_numpy()
    assert vc.std() > 0.005                                               # it moves ...
    assert vc.min() >= 0.5 - 0.15 - 1e-12 and vc.max() <= 0.5 + 0.15 + 1e-12   # ... around the nominal 0.5 m/s


def test_auv_position_is_dead_reckoned_between_usbl_fixes():
    df = simulate(Scenario("remus100", "waypoint", duration=900.0, seed=2, world="realistic"))
    err = np.hypot(df["x"] - df["x_true"], df["y"] - df["y_true"]).to_numpy()
    t = df["t"].to_numpy()
    at_fix = err[t % 10 == 0]                                            # a USBL fix every 10 s, sigma 1 m per axis
    assert np.sqrt(np.mean(at_fix ** 2)) == pytest.approx(math.sqrt(2), rel=0.15)
    dz = (df["z"] - df["z_true"]).to_numpy()
    assert dz.std() == pytest.approx(0.05, rel=0.1)                       # pressure depth sensor


def test_realistic_runs_are_seeded_and_a_batch_equals_its_missions():
    scs = [Scenario("remus100", "waypoint", duration=300.0, seed=s, world="realistic") for s in (1, 2)]
    batch = simulate(scs)
    for i, sc in enumerate(scs):
        one = simulate(sc).drop(columns="mission")
        assert np.array_equal(batch[batch["mission"] == i].drop(columns="mission").select_dtypes("number").to_numpy(),
                              one.select_dtypes("number").to_numpy())
    assert not batch[batch["mission"] == 0]["x"].reset_index(drop=True).equals(
        batch[batch["mission"] == 1]["x"].reset_index(drop=True))


def test_the_pilot_steers_on_the_measurements():
    """Same seed and plan: the realistic world's heading noise reaches the rudder, so the truth differs."""
    paper = simulate(Scenario("mariner", "zigzag", duration=300.0, seed=3))
    real = simulate(Scenario("mariner", "zigzag", duration=300.0, seed=3, world="realistic"))
    assert not np.allclose(paper["psi"], real["psi_true"], atol=1e-6)


# ---------------------------------------------------------------- rudder faults inside the normal range
def test_a_fault_leaves_the_log_before_onset_bit_for_bit(mariner_zigzag_pair):
    clean = mariner_zigzag_pair["none"]
    for kind in ("rudder-stuck", "rudder-rate", "rudder-offset"):
        f = mariner_zigzag_pair[kind]
        before = f["t"] <= ONSET                 # the onset sample too: a servo rudder moves only after it
        num = clean.select_dtypes("number").columns.drop(["ood", "mission"])
        assert np.array_equal(f.loc[before, num].to_numpy(), clean.loc[before, num].to_numpy()), kind


def test_rudder_stuck_holds_its_angle_at_onset(mariner_zigzag_pair):
    f = mariner_zigzag_pair["rudder-stuck"]
    w = _window(f)
    held = f.loc[w, "delta_r_true"].to_numpy()
    assert np.abs(held - held[0]).max() < 1e-9                             # the servo commanded to where it is stays
    assert abs(held[0]) < 20 * DEG + 1e-9                                  # inside the zigzag's own angle
    assert f.loc[w, "ood"].all()


def test_rudder_rate_is_limited_to_its_fraction(mariner_zigzag_pair):
    f, clean = mariner_zigzag_pair["rudder-rate"], mariner_zigzag_pair["none"]
    rate = np.abs(np.diff(f["delta_r_true"].to_numpy()))                  # rad per 1 s sample
    w = _window(f)[1:]
    assert rate[w].max() <= 0.25 * 5 * DEG + 1e-9                          # a quarter of the Mariner's 5 deg/s servo
    assert np.abs(np.diff(clean["delta_r_true"].to_numpy())).max() > 4 * DEG   # the normal rudder is faster


def test_rudder_offset_shifts_the_applied_angle(mariner_zigzag_pair):
    f = mariner_zigzag_pair["rudder-offset"]
    w = _window(f, ONSET + 10, WINDOW - 10)                                # once the servo has settled
    applied = f.loc[w, "delta_r_true"].to_numpy()
    settled = np.isclose(np.abs(applied - 5 * DEG), 20 * DEG, atol=1e-3)  # +-20 deg commands, 5 deg more
    assert settled.mean() > 0.5


def test_thruster_fault_scales_the_left_thrust():
    """Thrust goes as n|n|: half the left thrust equals the left propeller at n / sqrt(2)."""
    v = get_vessel("otter")
    x = v.x0(u=1.0)
    half = v.env(0.0, 0.0, None, 0.0, thrust=0.5)
    a = v.rhs(x, np.array([800.0, 900.0]), half)
    b = v.rhs(x, np.array([800.0 / math.sqrt(2), 900.0]), v.env())
    np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-12)


def test_thruster_fault_runs_on_the_auvs_and_slows_them():
    sc = dict(vessel="remus100", maneuver="waypoint", duration=700.0, seed=5, world="realistic")
    df = simulate([Scenario(**sc), Scenario(**sc, disturbance=Disturbance("thruster", 0.2, onset=ONSET))])
    clean, weak = (df[df["mission"] == i].reset_index(drop=True) for i in (0, 1))
    w = _window(weak, ONSET + 60, 60)
    assert weak.loc[w, "u_true"].mean() < clean.loc[w, "u_true"].mean() - 0.2


# ---------------------------------------------------------------- position-fix faults
def _pair(kind, magnitude, world="paper"):
    sc = dict(vessel="otter", maneuver="waypoint", duration=700.0, seed=6, world=world)
    df = simulate([Scenario(**sc), Scenario(**sc, disturbance=Disturbance(kind, magnitude, onset=ONSET))])
    return tuple(df[df["mission"] == i].reset_index(drop=True) for i in (0, 1))


def test_gnss_jump_offsets_the_fix_by_its_magnitude():
    _, f = _pair("gnss-jump", 25.0)
    w = _window(f)
    off = np.hypot(f["x_meas"] - f["x"], f["y_meas"] - f["y"])
    np.testing.assert_allclose(off[w], 25.0, rtol=1e-9)
    assert off[~w].max() == 0.0


def test_gnss_freeze_holds_the_fix():
    _, f = _pair("gnss-freeze", 0.0)
    w = _window(f)
    assert f.loc[w, "x_meas"].nunique() == 1 and f.loc[w, "y_meas"].nunique() == 1
    assert f.loc[w, "x"].nunique() > 100                                   # while the vessel moves on


def test_gnss_drift_grows_at_its_rate():
    _, f = _pair("gnss-drift", 0.2)
    w = _window(f)
    off = np.hypot(f["x_meas"] - f["x"], f["y_meas"] - f["y"])[w].to_numpy()
    t = f.loc[w, "t"].to_numpy() - ONSET
    np.testing.assert_allclose(off, 0.2 * t, atol=1e-9)


def test_realistic_sensor_fault_is_a_multiple_of_the_nominal_fix_error():
    _, f = _pair("sensor", 6.0, "realistic")
    err = (f["x"] - f["x_true"]).to_numpy()
    w = _window(f)
    assert err[w].std() == pytest.approx(6 * 0.5, rel=0.2)                 # 6 x the Otter's 0.5 m
    assert err[~w].std() == pytest.approx(0.5, rel=0.15)


def test_realistic_current_spike_rides_on_the_random_walk():
    clean, f = _pair("current", 0.65, "realistic")
    w = _window(f)
    excess = (f.loc[w, "Vc_true"] - clean.loc[w, "Vc_true"]).to_numpy()
    # the same walk until the onset; the spike adds 0.65 - 0.5 while the walks diverge only slowly
    assert np.median(excess[:5]) == pytest.approx(0.15, abs=0.01)


# ---------------------------------------------------------------- refusals
@pytest.mark.parametrize("kw, message", [
    (dict(vessel="otter", maneuver="waypoint", disturbance=Disturbance("rudder-stuck")), "has no rudder"),
    (dict(vessel="mariner", maneuver="waypoint", disturbance=Disturbance("thruster", 0.5)), "thruster disturbance needs"),
    (dict(vessel="mariner", maneuver="zigzag", disturbance=Disturbance("gnss-jump", 5.0)), "use maneuver 'waypoint'"),
    (dict(vessel="mariner", maneuver="zigzag", disturbance=Disturbance("rudder-rate", 1.5)), r"in \(0, 1\)"),
    (dict(vessel="mariner", maneuver="zigzag", disturbance=Disturbance("rudder-stuck", 0.3)), "takes no magnitude"),
    (dict(vessel="mariner", maneuver="zigzag", disturbance=Disturbance("rudder-offset", 0.0)), "not 0"),
])
def test_impossible_disturbances_are_refused_with_what_is_valid(kw, message):
    with pytest.raises(ConfigError, match=message):
        Scenario(**kw)


def test_plans_of_both_worlds_fly_the_same_missions():
    paper, real = (make_plan("rq1", "otter", n_train=2, n_test=1, n_val=1, n_val_normal=1, world=w)
                   for w in ("paper", "realistic"))
    for a, b in zip(paper.test, real.test):
        assert (a.waypoints, a.seed, a.onset()) == (b.waypoints, b.seed, b.onset())
        assert b.world == "realistic" and b.disturbance.magnitude == a.disturbance.magnitude   # 2..8 x nominal


@pytest.mark.parametrize("vessel, floor", [
    ("mariner", {"x": 0.01, "psi": 1e-4, "r": 1e-4}),        # SIMmariner.m's measurement noise (sigma)
    ("otter", {"x": 0.01, "psi": 1e-3, "r": 1e-3}),          # SIMotter.m's
])
def test_the_suites_are_no_quieter_than_the_mss_sim_scripts(vessel, floor):
    from oddit.sim.instruments import SUITES

    s = SUITES[vessel]
    assert s.fix_sigma_m >= floor["x"]
    assert s.channel("psi")[0] >= floor["psi"] and s.channel("r")[0] >= floor["r"]


# ---------------------------------------------------------------- wind
def test_blendermann_beam_and_head_wind_by_hand():
    """A beam wind's sway force is 1/2 rho_a V^2 CD_t A_L and a head wind's surge force
    -1/2 rho_a V^2 CD_l,AF(bow) A_F (Blendermann 1994: den = 1 at 0 and 90 deg); container ship,
    loaded: CD_t 0.90, CD_l,AF bow 0.55 (MSS blendermann94.m, row 4)."""
    from oddit.vessels.wind import blendermann_load, wind_area

    p = wind_area("container ship, loaded", AFw=500.0, ALw=2800.0, s_L=-5.0, L_oa=186.0)
    q = 0.5 * 1.224 * 10.0 ** 2
    X, Y, N = blendermann_load(0.0, 10.0, p)
    assert X == pytest.approx(-q * 0.55 * 500.0, rel=1e-12) and Y == 0.0 and N == 0.0
    X, Y, N = blendermann_load(math.pi / 2, 10.0, p)
    assert abs(X) < 1e-9 and Y == pytest.approx(q * 0.90 * 2800.0, rel=1e-12)
    assert N == pytest.approx(-5.0 / 186.0 * q * 0.90 * 2800.0 * 186.0, rel=1e-12)   # CN = s_L/L_oa CY at 90 deg


def test_wind_loads_mirror_port_and_starboard():
    from oddit.vessels.wind import blendermann_load, relative_wind, wind_area

    p = wind_area("cargo vessel, loaded", AFw=350.0, ALw=1900.0, s_L=-5.0, L_oa=171.8)
    for g in (0.3, 1.2, 2.5):
        a, b = blendermann_load(g, 8.0, p), blendermann_load(-g, 8.0, p)
        assert a[0] == pytest.approx(b[0]) and a[1] == pytest.approx(-b[1]) and a[2] == pytest.approx(-b[2])
    # at rest, heading north, a wind blowing toward the west comes from starboard: pushed to port (Y < 0)
    gamma_r, V_r = relative_wind(0.0, 0.0, 0.0, 8.0, -math.pi / 2)
    assert V_r == pytest.approx(8.0) and gamma_r == pytest.approx(-math.pi / 2)
    assert blendermann_load(gamma_r, V_r, p)[1] < 0.0


@pytest.mark.parametrize("vessel", ["mariner", "container", "otter"])
def test_a_beam_wind_pushes_a_surface_vessel_to_leeward(vessel):
    from oddit.vessels.base import ENV_VW

    v = get_vessel(vessel)
    x = v.x0(u=v.default_initial.get("u", 1.0))
    u = np.zeros(len(v.controls))
    calm = v.rhs(x, u, v.env())
    windy = v.rhs(x, u, v.env(Vw=10.0, beta_w=-math.pi / 2))     # from starboard, heading north
    i_v = v.states.index("v")
    assert windy[0, i_v] < calm[0, i_v]
    assert v.env()[ENV_VW] == 0.0                                  # the paper world's default: no wind


def test_realistic_surface_vessels_log_the_true_wind_and_auvs_none(otter_real):
    from oddit.sim.instruments import WIND

    m = WIND["otter"]
    w = otter_real["Vw_true"].to_numpy()
    assert (w >= 0.0).all()
    assert m.mean_speed * (1 - m.spread) - 4 * m.gust_intensity * m.mean_speed < w.mean() \
        < m.mean_speed * (1 + m.spread) + 4 * m.gust_intensity * m.mean_speed
    # gusts: a relative spread of the order of the intensity (0.15), over ~20 s
    assert 0.05 < w.std() / w.mean() < 0.4
    b = otter_real["beta_w_true"].to_numpy()
    assert b.max() - b.min() <= 2 * m.dir_bound + 1e-9
    auv = simulate(Scenario("remus100", "waypoint", duration=60.0, seed=1, world="realistic"))
    assert not [c for c in auv.columns if c.startswith(("Vw", "beta_w"))]


def test_wind_changes_the_realistic_track_but_not_the_paper_world():
    """The same realistic mission with its wind (as simulated) and without (the loads switched off by
    a zero-speed wind model) differs; the paper world has no wind to switch."""
    import oddit.sim.simulate as simulate_module
    from oddit.sim.instruments import WIND, WindModel

    sc = Scenario("otter", "waypoint", duration=600.0, seed=2, world="realistic")
    windy = simulate(sc)
    saved = dict(WIND)
    try:
        WIND["otter"] = WindModel(mean_speed=0.0)
        calm = simulate(sc)
    finally:
        WIND.clear()
        WIND.update(saved)
    assert simulate_module.WIND is WIND
    n = min(len(windy), len(calm))
    assert np.abs(windy["x_true"].to_numpy()[:n] - calm["x_true"].to_numpy()[:n]).max() > 0.5


# ---------------------------------------------------------------- waves (an option)
@pytest.mark.parametrize("vessel", ["otter", "mariner"])
def test_wave_motion_has_its_sigma_at_the_sea_s_frequency(vessel):
    """The second difference at 1 s of a narrow-band motion of sigma s at w0 has a sigma near
    s (2 - 2 cos w0): with waves the true north, east and heading show it; without, the smooth
    low-frequency motion gives well under half of it."""
    from oddit.sim.instruments import WAVES

    w = WAVES[vessel]
    scale = 2.0 - 2.0 * math.cos(w.w0)
    for waves, lo, hi in ((True, 0.7, 1.5), (False, 0.0, 0.45)):
        df = simulate(Scenario(vessel, "waypoint", duration=1800.0, seed=3, world="realistic", waves=waves,
                               stop_at_last_waypoint=False))
        for col, sigma in (("x_true", w.pos_sigma), ("y_true", w.pos_sigma), ("psi_true", w.psi_sigma)):
            x = df[col].to_numpy()
            ratio = np.diff(np.unwrap(x) if col == "psi_true" else x, 2).std() / (sigma * scale)
            assert lo <= ratio <= hi, (waves, col, ratio)


def test_waves_are_refused_outside_the_realistic_surface_world():
    with pytest.raises(ConfigError, match="realistic world's surface vessels"):
        Scenario("otter", "waypoint", waves=True)
    with pytest.raises(ConfigError, match="remus100"):
        Scenario("remus100", "waypoint", world="realistic", waves=True)
    with pytest.raises(ConfigError, match="true or false"):
        Scenario("otter", "waypoint", world="realistic", waves="yes")
