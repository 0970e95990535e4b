"""Compare runs: stored experiments and live runs, filtered; the paper's tables beside ours; boxplots;
score traces aligned on the disturbance onset; lead-time and false-alarm charts; CSV downloads."""
from __future__ import annotations

import json
import time

import pandas as pd
import streamlit as st

import appkit
from oddit.errors import OdditError
from oddit.eval import studio
from oddit.eval.plots import metric_bars, metric_boxplot, trace_overlay, tradeoff_figure
from oddit.eval.report import render, report_tables, run_table
from oddit.sim.scenario import Scenario
from oddit.sim.simulate import simulate
from oddit.twin.installed import twins_dir
from oddit.detect import registry as R
from oddit.detect.decision import LOGIC_CANDIDATES
from oddit.vessels import get_vessel

LIVE = 0        # the pseudo-experiment of runs saved from the live page
FILTERS = ("vessel", "maneuver", "disturbance", "magnitude", "detector", "mode", "rule", "current", "twin")
SHOW = ["linked", "run_id", "mission", "vessel", "maneuver", "disturbance", "magnitude", "seed", "onset", "n_rows",
        "run_end_t", "partial", "saved", "detector", "mode", "rule", "auroc", "tnr_at_tpr95", "detected", "delay", "lead",
        "left_envelope", "lead_before_arrival", "false_alarms_per_hour", "false_alarms_before_onset", "threshold",
        "current", "twin"]
EXPLAIN = ("**rule**: calibrated = threshold and alarm logic fitted on validation missions for a budget of false "
           "alarms per hour (1 unless the experiment set another); paper = mean + 3 std of the training errors. **lead**: over the reactive detector [s]. "
           "**left_envelope**: did the vessel's true state leave its normal envelope? **lead_before_arrival**: "
           "that moment minus the first alarm [s] (positive = warned before the vessel got there). "
           "**current**: observed = the twin reads the measured current, unobserved = it does not.")

st.title("Compare runs")
store = appkit.get_store()
exps = store.experiments()
options = [LIVE, *exps["experiment_id"].astype(int).tolist()[::-1]]
names = {LIVE: "Live runs (saved from the Live twin page)",
         **{int(r.experiment_id): f"#{r.experiment_id} {r.name} · {r.plan} · {r.status} · {r.n_runs} runs"
            for r in exps.itertuples()}}
# ?experiment=ID in the URL picks the experiment (links from Experiments); the choice is written back.
if "experiment" not in st.session_state:
    asked = st.query_params.get("experiment", str(LIVE))
    if asked.isdigit() and int(asked) in options:
        st.session_state["experiment"] = int(asked)
    else:
        st.warning(f"No stored experiment {asked!r}; showing the live runs.")
        st.session_state["experiment"] = LIVE
eid = st.selectbox("Experiment", options, format_func=names.get, key="experiment")
st.query_params["experiment"] = str(eid)
try:
    runs = run_table(store, None if eid == LIVE else int(eid))
except OdditError as e:
    st.error(str(e))
    st.stop()
if runs.empty:
    st.info("Nothing stored here yet: play a scenario on *Live twin* and press *Save run*, or start an experiment.")
    st.stop()

with st.expander("Filters", expanded=False):
    cols = st.columns(4)
    chosen = {}
    for i, f in enumerate(FILTERS):
        vals = sorted(runs[f].dropna().unique().tolist())
        chosen[f] = cols[i % 4].multiselect(f, vals, default=vals, key=f"filter-{f}") if len(vals) > 1 else vals
view = runs
for f, vals in chosen.items():
    if vals:
        view = view[view[f].isin(vals)]
st.caption(f"{len(view)} of {len(runs)} runs · every result names its future-controls mode and threshold rule")

tabs = st.tabs(["Runs", "Paper tables", "Boxplots", "Traces on the onset", "Lead time & false alarms",
                "Threshold studio"])
with tabs[0]:
    st.caption(EXPLAIN)
    linked = int(st.query_params["run"]) if st.query_params.get("run", "").isdigit() else None
    shown = view.assign(linked=view["run_id"] == linked).sort_values(["linked", "run_id"], ascending=[False, True])
    if "partial" in shown:
        shown["partial"] = shown["partial"].eq(1.0)
    if linked is not None and shown["linked"].any():
        r = shown.iloc[0]
        st.info(f"Run {linked} (from the link, first below): {r.vessel} {r.maneuver}, {r.disturbance} {r.magnitude:g}, "
                f"seed {r.seed}, {r.detector} · {r['mode']} · {r.rule}, saved {pd.Timestamp(r.saved):%Y-%m-%d %H:%M}.",
                icon=":material/link:")
    elif linked is not None:
        st.warning(f"Run {linked} from the link is not among these runs (another experiment, or filtered out).")
    st.dataframe(shown[[c for c in SHOW if c in shown]], hide_index=True, width="stretch",
                 column_config={"auroc": st.column_config.NumberColumn(format="%.3f"),
                                "tnr_at_tpr95": st.column_config.NumberColumn(format="%.3f"),
                                "linked": st.column_config.CheckboxColumn("linked", help="the run ?run= names"),
                                "n_rows": st.column_config.NumberColumn("scored s", help="seconds scored"),
                                "run_end_t": st.column_config.NumberColumn("end t [s]", format="%.0f"),
                                "partial": st.column_config.CheckboxColumn("partial", help="saved while paused"),
                                "saved": st.column_config.DatetimeColumn("saved", format="YYYY-MM-DD HH:mm")})
    st.download_button("Download runs as CSV", view.drop(columns=["scenario"]).to_csv(index=False),
                       file_name=f"oddit-runs-{eid}.csv", mime="text/csv")

