"""The drift check (``+drift``): the current estimated from the logged motion, for a twin without a current
sensor.  Expected values from the scenario (the spike's size) and from the truth columns (the surge's share
of the current, by a regression of its own), never from the check; causal; its model kept in the
calibration state; refused where a sensor reads the current, where no current is, and on data without the
speeds it reads."""
import numpy as np
import pandas as pd
import pytest

from oddit.detect import registry as R
from oddit.detect.drift import DriftCheck
from oddit.errors import DataError, NotCalibratedError
from oddit.sim.scenario import Disturbance, Scenario
from oddit.sim.simulate import simulate
from oddit.twin import DigitalTwin
from oddit.twin.installed import twins_dir

TWIN = "remus100-waypoint-unobserved-quick-realistic"
ONSET, SPIKE = 400.0, 0.15           # the realistic world's spike: +0.15 m/s over the random walk, 120 s


@pytest.fixture(scope="module")
def twin():
    return DigitalTwin.load(twins_dir() / TWIN)


@pytest.fixture(scope="module")
def train():
    """Eight normal realistic Remus 100 waypoint missions (each its own path, headings and current)."""
    runs = [simulate(Scenario("remus100", "waypoint", duration=1500.0, seed=100 + k, world="realistic"))
            .assign(mission=k) for k in range(8)]
    out = pd.concat(runs, ignore_index=True)
    out.attrs["vessel"] = "remus100"
    return out


@pytest.fixture(scope="module")
def fitted(twin, train):
    check = R.make_scorer("drift-check", twin)
    return check.fit(train)


@pytest.fixture(scope="module")
def spike():
    kw = dict(vessel="remus100", maneuver="waypoint", duration=1200.0, seed=7, world="realistic")
    return (simulate(Scenario(**kw, disturbance=Disturbance("current", 0.65, onset=ONSET, duration=120.0))),
            simulate(Scenario(**kw)))


def test_the_surge_share_of_the_current_is_the_vessels(fitted, train):
    """Remus 100 at fixed revolutions keeps only part of the current's surge component: from the truth columns,
    the slope of the true ground surge on the true current's surge component (a regression of its own, on
    steady legs), over that of the sway; the check's rho from the logged, noisy columns alone."""
    slopes = []
    for comp in ("u", "v"):
        xs, ys = [], []
        for _, g in train.groupby("mission"):
            psi, vc, beta = (g[c].to_numpy() for c in ("psi_true", "Vc_true", "beta_c_true"))
            steady = np.abs(g["r_true"].to_numpy()) < np.radians(0.5)
            c = vc * (np.cos(beta - psi) if comp == "u" else np.sin(beta - psi))
            y = g[f"{comp}_true"].to_numpy()
            xs.append(c[steady] - c[steady].mean())
            ys.append(y[steady] - y[steady].mean())
        x, y = np.concatenate(xs), np.concatenate(ys)
        slopes.append(float(x @ y / (x @ x)))
    expected = slopes[0] / slopes[1]
    assert 0.3 < expected < 0.8                      # the propeller's share, well under 1
    assert fitted.rho_ == pytest.approx(expected, rel=0.2)   # 20 %: noisy logs, turns, the walk within a mission


def test_the_drift_check_sees_a_spike_of_its_size(fitted, spike):
    disturbed, clean = spike
    d, c = fitted.score(disturbed), fitted.score(clean)
    t = d["t"].to_numpy()
    inside = (t >= ONSET + 15) & (t < ONSET + 60)     # the mean holds the new current, the median the old
    # m/s: the sway takes up the whole current (no side force on the hull), so the estimate moves by the spike
    assert np.median(d["score"].to_numpy()[inside]) == pytest.approx(SPIKE, rel=0.3)
    assert np.median(c["score"].to_numpy()[c["t"].to_numpy() < ONSET]) < SPIKE / 3
    assert np.mean(d["score"].to_numpy()[inside] > np.quantile(c["score"].to_numpy(), 0.99)) > 0.8
    first = max(fitted.twin.window - 1, 15 + 60 - 1)     # the longer recent mean and the least median
    assert d["t"].iloc[0] == pytest.approx(disturbed["t"].iloc[first])


def test_the_drift_check_is_causal(fitted, spike):
    _, clean = spike
    later = clean.copy()
    later.loc[later["t"] >= 700.0, ["u", "v"]] += 0.3
    a, b = fitted.score(clean), fitted.score(later)
    keep = a["t"] < 700.0
    # a causal score at t reads rows up to t only; 1e-12: the same float operations on the same rows
    np.testing.assert_allclose(a["score"][keep], b["score"][keep], rtol=0, atol=1e-12)
    assert not np.allclose(a["score"][~keep], b["score"][~keep])


