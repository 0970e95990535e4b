"""Min-max scaling to [0, 1], fitted on training data only; test values are not clipped."""
from __future__ import annotations

import numpy as np

__all__ = ["MinMaxScaler"]


class MinMaxScaler:
    """Per-feature (x - min) / (max - min); a constant feature gets range 1 (no division by 0)."""

    def __init__(self, data_min: np.ndarray | None = None, data_max: np.ndarray | None = None):
        self.data_min_ = None if data_min is None else np.asarray(data_min, dtype=float)
        self.data_max_ = None if data_max is None else np.asarray(data_max, dtype=float)

    def fit(self, X: np.ndarray) -> "MinMaxScaler":
        self.data_min_ = X.min(axis=0)
        self.data_max_ = X.max(axis=0)
        return self

    @property
    def scale_(self) -> np.ndarray:
        rng = self.data_max_ - self.data_min_
        return np.where(rng > 0, rng, 1.0)

    def transform(self, X: np.ndarray) -> np.ndarray:
        return (X - self.data_min_) / self.scale_

    def to_dict(self) -> dict:
        return {"min": self.data_min_.tolist(), "max": self.data_max_.tolist()}

    @classmethod
    def from_dict(cls, d: dict) -> "MinMaxScaler":
        return cls(d["min"], d["max"])
