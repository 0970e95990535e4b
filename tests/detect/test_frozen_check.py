"""The frozen-reading check (``+frozen``): a logged reading repeating itself exactly for longer than it did on
the normal missions.  Expected values from a hand count of the runs (a loop of the test's own) and from the
injected freeze's length, never from the check; causal; its statistics kept in the calibration state."""
import numpy as np
import pytest

from oddit.detect import registry as R
from oddit.detect.frozen import repeat_runs
from oddit.errors import DataError
from oddit.sim.scenario import free_scenario
from oddit.sim.simulate import simulate
from oddit.twin import DigitalTwin
from oddit.twin.installed import twins_dir

TWIN = "otter-waypoint-quick-realistic"
ONSET = 400.0


def _longest_repeat(x) -> int:
    """The longest run of exactly equal consecutive values, counted as samples after the first."""
    best = run = 0
    for a, b in zip(x[:-1], x[1:]):
        run = run + 1 if a == b else 0
        best = max(best, run)
    return best


@pytest.fixture(scope="module")
def twin():
    return DigitalTwin.load(twins_dir() / TWIN)


@pytest.fixture(scope="module")
def missions():
    """Three normal realistic Otter missions of 15 min (the instruments' noise and resolution on)."""
    runs = simulate([free_scenario("otter", "waypoint", seed=800 + k, duration=900.0, world="realistic")
                     for k in range(3)])
    runs.attrs["vessel"] = "otter"
    return runs


def test_repeat_runs_count_exact_repeats():
    got = repeat_runs(np.array([1.0, 1.0, 2.0, 2.0, 2.0, np.nan, np.nan, 3.0]))
    np.testing.assert_array_equal(got, [0, 1, 0, 1, 2, 0, 0, 0])            # NaN equals nothing


def test_a_frozen_thruster_reading_rises_with_the_freeze_and_not_before(twin, missions):
    ids = sorted(missions["mission"].unique())
    train = missions[missions["mission"].isin(ids[:2])]
    check = R.make_scorer("frozen-check", twin).fit(train)
    want = {c: max(1, max(_longest_repeat(g[c].to_numpy()) for _, g in train.groupby("mission")))
            for c in check.readings_}
    assert dict(zip(check.readings_, check.normal_runs_)) == pytest.approx(want)
    assert "n_left" in check.readings_ and "x_meas" in check.readings_
    held = missions[missions["mission"] == ids[2]].reset_index(drop=True)
    frozen = held.copy()
    after = frozen["t"] >= ONSET
    frozen.loc[after, "n_left"] = frozen.loc[frozen["t"] == ONSET, "n_left"].iloc[0]   # the reading sticks
    a, b = check.score(held), check.score(frozen)
    before = a["t"] < ONSET
    # causal, and exact: a score is a count of repeats over a stored count, no arithmetic that rounds differently
    np.testing.assert_array_equal(a.loc[before, "score"].to_numpy(), b.loc[before, "score"].to_numpy())
    for k in (30, 120):                               # k s into the freeze the reading has repeated k times
        s = b.loc[b["t"] == ONSET + k, "score"].iloc[0]
        assert s >= k / want["n_left"] - 1e-9
    assert b.loc[b["t"] >= ONSET + 120, "score"].min() > a["score"].max()   # past every normal run of the held mission
    state = check.state()
    back = R.make_scorer("frozen-check", twin).with_state(state)
    np.testing.assert_array_equal(back.score(frozen)["score"].to_numpy(), b["score"].to_numpy())


def test_a_reading_logged_as_a_constant_is_left_out(twin, missions):
    """A column that holds one value through a normal mission (a heave logged as 0) would otherwise make
    every longer held-out mission look frozen."""
    first = missions["mission"].min()
    train = missions[(missions["mission"] == first) & (missions["t"] < missions["t"].min() + 300)]   # 5 min
    check = R.make_scorer("frozen-check", twin).fit(train.assign(w=0.0))
    assert "w" not in check.readings_ and "u" in check.readings_
    later = missions[missions["mission"] != first]                     # 15 min: w's run three times as long
    np.testing.assert_array_equal(check.score(later.assign(w=0.0))["score"].to_numpy(),
                                  check.score(later)["score"].to_numpy())


def test_folded_in_and_refused_without_its_statistics(twin, missions):
    assert R.canonical("oddit-norm+frozen+pos") == "oddit-norm+pos+frozen"
    assert "frozen-check" in R.checks_for("realistic", card=True)
    assert "frozen-check" not in R.checks_for("realistic") and "frozen-check" not in R.checks_for("paper")
    check = R.make_scorer("frozen-check", twin)
    with pytest.raises(DataError, match="each run at least 1 sample"):
        check.with_state({"readings": ["u"], "normal_runs": [0.0]})
    fitted = R.make_scorer("frozen-check", twin).fit(missions)
    with pytest.raises(DataError, match="the data lacks"):
        fitted.score(missions.drop(columns=["x_meas"]))