with tabs[1]:
    if eid == LIVE:
        st.caption("The paper's tables need an experiment; live runs are single missions.")
    else:
        tables = report_tables(store, int(eid))
        for title, t in tables.items():
            st.markdown(f"**{title}**")
            st.dataframe(t, hide_index=True, width="stretch",      # p-values as 9.1e-233, not 0.0000…
                         column_config={c: st.column_config.NumberColumn(format="%.2e") for c in t.columns
                                        if c == "p" or c.endswith("_p")})
        if tables:
            st.download_button("Download the tables as CSV", render(tables, "csv"), file_name=f"oddit-report-{eid}.csv",
                               mime="text/csv")

with tabs[2]:
    c = st.columns(2)
    metric = c[0].selectbox("Metric", ["auroc", "tnr_at_tpr95", "lead", "lead_before_arrival", "delay",
                                       "false_alarms_per_hour"])
    x = c[1].selectbox("Group by", ["magnitude", "vessel", "detector", "mode", "rule"])
    for (mode, rule), g in view.groupby(["mode", "rule"]):
        if metric in g and g[metric].notna().any():
            st.plotly_chart(metric_boxplot(g, metric, x=x, color="vessel" if x != "vessel" else "detector",
                                           title=f"{metric} per mission of {', '.join(sorted(set(g['detector'])))} "
                                                 f"({mode} future controls, {rule} rule)"),
                            key=f"box-{mode}-{rule}")

with tabs[3]:
    with_trace = view[view["run_id"].isin(appkit.get_store().runs_with_traces(view["run_id"].tolist()))]
    default = [int(st.query_params["run"])] if st.query_params.get("run", "").isdigit() else []
    default = [r for r in default if r in set(with_trace.run_id)] or with_trace.run_id.head(3).astype(int).tolist()
    picked = st.multiselect("Runs (those of the paper's ODDIT and of each twin's recommended detector carry traces)",
                            with_trace.run_id.astype(int).tolist(), default=default,
                            format_func=lambda r: "run {} · {} · {} {} {:g} · {} · {}".format(
                                r, *with_trace.set_index("run_id").loc[r, ["detector", "vessel", "disturbance",
                                                                           "magnitude", "mode", "rule"]]))
    if picked:
        ev = store.events(picked).set_index("run_id")
        traces = {f"run {r}": store.trace(r) for r in picked}
        onsets = {f"run {r}": float(ev.loc[r, "onset"]) if r in ev.index else None for r in picked}
        normalise = st.toggle("Scores divided by each run's threshold", value=True)
        st.plotly_chart(trace_overlay(traces, onsets, normalise), key="overlay")

with tabs[4]:
    c = st.columns(2)
    view = view.assign(method=view["detector"] + " · " + view["rule"].astype(str))      # each bar: detector and rule
    by = "vessel" if view.vessel.nunique() > 1 else "magnitude"
    if view["lead"].notna().any() if "lead" in view else False:
        c[0].plotly_chart(metric_bars(view, "lead", x=by, color="method", title="Lead over the reactive detector [s] (positive = earlier)"),
                          key="lead")
    else:
        c[0].caption("No lead times (they need the reactive detector in the same run).")
    c[1].plotly_chart(metric_bars(view, "false_alarms_per_hour", x=by, color="method", title="False alarms per hour (clean missions)"),
                      key="fa")
    if "lead_before_arrival" in view and view["lead_before_arrival"].notna().any():
        st.plotly_chart(metric_bars(view, "lead_before_arrival", x=by, color="method",
                                    title="Lead before OOD arrival [s] (the state left its normal envelope; "
                                          "positive = warned before)"), key="arrival")
    else:
        st.caption("No OOD arrivals here: in these runs the vessel's true state never left its normal envelope "
                   "(e.g. sensor noise, which the vessel's state does not show), or the runs predate the measure.")


