"""The position check in the realistic world: a surface vessel's GNSS height stays out of it, an AUV's
depth stays in.  Expected values from the instrument suite's figures (oddit.sim.instruments), not from
the check: one sample's displacement error is the difference of two independent fixes, so each
horizontal axis adds 2 sigma^2 and the GNSS height (sigma_z = 2 sigma) would add 2 (2 sigma)^2."""
import math

import numpy as np
import pandas as pd
import pytest

from oddit.detect.checks import checks_depth, position_residuals, position_rms
from oddit.sim.instruments import SUITES
from oddit.sim.scenario import Disturbance, Scenario
from oddit.sim.simulate import simulate

ONSET = 400.0


@pytest.fixture(scope="module")
def otter():
    kw = dict(vessel="otter", maneuver="waypoint", duration=1000.0, seed=11, world="realistic")
    return simulate(Scenario(**kw)), simulate(Scenario(**kw, disturbance=Disturbance("sensor", 2.0, onset=ONSET,
                                                                                     duration=120.0)))


def test_which_vessels_check_depth():
    assert not checks_depth("otter", "realistic")              # GNSS: its height is left out
    assert checks_depth("otter", "paper")                      # exact positions: as before
    assert checks_depth("remus100", "realistic") and checks_depth("npsauv", "realistic")   # the depth sensor
    assert checks_depth("my-card-vessel", "realistic")         # a card's z_meas is what its card maps there


def test_the_otters_horizontal_residual_is_its_fix_noise(otter):
    clean, _ = otter
    sigma = SUITES["otter"].fix_sigma_m
    horizontal = np.sqrt(np.mean(np.square(position_residuals(clean, depth=False))))
    with_height = np.sqrt(np.mean(np.square(position_residuals(clean))))
    # m; 10 % for the speed log's and heading's share (about 1 %) and one mission's sampling spread
    assert horizontal == pytest.approx(2.0 * sigma, rel=0.10)
    assert with_height == pytest.approx(math.sqrt(4.0 * sigma ** 2 + 2.0 * (2.0 * sigma) ** 2), rel=0.10)


def test_a_doubled_fix_noise_doubles_the_horizontal_rms_only(otter):
    clean, faulty = otter
    sigma, N = SUITES["otter"].fix_sigma_m, 30
    t = faulty["t"].to_numpy()[N:]                               # row of each RMS (residual i spans rows i, i + 1)
    inside = (t >= ONSET + N) & (t < ONSET + 120.0)
    rms = position_rms(faulty, depth=False)
    # m: 2 x nominal on both axes, 2 (2 sigma) against the clean 2 sigma; 20 % for a 30-sample window's spread
    assert np.median(rms[inside]) == pytest.approx(4.0 * sigma, rel=0.20)
    assert position_rms(clean, depth=False)[inside].max() < 1.5 * 2.0 * sigma
    # with the untouched GNSS height in, the same fault moves the RMS by far less than 2x
    with_height = position_rms(faulty)
    assert np.median(with_height[inside]) / np.median(position_rms(clean)[inside]) < 1.7


@pytest.fixture(scope="module")
def remus():
    kw = dict(vessel="remus100", maneuver="waypoint", duration=1200.0, seed=11, world="realistic")
    return simulate(Scenario(**kw)), simulate(Scenario(**kw, disturbance=Disturbance("sensor", 2.0, onset=ONSET,
                                                                                     duration=120.0)))


def _walk_median(horizontal: float, vertical: float) -> float:
    """The median of |(e_x, e_y, e_z)| for independent normal components (sigma m each): a Monte Carlo, seeded."""
    e = np.random.default_rng(0).standard_normal((200_000, 3)) * np.array([horizontal, horizontal, vertical])
    return float(np.median(np.linalg.norm(e, axis=1)))


