"""Threshold studio: stored score traces decided again at another threshold or budget.

Every stored run of the paper's ODDIT and of the twin's recommended detector keeps its score trace (t, score) and its event (onset, end of the disturbance
window). At a threshold and an alarm logic (``AlarmLogic``), per run: whether an alarm came in the
window, the delay, the lead before the vessel's state left its normal envelope (where the run
recorded that moment), and the false-alarm episodes before the onset; over the runs: recall, median
delay and false alarms per hour of pre-onset (normal) time. ``threshold_for_budget`` finds the
lowest threshold whose rate is within a budget *on these runs*: an exploration of the trade-off,
not a calibration (``oddit.eval.calibrate`` fits thresholds on validation missions).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from ..errors import DataError
from ..detect.decision import AlarmLogic, Decision
from ..detect.detector import Detector

__all__ = ["StudioRuns", "load_runs", "decide", "summary", "tradeoff", "threshold_for_budget", "why"]


@dataclass
class StudioRuns:
    """The traces of some runs of one detector, one entry per run (times [s])."""

    run_ids: list[int]
    t: list[np.ndarray]
    score: list[np.ndarray]
    onset: np.ndarray
    end: np.ndarray
    arrival: np.ndarray          # when the state left its normal envelope; NaN: never, or not recorded

    @property
    def normal_hours(self) -> float:
        """Pre-onset time over all runs [h]: the normal part where every alarm is a false one."""
        return sum(float(np.sum(t < o)) for t, o in zip(self.t, self.onset)) / 3600.0


def load_runs(store, runs: pd.DataFrame, detector: str) -> StudioRuns:
    """The runs of ``detector`` among ``runs`` (a ``report.run_table`` frame) with their traces and events."""
    own = runs[runs["detector"] == detector]
    if own.empty:
        raise DataError(f"the threshold studio needs runs of {detector} with their score traces; none are selected")
    ids = [int(i) for i in own["run_id"]]
    tr = store.traces(ids)
    ev = store.events(ids).groupby("run_id").first()
    got = {int(k): g for k, g in tr.groupby("run_id")}
    keep = [i for i in ids if i in got and i in ev.index]
    if not keep:
        raise DataError(f"none of the selected {detector} runs has a stored score trace (the paper's ODDIT and each "
                        "twin's recommended detector keep theirs)")
    arrival = ev.loc[keep, "arrival"].to_numpy(float) if "arrival" in ev else np.full(len(keep), math.nan)
    return StudioRuns(keep, [got[i]["t"].to_numpy(float) for i in keep], [got[i]["score"].to_numpy(float) for i in keep],
                      ev.loc[keep, "onset"].to_numpy(float), ev.loc[keep, "window_end"].to_numpy(float),
                      np.asarray(arrival, dtype=float))


def decide(runs: StudioRuns, threshold: float, logic: AlarmLogic = AlarmLogic()) -> pd.DataFrame:
    """Per run at ``threshold``: detected, delay [s], first alarm [s], lead before arrival [s] and
    false-alarm episodes before the onset (the stored scores decided again by a ``Detector``)."""
    traces = pd.concat([pd.DataFrame({"mission": i, "t": t, "score": s}) for i, (t, s) in enumerate(zip(runs.t, runs.score))],
                       ignore_index=True)
    decided = Detector(None).set_decision(Decision("studio", float(threshold), logic)).decide(traces)
    alarms = np.split(decided["alarm"].to_numpy().astype(bool), np.cumsum([len(t) for t in runs.t])[:-1])
    rows = []
    for rid, t, alarm, on, end, arr in zip(runs.run_ids, runs.t, alarms, runs.onset, runs.end, runs.arrival):
        hit = np.flatnonzero(alarm & (t >= on) & (t < end))
        first = float(t[hit[0]]) if hit.size else math.nan
        before = t < on
        rows.append({"run_id": rid, "detected": bool(hit.size), "first_alarm": first, "delay": first - on,
                     "lead_before_arrival": arr - first if np.isfinite(arr) else math.nan,
                     "false_alarms_before_onset": logic.episodes(alarm[before].astype(np.int8)) if before.any() else 0})
    return pd.DataFrame(rows)


def summary(per_run: pd.DataFrame, normal_hours: float) -> dict:
    """Recall, median delay [s] of the detected, median lead before arrival [s], false alarms per hour."""
    det = per_run[per_run["detected"]]
    lead = det["lead_before_arrival"].dropna()
    return {"runs": len(per_run), "recall": float(per_run["detected"].mean()) if len(per_run) else math.nan,
            "median_delay_s": float(det["delay"].median()) if len(det) else math.nan,
            "median_lead_before_arrival_s": float(lead.median()) if len(lead) else math.nan,
            "false_alarms": int(per_run["false_alarms_before_onset"].sum()),
            "false_alarms_per_hour": (float(per_run["false_alarms_before_onset"].sum()) / normal_hours
                                      if normal_hours > 0 else math.nan)}


def _candidates(runs: StudioRuns, n: int) -> np.ndarray:
    allscores = np.concatenate(runs.score)
    return np.unique(np.quantile(allscores, np.linspace(0.5, 1.0, n)))


def tradeoff(runs: StudioRuns, logic: AlarmLogic = AlarmLogic(), n: int = 25) -> pd.DataFrame:
    """The summary at ``n`` thresholds from the median score to the largest: the delay against
    false-alarm trade-off."""
    hours = runs.normal_hours
    return pd.DataFrame([{"threshold": float(th), **summary(decide(runs, th, logic), hours)}
                         for th in _candidates(runs, n)])


def threshold_for_budget(runs: StudioRuns, per_hour: float, logic: AlarmLogic = AlarmLogic(), n: int = 200) -> float:
    """The lowest of ``n`` candidate thresholds whose false alarms per hour on these runs' pre-onset
    time are within ``per_hour``, found by bisection (the count falls as the threshold rises, except
    where a higher threshold splits an episode in two); the largest score when none is (no alarm)."""
    if not (math.isfinite(per_hour) and per_hour >= 0):
        raise DataError(f"the budget is false alarms per hour >= 0; got {per_hour!r}")
    hours, cand = runs.normal_hours, _candidates(runs, n)

    def fits(th: float) -> bool:
        return hours > 0 and sum(decide(runs, th, logic)["false_alarms_before_onset"]) / hours <= per_hour

    lo, hi = 0, len(cand) - 1
    if not fits(cand[hi]):
        return float(np.max(np.concatenate(runs.score)))
    while lo < hi:
        mid = (lo + hi) // 2
        if fits(cand[mid]):
            hi = mid
        else:
            lo = mid + 1
    return float(cand[lo])


def why(twin, mission: pd.DataFrame, threshold: float, logic: AlarmLogic, onset: float, end: float,
        mode: str | None = None, plan=None) -> dict | None:
    """Why ODDIT's first alarm in [onset, end) rose at ``threshold``: the time [s], the three features with
    the largest share of the reconstruction error then, and the first horizon step [s ahead] whose
    error crossed the threshold.  ``mission``: the run's mission (mission id 0), simulated again from
    its scenario (deterministic); ``mode``: the runs' future-controls mode (None: the twin's own);
    ``plan``: the mission's ``MissionPlan`` (plan mode needs it).  None when no alarm comes in the window."""
    from ..detect.registry import ODDIT, make_scorer

    fc = twin.forecasts(mission, mode, None if plan is None else [plan])
    det = Detector(make_scorer(ODDIT, twin, mode)).set_decision(Decision("studio", float(threshold), logic))
    s = det.score(mission, fc)
    t = s["t"].to_numpy(float)
    hit = np.flatnonzero(s["alarm"].to_numpy().astype(bool) & (t >= onset) & (t < end))
    if not hit.size:
        return None
    row = fc.frame(with_forecast=False).iloc[int(hit[0])]
    share = pd.Series(np.asarray(row["contrib"], dtype=float), index=list(twin.dtc_features)).sort_values(ascending=False)
    over = np.flatnonzero(np.asarray(row["step_errors"], dtype=float) > threshold)
    return {"t": float(s["t"].iat[int(hit[0])]), "score": float(s["score"].iat[int(hit[0])]),
            "top": list(share.head(3).items()), "step_s": int(over[0]) + 1 if over.size else None}
