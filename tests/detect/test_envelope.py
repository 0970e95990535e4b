"""OOD arrival: the state-only envelope, by hand and on a simulated current spike."""
import math

import numpy as np
import pandas as pd
import pytest

from oddit.errors import DataError, NotFittedError
from oddit.sim.scenario import Disturbance, Scenario, make_plan
from oddit.sim.simulate import simulate
from oddit.detect.envelope import StateEnvelope, arrival_time, lead_before_arrival


def test_bands_and_arrival_by_hand():
    rng = np.random.default_rng(0)
    normal = pd.DataFrame({f: rng.uniform(0.0, 1.0, 5000) for f in ("u", "v", "r", "psi")})
    env = StateEnvelope("mariner", q=0.0, margin=0.1).fit(normal)
    assert env.features == ("u", "v", "r")                          # heading bounds nothing
    # bands: [min - 0.1 range, max + 0.1 range] ~ [-0.1, 1.1]
    test = pd.DataFrame({"u": [0.5, 1.05, 1.2, 0.5], "v": [0.5, 0.5, 0.5, -0.3], "r": 0.5, "psi": 9.0})
    assert env.outside(test).tolist() == [False, False, True, True]
    t = np.arange(10.0)
    out = np.array([0, 1, 0, 0, 0, 1, 1, 0, 0, 0], dtype=bool)
    assert arrival_time(t, out, onset=3.0, end=4.0, after_s=3.0) == 5.0   # the one at t=1 is before onset
    assert math.isnan(arrival_time(t, out, onset=7.0, end=8.0, after_s=1.0))
    assert lead_before_arrival(2.0, 5.0) == 3.0 and math.isnan(lead_before_arrival(math.nan, 5.0))


def test_envelope_refuses_disturbed_data_and_needs_fit():
    with pytest.raises(NotFittedError):
        StateEnvelope("otter").outside(pd.DataFrame({"u": [1.0]}))
    with pytest.raises(DataError, match="ood = 1"):
        StateEnvelope("otter").fit(pd.DataFrame({"u": [1.0], "ood": [1]}))


def test_a_strong_current_spike_drives_the_otter_out_of_its_envelope():
    plan = make_plan("rq1", "otter", seed=0)
    env = StateEnvelope("otter").fit(simulate(plan.train))
    unseen = simulate(plan.test[:14])                                # other paths, sensor noise
    assert not env.outside(unseen[unseen.ood == 0]).any()            # unseen normal seconds stay inside
    sc = Scenario("otter", "waypoint", seed=3, duration=900.0, disturbance=Disturbance("current", 1.5, onset=300.0))
    m = simulate([sc])
    assert not env.outside(m[m.t < 300]).any()
    assert 300.0 <= arrival_time(m["t"], env.outside(m), 300.0, 420.0) < 320.0
