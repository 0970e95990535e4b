"""The tester's Live twin view after a run or on Pause: the debrief, every detector under both rules,
the run saved as the record of what was played; a replayed log's summary and its scores."""
from __future__ import annotations

import math

import pandas as pd
import streamlit as st

import appkit
from oddit.errors import OdditError

from .sidebar import Choice
from .widgets import debrief_table

ss = st.session_state


def how_to_read(L, c: Choice) -> None:
    with st.expander("How to read this", icon=":material/help:"):
        st.markdown(
            f"- The **twin** watches the last {L.twin.window} s of the vessel's motion and forecasts the next "
            f"{L.twin.horizon} s. Its **score** says how unlike normal voyages that forecast is; above the red dashed "
            "**threshold** the future looks out of the ordinary.\n"
            "- **Alerts**, as on a bridge: *caution* (the score is close to the threshold, or an alarm ended "
            "unacknowledged), *warning* (above the threshold: not yet confirmed by the alarm rule, or confirmed "
            "less than 10 s ago), *alarm* (confirmed for 10 s). An alarm sounds again every 30 s until someone "
            "presses **Acknowledge**. *Back to normal* only once the forecast and the vessel's motion are both "
            "normal and no known fault is active.\n"
            "- **Shaded bands**: orange = the fault is active (what the twin should catch); red = an alarm "
            "episode; purple = the forecast horizon ahead of now, with the twin's forecast and its usual error.\n"
            "- **Warned before the vessel left its normal motion**: did the twin's first alarm come before the "
            "vessel's true state left its normal envelope (what a check on the present state would see). An "
            "alarm that ends before the fault could be foreseen is a false alarm; every alarm is counted once.\n"
            f"- **{c.mode}** future controls: "
            + ("the twin assumes the helm stays as it is now (it knows nothing of the future)." if c.mode == "causal"
               else "the twin reads the logged next controls (the paper's set-up: it sees the future), so an alarm "
                    f"up to {L.twin.horizon} s before the onset foresees the fault.")
            + f" **{c.rule}** alarm rule: " + ("threshold and rule fitted for at most 1 false alarm per hour."
                                              if c.rule == "calibrated" else "the paper's mean + 3 std, every second above."))


def log_metrics(L, c: Choice) -> None:
    """A replayed log: the twin's alarms so far (and, where the log is labelled, delay, false alarms
    and AUROC), and its scores to download."""
    m = L.log_summary()
    k = st.columns(5)
    k[0].metric("Alarm episodes", f"{m['alarm_episodes']:.0f}", help=f"runs of alarms ({c.rule} rule)")
    k[1].metric("Alarm seconds", f"{m['alarm_s']:.0f} of {m['scored_s']:.0f}")
    if L.labelled:
        k[2].metric("Detection delay", "no disturbance" if not math.isfinite(L.onset) else
                    "missed" if pd.isna(m["delay"]) else f"{m['delay']:.0f} s",
                    help="first alarm in the labelled disturbance minus its onset")
        k[3].metric("False alarms before onset", f"{m['false_alarms_before_onset']:.0f}")
        k[4].metric("AUROC of this run", "n/a" if pd.isna(m["auroc"]) else f"{100 * m['auroc']:.1f} %",
                    help="the score against the log's ood labels (needs both labels in the part played)")
    else:
        k[2].caption("The log has no ood column, so delay, false alarms and AUROC cannot be measured.")
    out = L.scores[["t", "score", "alarm"]].assign(threshold=L.threshold, mode=c.mode, rule=c.rule, twin=c.twin_name)
    st.download_button("Download the scores (CSV)", out.to_csv(index=False), f"{c.log_info.name}-scores.csv",
                       "text/csv", help="t, the twin's score, its threshold and alarm per second; a log's run is "
                                        "not stored in the results database (it has no undisturbed counterpart)")


def _records(L, c: Choice):
    """Every detector under both rules for the run so far (None: not yet asked for, or not possible yet)."""
    if ss.get("result") is None:
        with st.spinner("Scoring the run with every detector…"):
            try:
                from oddit.eval.experiments import DEFAULT_DETECTORS, detectors_of

                cal = appkit.twin_calibration(c.twin_path, c.mode)
                ss.result = L.result(cal, detectors_of(DEFAULT_DETECTORS, cal, c.vessel, c.maneuver))
            except OdditError as e:     # e.g. paused before the residual detectors have a full horizon
                st.info(f"The run so far cannot be scored yet: {e}.")
                return None
    return ss.result


