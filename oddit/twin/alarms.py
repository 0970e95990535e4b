"""Alarm logic: per-second exceedances of a threshold -> alarm episodes, as a bridge alarm raises them.

Three settings, all in samples of 1 s:
- on-delay ``k`` of ``n``: the alarm rises at the first second where at least k of the last n
  seconds (this one included) exceeded the threshold (k = n = 1: at once);
- ``off_delay``: once raised, it clears only after ``off_delay`` seconds in a row without an
  exceedance (hysteresis; 0: it clears with the first quiet second);
- ``min_gap``: an alarm that would rise within ``min_gap`` seconds of the last one's end joins it,
  so one situation is one episode.
The raw scores stay untouched (AUROC is computed on them); this only shapes the 0/1 ``alarm``.
The default ``AlarmLogic()`` is the identity: alarm = exceedance, as the paper decides.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numba import njit

from ..errors import ConfigError

__all__ = ["AlarmLogic"]


@njit(cache=True)
def _episodes(x, rise, off_delay, min_gap, out):
    """The alarm state machine over one mission's seconds (compiled: calibration runs it often)."""
    on, quiet, since_end = False, 0, -1          # since_end -1: no episode has ended yet
    for i in range(x.size):
        if not on:
            if since_end >= 0:
                since_end += 1
            if rise[i]:
                if 0 <= since_end <= min_gap:
                    out[i - since_end:i] = 1     # too soon after the last one: one episode
                on, quiet = True, 0
        elif x[i]:
            quiet = 0
        else:
            quiet += 1
            if quiet > off_delay:
                on, since_end = False, 0
        out[i] = 1 if on else 0


@dataclass(frozen=True)
class AlarmLogic:
    """k-of-n on-delay, off-delay and minimum gap between episodes [samples of 1 s]."""

    k: int = 1
    n: int = 1
    off_delay: int = 0
    min_gap: int = 0

    def validate(self) -> "AlarmLogic":
        for name in ("k", "n", "off_delay", "min_gap"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < (1 if name in "kn" else 0):
                raise ConfigError(f"alarm logic {name} must be an integer >= {1 if name in 'kn' else 0}; got {v!r}")
        if self.k > self.n:
            raise ConfigError(f"alarm logic needs k <= n (k of the last n seconds); got k={self.k}, n={self.n}")
        return self

    @property
    def is_identity(self) -> bool:
        return self.k == 1 and self.off_delay == 0 and self.min_gap == 0

    def apply(self, exceed) -> np.ndarray:
        """Alarm (0/1, int8) for one mission's exceedances, a sequence of bools one per second."""
        self.validate()
        x = np.asarray(exceed, dtype=bool)
        if self.is_identity:
            return x.astype(np.int8)
        # on-delay: k of the last n (a running count over a window of n)
        c = np.concatenate([[0], np.cumsum(x)])
        idx = np.arange(1, x.size + 1)
        rise = (c[idx] - c[np.maximum(idx - self.n, 0)]) >= self.k
        out = np.zeros(x.size, dtype=np.int8)
        _episodes(x, rise, self.off_delay, self.min_gap, out)
        return out

    def apply_frame(self, scores, threshold: float):
        """``scores`` (a DataFrame of mission, t, score sorted by mission and t) -> its 0/1 alarm column."""
        out = np.zeros(len(scores), dtype=np.int8)
        above = scores["score"].to_numpy() > threshold
        for _, pos in scores.groupby("mission", sort=False).indices.items():
            out[pos] = self.apply(above[pos])
        return out

    def describe(self) -> str:
        """In words, e.g. "3 of 5 s above, joined within 60 s"."""
        parts = ["every second above" if self.k == 1 else f"{self.k} of {self.n} s above"]
        if self.off_delay:
            parts.append(f"held {self.off_delay} s")
        if self.min_gap:
            parts.append(f"joined within {self.min_gap} s")
        return ", ".join(parts)

    def to_dict(self) -> dict:
        return asdict(self)