@st.fragment
def threshold_studio(view: pd.DataFrame) -> None:
    """The studio reruns alone when one of its widgets changes (not the whole page's tables and plots)."""
    st.caption("A detector's stored score traces decided again at another threshold or false-alarm budget, here and now. "
               "False alarms are counted before each run's onset (its normal part). A threshold chosen here is "
               "chosen on these runs: an exploration, not a calibration (that is fitted on validation missions).")
    traced = view[view["run_id"].isin(appkit.get_store().runs_with_traces(view["run_id"].tolist()))]
    names = list(dict.fromkeys(traced["detector"]))
    if not names:
        st.info("No runs with score traces in this selection (the paper's ODDIT and each twin's recommended detector "
                "keep theirs).")
    else:
        c = st.columns(6)
        who = c[0].selectbox("Detector", names, key="studio_detector")
        mine = traced[traced["detector"] == who]
        twins = list(dict.fromkeys(mine["twin"].astype(str)))
        # one twin at a time: each twin's scores live on its own scale (its own threshold)
        twin = c[5].selectbox("Twin", twins, key="studio_twin") if len(twins) > 1 else twins[0]
        mine = mine[mine["twin"].astype(str) == twin]
        modes = sorted(mine["mode"].dropna().unique().tolist())
        mode = c[4].selectbox("Future controls", modes, key="studio_mode") if len(modes) > 1 else modes[0]
        one = mine[mine["mode"] == mode]
        one = one[one["rule"] == one["rule"].iloc[0]]        # the same trace is stored once per rule: one each
        by = c[1].radio("Choose", ["false-alarm budget", "threshold"], key="studio_by", horizontal=True)
        logic = c[2].selectbox("Alarm logic", list(LOGIC_CANDIDATES), format_func=lambda x: x.describe(),
                               key="studio_logic")
        try:
            sr = studio.load_runs(store, one, who)
        except OdditError as e:
            st.info(str(e))
        else:
            t0 = time.perf_counter()
            if by == "false-alarm budget":
                budget = c[3].number_input("False alarms per hour", 0.0, 60.0, 1.0, 0.1, key="studio_budget")
                thr = studio.threshold_for_budget(sr, budget, logic)
            else:
                hi = float(max(s.max() for s in sr.score))
                stored = one["threshold"].median() if "threshold" in one else float("nan")
                start = float(stored) if pd.notna(stored) and 0.0 <= stored <= hi else hi / 2
                thr = c[3].number_input("Threshold", 0.0, hi, start, hi / 200, format="%.4f", key="studio_threshold")
            per_run = studio.decide(sr, thr, logic)
            summ = studio.summary(per_run, sr.normal_hours)
            curve = studio.tradeoff(sr, logic)
            took = time.perf_counter() - t0
            k = st.columns(5)
            k[0].metric("Threshold", f"{thr:.4f}")
            k[1].metric("Recall", f"{100 * summ['recall']:.0f} %", help="runs with an alarm in the disturbance window")
            k[2].metric("Median delay", "—" if pd.isna(summ["median_delay_s"]) else f"{summ['median_delay_s']:.0f} s")
            k[3].metric("Median lead before OOD arrival", "—" if pd.isna(summ["median_lead_before_arrival_s"])
                        else f"{summ['median_lead_before_arrival_s']:+.0f} s")
            k[4].metric("False alarms / h", f"{summ['false_alarms_per_hour']:.2f}",
                        help=f"{summ['false_alarms']} episodes in {sr.normal_hours:.1f} h before the onsets")
            st.caption(f"{summ['runs']} runs ({mode}), recomputed in {took:.2f} s"
                   + (f" for a budget of {budget:g}/h" if by == "false-alarm budget" else "")
                   + (f"; twin {twin}" if len(twins) > 1 else ""))
            st.plotly_chart(tradeoff_figure(curve, thr), key="studio_curve")
            st.dataframe(per_run, hide_index=True, width="stretch", key="studio_runs")
            detected = per_run[per_run["detected"]]["run_id"].astype(int).tolist()
            if detected and who != R.ODDIT:
                st.caption(f"Why an alarm rose is told from the paper's {R.ODDIT} forecast errors: pick its runs.")
            elif detected:
                pick = st.selectbox("Why did this run alarm?", detected, key="studio_why",
                                    format_func=lambda r: f"run {r}")
                row = one.set_index("run_id").loc[pick]
                folder = twins_dir() / str(row["twin"])
                if not (folder / "manifest.json").exists():
                    st.info(f"Twin {row['twin']} is not installed here, so the alarm cannot be explained.")
                else:
                    try:
                        with st.spinner("Simulating the run again and asking the twin…"):
                            sc = Scenario.from_dict(json.loads(row["scenario"]))
                            i = sr.run_ids.index(pick)
                            w = studio.why(appkit.twin(str(folder)), simulate([sc]), thr, logic, float(sr.onset[i]),
                                           float(sr.end[i]), mode, sc.plan)
                    except OdditError as e:
                        st.info(f"Run {pick} cannot be replayed: {e}")
                        w = False
                    if w is False:
                        pass
                    elif w is None:
                        st.info("No alarm in the window when the run is scored again.")
                    else:
                        feats = ", ".join(f"{get_vessel(sc.vessel).describe(f).split(' [')[0]} ({100 * v:.0f} %)"
                                          for f, v in w["top"])
                        step = (f"the forecast {w['step_s']} s ahead was the first to cross the threshold"
                                if w["step_s"] else "no single step crossed it (the alarm logic joined seconds)")
                        st.markdown(f"First alarm at **t = {w['t']:.0f} s** (score {w['score']:.3f}): {step}. "
                                    f"Largest shares of the error then: {feats}.")


with tabs[5]:
    threshold_studio(view)
