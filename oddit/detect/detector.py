"""``Detector`` = a scorer and a decision: the only place an alarm is made.

The scorer gives one number per present t (``oddit.detect.scorers``); the ``Decision`` (a threshold
rule's threshold and alarm logic, ``oddit.detect.decision``) turns it into the 0/1 alarm.  ``fit``
on normal training missions takes the paper rule (mean + 3 std of the scorer's training values),
``calibrate`` fits the calibrated rule on validation missions; a stored decision (the twin's
calibration, ``oddit.detect.calibration``) is set with ``set_decision``.  ``score`` gives the frame
every user of alarms reads: the CLI, experiments, the Live twin and the threshold studio.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from ..errors import NotFittedError
from .decision import Decision, tune_calibrated
from .registry import make_scorer
from .scorers import Scorer

if TYPE_CHECKING:
    from ..twin.twin import DigitalTwin, Forecasts

__all__ = ["Detector", "make_detector"]


class Detector:
    """A scorer and the decision that turns its score into an alarm (scikit-learn/PyOD-style).

    Parameters
    ----------
    scorer : Scorer or None
        From ``oddit.detect.registry.make_scorer`` (``make_detector`` builds both from a name); None for
        a detector that only decides stored scores again (``decide``; the threshold studio).

    Fitted attributes: ``decision_`` (``Decision``), ``threshold_`` (its threshold) and
    ``train_scores_`` (the values the paper rule was fitted on).
    """

    def __init__(self, scorer: Scorer | None):
        self.scorer = scorer

    @property
    def name(self) -> str:
        return self.scorer.name if self.scorer is not None else ""

    @property
    def mode(self) -> str:
        """The future-controls mode it scores in ("" for stored scores)."""
        return self.scorer.mode_ if self.scorer is not None else ""

    @property
    def threshold_(self) -> float:
        return self._decision().threshold

    def _decision(self) -> Decision:
        if not hasattr(self, "decision_"):
            raise NotFittedError(f"detector {self.name} has no decision yet: fit(normal missions), calibrate(...) "
                                 "or set_decision(a stored one)")
        return self.decision_

    def fit(self, missions: pd.DataFrame, forecasts: Forecasts | None = None) -> "Detector":
        """The scorer's normal statistics and the paper rule's decision from normal ``missions`` (the
        twin is fitted on them first if it is not yet).  ``forecasts``: ``twin.forecasts(missions,
        mode)``, to share one DTM pass between detectors."""
        twin = self.scorer.twin
        if not hasattr(twin, "threshold_"):
            twin.fit(missions)
        self.scorer.fit(missions, forecasts)
        self.train_scores_ = self.scorer.train_values_
        self.decision_ = Decision("paper", self.scorer.paper_threshold())
        return self

    def calibrate(self, normal: pd.DataFrame, disturbed: pd.DataFrame, windows: dict, per_hour: float = 1.0,
                  forecasts: tuple[Forecasts | None, Forecasts | None] = (None, None), tail: bool = True) -> "Detector":
        """The calibrated rule's decision on validation missions: the false-alarm budget ``per_hour`` on
        the ``normal`` ones, the alarm logic chosen on the ``disturbed`` ones (``windows``: mission ->
        (onset, end) [s]); the scorer must have its normal statistics (``fit`` or ``with_state``).
        ``tail``: extrapolate the tail where validation is too short for the budget (``tune_calibrated``)."""
        self.decision_ = tune_calibrated(self.scorer.score(normal, forecasts[0]),
                                         self.scorer.score(disturbed, forecasts[1]), windows, per_hour, tail=tail)
        return self

    def set_decision(self, decision: Decision) -> "Detector":
        """This detector deciding with ``decision`` (e.g. the twin's stored calibrated one); returns self."""
        self.decision_ = decision
        return self

    def decide(self, scores: pd.DataFrame) -> pd.DataFrame:
        """``scores`` (mission, t, score, sorted by t within each mission) with ``threshold``, ``alarm``
        (0/1: the score above the threshold, shaped by the decision's alarm logic), ``detector``,
        ``mode`` and ``rule``; the scores stay as they are."""
        dec = self._decision()
        out = scores.copy()
        out["threshold"] = dec.threshold
        out["alarm"] = dec.logic.apply_frame(out, dec.threshold)
        out["detector"], out["mode"], out["rule"] = self.name, self.mode, dec.rule
        return out

    def score(self, missions: pd.DataFrame, forecasts: Forecasts | None = None) -> pd.DataFrame:
        """Rows of mission, t, score (higher = more OOD), threshold, alarm, detector, mode, rule (and
        ood where given), one per mission and present t the scorer scores."""
        self._decision()
        return self.decide(self.scorer.score(missions, forecasts))

    def decision_function(self, missions: pd.DataFrame, forecasts: Forecasts | None = None) -> np.ndarray:
        """Scores (n_rows,), higher = more OOD, rows as in ``score``."""
        return self.scorer.score(missions, forecasts)["score"].to_numpy()

    def predict(self, missions: pd.DataFrame, forecasts: Forecasts | None = None) -> np.ndarray:
        """The alarm (n_rows,) of 0/1, rows as in ``score``."""
        return self.score(missions, forecasts)["alarm"].to_numpy().astype(int)


def make_detector(name: str, twin: DigitalTwin, mode: str | None = None) -> Detector:
    """The detector ``name`` (``oddit.detect.registry``) on ``twin`` in future-controls ``mode``, unfitted."""
    return Detector(make_scorer(name, twin, mode))