def test_the_median_check_reads_the_dead_reckoning_walk_between_usbl_fixes(remus):
    """Between fixes (every 10 s) an AUV's position error walks dr_walk m/sqrt(s) per horizontal axis and
    its depth reading is white (two readings' difference: sqrt 2 x depth sigma); the median over 30
    samples passes over the 3 fix jumps.  The fault multiplies the horizontal error by 2."""
    from oddit.detect.checks import position_median

    clean, faulty = remus
    s = SUITES["remus100"]
    vertical = math.sqrt(2.0) * s.depth_sigma
    t = faulty["t"].to_numpy()[30:]
    inside = (t >= ONSET + 30) & (t < ONSET + 120.0)
    before = (t > 60.0) & (t < ONSET)
    normal = _walk_median(s.dr_walk, vertical)                 # m, about 0.09
    # 15 %: the speed log's and heading's share, and the windows' sampling spread
    assert np.median(position_median(clean)[before]) == pytest.approx(normal, rel=0.15)
    assert np.median(position_median(faulty)[inside]) == pytest.approx(_walk_median(2 * s.dr_walk, vertical), rel=0.15)
    assert position_median(faulty)[inside].min() > position_median(clean)[before].max()
    # the RMS over the same windows is the fix jumps': it does not separate them
    rms = position_rms(faulty)
    assert rms[inside].min() < position_rms(clean)[before].max()


def test_the_trimmed_check_is_the_dead_reckoning_walks_rms_between_usbl_fixes(remus):
    """Leaving out the window's 3 fix jumps (a USBL fix every 10 s, 30 samples), the RMS is the walk's
    between fixes: E|e|^2 = 2 dr_walk^2 per horizontal pair plus the depth readings' 2 depth_sigma^2."""
    from oddit.detect.checks import fixes_per_window, position_trimmed

    clean, faulty = remus
    s = SUITES["remus100"]
    drop = fixes_per_window("remus100", "realistic")
    assert drop == math.ceil(30 / s.fix_period_s) == 3
    walk = lambda h: math.sqrt(2.0 * h ** 2 + 2.0 * s.depth_sigma ** 2)  # noqa: E731  m, about 0.10 clean
    t = faulty["t"].to_numpy()[30:]
    inside = (t >= ONSET + 30) & (t < ONSET + 120.0)
    before = (t > 60.0) & (t < ONSET)
    # 10 %: the speed log's and heading's share, and the windows' sampling spread
    assert np.median(position_trimmed(clean, drop=drop)[before]) == pytest.approx(walk(s.dr_walk), rel=0.10)
    assert np.median(position_trimmed(faulty, drop=drop)[inside]) == pytest.approx(walk(2 * s.dr_walk), rel=0.10)
    assert position_trimmed(faulty, drop=drop)[inside].min() > position_trimmed(clean, drop=drop)[before].max()
    # dropping nothing is the RMS
    np.testing.assert_allclose(position_trimmed(clean, drop=0), position_rms(clean), rtol=1e-12)


def test_the_trimmed_check_runs_only_where_fixes_are_periodic():
    from oddit.detect import registry as R
    from oddit.detect.checks import fixes_per_window, position_trimmed

    assert fixes_per_window("npsauv", "realistic") == 3
    assert fixes_per_window("otter", "realistic") == 0           # GNSS: a fix every sample
    assert fixes_per_window("remus100", "paper") == 0            # exact positions
    assert fixes_per_window("my-card-vessel", "realistic") == 0
    why = R.unavailable_why("oddit-norm+pos+rms+trim", "otter", "waypoint")
    assert "npsauv, remus100" in why and "+rms" in why
    assert R.unavailable_why("oddit-norm+pos+rms+trim", "remus100", "waypoint") is None
    assert not any("trim" in d for d in R.applicable(R.candidates_for("realistic"), "otter", "waypoint"))
    with pytest.raises(Exception, match="drops 0 to 29"):
        position_trimmed(pd.DataFrame(), drop=30)
