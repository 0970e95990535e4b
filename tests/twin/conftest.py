import dataclasses
import math

import pytest

from oddit.sim.scenario import Disturbance, Scenario, make_plan
from oddit.sim.simulate import simulate
from oddit.twin import DigitalTwin


@pytest.fixture(scope="session")
def zigzag_scenarios():
    """The scenarios of ``zigzag_data``: (train list, [fault], [clean]), by mission id."""
    plan = make_plan("rq2", "mariner", seed=0, duration=700.0, zigzag_runs=1)
    again = [dataclasses.replace(s, initial={"u": round(s.initial["u"] * 0.95, 4)}, seed=s.seed + 1) for s in plan.train]
    fault = Scenario("mariner", "zigzag", duration=700.0, zigzag_delta=math.radians(20), seed=5,
                     disturbance=Disturbance("actuator", math.radians(45), onset=300.0))
    clean = Scenario("mariner", "zigzag", duration=700.0, zigzag_delta=math.radians(20), seed=5)
    return plan.train + again, [fault], [clean]


@pytest.fixture(scope="session")
def zigzag_data(zigzag_scenarios):
    """Normal mariner zigzags (train: the paper's recipe, from heading 0 at two initial speeds, per
    delta) and one 20-deg zigzag with a 45-deg rudder fault at 300 s (test)."""
    return tuple(simulate(s) for s in zigzag_scenarios)


@pytest.fixture(scope="session")
def twin(zigzag_data):
    return DigitalTwin("mariner", "zigzag", profile="test", seed=0).fit(zigzag_data[0])
