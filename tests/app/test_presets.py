"""The Live twin's default scenario and its demo presets fly missions of no plan: no training, validation
or test mission of any plan the twins were trained, calibrated or tested on has their path or zigzag."""
import json

import pytest

from oddit.app.presets import load_presets
from oddit.sim.instruments import APP_WORLD, WORLDS
from oddit.sim.scenario import PLANS, ZIGZAG_ANGLES, Disturbance, Scenario, free_scenario, magnitude_of, make_plan
from oddit.vessels import VESSELS

PAGE_SEED = 0                     # the Live page's default seed (views/live.py: the Seed widget's value)


def _plan_missions(vessel: str):
    """Every mission of every plan a twin of this vessel meets (seed 0, as the shipped twins)."""
    for name in PLANS:
        try:
            p = make_plan(name, vessel, seed=0)
        except Exception:  # noqa: BLE001 - the plan does not apply to this vessel
            continue
        yield from (*p.train, *p.validation, *p.test)


def _key(sc):
    """What makes two missions the same flight: the path, or the zigzag's start and switching."""
    if sc.maneuver == "waypoint":
        return ("waypoint", json.dumps(sc.waypoints))
    return ("zigzag", round(sc.zigzag_delta, 6), round(sc.psi_sw, 6), json.dumps(sc.initial_state(), sort_keys=True))


@pytest.mark.parametrize("vessel", sorted(VESSELS))
def test_the_live_default_and_the_presets_fly_paths_of_no_plan(vessel):
    planned = {_key(s) for s in _plan_missions(vessel)}
    assert len(planned) > 30                                       # the check is not vacuous
    flown = []
    for maneuver in VESSELS[vessel].maneuvers:
        for seed in (PAGE_SEED, 1, 2, 1000):
            kw = {"zigzag_delta": ZIGZAG_ANGLES[2]} if maneuver == "zigzag" else {}     # the page's 20 deg
            flown.append(free_scenario(vessel, maneuver, seed, **kw))
    for p in load_presets():
        if p["vessel"] == vessel:
            world = p.get("world", "paper")
            mag = magnitude_of(p["disturbance"], world)
            flown.append(free_scenario(vessel, p["maneuver"], p["seed"], world=world,
                                       disturbance=Disturbance(p["disturbance"], 0.0 if mag is None else
                                                               mag.to_si(p["magnitude"]), onset=p["onset"])))
    assert not [s for s in flown if _key(s) in planned]


@pytest.mark.parametrize("vessel", sorted(v for v in VESSELS if "zigzag" in VESSELS[v].maneuvers))
def test_a_default_zigzag_is_not_the_papers_training_run(vessel):
    """A Scenario's default zigzag (heading 0, switching at delta) is the paper's training run: the page varies it."""
    paper_run = make_plan("rq2", vessel, seed=0).train[0]
    assert _key(Scenario(vessel, "zigzag", zigzag_delta=paper_run.zigzag_delta, initial=paper_run.initial)) == \
        _key(paper_run)                                                  # the check can tell them apart
    assert _key(free_scenario(vessel, "zigzag", PAGE_SEED, zigzag_delta=paper_run.zigzag_delta)) != _key(paper_run)


@pytest.mark.parametrize("world", WORLDS)
def test_every_vessel_has_a_preset_of_each_world_played_with_its_recommended_twin(world):
    """The app opens in APP_WORLD, so a class sees that world's presets first; the paper's stay."""
    presets = [p for p in load_presets() if p.get("world", "paper") == world]
    assert {p["vessel"] for p in presets} == set(VESSELS)
    assert all(p.get("twin") and p.get("detector") for p in presets)
    assert all(p["twin"].endswith("-realistic") == (world == "realistic") for p in presets)   # the world's own twins
