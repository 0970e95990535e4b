"""The model-based baseline: the vessel's EKF and its normalised innovation squared (NIS)."""
from __future__ import annotations

import numpy as np
import pytest

from oddit.detect.detector import make_detector
from oddit.errors import NotFittedError
from oddit.sim.scenario import Disturbance, Scenario
from oddit.sim.simulate import simulate
from oddit.twin import DigitalTwin

ONSET = 400.0


@pytest.fixture(scope="module")
def otter():
    """Realistic Otter missions: four normal ones to fit on, a clean one and its thruster-fault twin."""
    sc = dict(vessel="otter", maneuver="waypoint", duration=900.0, world="realistic")
    normal = simulate([Scenario(**sc, seed=s) for s in (11, 12, 13, 14)])
    test = simulate([Scenario(**sc, seed=3), Scenario(**sc, seed=3, disturbance=Disturbance("thruster", 0.3, onset=ONSET))])
    twin = DigitalTwin("otter", "waypoint", profile="test", world="realistic")   # names the vessel and world only
    return twin, normal, test


@pytest.mark.parametrize("name", ["ekf", "ekf-cusum"])
def test_the_ekf_is_consistent_on_normal_missions_and_sees_a_weak_thruster(otter, name):
    twin, normal, test = otter
    det = make_detector(name, twin)
    with pytest.raises(NotFittedError):
        det.score(test)
    det.fit(normal)
    s = det.score(test)
    clean, fault = s[s["mission"] == 0], s[s["mission"] == 1]
    if name == "ekf":
        # the Q scale makes the mean NIS / m about 1 on normal missions it was not fitted on
        assert 0.3 < clean["score"].iloc[1:].mean() < 3.0
    window = fault["t"].between(ONSET + 30, ONSET + 119)
    assert fault.loc[window, "score"].median() > 3 * np.quantile(clean["score"], 0.99)
    before = fault["t"] < ONSET
    np.testing.assert_array_equal(fault.loc[before, "score"].to_numpy(), clean.loc[clean["t"] < ONSET, "score"].to_numpy())


def test_the_ekf_state_round_trips(otter):
    twin, normal, test = otter
    det = make_detector("ekf-cusum", twin).fit(normal)
    again = make_detector("ekf-cusum", twin)
    again.scorer.with_state(det.scorer.state())
    np.testing.assert_array_equal(again.scorer.score(test)["score"], det.scorer.score(test)["score"])
