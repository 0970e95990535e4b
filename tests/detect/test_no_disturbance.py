"""Scorers see no disturbance: they are given each mission's plan (waypoints, pilot, manoeuvre settings),
never the Scenario with its disturbance, so scoring with and without the disturbance object gives
identical frames, for every detector, the steering check and plan mode included."""
import dataclasses
import math

import pandas as pd
import pytest

from oddit.detect import registry as R
from oddit.detect.detector import make_detector
from oddit.errors import ConfigError
from oddit.sim.mission import MissionPlan, plan_of
from oddit.sim.scenario import Disturbance, Scenario


def test_a_plan_holds_no_disturbance_and_no_seed():
    sc = Scenario("mariner", "zigzag", duration=300.0, seed=9, disturbance=Disturbance("actuator", math.radians(45)))
    plan = sc.plan
    assert type(plan) is MissionPlan and not hasattr(plan, "disturbance") and not hasattr(plan, "seed")
    assert plan_of(sc) == plan == plan_of(plan) and MissionPlan.from_dict(sc.to_dict()) == plan


@pytest.fixture(scope="module")
def shared(twin, zigzag_data, zigzag_scenarios):
    """One DTM pass each: the training missions, and the fault given with and without its disturbance."""
    train, fault, _ = zigzag_data
    with_fault = zigzag_scenarios[1]                                  # the Scenario with its disturbance
    without = [dataclasses.replace(s, disturbance=Disturbance()) for s in with_fault]
    return (twin.forecasts(train, None, zigzag_scenarios[0]), twin.forecasts(fault, None, with_fault),
            twin.forecasts(fault, None, without))


@pytest.mark.parametrize("name", R.expand(("paper", "candidates", "checks")))
def test_scores_are_the_same_with_and_without_the_disturbance(name, twin, zigzag_data, shared):
    train, fault, _ = zigzag_data
    f_train, f_with, f_without = shared
    if not R.applicable_to([name], twin):   # the current check on a twin without Vc, the trimmed one without
        # periodic fixes, the drift check where no current is: refused, by name
        with pytest.raises(ConfigError, match="reads the measured current Vc|has no periodic fixes|sees no current"):
            make_detector(name, twin).fit(train, f_train)
        return
    det = make_detector(name, twin).fit(train, f_train)
    pd.testing.assert_frame_equal(det.score(fault, f_with), det.score(fault, f_without))
    assert all(type(p) is MissionPlan for p in f_with.plans.values())


def test_plan_mode_sees_only_the_plan(twin, zigzag_data, zigzag_scenarios):
    fault = zigzag_data[1]
    a = twin.forecasts(fault, "plan", zigzag_scenarios[1])
    b = twin.forecasts(fault, "plan", [s.plan for s in zigzag_scenarios[1]])
    assert (a.missions[0].pred == b.missions[0].pred).all()
