"""Detection metrics: AUROC, TNR@TPR95, and per-event delay, lead, misses and false alarms.

Scores are higher-is-more-OOD; labels are 0/1 (``ood``); times in seconds.  Degenerate input
never yields a silent 0.5: an empty or NaN input raises ``DataError``; a single-class label set
gives NaN (with the reason in ``MetricUndefined``'s message when ``strict=True``).
"""
from __future__ import annotations

import math

import numpy as np

from ..errors import DataError

__all__ = ["MetricUndefined", "auroc", "tnr_at_tpr", "first_alarm", "detection_delay", "lead_time",
           "alarm_spans", "alarm_episodes", "false_alarms_per_hour", "event_metrics"]


class MetricUndefined(DataError):
    """A metric that is undefined for this input (e.g. only one class)."""


def _check(y, s):
    y = np.asarray(y)
    s = np.asarray(s, dtype=float)
    if y.shape != s.shape or y.ndim != 1:
        raise DataError(f"labels and scores must be 1-D of the same length; got {y.shape} and {s.shape}")
    if y.size == 0:
        raise DataError("no samples to evaluate")
    if not np.isfinite(s).all():
        raise DataError(f"{int((~np.isfinite(s)).sum())} scores are NaN or infinite")
    if not np.isin(y, (0, 1)).all():
        raise DataError("labels must be 0/1")
    return y.astype(int), s


def _two_classes(y, strict: bool, name: str) -> bool:
    if y.min() == y.max():
        if strict:
            raise MetricUndefined(f"{name} is undefined: all {y.size} labels are {int(y[0])} (need both classes)")
        return False
    return True


def auroc(y, scores, strict: bool = False) -> float:
    """Area under the ROC curve; NaN (or MetricUndefined if strict) when only one class is present."""
    y, s = _check(y, scores)
    if not _two_classes(y, strict, "AUROC"):
        return math.nan
    from sklearn.metrics import roc_auc_score   # imported here: it costs 0.7 s, and the app starts without it

    return float(roc_auc_score(y, s))


def tnr_at_tpr(y, scores, tpr: float = 0.95, strict: bool = False) -> float:
    """1 - FPR at the ROC point whose TPR is closest to ``tpr``.

    Ties (several ROC points equally close) are broken toward the lowest FPR, i.e. the best TNR
    among the equally close points (the ROC curve lists points by increasing FPR; we take the first).
    """
    y, s = _check(y, scores)
    if not _two_classes(y, strict, "TNR@TPR"):
        return math.nan
    from sklearn.metrics import roc_curve

    fpr, tp, _ = roc_curve(y, s, drop_intermediate=False)
    d = np.abs(tp - tpr)
    i = int(np.flatnonzero(d == d.min())[0])
    return float(1.0 - fpr[i])


def first_alarm(t, alarm, start: float, end: float) -> float:
    """Time of the first alarm in [start, end) [s]; NaN if none."""
    t = np.asarray(t, dtype=float)
    a = np.asarray(alarm).astype(bool)
    hit = np.flatnonzero(a & (t >= start) & (t < end))
    return float(t[hit[0]]) if hit.size else math.nan


def detection_delay(t, alarm, onset: float, end: float) -> float:
    """First alarm at or after the onset minus the onset [s]; NaN = missed (none before ``end``)."""
    fa = first_alarm(t, alarm, onset, end)
    return fa - onset


def lead_time(t, alarm, t_ref, alarm_ref, onset: float, end: float) -> float:
    """Lead over a reference (reactive) detector [s]: its first alarm minus ours, both in [onset, end).

    Positive = we warned earlier.  If only the reference misses, the lead is counted up to ``end``
    (a lower bound); if we miss, NaN.
    """
    ours = first_alarm(t, alarm, onset, end)
    ref = first_alarm(t_ref, alarm_ref, onset, end)
    if math.isnan(ours):
        return math.nan
    return (end if math.isnan(ref) else ref) - ours


def alarm_spans(t, alarm) -> list[tuple[float, float]]:
    """Alarm episodes as (first, last) alarmed time [s]: maximal runs of consecutive alarmed samples
    (per mission, sorted by t)."""
    t = np.asarray(t, dtype=float)
    edges = np.diff(np.r_[0, np.asarray(alarm).astype(int), 0])
    return [(float(t[i]), float(t[j - 1])) for i, j in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1))]


def alarm_episodes(t, alarm, join_s: float = 0.0) -> int:
    """Number of alarm episodes (``alarm_spans``); an alarm that rises at most ``join_s`` seconds of
    quiet after the last one is the same episode (the alarm logic's ``min_gap``)."""
    spans = alarm_spans(t, alarm)
    if len(spans) < 2 or not join_s:
        return len(spans)
    t = np.asarray(t, dtype=float)
    dt = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    quiet = np.array([b[0] - a[1] - dt for a, b in zip(spans, spans[1:])])    # quiet seconds between episodes
    return 1 + int((quiet > join_s + 1e-9).sum())


def false_alarms_per_hour(t, alarm, join_s: float = 0.0) -> float:
    """Alarm episodes per hour of a clean (normal) mission; t in s, one mission sorted by t."""
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        raise DataError("need at least two samples to measure a duration")
    hours = (t[-1] - t[0] + (t[1] - t[0])) / 3600.0
    return alarm_episodes(t, alarm, join_s) / hours


def event_metrics(t, alarm, onset: float, end: float, t_ref=None, alarm_ref=None, join_s: float = 0.0) -> dict:
    """Per-event summary: detected, delay [s], lead over the reference [s] and false-alarm episodes before onset."""
    t = np.asarray(t, dtype=float)
    a = np.asarray(alarm).astype(int)
    delay = detection_delay(t, a, onset, end)
    before = t < onset
    out = {"onset": onset, "end": end, "first_alarm": first_alarm(t, a, onset, end), "delay": delay,
           "detected": not math.isnan(delay),
           "false_alarms_before_onset": alarm_episodes(t[before], a[before], join_s)}
    if t_ref is not None:
        out["lead"] = lead_time(t, a, t_ref, alarm_ref, onset, end)
    return out
