"""ODDIT placeholder app: simulate a mission and score it with the shipped twin (the full dashboard comes later)."""
import math

import plotly.graph_objects as go
import streamlit as st

from oddit.errors import OdditError
from oddit.scenario import Disturbance, Scenario
from oddit.simulate import simulate
from oddit.twin import DigitalTwin
from oddit.twin.installed import default_twin_path
from oddit.vessels import VESSELS


@st.cache_resource
def load_twin(vessel: str, maneuver: str):
    path = default_twin_path(vessel, maneuver)
    return DigitalTwin.load(path) if (path / "manifest.json").is_file() else None


st.set_page_config(page_title="ODDIT", layout="wide")
st.title("ODDIT: vessel simulator")
st.caption("Digital-twin out-of-distribution detection for autonomous vessels. "
           "This page runs the simulator; the live twin arrives with the dashboard.")

vessel = st.selectbox("Vessel", sorted(VESSELS), format_func=lambda n: VESSELS[n].title)
v = VESSELS[vessel]
maneuver = st.selectbox("Manoeuvre", v.maneuvers)
kinds = ["none"] + (["sensor"] if maneuver == "waypoint" else []) + \
        (["actuator"] if "delta_r" in v.controls else []) + (["current"] if v.supports_current else [])
kind = st.selectbox("Disturbance", kinds)
mag = 0.0
if kind == "sensor":
    mag = st.slider("Sensor noise sigma [m]", 1.0, 10.0, 5.0)
elif kind == "actuator":
    mag = math.radians(st.select_slider("Faulty rudder angle [deg]", [40, 45, 50], 45))
elif kind == "current":
    mag = st.slider("Current during the spike [m/s]", 0.5, 1.0, 0.65)
seed = st.number_input("Seed", 0, 10_000, 0)
duration = st.slider("Time limit [s]", 120, 3600, 1200, step=60)

try:
    sc = Scenario(vessel, maneuver, duration=float(duration), seed=int(seed), disturbance=Disturbance(kind, mag))
    df = simulate([sc])
except OdditError as e:
    st.error(str(e))
    st.stop()

fig = go.Figure(go.Scattergl(x=df["y"], y=df["x"], mode="lines", name="track"))
bad = df[df["ood"] == 1]
fig.add_trace(go.Scattergl(x=bad["y"], y=bad["x"], mode="markers", marker=dict(color="red", size=4), name="disturbed"))
if sc.waypoints:
    fig.add_trace(go.Scatter(x=[w[1] for w in sc.waypoints], y=[w[0] for w in sc.waypoints],
                             mode="markers+text", text=list(range(len(sc.waypoints))), name="waypoints"))
fig.update_layout(xaxis_title="East y [m]", yaxis_title="North x [m]", yaxis_scaleanchor="x", height=500)
st.plotly_chart(fig, width="stretch")
twin = load_twin(vessel, maneuver)
if twin is None:
    st.info(f"No shipped twin for {vessel}-{maneuver} (build them with `make twins`).")
else:
    mode = st.radio("Future controls", ["causal", "recorded"], horizontal=True)
    sc_df = twin.score(df, mode=mode)
    err = go.Figure(go.Scattergl(x=sc_df["t"], y=sc_df["score"], mode="lines", name="twin score"))
    err.add_hline(y=twin.threshold_, line_dash="dash", line_color="red", annotation_text="threshold")
    if sc_df["ood"].any():
        on = sc_df.loc[sc_df["ood"] == 1, "t"]
        err.add_vrect(x0=on.min(), x1=on.max(), fillcolor="orange", opacity=0.2, line_width=0)
    err.update_layout(xaxis_title="t [s]", yaxis_title="reconstruction error of the forecast", height=300)
    st.plotly_chart(err, width="stretch")
    st.caption(f"{int(sc_df['alarm'].sum())} alarm samples ({mode} future controls).")
st.line_chart(df.set_index("t")[["u", "r"]])
st.dataframe(df.head(200))
