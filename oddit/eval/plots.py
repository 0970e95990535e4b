"""Plotly figures from result tables (no Streamlit here)."""
from __future__ import annotations

import numpy as np
import pandas as pd
import plotly.colors
import plotly.graph_objects as go

from ..vessels import UNITS

__all__ = ["metric_boxplot", "trajectory_figure", "contribution_figure",
           "trace_overlay", "metric_bars", "bridge_figure", "compass_figure", "timeline_figure", "display_values",
           "KNOTS_PER_MS", "tradeoff_figure", "bridge_instruments"]

KNOTS_PER_MS = 1.0 / 0.514444        # 1 kn = 1852 m/h = 0.514444 m/s


# one colour per detector in every chart (a "detector · rule" method takes its detector's): the registry's
# detectors in its order (the paper's four first), each its own colour of this palette
PALETTE = ("#1f77b4", "#2ca02c", "#9467bd", "#7f7f7f", "#17becf", "#bcbd22", "#8c564b", "#e377c2", "#aec7e8",
           "#9edae5", "#f7b6d2", "#ff7f0e", "#d62728", "#c5b0d5", "#c49c94", "#dbdb8d")


def detector_order() -> tuple[str, ...]:
    """The detectors in the order charts show them: the paper's four, the candidates, the checks alone."""
    from ..detect import registry as R

    return R.expand(("paper", "candidates", "checks"))


def _color_map(df: pd.DataFrame, color: str) -> dict | None:
    """The fixed detector colours when the colour key names detectors (or detector · rule methods)."""
    if color not in df or df.empty:
        return None
    values = df[color].astype(str).unique()
    base = {v: v.split(" · ")[0] for v in values}
    order = detector_order()
    if not all(b in order for b in base.values()):
        return None
    return {v: PALETTE[order.index(b) % len(PALETTE)] for v, b in base.items()}


def metric_boxplot(runs: pd.DataFrame, metric: str = "auroc", x: str = "magnitude",
                   color: str = "vessel", title: str | None = None) -> go.Figure:
    """Boxplots of a per-mission metric (one observation = one test mission), like the paper's figures.
    Detectors are never pooled into one box: with several, and colour not the detector, one panel each;
    nor are twins: where a vessel's runs come from several twins (the observed- and unobserved-current
    variants), each twin is its own colour."""
    df = runs.dropna(subset=[metric]).copy()
    if color == "vessel" and {"vessel", "twin"} <= set(df) and (df.groupby("vessel")["twin"].nunique() > 1).any():
        df["vessel · twin"] = df["vessel"].astype(str) + " · " + df["twin"].astype(str).str.rstrip("/").str.split("/").str[-1]
        color = "vessel · twin"
    if metric in ("auroc", "tnr_at_tpr95"):
        df[metric] = 100 * df[metric]
    import plotly.express as px   # here, not at import: it costs 0.4 s that the Live twin does not need

    facet = "detector" if "detector" in df and df["detector"].nunique() > 1 and "detector" not in (x, color) else None
    fig = px.box(df, x=x, y=metric, color=color, points="all", facet_col=facet,
                 color_discrete_map=_color_map(df, color),
                 category_orders={"detector": [d for d in detector_order() if d in set(df.get("detector", []))]},
                 title=title or f"{metric} per test mission", labels={metric: metric + (" [%]" if metric in
                                                                                       ("auroc", "tnr_at_tpr95") else "")})
    fig.update_layout(boxmode="group", height=450)
    return fig


# ---------------------------------------------------------------- live twin
OOD_FILL = dict(fillcolor="#f28e2b", opacity=0.18, line_width=0)
ALARM_COLOR = "#d62728"


