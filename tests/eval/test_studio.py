"""Threshold studio on stored traces (a real DuckDB file); expected values worked out by hand."""
import math

import numpy as np
import pandas as pd
import pytest

from oddit.errors import DataError
from oddit.eval.report import run_table
from oddit.eval.store import RunRecord, Store
from oddit.eval.studio import decide, load_runs, summary, threshold_for_budget, tradeoff
from oddit.detect.decision import AlarmLogic


def _record(scores: np.ndarray, onset: float, end: float, arrival: float = math.nan) -> RunRecord:
    t = np.arange(len(scores), dtype=float)
    trace = pd.DataFrame({"t": t, "score": scores, "threshold": 1.0, "alarm": (scores > 1.0).astype(int),
                          "ood": ((t >= onset) & (t < end)).astype(int), "x": 0.0, "y": 0.0, "z": np.nan, "psi": 0.0})
    first = float(t[(scores > 1.0) & (t >= onset)][0]) if ((scores > 1.0) & (t >= onset)).any() else math.nan
    ev = {"onset": onset, "end": end, "first_alarm": first, "delay": first - onset, "lead": math.nan,
          "detected": bool(np.isfinite(first)), "arrival": arrival}
    metrics = {"auroc": 0.5}
    return RunRecord(None, 0, "otter", "waypoint", "current", 1.0, "oddit", "causal", "/x/otter-waypoint", "quick", 0,
                     {"vessel": "otter"}, metrics, [ev], trace, pd.Timestamp.now(tz="UTC"), pd.Timestamp.now(tz="UTC"),
                     rule="paper", current="observed")


@pytest.fixture
def runs(tmp_path):
    a = np.full(1800, 0.2)          # run A: a false bump at 100-104 s (score 1.5), the event from 900 s (score 3)
    a[100:105] = 1.5
    a[900:1000] = 3.0
    b = np.full(1800, 0.2)          # run B: only a weak response to its event from 900 s (score 1.2)
    b[910:950] = 1.2
    with Store(tmp_path / "s.duckdb") as st:
        st.save_runs([_record(a, 900.0, 1020.0, arrival=930.0), _record(b, 900.0, 1020.0)])
        table = run_table(st, None)
        yield load_runs(st, table, "oddit")


def test_decide_at_a_threshold(runs):
    assert runs.normal_hours == pytest.approx(2 * 900 / 3600)
    low = decide(runs, 1.0)
    assert low["detected"].tolist() == [True, True] and low["delay"].tolist() == [0.0, 10.0]
    assert low["false_alarms_before_onset"].tolist() == [1, 0]
    assert low["lead_before_arrival"].iloc[0] == 30.0 and math.isnan(low["lead_before_arrival"].iloc[1])
    s = summary(low, runs.normal_hours)
    assert s["recall"] == 1.0 and s["median_delay_s"] == 5.0 and s["false_alarms_per_hour"] == pytest.approx(2.0)
    high = summary(decide(runs, 2.0), runs.normal_hours)
    assert high["recall"] == 0.5 and high["false_alarms"] == 0
    slow = decide(runs, 1.0, AlarmLogic(10, 10))               # 10 s in a row: the 5 s bump never alarms
    assert slow["false_alarms_before_onset"].tolist() == [0, 0] and slow["delay"].tolist() == [9.0, 19.0]


def test_budget_and_tradeoff(runs):
    th = threshold_for_budget(runs, 0.0)
    assert 1.5 <= th <= 3.0                                      # at or above the bump (1.5): no false alarm
    assert summary(decide(runs, th), runs.normal_hours)["false_alarms"] == 0
    curve = tradeoff(runs, n=20)
    assert {"threshold", "recall", "false_alarms_per_hour", "median_delay_s"} <= set(curve.columns)
    assert curve["false_alarms_per_hour"].is_monotonic_decreasing
    with pytest.raises(DataError, match="false alarms per hour >= 0"):
        threshold_for_budget(runs, -1.0)


def test_no_runs_of_the_detector_is_a_clear_error(tmp_path):
    with Store(tmp_path / "e.duckdb") as st:
        with pytest.raises(DataError, match="needs runs of oddit with their score traces"):
            load_runs(st, pd.DataFrame({"detector": ["reactive"], "run_id": [1]}), "oddit")


def test_why_explains_the_alarm_in_the_runs_own_mode():
    """The explanation is made from the forecasts of the runs' future-controls mode: its time is the first
    second in the window whose largest step error (the twin's forecast frame, recorded mode) passes the
    threshold, and its horizon step the first one over it then."""
    from oddit.detect.recommend import resolve_twin
    from oddit.eval.studio import why
    from oddit.sim.scenario import Disturbance, free_scenario
    from oddit.sim.simulate import simulate
    from oddit.twin import DigitalTwin

    twin = DigitalTwin.load(resolve_twin("mariner-zigzag-quick"))
    sc = free_scenario("mariner", "zigzag", seed=3, duration=900.0,
                       disturbance=Disturbance("actuator", math.radians(45), onset=400.0))
    mission = simulate([sc])
    frame = twin.forecasts(mission, "recorded").frame(with_forecast=False)
    peak = np.array([np.max(e) for e in frame["step_errors"]])
    t = frame["t"].to_numpy()
    thr = 0.5 * float(peak[(t >= 400.0) & (t < 520.0)].max())      # half the fault window's highest peak
    first = np.flatnonzero((peak > thr) & (t >= 400.0) & (t < 520.0))
    assert first.size, "the fault must put the recorded-mode forecast over the threshold"
    w = why(twin, mission, thr, AlarmLogic(), 400.0, 520.0, "recorded", sc.plan)
    assert w["t"] == pytest.approx(t[first[0]], abs=1e-9)
    steps = np.asarray(frame["step_errors"].iat[first[0]], dtype=float)
    assert w["step_s"] == int(np.flatnonzero(steps > thr)[0]) + 1
    assert len(w["top"]) == 3 and all(f in twin.features for f, _ in w["top"])
