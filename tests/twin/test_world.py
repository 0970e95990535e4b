"""A twin knows its world: recorded in its manifest, data of the other world refused unless asked,
and nothing it or a detector scores reads the realistic log's true states."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from oddit.detect.detector import make_detector
from oddit.detect.envelope import StateEnvelope
from oddit.errors import TwinFormatError, TwinMismatchError
from oddit.sim.scenario import Disturbance, Scenario
from oddit.sim.simulate import simulate
from oddit.twin import DigitalTwin


@pytest.fixture(scope="module")
def realistic_zigzag():
    """A realistic Mariner zigzag with the rudder stuck where it is at 300 s."""
    return simulate(Scenario("mariner", "zigzag", duration=700.0, zigzag_delta=math.radians(20), seed=5,
                             world="realistic", disturbance=Disturbance("rudder-stuck", onset=300.0)))


def test_a_paper_twin_refuses_realistic_data_unless_asked(twin, realistic_zigzag):
    assert twin.world == "paper"
    with pytest.raises(TwinMismatchError, match="realistic world given to a twin of the paper world.*--any-world"):
        twin.check(realistic_zigzag)
    try:
        twin.any_world = True
        assert len(twin.check(realistic_zigzag)) == len(realistic_zigzag)
    finally:
        twin.any_world = False
    # a log of no stated world (a real vessel's) is accepted
    assert len(twin.check(realistic_zigzag.drop(columns="world"))) == len(realistic_zigzag)


def test_the_world_is_kept_in_the_manifest(twin, tmp_path):
    folder = twin.save(tmp_path / "tw")
    man = json.loads((folder / "manifest.json").read_text())
    assert man["world"] == "paper"
    man["world"] = "realistic"
    (folder / "manifest.json").write_text(json.dumps(man))
    assert DigitalTwin.load(folder).world == "realistic"
    man["world"] = "moon"
    (folder / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(TwinFormatError, match="world 'moon'; expected one of paper, realistic"):
        DigitalTwin.load(folder)


@pytest.mark.parametrize("name", ["oddit", "oddit-norm+pos", "reactive", "ekf"])
def test_no_detector_reads_the_true_states(twin, zigzag_data, realistic_zigzag, name):
    """Scramble every *_true column: the scores stay exactly what they were."""
    det = make_detector(name, twin).fit(zigzag_data[0])
    df = realistic_zigzag.drop(columns="world")
    scrambled = df.copy()
    rng = np.random.default_rng(0)
    for c in [c for c in df.columns if c.endswith("_true")]:
        scrambled[c] = rng.permutation(df[c].to_numpy())
    a, b = det.score(df), det.score(scrambled)
    np.testing.assert_array_equal(a["score"].to_numpy(), b["score"].to_numpy())
    np.testing.assert_array_equal(a["alarm"].to_numpy(), b["alarm"].to_numpy())


def test_the_envelope_reads_the_truth_where_a_log_has_it(zigzag_data, realistic_zigzag):
    env = StateEnvelope("mariner").fit(zigzag_data[0])
    df = realistic_zigzag.copy()
    truth = env.outside(df)
    noisy = df.copy()
    noisy["u"] = 1e3                                  # the instruments say something absurd ...
    np.testing.assert_array_equal(env.outside(noisy), truth)    # ... the arrival is the true state's
    assert env.outside(df.drop(columns=[c for c in df.columns if c.endswith("_true")]).assign(u=1e3)).all()
