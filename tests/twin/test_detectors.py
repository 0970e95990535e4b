"""One contract for every detector: fit/score/predict, NotFittedError, shapes, OOD scores higher, seeds."""
import numpy as np
import pytest

from oddit.twin.detectors import DETECTORS, make_detector
from oddit.errors import ConfigError, NotFittedError
from oddit.twin import DigitalTwin


@pytest.fixture(scope="module", params=DETECTORS)
def fitted(request, twin, zigzag_data):
    det = make_detector(request.param, twin)
    with pytest.raises(NotFittedError):
        det.score(zigzag_data[1])
    assert det.fit(zigzag_data[0]) is det
    return det


def test_contract(fitted, zigzag_data):
    s = fitted.score(zigzag_data[1])
    assert {"mission", "t", "score", "threshold", "alarm", "ood", "detector"} <= set(s.columns)
    scores = fitted.decision_function(zigzag_data[1])
    assert scores.shape == (len(s),) and np.isfinite(scores).all()
    np.testing.assert_array_equal(fitted.predict(zigzag_data[1]), (scores > fitted.threshold_).astype(int))
    assert fitted.threshold_ > 0


def test_threshold_rule(fitted, twin):
    """Every detector, ODDIT included: mean + 3 std of its own training scores (ODDIT's are the
    twin's training step errors, so its threshold is the twin's)."""
    s = np.asarray(fitted.train_scores_, dtype=float)
    assert s.size > 100 and fitted.threshold_ == pytest.approx(s.mean() + 3 * s.std())
    assert (fitted.name != "oddit") or fitted.threshold_ == twin.threshold_


def test_disturbed_scores_higher(fitted, zigzag_data):
    s = fitted.score(zigzag_data[1])
    assert s.loc[s.ood == 1, "score"].mean() > s.loc[(s.ood == 0) & (s.t < 300), "score"].mean()


def test_same_seed_same_scores(fitted, zigzag_data):
    other = make_detector(fitted.name, DigitalTwin("mariner", profile="test", seed=0)).fit(zigzag_data[0])
    np.testing.assert_allclose(other.decision_function(zigzag_data[1]), fitted.decision_function(zigzag_data[1]),
                               rtol=1e-5)


def test_unknown_detector(twin):
    with pytest.raises(ConfigError, match="oddit, dtm-r, dtm-e, reactive"):
        make_detector("lof", twin)


def test_recorded_mode_gets_its_own_threshold(twin, zigzag_data):
    det = make_detector("oddit", twin, mode="recorded").fit(zigzag_data[0])
    assert det.threshold_ != twin.threshold_
    assert det.threshold_ == pytest.approx(det.train_scores_.mean() + 3 * det.train_scores_.std())
    s = det.score(zigzag_data[1])
    assert (s["mode"] == "recorded").all()


def test_dtm_e_decides_per_state_and_is_no_multiple_of_dtm_r(twin, zigzag_data):
    """DTM-E = largest Euclidean distance of a predicted state from the true one (threshold on the
    per-state distances); DTM-R = RMSE over the whole forecast. Before, DTM-E was sqrt(H n) DTM-R."""
    r = make_detector("dtm-r", twin).fit(zigzag_data[0])
    e = make_detector("dtm-e", twin).fit(zigzag_data[0])
    sr, se = r.score(zigzag_data[1]), e.score(zigzag_data[1])
    assert np.array_equal(sr["t"], se["t"])
    ratio = se["score"].to_numpy() / sr["score"].to_numpy()
    assert ratio.std() > 0.01 * ratio.mean()                          # not a constant multiple any more
    # the largest per-state distance is at least the RMSE over states and steps ...
    assert (se["score"].to_numpy() >= sr["score"].to_numpy() * np.sqrt(len(twin.state_features)) - 1e-9).all()
    # ... and its threshold comes from one value per predicted state: H per scored window
    rows = len(make_detector("dtm-r", twin).fit(zigzag_data[0]).train_scores_)
    assert len(e.train_scores_) == rows * twin.horizon