def trajectory_figure(mission: pd.DataFrame, k: int, waypoints: list | None = None, three_d: bool = False,
                      alarm_t: float | None = None) -> go.Figure:
    """Track so far (north x up, east y right; or 3-D with depth z down), waypoints, the present
    position and the disturbed segment; ``alarm_t`` marks where the first alarm fired."""
    past = mission.iloc[:k]
    bad = past[past["ood"] == 1]
    wp = pd.DataFrame(waypoints or [], columns=["x", "y", "z"][: len(waypoints[0])] if waypoints else ["x", "y"])
    if three_d:
        sc = go.Scatter3d
        xyz = lambda d: dict(x=d["y"], y=d["x"], z=d["z"])  # noqa: E731
    else:
        sc = go.Scattergl
        xyz = lambda d: dict(x=d["y"], y=d["x"])  # noqa: E731
    fig = go.Figure()
    if len(wp):
        fig.add_trace((go.Scatter3d if three_d else go.Scatter)(
            **xyz(wp.reindex(columns=["x", "y", "z"], fill_value=0.0)), mode="markers+lines+text",
            text=[str(i) for i in range(len(wp))], line=dict(color="#bbbbbb", dash="dot"),
            marker=dict(size=6 if three_d else 9, symbol="diamond", color="#7f7f7f"), name="waypoints"))
    fig.add_trace(sc(**xyz(past), mode="lines", line=dict(color="#1f77b4", width=3), name="track"))
    if len(bad):
        fig.add_trace(sc(**xyz(bad), mode="markers", marker=dict(color="#f28e2b", size=3 if three_d else 5),
                         name="disturbed"))
    if alarm_t is not None:
        a = past[past["t"] == alarm_t]
        if len(a):
            fig.add_trace(sc(**xyz(a), mode="markers", marker=dict(color=ALARM_COLOR, size=8 if three_d else 14,
                                                                     symbol="x"), name="first alarm"))
    if k:
        fig.add_trace(sc(**xyz(past.iloc[-1:]), mode="markers",
                         marker=dict(color="#2ca02c", size=7 if three_d else 13, symbol="circle"), name="vessel"))
    if three_d:
        fig.update_layout(scene=dict(xaxis_title="East y [m]", yaxis_title="North x [m]", zaxis_title="Depth z [m]",
                                     zaxis=dict(autorange="reversed"),
                                     # depth spans tens of metres, the track hundreds: a flat box reads better
                                     aspectmode="manual", aspectratio=dict(x=1, y=1, z=0.35),
                                     camera=dict(eye=dict(x=1.5, y=-1.5, z=0.9))))
    else:
        fig.update_layout(xaxis_title="East y [m]", yaxis_title="North x [m]", yaxis_scaleanchor="x")
    fig.update_layout(height=420, margin=dict(l=10, r=10, t=30, b=10), uirevision="track",
                      legend=dict(orientation="h", y=1.08), title="Trajectory")
    return fig


# ---------------------------------------------------------------- the bridge (trainer mode)
def display_values(column: str, values) -> tuple[np.ndarray, str]:
    """A state as a mariner reads it: angles in degrees (heading wrapped to 0-360, the line broken
    where it wraps), rates in deg/s, everything else as stored; returns the values and the unit."""
    x = np.asarray(values, dtype=float)
    unit = UNITS.get(column, "")
    if unit == "rad":
        x = np.degrees(x)
        if column == "psi":
            x = np.mod(x, 360.0)
            jump = np.abs(np.diff(x)) > 180.0
            x = np.insert(x, np.flatnonzero(jump) + 1, np.nan) if jump.any() else x
        return x, "deg"
    if unit == "rad/s":
        return np.degrees(x), "deg/s"
    return x, unit


def _break_where_heading_wraps(t, column: str, values):
    """t and the display values of ``column`` with a NaN gap at each 360-0 wrap (same length)."""
    y, unit = display_values(column, values)
    t = np.asarray(t, dtype=float)
    if len(y) != len(t):                       # heading: gaps were inserted; give them a time too
        raw = np.mod(np.degrees(np.asarray(values, dtype=float)), 360.0)
        at = np.flatnonzero(np.abs(np.diff(raw)) > 180.0) + 1
        t = np.insert(t, at, t[at] - 0.5)
    return t, y, unit


BRIDGE_MARGIN = dict(l=75, r=10, t=30, b=55)       # px: room for 16 px tick labels and the axis titles


