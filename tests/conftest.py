import dataclasses
import math
from pathlib import Path

import pytest

from oddit.sim.scenario import Disturbance, Scenario, make_plan
from oddit.sim.simulate import simulate
from oddit.twin import DigitalTwin

ROOT = Path(__file__).resolve().parents[1]
MSS_DATA = ROOT / "tests" / "data" / "mss"     # MSS reference trajectories, kept with the tests (data)


@pytest.fixture(scope="session")
def validation_dir() -> Path:
    """The MSS reference trajectories; missing files fail the tests that need them (never a skip)."""
    missing = [n for n in ("mariner_zigzag_20_20.csv", "remus100_open_loop.csv", "otter_open_loop.csv")
               if not (MSS_DATA / n).is_file()]
    assert not missing, f"MSS reference data missing from {MSS_DATA}: {', '.join(missing)}"
    return MSS_DATA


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