def test_its_model_is_kept_in_the_state(twin, fitted, spike):
    again = R.make_scorer("drift-check", twin).with_state(fitted.state())
    np.testing.assert_allclose(again.score(spike[0])["score"], fitted.score(spike[0])["score"], rtol=1e-12)
    with pytest.raises(DataError, match="features"):
        R.make_scorer("drift-check", twin).with_state({**fitted.state(), "surge": [0.0, 1.0]})
    old = {k: v for k, v in fitted.state().items() if k != "worst"}       # a calibration from one recent mean
    with pytest.raises(NotCalibratedError, match="calibrate the twin again"):
        R.make_scorer("drift-check", twin).with_state(old)
    folded = R.make_scorer("oddit-norm+pos+rms+drift", twin)
    assert isinstance(folded.check, DriftCheck)


def test_the_folded_check_keeps_the_drift_model(twin, train, spike):
    folded = R.make_scorer("oddit-norm+drift", twin).fit(train)
    state = folded.state()
    assert state["drift_state"]["rho"] == pytest.approx(folded.check.rho_)
    again = R.make_scorer("oddit-norm+drift", twin).with_state(state)
    # 1e-6: the base's forecasts are float32, computed again
    np.testing.assert_allclose(again.score(spike[0])["score"], folded.score(spike[0])["score"], rtol=1e-6)


def test_where_the_drift_check_runs():
    assert R.unavailable_why("oddit-norm+pos+rms+drift", "remus100", "waypoint", current=False) is None
    assert R.unavailable_why("oddit-norm+pos+rms+drift", "otter", "waypoint", current=False) is None
    assert "use +cur" in R.unavailable_why("oddit-norm+pos+rms+drift", "remus100", "waypoint", current=True)
    assert "sees no current" in R.unavailable_why("oddit-norm+drift", "mariner", "waypoint", current=False)
    assert not any("drift" in c for c in R.applicable(R.candidates_for("realistic", card=True), "my-boat", None,
                                                      current=False))
    assert "card vessel" in R.unavailable_why("drift-check", "my-boat", None, current=False)
    assert "drift-check" not in R.checks_for("paper")


def test_data_without_the_speeds_is_refused_by_name(twin, spike):
    check = DriftCheck(twin)
    with pytest.raises(DataError, match="lacks .*v"):
        check.fit(spike[1].drop(columns=["v"]).assign(mission=0))
    with pytest.raises(Exception, match="fit"):
        DriftCheck(twin).score(spike[1])


def test_one_heading_cannot_tell_the_current_from_the_speed(twin):
    """A vessel that never turns: its own speed and the current's component along it are one constant."""
    g = simulate(Scenario("remus100", "waypoint", duration=900.0, seed=3, world="realistic"))
    g = g[g["t"] < 100.0]                 # before the first waypoint: one heading, no turn
    with pytest.raises(DataError, match="none turns"):
        DriftCheck(twin).fit(g.assign(mission=0))


def test_a_twin_with_a_current_sensor_is_refused_by_name(spike):
    from oddit.errors import ConfigError

    observed = DigitalTwin.load(twins_dir() / "remus100-waypoint-quick-realistic")
    with pytest.raises(ConfigError, match=r"reads the current sensor: use the current check \(\+cur\)"):
        DriftCheck(observed).fit(spike[1].assign(mission=0))


def test_hard_turns_are_left_out(fitted, spike):
    """The samples of a hard turn (|r| past the training missions' 95th percentile) and the 10 s after it do
    not move the residual: as a navigator, the check reads set and drift on steady legs."""
    from oddit.detect.drift import TURN_HOLD, TURN_QUANTILE

    _, clean = spike
    g = clean.reset_index(drop=True)
    steady = fitted.steady(g)
    assert 0.0 < 1.0 - steady.mean() < 1.0 - TURN_QUANTILE + 0.15      # a few turns and their 10 s
    hard = np.flatnonzero(np.abs(g["r"].to_numpy()) > fitted.turn_)
    assert not steady[np.minimum(hard + TURN_HOLD, len(g) - 1)].any()
    shaken = g.copy()
    shaken.loc[~steady, ["u", "v"]] += 1.0                               # a 1 m/s error only inside the turns
    np.testing.assert_allclose(fitted.residuals(shaken), fitted.residuals(g), rtol=0, atol=1e-12)
