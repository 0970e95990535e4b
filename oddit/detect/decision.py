"""How a detector's statistic becomes an alarm: the threshold rules, the alarm logic and ``Decision``.

Threshold rules, both kept (SPEC section 4), applied by every detector to its own statistic:
- ``paper``: mean + 3 std of the training values (the paper; for the per-state deciders, ODDIT and
  DTM-E, of the per-state values), decided per predicted state as the paper does, every
  exceedance an alarm;
- ``calibrated``: threshold *and* alarm logic fitted on *validation* missions, on the exact
  statistic that raises the alarm (after the alarm logic), for a budget of false-alarm episodes
  per hour (default 1/h). ``Decision`` holds either.

The calibrated threshold is empirical, with a margin for the hours validation did not see: the
validation normal hours may show at most as many episodes as keep the Poisson 95 % upper bound on
the rate within the budget (``allowed_episodes``: 4 episodes in 10 h for 1/h; none in under 3 h).
Episodes that come by mission rather than one by one (a mission whose current or instrument errors run
high alarms several times; the realistic world) carry less evidence than their count: the margin takes
the Pearson dispersion phi of the per-mission episode counts at the level of the ``TAIL_PEAKS`` highest
episodes (``episode_dispersion``, at least 1) and counts k clustered episodes in h hours as k / phi
independent ones in h / phi (quasi-Poisson; ``DISPERSION``, the decision keeps its phi).  Fitted on
validation draws and counted on unseen validation missions, the Poisson margin alone broke the budget for
up to 13 % of draws of a realistic waypoint twin and 42.5 % of a zigzag one; with phi and twice the
validation missions (``missions.CALIBRATION_SCALE``), at most 4 % and 7.5 % (``bench/studies/calibration_hours.py``).  ``dispersion=False`` keeps the Poisson margin alone.
Coming down from the largest validation score, it takes the last threshold before the episodes
first exceed that count (steps that double, then bisection between the last threshold inside and
the first outside). It comes from above on purpose: far down, exceedances merge into few long
episodes, and an alarm that is always on would "meet" any budget of episodes. For the same reason
the budget also bounds the time in alarm: each budgeted false alarm may last at most
``FALSE_ALARM_S`` (a disturbance window), so at most per_hour x 120 s of every normal hour.

Validation too short for the budget (fewer hours than even no episode is evidence for: about 3 h for
1/h) gets the threshold by **extrapolating the tail** (``tail_threshold``, peaks over threshold after
Coles 2001, ch. 4-5): the peaks of the ``TAIL_PEAKS`` highest validation alarm episodes (each episode's
largest value of the statistic the alarm logic raises on) over the level where they begin are fitted
with a generalised Pareto distribution (its shape no lighter than exponential), whose rate of
exceedance then gives the level at which the episodes are as rare as the empirical rule would allow on
the hours it needs (one in about 3 h for 1/h). It is never below the empirical threshold (the largest
validation score: no episode at all). ``tail=False`` keeps that empirical threshold alone (the rule
before; selectable).

The alarm logic is chosen among ``LOGIC_CANDIDATES`` (at once, or k of n seconds; episodes within
60 s joined or not): each gets its own threshold for the budget, and the one that detects most of
the disturbed validation events (then the shortest median delay, then the simpler) is kept.

Alarm logic (``AlarmLogic``): per-second exceedances of a threshold -> alarm episodes, as a bridge
alarm raises them.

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

import math
from dataclasses import asdict, dataclass
from functools import cache

import numpy as np
import pandas as pd

from ..errors import ConfigError, DataError
from ..twin.twin import mean_plus_3std  # the paper's rule, the twin's own threshold

__all__ = ["AlarmLogic", "RULES", "Decision", "LOGIC_CANDIDATES", "mean_plus_3std", "normal_hours",
           "episodes_per_hour", "allowed_episodes", "episode_dispersion", "hours_needed", "is_short", "calibrated_threshold",
           "tail_threshold", "tune_calibrated"]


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


RULES = ("calibrated", "paper")      # the first is the headline (the app's and the tables' default)
FALSE_ALARM_S = 120.0     # the longest a budgeted false alarm may last [s] (a disturbance window)
CONFIDENCE = 0.95         # the calibrated budget holds with this confidence on the validation hours
DISPERSION = True         # the margin allows for episodes clustered by mission (``episode_dispersion``)
# The alarm logics the calibrated rule chooses among (on validation): at once, or k of n seconds, and
# episodes closer than 60 s joined into one (one situation, one alarm). The first is the paper's.
LOGIC_CANDIDATES = tuple(AlarmLogic(k, n, 0, gap) for gap in (0, 60) for k, n in ((1, 1), (2, 3), (3, 5), (5, 10)))


@dataclass(frozen=True)
class Decision:
    """How one detector's statistic becomes an alarm: a rule's threshold and alarm logic.

    rule : "paper" (mean + 3 std of the training values, every exceedance an alarm) or
        "calibrated" (threshold and logic fitted on validation missions for ``per_hour``).
    """

    rule: str
    threshold: float
    logic: AlarmLogic = AlarmLogic()
    per_hour: float | None = None
    tail: bool = False        # calibrated on validation too short for the budget: the tail extrapolated
    dispersion: float = 1.0   # the clustering of episodes by mission the margin allowed for (1: none)

    def describe(self) -> str:
        if self.rule == "paper":
            return "paper rule (mean + 3 std of the training errors)"
        budget = "a false-alarm budget" if self.per_hour is None else f"{self.per_hour:g} false alarm/h"
        tail = "; too few validation hours: the tail extrapolated" if self.tail else ""
        clustered = f"; episodes clustered by mission, dispersion {self.dispersion:.2f}" if self.dispersion > 1 else ""
        return f"calibrated for {budget} on validation ({self.logic.describe()}{tail}{clustered})"

    def to_dict(self) -> dict:
        return {"threshold": float(self.threshold), "logic": self.logic.to_dict(),
                **({"per_hour": self.per_hour} if self.per_hour is not None else {}),
                **({"tail": True} if self.tail else {}),
                **({"dispersion": float(self.dispersion)} if self.dispersion > 1 else {})}

    @classmethod
    def from_dict(cls, rule: str, d: dict) -> "Decision":
        thr = d["threshold"]
        if isinstance(thr, bool) or not isinstance(thr, (int, float)) or not math.isfinite(thr):
            raise DataError(f"stored {rule} threshold must be a finite number; got {thr!r}")
        phi = d.get("dispersion", 1.0)
        if isinstance(phi, bool) or not isinstance(phi, (int, float)) or not math.isfinite(phi) or phi < 1:
            raise DataError(f"stored {rule} dispersion must be a finite number >= 1; got {phi!r}")
        return cls(rule, float(thr), AlarmLogic(**d.get("logic", {})).validate(), d.get("per_hour"),
                   bool(d.get("tail", False)), float(phi))


def normal_hours(scores: pd.DataFrame) -> float:
    """Hours covered by the scored rows (1 s each), summed over missions."""
    return float(scores.groupby("mission")["t"].size().sum()) / 3600.0


def _episodes(scores: pd.DataFrame, threshold: float, logic: AlarmLogic, alarm=None) -> int:
    alarm = logic.apply_frame(scores, threshold) if alarm is None else alarm
    return sum(logic.episodes(alarm[pos]) for pos in scores.groupby("mission", sort=False).indices.values())


def episodes_per_hour(scores: pd.DataFrame, threshold: float, logic: AlarmLogic | None = None) -> float:
    """Alarm episodes per hour on ``scores`` (normal missions: every episode is a false alarm)."""
    return _episodes(scores, threshold, logic or AlarmLogic()) / max(normal_hours(scores), 1e-12)


@cache
def allowed_episodes(hours: float, per_hour: float, confidence: float = CONFIDENCE, dispersion: float = 1.0) -> int:
    """The most false-alarm episodes ``hours`` of validation may show for the budget to hold on
    unseen hours: the largest k whose Poisson upper confidence bound on the rate, chi2(confidence;
    2k + 2) / 2 / hours, is within ``per_hour``; ``confidence`` 0: simply floor(per_hour x hours).
    ``dispersion`` phi >= 1 (``episode_dispersion``): episodes that come in clusters count as k / phi
    independent ones in hours / phi (a quasi-Poisson bound, phi x chi2(confidence; 2k / phi + 2) / 2 / hours).
    -1 when not even 0 episodes would be enough evidence (too few hours).  Cached: a calibration asks it
    the same hours for every alarm logic and detector."""
    if not confidence:
        return math.floor(per_hour * hours + 1e-9)
    from scipy.stats import chi2

    phi = max(float(dispersion), 1.0)
    k = -1
    while phi * chi2.ppf(confidence, 2 * (k + 1) / phi + 2) / 2 <= per_hour * hours + 1e-9:
        k += 1
    return k


def episode_dispersion(scores: pd.DataFrame, threshold: float, logic: AlarmLogic | None = None) -> float:
    """How much more the alarm episodes above ``threshold`` vary from one normal mission to the next than
    episodes that come one by one would: Pearson's dispersion of the per-mission counts against one rate per
    hour, sum((c_i - e_i)^2 / e_i) / (missions - 1) with e_i the mission's hours x the pooled rate; at least 1
    (1: as a Poisson process; 1 too with no episode or a single mission)."""
    logic = (logic or AlarmLogic()).validate()
    alarm = logic.apply_frame(scores, threshold)
    idx = list(scores.groupby("mission", sort=False).indices.values())
    counts = np.array([logic.episodes(alarm[pos]) for pos in idx], dtype=float)
    hours = np.array([pos.size for pos in idx], dtype=float)
    if len(idx) < 2 or counts.sum() == 0:
        return 1.0
    expected = counts.sum() * hours / hours.sum()
    return max(float(((counts - expected) ** 2 / expected).sum() / (len(idx) - 1)), 1.0)


def _from_above(scores: pd.DataFrame, logic: AlarmLogic, allowed: int, max_alarm_s: float) -> float:
    """Coming down from the largest score: the last threshold before the alarm episodes on ``scores``
    exceed ``allowed`` or their time in alarm ``max_alarm_s`` [s]."""
    s = np.unique(scores["score"].to_numpy(dtype=float))
    if not np.isfinite(s).all():
        raise DataError("validation scores contain NaN or infinite values")

    def fits(threshold: float) -> bool:
        alarm = logic.apply_frame(scores, threshold)
        return int(alarm.sum()) <= max_alarm_s and _episodes(scores, threshold, logic, alarm) <= allowed

    desc = s[::-1]                    # desc[0], the largest score, raises no alarm at all
    good, step = 0, 1
    while True:                       # from the top: double the step until the budget is exceeded
        probe = min(good + step, len(desc) - 1)
        if probe == good:
            return float(desc[good])  # every candidate fits the budget
        if not fits(float(desc[probe])):
            bad = probe
            break
        good, step = probe, step * 2
    while bad - good > 1:             # invariant: desc[good] meets the budget, desc[bad] does not
        mid = (good + bad) // 2
        if fits(float(desc[mid])):
            good = mid
        else:
            bad = mid
    return float(desc[good])


def _check_budget(scores: pd.DataFrame, per_hour: float) -> None:
    if not (isinstance(per_hour, (int, float)) and math.isfinite(per_hour) and per_hour >= 0):
        raise DataError(f"the false-alarm budget must be a number of episodes per hour >= 0; got {per_hour!r}")
    if scores.empty:
        raise DataError("the calibrated threshold needs validation normal missions with scores")


def hours_needed(per_hour: float, confidence: float = CONFIDENCE) -> float:
    """Validation normal hours the budget ``per_hour`` needs to be fitted empirically: where
    ``allowed_episodes`` reaches 0, chi2(confidence; 2) / 2 / per_hour (2.996 h for 1/h at 95 %)."""
    from scipy.stats import chi2

    return chi2.ppf(confidence, 2) / 2 / per_hour if per_hour > 0 else math.inf


def is_short(hours: float, per_hour: float, confidence: float = CONFIDENCE) -> bool:
    """Whether ``hours`` of validation are too few for the budget to be fitted empirically (not even
    no episode at all would be evidence enough): the calibrated rule then extrapolates the tail."""
    return allowed_episodes(hours, per_hour, confidence) < 0


def calibrated_threshold(scores: pd.DataFrame, per_hour: float = 1.0, logic: AlarmLogic | None = None,
                         confidence: float = CONFIDENCE, tail: bool = True, dispersion: bool | None = None) -> float:
    """The calibrated rule on validation normal ``scores`` (columns mission, t, score; sorted by t in
    each mission): the lowest threshold whose alarm episodes on them are few enough that the rate of
    ``per_hour`` per hour holds with ``confidence`` (``allowed_episodes``; 0: at most per_hour x hours).
    On validation too short for that (``is_short``), with ``tail``, the higher of that and
    ``tail_threshold``.  ``dispersion`` (None: ``DISPERSION``): the margin allows for episodes that cluster by
    mission (``episode_dispersion`` at the level of the ``TAIL_PEAKS`` highest episodes)."""
    return _calibrated(scores, per_hour, logic, confidence, tail, DISPERSION if dispersion is None else dispersion)[0]


def _calibrated(scores, per_hour, logic, confidence, tail, dispersion=DISPERSION) -> tuple[float, bool, float]:
    """``calibrated_threshold``, whether the extrapolated tail set it, and the dispersion allowed for."""
    _check_budget(scores, per_hour)
    logic = (logic or AlarmLogic()).validate()
    hours = normal_hours(scores)
    phi = episode_dispersion(scores, _from_above(scores, logic, TAIL_PEAKS, math.inf), logic) if dispersion else 1.0
    allowed = max(allowed_episodes(hours, per_hour, confidence, round(phi, 3)), 0)
    thr = _from_above(scores, logic, allowed, per_hour * hours * FALSE_ALARM_S)
    if tail and is_short(hours, per_hour, confidence):
        extrapolated = tail_threshold(scores, per_hour, logic, confidence)
        if math.isfinite(extrapolated) and extrapolated > thr:
            return extrapolated, True, 1.0
    return thr, False, round(phi, 3)


TAIL_PEAKS = 25           # validation alarm episodes whose peaks the tail is fitted on
MIN_TAIL_PEAKS = 10       # fewer: no tail is fitted (the empirical threshold stands)
# The generalised Pareto shape is clipped to this: no lighter than an exponential tail (10-25 peaks
# cannot tell a bounded tail from an exponential one, and taking a bounded one puts the threshold too
# low), no heavier than a variance allows.
TAIL_SHAPE = (0.0, 0.5)


def _raised(score: np.ndarray, k: int, n: int) -> np.ndarray:
    """Per second, the value the alarm logic rises on: above a threshold, a k-of-n alarm can rise at t
    only if this second and k of the last n exceed it, i.e. if min(score_t, k-th largest of the n) does."""
    if n == 1:
        return score
    padded = np.concatenate([np.full(n - 1, -np.inf), score])
    kth = np.sort(np.lib.stride_tricks.sliding_window_view(padded, n), axis=1)[:, n - k]
    return np.minimum(score, kth)


def _episode_peaks(alarm: np.ndarray, raised: np.ndarray, min_gap: int) -> list[float]:
    """The largest ``raised`` value of each alarm episode in one mission (rises within ``min_gap``
    quiet seconds of the last joined, as ``AlarmLogic.episodes`` counts them)."""
    on = np.flatnonzero(alarm)
    if not on.size:
        return []
    return [float(raised[g].max()) for g in np.split(on, np.flatnonzero(np.diff(on) > min_gap + 1) + 1)]


def tail_threshold(scores: pd.DataFrame, per_hour: float = 1.0, logic: AlarmLogic | None = None,
                   confidence: float = CONFIDENCE) -> float:
    """The threshold at which validation normal ``scores`` would raise alarm episodes at the rate the
    empirical rule allows on the hours it needs (``per_hour`` / (chi2(confidence; 2) / 2): one in about
    3 h for 1/h; ``confidence`` 0: ``per_hour``), extrapolated from the tail: the peaks of the (at most)
    ``TAIL_PEAKS`` highest episodes over the level where they begin, fitted with a generalised Pareto
    distribution (maximum likelihood, the shape clipped to ``TAIL_SHAPE``: at least exponential).  NaN
    where the scores give fewer than ``MIN_TAIL_PEAKS`` episodes at any level (or peaks all alike).
    The k-of-n logic's reset after an alarm is left out of the peaks (an approximation at the tail)."""
    from scipy.stats import genpareto

    _check_budget(scores, per_hour)
    logic = (logic or AlarmLogic()).validate()
    base = _from_above(scores, logic, TAIL_PEAKS, math.inf)
    alarm = logic.apply_frame(scores, base)
    values = scores["score"].to_numpy(dtype=float)
    peaks: list[float] = []
    for pos in scores.groupby("mission", sort=False).indices.values():
        peaks += _episode_peaks(alarm[pos], _raised(values[pos], logic.k, logic.n), logic.min_gap)
    excess = np.asarray(peaks) - base
    excess = excess[excess > 0]
    if excess.size < MIN_TAIL_PEAKS or np.ptp(excess) <= 0:
        return math.nan
    shape, _, scale = genpareto.fit(excess, floc=0)
    if not TAIL_SHAPE[0] <= shape <= TAIL_SHAPE[1]:
        shape = float(np.clip(shape, *TAIL_SHAPE))
        _, _, scale = genpareto.fit(excess, fc=shape, floc=0)
    target = 1.0 / hours_needed(per_hour, confidence) if confidence else per_hour
    p = min(target * normal_hours(scores) / excess.size, 1.0)     # the share of the peaks allowed above it
    return float(base + genpareto.isf(p, shape, 0, scale)) if p > 0 else math.nan