def played(L, c: Choice, recs) -> int:
    """The index in ``recs`` of the record of what was played: the session's detector, rule and mode
    (every run scores it: ``L.result`` takes the paper's four and the twin's recommended one)."""
    found = [i for i, r in enumerate(recs) if r.detector == L.detector.name and r.rule == c.rule and r.mode == c.mode]
    if not found:
        raise OdditError(f"the run's records hold no {L.detector.name} under the {c.rule} rule in {c.mode} mode")
    return found[0]


def run_metrics(L, c: Choice, save_clicked: bool) -> None:
    """After a run or on Pause: the debrief, every detector under both rules, saving."""
    st.subheader("This run" + (" (finished)" if L.done else f" so far (paused at t = {L.t:.0f} s)"))
    debrief_table(L)
    if c.replaying:
        log_metrics(L, c)
        return
    if ss.get("result") is None and not (L.done or ss.get("score_now") or save_clicked):
        if st.button("Score the run so far", help="every detector under both rules, as an experiment would "
                                                  "(a few seconds)"):
            ss.score_now = True
            st.rerun()
        return
    recs = _records(L, c)
    if recs is None:
        return
    every = pd.DataFrame([{"detector": r.detector, "rule": r.rule, **r.metrics} for r in recs])
    try:
        i_played = played(L, c, recs)
    except OdditError as e:
        st.error(str(e))
        return
    m = every.iloc[i_played]
    no_fault = not math.isfinite(L.onset)
    k = st.columns(5)
    k[0].metric("Detection delay", "no disturbance" if no_fault else "missed" if pd.isna(m.get("delay"))
                else f"{m['delay']:.0f} s", help="first alarm at or after the onset minus the onset (the paper's)")
    k[1].metric("False alarms / h", f"{m['false_alarms_per_hour']:.1f}",
                help="alarm episodes per hour on the same mission without its disturbance")
    k[2].metric("False alarms before onset", f"{m['false_alarms_before_onset']:.0f}",
                help="the paper's count: alarm episodes that began before the onset (the debrief counts an "
                     "episode running into the onset as the detection)")
    k[3].metric("Lead over the reactive detector", "no disturbance" if no_fault else "n/a"
                if pd.isna(m.get("lead", float("nan"))) else f"{m['lead']:+.0f} s",
                help="the reactive check's first alarm minus the twin's (positive = the twin warned earlier)")
    k[4].metric("AUROC of this run", "n/a" if pd.isna(m["auroc"]) else f"{100 * m['auroc']:.1f} %")
    cols = [col for col in ("rule", "auroc", "tnr_at_tpr95", "detected", "delay", "lead", "lead_before_arrival",
                            "false_alarms_per_hour", "false_alarms_before_onset", "threshold") if col in every]
    chosen_first = every.assign(other=every["rule"] != c.rule).sort_values(["other", "detector"], kind="stable")
    st.dataframe(chosen_first.set_index("detector")[cols].rename_axis(f"detector ({c.mode})"), width="stretch")
    if save_clicked and not (ss.get("saved") and ss.get("saved_at") == L.k):    # idempotent: one save per instant
        ss.saved, ss.saved_at = appkit.get_store().save_runs(recs), L.k
        st.rerun()                  # redraw with the button off for this instant and the message below
    if ss.get("saved"):
        upto = "the whole mission" if L.done else f"the mission up to t = {L.t:.0f} s (paused)"
        run_id = ss.saved[i_played]
        st.success(f"Saved with {upto}: run {run_id} is the run you played ({L.detector.name}, {c.rule} rule, {c.mode} "
                   f"future controls); runs {ss.saved[0]} to {ss.saved[-1]} hold every detector under both rules.")
        st.page_link("views/compare.py", label=f"Open run {run_id} in Compare runs", icon=":material/compare:",
                     query_params={"run": str(run_id)})
