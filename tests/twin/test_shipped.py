"""The shipped default twins load, match their vessels and score a fresh mission."""
import numpy as np
import pytest

from oddit.sim.pilots import PILOTS
from oddit.sim.scenario import Scenario
from oddit.sim.simulate import simulate
from oddit.twin import DigitalTwin
from oddit.twin.installed import default_twin_path, installed_twins


@pytest.mark.parametrize("vessel,maneuver", sorted(PILOTS))
def test_shipped_twin(vessel, maneuver):
    path = default_twin_path(vessel, maneuver)
    twin = DigitalTwin.load(path)
    man = twin.manifest()
    assert (man["vessel"], man["maneuver"], man["profile"]["name"], man["future_controls"]) == \
        (vessel, maneuver, "quick", "causal")
    s = twin.score(simulate([Scenario(vessel, maneuver, duration=240.0, seed=123)]))
    assert len(s) == 241 - 59 and np.isfinite(s["score"]).all()
    assert path.name in [n for n, _ in installed_twins()]


@pytest.mark.parametrize("name", [n for n, _ in installed_twins()])
def test_shipped_twin_carries_its_calibration(name, monkeypatch):
    """Every shipped twin (the -unobserved variants too) brings both rules' decisions in both modes for
    every detector and scorer that can score it (the steering ones where its pilot has a rudder), and
    its envelope, valid for its manifest: a fresh clone never refits them."""
    import oddit.eval.calibration as C
    from oddit.twin.installed import twins_dir

    monkeypatch.setattr(C, "fit_decisions", lambda *a, **k: pytest.fail(f"{name}: calibration.json is stale"))
    monkeypatch.setattr("oddit.sim.simulate.simulate", lambda *a, **k: pytest.fail(f"{name}: the envelope is missing"))
    from oddit.twin.detectors import DETECTORS, SCORERS, STEERED, detectors_for

    twin = DigitalTwin.load(twins_dir() / name)
    names = detectors_for(DETECTORS + SCORERS, twin.vessel, twin.maneuver)
    steered = (twin.vessel, twin.maneuver) in (("mariner", "waypoint"), ("mariner", "zigzag"), ("container", "zigzag"),
                                               ("remus100", "zigzag"))
    assert set(names) == set(DETECTORS + SCORERS) - (set() if steered else set(STEERED))
    for rule in ("calibrated", "paper"):      # our scorers' too (`oddit twins --fit-thresholds` stores them all)
        got = C.stored_decisions(twin, twins_dir() / name, ("causal", "recorded"), rule=rule, detectors=names)
        assert len(got) == 2 * len(names) and all(np.isfinite(d.threshold) for d in got.values())
    assert got[("oddit", "causal")].threshold == pytest.approx(twin.threshold_)        # paper, own mode
    env = C.stored_envelope(twin, twins_dir() / name)
    assert (env.lower_ < env.upper_).all()


def test_the_installed_twins_of_a_profile_are_found_by_their_pair(tmp_path):
    """``profile_twins``: reproduce --profile standard takes these where they exist, quick elsewhere."""
    import shutil

    from oddit.twin.installed import profile_twins, twins_dir

    assert set(profile_twins("quick")) >= {"mariner-zigzag", "otter-waypoint-unobserved"}
    assert profile_twins("standard", tmp_path) == {}
    shutil.copytree(twins_dir() / "otter-waypoint-unobserved", tmp_path / "otter-copy")
    assert profile_twins("quick", tmp_path) == {"otter-waypoint-unobserved": tmp_path / "otter-copy"}
