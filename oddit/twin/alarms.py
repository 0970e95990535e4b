"""Alarm logic: per-second exceedances of a threshold -> alarm episodes, as a bridge alarm raises them.

Three settings, all in samples of 1 s:
- on-delay ``k`` of ``n``: the alarm rises at an exceeding second when at least k of the last n
  seconds (this one included) exceeded the threshold (k = n = 1: at once). Only exceedances since
  the last alarm ended count: an alarm that has just cleared does not rise again on its own tail;
- ``off_delay``: once raised, it clears only after ``off_delay`` seconds in a row without an
  exceedance (hysteresis; 0: it clears with the first quiet second);
- ``min_gap``: when alarm *episodes* are counted (false alarms per hour), an alarm that rises
  within ``min_gap`` seconds of the last one's end is the same episode: one situation, one alarm.
  It never changes the 0/1 alarm column, which stays causal (nothing is filled in after the fact).
The raw scores stay untouched (AUROC is computed on them); this only shapes the 0/1 ``alarm``.
The default ``AlarmLogic()`` is the identity: alarm = exceedance, as the paper decides.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from functools import cache

import numpy as np

from ..errors import ConfigError

__all__ = ["AlarmLogic"]


def _alarm(x, k, n, off_delay, out):
    """The alarm state machine over one mission's seconds."""
    on, quiet, count, since = False, 0, 0, 0      # count: exceedances among the last n since the last end
    for i in range(x.size):
        if x[i]:
            count += 1
        if since >= n and x[i - n]:                # the exceedance leaving the window of n
            count -= 1
        since += 1
        if not on:
            if x[i] and count >= k:
                on, quiet = True, 0
        elif x[i]:
            quiet = 0
        else:
            quiet += 1
            if quiet > off_delay:
                on, count, since = False, 0, 0     # later alarms need fresh evidence
        out[i] = 1 if on else 0


def _count_episodes(alarm, min_gap):
    """Rises of ``alarm`` (0/1), a rise within ``min_gap`` samples of the last episode's end joined to it."""
    n, gap, seen = 0, 0, False
    for i in range(alarm.size):
        if alarm[i]:
            if not (i > 0 and alarm[i - 1]) and not (seen and gap <= min_gap):
                n += 1
            seen, gap = True, 0
        else:
            gap += 1
    return n


@cache
def _compiled(fn):
    from numba import njit

    return njit(cache=True)(fn)


_PYTHON_CALLS = 64     # calls run as Python before the compiled kernel is worth its load (Numba: about 1 s)
_calls = 0


def _kernel(fn):
    """``fn`` as Python for the first ``_PYTHON_CALLS`` calls of the process (a scored log: a few ms
    each), then compiled by Numba (a calibration runs it thousands of times).  Integer logic: both
    give the same answers (tested)."""
    global _calls
    _calls += 1
    return fn if _calls <= _PYTHON_CALLS else _compiled(fn)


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

    def apply(self, exceed) -> np.ndarray:
        """Alarm (0/1, int8) for one mission's exceedances, a sequence of bools one per second."""
        self.validate()
        x = np.asarray(exceed, dtype=bool)
        if self.k == 1 and self.off_delay == 0:
            return x.astype(np.int8)
        out = np.zeros(x.size, dtype=np.int8)
        _kernel(_alarm)(x, self.k, self.n, self.off_delay, out)
        return out

    def episodes(self, alarm) -> int:
        """Alarm episodes in one mission's 0/1 ``alarm`` column, joining rises within ``min_gap`` s."""
        return int(_kernel(_count_episodes)(np.asarray(alarm, dtype=np.int8), self.min_gap))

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