def _recall_and_delay(scores: pd.DataFrame, windows: dict, threshold: float, logic: AlarmLogic) -> tuple[float, float]:
    """Share of events with an alarm inside their window, and the median delay of those detected [s]."""
    alarm = logic.apply_frame(scores, threshold)
    t = scores["t"].to_numpy()
    hits, delays = 0, []
    for m, pos in scores.groupby("mission", sort=False).indices.items():
        onset, end = windows[m]
        inside = pos[(t[pos] >= onset) & (t[pos] < end) & (alarm[pos] == 1)]
        if inside.size:
            hits += 1
            delays.append(t[inside[0]] - onset)
    return hits / max(len(windows), 1), float(np.median(delays)) if delays else math.inf


def tune_calibrated(normal: pd.DataFrame, disturbed: pd.DataFrame, windows: dict, per_hour: float = 1.0,
                    candidates: tuple[AlarmLogic, ...] = LOGIC_CANDIDATES, confidence: float = CONFIDENCE,
                    tail: bool = True, dispersion: bool | None = None) -> Decision:
    """The calibrated rule, fitted on validation only: for every candidate alarm logic, the threshold
    that meets ``per_hour`` on the ``normal`` scores (``calibrated_threshold``, with ``tail``); of those,
    the one that detects most of the ``disturbed`` validation events (``windows``: mission -> (onset,
    end) [s]), then the shortest median delay, then the earlier candidate (the simpler).  ``dispersion``: as in
    ``calibrated_threshold``."""
    dispersion = DISPERSION if dispersion is None else dispersion
    if disturbed.empty or not windows:
        thr, extrapolated, phi = _calibrated(normal, per_hour, candidates[0], confidence, tail, dispersion)
        return Decision("calibrated", thr, candidates[0], per_hour, extrapolated, phi)
    best = None
    for i, logic in enumerate(candidates):
        thr, extrapolated, phi = _calibrated(normal, per_hour, logic, confidence, tail, dispersion)
        recall, delay = _recall_and_delay(disturbed, windows, thr, logic)
        key = (-recall, delay, i)
        if best is None or key < best[0]:
            best = (key, Decision("calibrated", thr, logic, per_hour, extrapolated, phi))
    return best[1]
