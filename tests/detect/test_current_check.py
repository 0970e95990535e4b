"""The current check (``+cur``): the measured current's last seconds against its median over the minutes
before, worked out by hand (one recent mean, and the two over their normal worst), causal, on a simulated
spike, and refused where the twin reads no current."""
import numpy as np
import pytest

from oddit.detect import registry as R
from oddit.detect.checks import CURRENT_BASE, current_residuals, reads_current
from oddit.detect.detector import make_detector
from oddit.errors import ConfigError, NotCalibratedError, NotFittedError
from oddit.sim.scenario import Disturbance, Scenario
from oddit.sim.simulate import simulate
from oddit.twin import DigitalTwin
from oddit.twin.installed import twins_dir

ONSET, SPIKE = 400.0, 0.15           # the realistic world's spike: 0.5 -> 0.65 m/s over the random walk, 120 s


def by_hand(vc: np.ndarray, j: int, short: int, base: int) -> float:
    recent = sum(vc[j - short + 1:j + 1]) / short
    before = sorted(vc[max(0, j - short - base + 1):j - short + 1])
    n = len(before)
    median = before[n // 2] if n % 2 else 0.5 * (before[n // 2 - 1] + before[n // 2])
    return abs(recent - median)


def test_current_residuals_by_hand():
    """At row j: |mean of the last 10 samples - median of up to 300 samples before them|, from the row with
    10 + 60 samples behind it."""
    vc = 0.5 + 0.02 * np.random.default_rng(3).standard_normal(700)
    vc[450:] += SPIKE
    r = current_residuals(vc, short=10)
    first = 10 + 60 - 1
    assert np.isnan(r[:first]).all() and np.isfinite(r[first:]).all()
    for j in (first, 100, 320, 455, 460, 520, 699):
        assert r[j] == pytest.approx(by_hand(vc, j, 10, CURRENT_BASE), abs=1e-12)
    assert r[460:560].min() > 0.12 and r[first:450].max() < 0.03    # the step against the sensor's noise


def test_current_residuals_are_causal():
    vc = 0.5 + 0.02 * np.random.default_rng(4).standard_normal(600)
    later = vc.copy()
    later[400:] += 0.3
    # exact: a causal residual at row j is the same operations on the same first j + 1 samples, in one process
    np.testing.assert_array_equal(current_residuals(vc)[:400], current_residuals(later)[:400])


def clean_missions(seeds, duration=900.0):
    return simulate([Scenario(vessel="otter", maneuver="waypoint", duration=duration, seed=s, world="realistic")
                     for s in seeds])


def test_the_check_holds_two_recent_means_over_their_normal_worst():
    """Fitted on normal missions: the worst of the 2- and the 15-sample residual over their scored rows (from
    15 + 60 - 1 on); then at a row, the larger of the two over its worst, in m/s of the 15-sample one's."""
    twin = DigitalTwin.load(twins_dir() / "otter-waypoint-quick-realistic")
    check = make_detector("current-check", twin).scorer
    with pytest.raises(NotFittedError, match="fit"):
        check.score(clean_missions([11], 300.0))
    train, other = clean_missions([11, 12]), clean_missions([13])
    check.fit(train)
    first = max(twin.window - 1, 15 + 60 - 1)
    vcs = [g.sort_values("t")["Vc"].to_numpy() for _, g in train.groupby("mission")]
    worst = [max(max(by_hand(v, j, s, CURRENT_BASE) for j in range(first, len(v))) for v in vcs) for s in (2, 15)]
    np.testing.assert_allclose(check.worst_, worst, rtol=1e-9)
    v = other.sort_values("t")["Vc"].to_numpy()
    got = check.score(other)
    assert got["t"].iloc[0] == pytest.approx(other.sort_values("t")["t"].iloc[first])
    for j in (first, 200, 500, len(v) - 1):
        want = max(by_hand(v, j, 2, CURRENT_BASE) / worst[0], by_hand(v, j, 15, CURRENT_BASE) / worst[1]) * worst[1]
        assert got["score"].iloc[j - first] == pytest.approx(want, rel=1e-9)
    again = make_detector("current-check", twin).scorer.with_state(check.state())
    np.testing.assert_allclose(again.score(other)["score"], got["score"], rtol=1e-12)
    with pytest.raises(NotCalibratedError, match="calibrate the twin again"):
        make_detector("current-check", twin).scorer.with_state({})          # a calibration from before


@pytest.fixture(scope="module")
def spike():
    """A realistic Otter waypoint mission with a current spike at 400 s, and the same mission without it."""
    kw = dict(vessel="otter", maneuver="waypoint", duration=1200.0, seed=7, world="realistic")
    return (simulate(Scenario(**kw, disturbance=Disturbance("current", 0.65, onset=ONSET, duration=120.0))),
            simulate(Scenario(**kw)))


def test_the_current_check_sees_the_spike_through_the_noisy_sensor(spike):
    twin = DigitalTwin.load(twins_dir() / "otter-waypoint-quick-realistic")
    assert reads_current(twin)
    disturbed, clean = spike
    on = disturbed["ood"].to_numpy() == 1
    step = disturbed["Vc"].to_numpy() - clean["Vc"].to_numpy()      # the same draws: the spike alone
    np.testing.assert_allclose(step[on], SPIKE, atol=1e-9)
    np.testing.assert_allclose(step[~on], 0.0, atol=1e-9)
    check = make_detector("current-check", twin).scorer.fit(clean_missions([11, 12]))
    s, c = check.score(disturbed), check.score(clean)
    during = s["t"].between(ONSET + 15, ONSET + 119)        # both recent means hold the spike alone
    # m/s: at least the 15-sample mean's residual, most of the 0.15 m/s step, less what the random walk wanders
    # meanwhile (in this mission it drifts down), against the wander of the same 20 minutes without it
    assert s.loc[during, "score"].median() > 0.1 and s.loc[during, "score"].min() > 0.06
    assert c["score"].max() < 0.08
    folded = make_detector("oddit-norm+pos+rms+cur", twin)
    assert folded.name == "oddit-norm+pos+rms+cur" and R.parse("oddit-norm+cur+rms+pos").name == folded.name


def test_a_twin_that_reads_no_current_has_no_current_check(spike):
    twin = DigitalTwin.load(twins_dir() / "otter-waypoint-unobserved-quick-realistic")
    assert not reads_current(twin)
    with pytest.raises(ConfigError, match="reads the measured current Vc, which the otter-waypoint-unobserved twin"):
        make_detector("current-check", twin).scorer.score(spike[0])
    assert "reads none" in R.unavailable_why("oddit-norm+cur", twin.vessel, twin.maneuver, current=False)
    cands = R.applicable_to(R.candidates_for("realistic"), twin)
    assert cands and not any(R.needs_current(n) for n in cands)
    observed = DigitalTwin.load(twins_dir() / "otter-waypoint-quick-realistic")
    assert {"oddit-norm+pos+rms+cur", "oddit-norm+pos+rms+cur+hold"} <= set(R.applicable_to(R.candidates_for("realistic"),
                                                                                           observed))
    assert "current-check" in R.checks_for("realistic") and "current-check" not in R.checks_for("paper")


def test_oddit_score_refuses_the_current_check_for_a_twin_without_the_current(spike, tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    log = tmp_path / "spike.csv"
    spike[0].to_csv(log, index=False)
    r = subprocess.run([sys.executable, "-m", "oddit", "score", "--twin", "otter-waypoint-unobserved-quick-realistic",
                        "--input", str(log), "--detector", "oddit-norm+cur", "--out", str(tmp_path / "s.csv")],
                       cwd=Path(__file__).resolve().parents[2], capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "reads the measured current (the current check)" in r.stderr
    assert "choose a detector without it" in r.stderr and not (tmp_path / "s.csv").exists()