def bridge_figure(mission: pd.DataFrame, k: int, waypoints: list | None = None, alarm_t: float | None = None,
                  height: int = 520, glyph: int | None = None) -> go.Figure:
    """The chart as on a bridge: north up, the track so far, numbered waypoints (WP1 = the first
    target), a start marker, the disturbed stretch, the first alarm, and the vessel as an arrow
    pointing along its heading, ``glyph`` px (default 26), drawn above the alarm's mark."""
    past = mission.iloc[:k]
    fig = go.Figure()
    if waypoints:
        wp = np.asarray(waypoints, dtype=float)
        fig.add_trace(go.Scatter(x=wp[:, 1], y=wp[:, 0], mode="markers+lines+text", name="waypoints",
                                 text=[f"WP{i}" for i in range(len(wp))], textposition="top center",
                                 line=dict(color="#bbbbbb", dash="dot"),
                                 marker=dict(size=10, symbol="diamond", color="#7f7f7f")))
    if k:
        fig.add_trace(go.Scatter(x=past["y"].iloc[:1], y=past["x"].iloc[:1], mode="markers+text", text=["start"],
                                 textposition="bottom center", name="start",
                                 marker=dict(size=12, symbol="square", color="#444444")))
        step = max(1, len(past) // 1500)                    # at most ~1,500 points: the browser keeps up
        fig.add_trace(go.Scatter(x=past["y"].iloc[::step], y=past["x"].iloc[::step], mode="lines", name="track",
                                 line=dict(color="#1f77b4", width=3)))
        bad = past[past["ood"] == 1]
        if len(bad):
            fig.add_trace(go.Scatter(x=bad["y"], y=bad["x"], mode="markers", name="disturbance active",
                                     marker=dict(color="#f28e2b", size=5)))
        if alarm_t is not None:
            a = past[past["t"] == alarm_t]
            if len(a):
                fig.add_trace(go.Scatter(x=a["y"], y=a["x"], mode="markers", name="first alarm",
                                         marker=dict(color=ALARM_COLOR, size=14, symbol="x-thin",
                                                     line=dict(color=ALARM_COLOR, width=3))))
        now = past.iloc[-1]
        fig.add_trace(go.Scatter(x=[now["y"]], y=[now["x"]], mode="markers", name="vessel (arrow = heading)",
                                 marker=dict(size=glyph or 26, symbol="arrow", angle=float(np.degrees(now["psi"])) % 360.0,
                                             color="#2ca02c", line=dict(color="#145214", width=1))))
    # fixed margins, no axis auto-margin: with equal axes (scaleanchor) a margin that follows the tick labels
    # moves the ranges, which change the labels, and plotly redraws it again and again (its "Too many
    # auto-margin redraws" warning, while the Live page played)
    fig.update_layout(xaxis_title="East [m]", yaxis_title="North [m]", yaxis_scaleanchor="x", height=height,
                      margin=BRIDGE_MARGIN, uirevision="bridge", title="Chart (north up)",
                      legend=dict(orientation="h", y=-0.16))
    fig.update_xaxes(automargin=False).update_yaxes(automargin=False)
    return fig


def compass_figure(heading_rad: float, course_rad: float | None = None, size: int = 260) -> go.Figure:
    """A compass card: the heading (and the course over ground) in degrees, north up, clockwise."""
    hdg = float(np.degrees(heading_rad)) % 360.0
    fig = go.Figure(go.Scatterpolar(r=[0, 1], theta=[hdg, hdg], mode="lines+markers", name="heading",
                                    line=dict(color="#2ca02c", width=5), marker=dict(size=[0, 14], symbol="arrow",
                                                                                      angle=hdg)))
    if course_rad is not None:
        cog = float(np.degrees(course_rad)) % 360.0
        fig.add_trace(go.Scatterpolar(r=[0, 0.85], theta=[cog, cog], mode="lines", name="course over ground",
                                      line=dict(color="#1f77b4", width=2, dash="dot")))
    fig.update_layout(polar=dict(angularaxis=dict(rotation=90, direction="clockwise", tickvals=[0, 90, 180, 270],
                                                  ticktext=["N", "E", "S", "W"]),
                                 radialaxis=dict(visible=False, range=[0, 1])),
                      showlegend=False, height=size, margin=dict(l=30, r=30, t=40, b=20),
                      title=f"Heading {hdg:03.0f}°")
    return fig


def bridge_instruments(heading_rad: float, speed_ms: float, gauges: list[tuple[str, float, float, float]],
                       height: int = 190, large: bool = False) -> go.Figure:
    """A bridge's instrument row: a compass card with the heading in degrees and the speed in knots,
    then one dial per actuator: ``gauges`` = (label, value, low, high) in display units (rudder in
    degrees, + = starboard; propellers in rpm).  A two-sided dial has a needle from its centre, a
    rudder's port half red and starboard half green.  ``large``: type for a room (numbers 32 px,
    labels and the heading line 24 px, ranges 16 px)."""
    from plotly.subplots import make_subplots

    big = (16, 18, 32, 24) if large else (9, 13, 22, 14)       # ticks, dial labels, dial numbers, heading line [px]

    hdg = float(np.degrees(heading_rad)) % 360.0
    n = 1 + len(gauges)
    fig = make_subplots(rows=1, cols=n, specs=[[{"type": "polar"}] + [{"type": "domain"}] * len(gauges)],
                        horizontal_spacing=0.09)
    fig.add_trace(go.Scatterpolar(r=[0, 1], theta=[hdg, hdg], mode="lines+markers", name="heading",
                                  line=dict(color="#2ca02c", width=5),
                                  marker=dict(size=[0, 14], symbol="arrow", angle=hdg)), row=1, col=1)
    fig.update_polars(angularaxis=dict(rotation=90, direction="clockwise", tickvals=[0, 90, 180, 270],
                                       ticktext=["N", "E", "S", "W"]), radialaxis=dict(visible=False, range=[0, 1]))
    for i, (label, value, lo, hi) in enumerate(gauges, start=2):
        two_sided = lo < 0 < hi         # a needle from the centre: port/astern left, starboard/ahead right
        rudder = "rudder" in label.lower()
        gauge = dict(axis=dict(range=[lo, hi], tickvals=[0.0] if two_sided else [lo, hi], tickformat=".0f",
                               tickfont=dict(size=big[0])),
                     bar=dict(color="rgba(0,0,0,0)" if two_sided else "#0b5d8c", thickness=0.35))
        if two_sided:
            gauge["steps"] = [dict(range=[lo, 0], color="#f6c9c9" if rudder else "#e4e4e4"),
                              dict(range=[0, hi], color="#c9ecc9" if rudder else "#d4e6f4")]
            gauge["threshold"] = dict(line=dict(color="#1b2a36", width=4), thickness=0.95, value=float(value))
        fig.add_trace(go.Indicator(mode="gauge+number", value=float(value),
                                   title=dict(text=label, font=dict(size=big[1])),
                                   number=dict(valueformat=".0f", font=dict(size=big[2])), gauge=gauge), row=1, col=i)
    fig.update_traces(selector=dict(type="indicator"), title_align="center")
    fig.update_layout(height=height, showlegend=False, margin=dict(l=25, r=25, t=75 if large else 50, b=12 if large else 18),
                      font=dict(size=big[0]),
                      annotations=[dict(text=f"Heading {hdg:03.0f}° · {speed_ms * KNOTS_PER_MS:.1f} kn"
                                             + ("" if large else f" ({speed_ms:.2f} m/s)"), x=0.0, xref="paper",
                                        xanchor="left", y=1.62 if large else 1.3, yref="paper", showarrow=False,
                                        font=dict(size=big[3]))])
    fig.update_polars(angularaxis_tickfont_size=big[1])
    return fig


def timeline_figure(scores: pd.DataFrame, past: pd.DataFrame, forecast: pd.DataFrame | None, states: list[str],
                    threshold: float, ood_window: tuple[float, float] | None = None,
                    episodes: list[tuple[float, float]] = (), horizon: float = 60.0,
                    follow_s: float | None = 300.0, spread: dict[str, float] | None = None,
                    describe=None) -> go.Figure:
    """The twin's score and the chosen states on one time axis.  ``follow_s``: show only the last
    ``follow_s`` seconds and the horizon ahead (None: the whole mission so far); the horizon
    t..t+H is shaded and the forecast drawn in it with a band of +- ``spread`` (the twin's forecast
    RMSE per state on its training data).  Angles in degrees, heading 0-360 (``display_values``).  A
    state's axis spans what was measured, widened by its own range on each side: a forecast that runs
    further away is cut at the edge."""
    from plotly.subplots import make_subplots

    describe = describe or (lambda c: c)
    now = float(past["t"].iat[-1]) if len(past) else 0.0
    lo = -np.inf if follow_s is None else now - follow_s
    if len(past):
        past = past[past["t"] >= lo]
        step = max(1, len(past) // 1500)
        past = past.iloc[::step]
    sc = scores[scores["t"] >= lo] if len(scores) else scores
    n = 1 + len(states)
    fig = make_subplots(rows=n, cols=1, shared_xaxes=True, vertical_spacing=0.03,
                        row_heights=[1.3] + [1.0] * len(states))
    if len(sc):
        fig.add_trace(go.Scatter(x=sc["t"], y=sc["score"], mode="lines", line=dict(color="#1f77b4"),
                                 name="twin score (forecast error)"), row=1, col=1)
    fig.add_hline(y=threshold, line=dict(color=ALARM_COLOR, dash="dash"), row=1, col=1, name="threshold")
    fig.add_trace(go.Scatter(x=[None], y=[None], mode="lines", line=dict(color=ALARM_COLOR, dash="dash"),
                             name="alarm threshold"), row=1, col=1)
    fig.update_yaxes(title_text="score", row=1, col=1)
    shown = {"ood": False, "alarm": False}
    for r in range(1, n + 1):
        if ood_window:
            fig.add_vrect(x0=ood_window[0], x1=ood_window[1], row=r, col=1, name="disturbance active",
                          showlegend=not shown["ood"], legendgroup="ood", **OOD_FILL)
            shown["ood"] = True
        for a, b in episodes:
            if b >= lo:
                fig.add_vrect(x0=a - 0.5, x1=b + 0.5, row=r, col=1, fillcolor=ALARM_COLOR, opacity=0.12, line_width=0,
                              name="alarm episode", showlegend=not shown["alarm"], legendgroup="alarm")
                shown["alarm"] = True
        if len(past):
            fig.add_vrect(x0=now, x1=now + horizon, row=r, col=1, fillcolor="#9467bd", opacity=0.07, line_width=0,
                          name=f"forecast horizon (next {horizon:.0f} s)", showlegend=r == 1, legendgroup="horizon")
    for i, s in enumerate(states, start=2):
        t, y, unit = _break_where_heading_wraps(past["t"], s, past[s])
        fig.add_trace(go.Scatter(x=t, y=y, mode="lines", line=dict(color="#1f77b4"), name="measured",
                                 showlegend=i == 2, legendgroup="m"), row=i, col=1)
        if forecast is not None and s in forecast:
            ft, fy, _ = _break_where_heading_wraps(forecast["t"], s, forecast[s])
            if spread and s in spread and s != "psi":
                half = display_values(s, np.full(len(forecast), spread[s]))[0]
                if unit == "deg" or unit == "deg/s":
                    half = np.abs(half)
                fig.add_trace(go.Scatter(x=np.r_[ft, ft[::-1]], y=np.r_[fy + half, (fy - half)[::-1]], fill="toself",
                                         fillcolor="rgba(148,103,189,0.18)", line=dict(width=0), hoverinfo="skip",
                                         name="forecast +- training RMSE", showlegend=i == 2, legendgroup="fan"),
                              row=i, col=1)
            fig.add_trace(go.Scatter(x=ft, y=fy, mode="lines", line=dict(color="#9467bd", dash="dash", width=2),
                                     name=f"twin's forecast (next {horizon:.0f} s)", showlegend=i == 2,
                                     legendgroup="f"), row=i, col=1)
        label = describe(s).rsplit(" [", 1)[0]
        fig.update_yaxes(title_text=f"{label} [{unit}]" if unit else label, row=i, col=1)
        seen = np.asarray(y, dtype=float)
        seen = seen[np.isfinite(seen)]
        if seen.size and s != "psi":    # a forecast that runs away is cut at the axis, not scaled into view
            lo, hi = float(seen.min()), float(seen.max())
            pad = max(hi - lo, 1e-3 * max(abs(lo), abs(hi), 1.0))
            fig.update_yaxes(range=[lo - pad, hi + pad], row=i, col=1)
    if len(past):
        fig.add_vline(x=now, line=dict(color="#2ca02c", width=1))
    x1 = now + horizon
    fig.update_xaxes(range=[max(0.0, now - follow_s) if follow_s is not None else 0.0, max(x1, 1.0)])
    fig.update_xaxes(title_text="t [s]", row=n, col=1)
    fig.update_layout(height=200 + 150 * len(states), margin=dict(l=10, r=10, t=30, b=10), uirevision="timeline",
                      legend=dict(orientation="h", y=1.06), title="The twin's score and forecast, on one time axis")
    return fig


def contribution_figure(contrib: pd.Series) -> go.Figure:
    """Share of the present reconstruction error per feature."""
    c = contrib.sort_values()
    fig = go.Figure(go.Bar(x=100 * c.to_numpy(), y=c.index, orientation="h", marker_color="#9467bd"))
    fig.update_layout(height=300, margin=dict(l=10, r=10, t=30, b=10), xaxis_title="share of the error [%]",
                      title="What drives the error now", xaxis_range=[0, 100])
    return fig


# ---------------------------------------------------------------- comparing runs
def trace_overlay(traces: dict[str, pd.DataFrame], onsets: dict[str, float], normalise: bool = True) -> go.Figure:
    """Score traces of several runs on a common clock t - onset [s]; scores divided by each run's
    threshold when ``normalise`` (1 = threshold), alarms as markers."""
    fig = go.Figure()
    for i, (label, tr) in enumerate(traces.items()):
        color = plotly.colors.qualitative.Plotly[i % 10]
        x = tr["t"] - (onsets.get(label) if onsets.get(label) is not None and pd.notna(onsets.get(label)) else 0.0)
        y = tr["score"] / tr["threshold"] if normalise else tr["score"]
        fig.add_trace(go.Scattergl(x=x, y=y, mode="lines", line=dict(color=color), name=label, legendgroup=label))
        al = tr["alarm"] == 1
        fig.add_trace(go.Scattergl(x=x[al], y=y[al], mode="markers", marker=dict(color=color, size=5, symbol="x"),
                                   name=f"{label} alarms", legendgroup=label, showlegend=False))
    fig.add_vline(x=0, line=dict(color="#f28e2b"), annotation_text="onset")
    if normalise:
        fig.add_hline(y=1.0, line=dict(color=ALARM_COLOR, dash="dash"), annotation_text="threshold")
    fig.update_layout(height=400, xaxis_title="t - onset [s]",
                      yaxis_title="score / threshold" if normalise else "score", title="Runs aligned on the onset")
    return fig


def metric_bars(df: pd.DataFrame, metric: str, x: str = "vessel", color: str = "detector",
                title: str | None = None) -> go.Figure:
    """Mean of a per-run metric by group (lead time, false alarms per hour ...)."""
    g = df.dropna(subset=[metric]).groupby([x, color], as_index=False)[metric].mean()
    import plotly.express as px

    fig = px.bar(g, x=x, y=metric, color=color, barmode="group", title=title or f"mean {metric}",
                 color_discrete_map=_color_map(g, color))
    fig.update_layout(height=350)
    return fig


def tradeoff_figure(curve: pd.DataFrame, threshold: float | None = None) -> go.Figure:
    """Median delay against false alarms per hour over thresholds (``studio.tradeoff``), recall in the
    hover; the chosen threshold marked.  The points are joined in order of their false-alarm rate (a
    rate is not monotone in the threshold where a higher one splits an episode in two, so joined in
    threshold order the line would cross itself)."""
    curve = curve.sort_values(["false_alarms_per_hour", "median_delay_s"], kind="stable").reset_index(drop=True)
    fig = go.Figure(go.Scatter(x=curve["false_alarms_per_hour"], y=curve["median_delay_s"], mode="lines+markers",
                               name="thresholds", marker=dict(color=curve["recall"], colorscale="Viridis", cmin=0,
                                                              cmax=1, showscale=True,
                                                              colorbar=dict(title="recall"), size=8),
                               customdata=np.c_[curve["threshold"], 100 * curve["recall"]],
                               hovertemplate="threshold %{customdata[0]:.4f}<br>recall %{customdata[1]:.0f} %<br>"
                                             "false alarms %{x:.2f}/h<br>median delay %{y:.0f} s<extra></extra>"))
    if threshold is not None and len(curve):
        i = int(np.argmin(np.abs(curve["threshold"].to_numpy() - threshold)))
        fig.add_trace(go.Scatter(x=[curve["false_alarms_per_hour"].iat[i]], y=[curve["median_delay_s"].iat[i]],
                                 mode="markers", marker=dict(symbol="x", size=16, color=ALARM_COLOR),
                                 name="chosen threshold"))
    fig.update_layout(height=360, margin=dict(l=10, r=10, t=40, b=10), xaxis_title="false alarms per hour",
                      yaxis_title="median detection delay [s]", title="Delay against false alarms",
                      legend=dict(orientation="h", y=1.1))
    return fig
