"""Cross-fitted calibration of a card twin whose validation split is too short for its budget.

A card twin validates on a third of its missions (``card_twin.split_missions``): on 2 h of logs that is
0.75 h, and a budget of 1 false alarm per hour needs about 3 h to be fitted.  A threshold read off three
missions cannot see a mission unlike all three.  Here every mission is scored *out of fold* instead: the
missions are cut into ``FOLDS`` folds, the kept validation split the first; the shipped twin scores it,
and for each other fold a twin of the same settings, trained on every mission but that fold's, scores
that fold (its scorers' normal statistics fitted on its own training missions).  The calibrated rule,
the alarm logic and the recommended detector are then fitted on the scores of all the folds together:
every mission is validation once, never scored by a twin that trained on it.  The thresholds so fitted
are the shipped twin's: each fold twin trains on about as many missions as it (two thirds), so their
scores on unseen missions are alike (cross-conformal calibration; slightly conservative).

The fold twins are kept in the twin's folder (``crossfit/fold1``, ...), tied to its manifest, so a
second calibration adds detectors without training them again.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from ..detect.calibration import _sha
from ..detect.decision import hours_needed
from ..detect.detector import make_detector
from ..errors import DataError
from .missions import _LogMissions, _Scored, log_events

__all__ = ["CrossFitted", "FOLDS", "needs_crossfit", "fold_missions"]

FOLDS = 3                 # the validation split and the training missions halved: each mission validates once
FOLD_DIR = "crossfit"     # in the twin's folder
MISSION_OFFSET = 100_000  # fold j's disturbed missions are numbered from j x this (one pooled set)


def needs_crossfit(validation: pd.DataFrame, per_hour: float = 1.0) -> bool:
    """Whether the normal ``validation`` split (1 s samples) is too short for ``per_hour`` to be fitted
    empirically (``decision.hours_needed``): then the twin is calibrated cross-fitted."""
    return len(validation) / 3600.0 < hours_needed(per_hour)


def _key(frame: pd.DataFrame) -> str:
    """The column that names a mission (the segments of one trial, split by a gap, stay together)."""
    return "source" if "source" in frame.columns else "mission"


def fold_missions(train: pd.DataFrame, seed: int = 0, folds: int = FOLDS) -> list[list]:
    """The training missions (by ``_key``) shuffled with ``seed`` and cut into ``folds - 1`` folds of
    about equal size (fewer where there are fewer missions), each a list of mission names."""
    names = list(pd.unique(train[_key(train)]))
    order = np.random.default_rng(seed + 1).permutation(len(names))
    return [[names[i] for i in part] for part in np.array_split(order, min(folds - 1, len(names))) if len(part)]


class _Fold(_Scored):
    """One fold other than the first: its twin (trained on every mission but the fold's), its normal
    missions, their injected faults, and the detectors fitted on the twin's training missions."""

    def __init__(self, twin, train: pd.DataFrame, normal: pd.DataFrame, seed: int, number: int):
        self.twin, self.train, self.number, self._fc, self._det = twin, train, number, {}, {}
        self.normal = normal.assign(mission=[f"fold{number}/{m}" for m in normal["mission"]])
        try:
            disturbed, windows, self.events = log_events(normal, twin, seed + number)
        except DataError:                 # no mission of the fold is long enough for a fault: its normal hours count
            disturbed, windows, self.events = None, {}, []
        off = number * MISSION_OFFSET
        self.disturbed = None if disturbed is None else disturbed.assign(mission=disturbed["mission"] + off)
        self.windows = {m + off: w for m, w in windows.items()}

    def forecasts(self, part: str, mode: str):
        if (part, mode) not in self._fc:
            self._fc[(part, mode)] = self.twin.forecasts(getattr(self, part), mode)
        return self._fc[(part, mode)]

    def detector(self, name: str, mode: str):
        """``name`` in ``mode`` on this fold's twin, its normal statistics fitted on the fold's training."""
        if (name, mode) not in self._det:
            det = make_detector(name, self.twin, mode)
            if det.scorer.needs_state:
                det.scorer.fit(self.train, self.forecasts("train", det.scorer.forecast_mode or mode))
            self._det[(name, mode)] = det
        return self._det[(name, mode)]


class CrossFitted(_LogMissions):
    """A card twin's missions for calibration, every one scored out of fold (module docstring): the
    shipped twin's training split and forecasts as ``_LogMissions`` has them; its validation scores,
    events and windows pooled with the other folds'."""

    def __init__(self, twin, folder: Path, seed: int, say: Callable[[str], None] = print, folds: int = FOLDS):
        super().__init__(twin, folder, seed)
        key = _key(self.train)
        parts = fold_missions(self.train, seed, folds)
        everything = pd.concat([self.train, self.normal], ignore_index=True)
        everything.attrs["vessel"] = twin.vessel
        self.folds: list[_Fold] = []
        for j, names in enumerate(parts, start=1):
            inside = everything[key].isin(names)
            fold_train = everything[~inside].reset_index(drop=True)
            fold_normal = everything[inside].reset_index(drop=True)
            for part in (fold_train, fold_normal):
                part.attrs["vessel"] = twin.vessel
            fold_twin = _fold_twin(twin, folder, j, fold_train, names, say, len(parts))
            self.folds.append(_Fold(fold_twin, fold_train, fold_normal, seed, j))
        self.events = [*self.events, *(e for f in self.folds for e in f.events)]
        self.windows = {**self.windows, **{m: w for f in self.folds for m, w in f.windows.items()}}

    def scored(self, det, part: str) -> pd.DataFrame:
        own = super().scored(det, part)
        return pd.concat([own, *(f.scored(f.detector(det.name, det.mode), part) for f in self.folds
                                 if getattr(f, part) is not None)], ignore_index=True)

    @property
    def normal_hours(self) -> float:
        return (len(self.normal) + sum(len(f.normal) for f in self.folds)) / 3600.0

    def describe(self) -> dict:
        """The folds in words, for the calibration file."""
        key = _key(self.normal)
        return {"folds": 1 + len(self.folds),
                "missions": [sorted(map(str, pd.unique(self.normal[key])))]
                + [sorted(map(str, pd.unique(f.normal[key]))) for f in self.folds],
                "rule": "each fold's missions scored by a twin trained on the other folds' (the first fold: the "
                        "validation split, by the shipped twin); the calibrated rule and the recommendation "
                        "fitted on all the folds' scores together"}


def _fold_twin(twin, folder: Path, number: int, train: pd.DataFrame, names: list, say, total: int):
    """Fold ``number``'s twin: the one kept in the folder where it was trained for this manifest on these
    missions, else a twin of ``twin``'s settings trained now on ``train`` and kept."""
    from ..twin import DigitalTwin

    where = Path(folder) / FOLD_DIR / f"fold{number}"
    tag = {"of_manifest_sha256": _sha(Path(folder)), "validates_on": sorted(map(str, names))}
    try:
        if json.loads((where / "fold.json").read_text()) == tag:
            return DigitalTwin.load(where)
    except (OSError, ValueError):                  # ValueError: also a TwinFormatError
        pass                                        # none kept, or for another manifest: train it
    say(f"cross-fitting: fold twin {number} of {total}, trained on {train[_key(train)].nunique()} mission(s) "
        f"({len(train) / 3600.0:.2f} h), validates on {len(names)}")
    fold = DigitalTwin(twin.vessel, twin.maneuver, twin.profile_, twin.future_controls, twin.reduce, twin.window,
                       twin.horizon, twin.seed, twin.current, twin.fidelity, twin.world, card=twin.card)
    fold.trained_on_ = f"fold {number} of {twin.name}'s cross-fitted calibration"
    fold.fit(train)
    fold.save(where)
    (where / "fold.json").write_text(json.dumps(tag))
    return fold
