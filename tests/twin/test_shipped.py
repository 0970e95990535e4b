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
