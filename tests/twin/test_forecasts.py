"""Forecast sharing is an object the caller owns: nothing is kept on a (cached, shared) twin."""
import threading

import numpy as np
import pandas as pd
import pytest

from oddit.errors import ConfigError
from oddit.detect.detector import make_detector
from oddit.detect.registry import PAPER as DETECTORS


@pytest.fixture(scope="module")
def fitted(twin, zigzag_data):
    return {d: make_detector(d, twin).fit(zigzag_data[0]) for d in DETECTORS}


def _score_all(fitted, twin, frame):
    shared = twin.forecasts(frame, "causal")
    return {d: det.score(frame, shared) for d, det in fitted.items()}


def test_shared_forecasts_give_the_same_scores_as_none(fitted, twin, zigzag_data):
    frame = zigzag_data[1]
    for d, s in _score_all(fitted, twin, frame).items():
        pd.testing.assert_frame_equal(s, fitted[d].score(frame))
    assert not any(k.startswith("_memo") for k in vars(twin))       # the twin keeps no forecasts


def test_two_threads_scoring_different_missions_on_one_twin(fitted, twin, zigzag_data):
    frames = {"fault": zigzag_data[1], "clean": zigzag_data[2]}
    alone = {k: _score_all(fitted, twin, f) for k, f in frames.items()}
    got, errors, start = {}, [], threading.Barrier(2)

    def work(key):
        try:
            start.wait()
            for _ in range(3):
                got[key] = _score_all(fitted, twin, frames[key])
        except Exception as e:  # noqa: BLE001 - reported below
            errors.append(e)

    threads = [threading.Thread(target=work, args=(k,)) for k in frames]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    for key in frames:
        for d in DETECTORS:
            pd.testing.assert_frame_equal(got[key][d], alone[key][d])
    assert not np.array_equal(got["fault"]["oddit"]["score"], got["clean"]["oddit"]["score"])


def test_forecasts_of_another_frame_or_mode_are_refused(fitted, twin, zigzag_data):
    shared = twin.forecasts(zigzag_data[1], "causal")
    with pytest.raises(ConfigError, match="'causal' mode"):
        make_detector("dtm-r", twin, "recorded").fit(zigzag_data[1], shared)
    with pytest.raises(ConfigError, match="701 rows"):
        fitted["oddit"].score(zigzag_data[1].iloc[:300], shared)
