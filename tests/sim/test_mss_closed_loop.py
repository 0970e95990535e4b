"""Closed-loop parity with the MSS SIM scripts (fidelity "mss").

The references in tests/data/mss_closed_loop were made by GNU Octave running each SIM script's loop
with MSS's own functions (``make_reference.sh``); the expected values come from MSS, not from oddit.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from oddit.sim.scenario import Scenario
from oddit.sim.simulate import simulate
from oddit.vessels.otter import RAD2RPM

REF = Path(__file__).resolve().parents[1] / "data" / "mss_closed_loop"
T_FINAL = 900.0
ZEROS = dict.fromkeys(("u", "v", "w", "p", "q", "r", "phi", "theta"), 0.0)


def _reference(name: str) -> tuple[pd.DataFrame, list[list[float]]]:
    ref = pd.read_csv(REF / f"{name}_waypoint.csv")
    wpt = pd.read_csv(REF / f"{name}_waypoint_wpt.csv")
    if "z" not in wpt:
        wpt["z"] = 0.0
    return ref, wpt[["x", "y", "z"]].to_numpy().tolist()


def _mss_mission(vessel: str, wps, **kw) -> pd.DataFrame:
    sc = Scenario(vessel, "waypoint", duration=T_FINAL, waypoints=wps, fidelity="mss", stop_at_last_waypoint=False,
                  vc_noise=0.0, **kw)
    out = simulate([sc])
    assert len(out) == int(T_FINAL) + 1, "an mss mission that sails on runs until its duration"
    return out


def _max_gap(ours: pd.DataFrame, ref: pd.DataFrame, cols: dict[str, str], sign: dict[str, float] | None = None):
    sign = sign or {}
    return {c: float(np.max(np.abs(ours[c].to_numpy() - sign.get(c, 1.0) * ref[r].to_numpy()))) for c, r in cols.items()}


POSITIONS = {"x": "x", "y": "y", "z": "z"}


def test_otter_matches_simotter():
    ref, wps = _reference("otter")
    ours = _mss_mission("otter", wps, Vc=0.3, beta_c=math.radians(30.0), initial={**ZEROS, "z": 0.0})
    gap = _max_gap(ours, ref, {**POSITIONS, "u": "u", "r": "r", "psi": "psi"})
    assert max(gap[c] for c in POSITIONS) <= 1e-6, gap
    assert gap["u"] <= 1e-6 and gap["r"] <= 1e-6 and gap["psi"] <= 1e-6, gap
    n_gap = np.max(np.abs(ours["n_left"].to_numpy() - RAD2RPM * ref["n_left"].to_numpy()))
    assert n_gap <= 1e-4, f"propeller speed differs by {n_gap} rpm"


def test_remus100_matches_simremus100():
    ref, wps = _reference("remus100")
    ours = _mss_mission("remus100", wps, Vc=0.5, beta_c=math.radians(150.0), initial={**ZEROS, "u": 1.0, "z": 0.0})
    gap = _max_gap(ours, ref, {**POSITIONS, "u": "u", "w": "w", "theta": "theta", "psi": "psi", "n": "n",
                               "delta_r": "delta_r"})
    assert max(gap[c] for c in POSITIONS) <= 1e-6, gap
    assert max(gap.values()) <= 1e-6, gap


def test_npsauv_matches_simnpsauv():
    ref, wps = _reference("npsauv")
    ours = _mss_mission("npsauv", wps, Vc=0.3, beta_c=math.radians(20.0),
                        initial={**ZEROS, "u": 1.0, "z": 0.0, "n": 1000.0})
    # canonical delta_r is minus NPS's internal rudder state (positive rudder, positive r)
    gap = _max_gap(ours, ref, {**POSITIONS, "u": "u", "w": "w", "theta": "theta", "psi": "psi", "n": "n",
                               "delta_r": "x_delta_r"}, sign={"delta_r": -1.0})
    assert max(gap[c] for c in POSITIONS) <= 1e-6, gap
    assert max(gap.values()) <= 1e-6, gap
    assert ref["n"].iloc[30] < 1300 < ref["n"].iloc[45], "MSS's ramp through the shaft lag takes about 38 s"


def test_mariner_matches_simmariner():
    ref, wps = _reference("mariner")
    ours = _mss_mission("mariner", [w[:2] for w in wps], initial={"u": 7.7175, "v": 0.0, "r": 0.0, "psi": 0.0,
                                                                  "delta_r": 0.0})
    # canonical delta_r is minus the Mariner's rudder state x(7)
    gap = _max_gap(ours, ref, {"x": "x", "y": "y", "psi": "psi", "delta_r": "x_delta"}, sign={"delta_r": -1.0})
    assert gap["x"] <= 1e-6 and gap["y"] <= 1e-6, gap        # the issue asked <= 0.1 m; it is round-off
    assert gap["psi"] <= 1e-9 and gap["delta_r"] <= 1e-9, gap


@pytest.mark.parametrize("vessel", ["remus100", "npsauv"])
def test_robust_and_mss_differ_only_where_documented(vessel):
    """With every documented difference set equal (switching radius, vertical current, the propeller
    already at n_d, so no start-up ramp) on a first leg whose heading error stays inside the
    anti-windup window, the two settings give the same mission to the bit."""
    wps = [[0.0, 0.0, 10.0], [0.0, 300.0, 15.0], [150.0, 300.0, 15.0]]
    init = {"u": 1.5, "z": 10.0, "n": 1300.0}
    runs = [simulate([Scenario(vessel, "waypoint", duration=120.0, waypoints=wps, fidelity=f, R_switch=10.0, w_c=0.0,
                               initial=init, vc_noise=0.0)]) for f in ("robust", "mss")]
    pd.testing.assert_frame_equal(runs[0], runs[1], check_exact=True)
    # and with the defaults they do differ (mss: 5 m switching, w_c = 0.1 m/s, MSS's propeller start)
    defaults = [simulate([Scenario(vessel, "waypoint", duration=120.0, waypoints=wps, fidelity=f, vc_noise=0.0)])
                for f in ("robust", "mss")]
    assert not np.allclose(defaults[0]["z"], defaults[1]["z"])


def test_vertical_current_moves_an_auv_and_is_refused_on_the_surface():
    from oddit.errors import ConfigError

    sc = Scenario("remus100", "waypoint", duration=120.0, waypoints=[[0, 0, 10], [0, 300, 10]], vc_noise=0.0)
    still, up = simulate([sc]), simulate([Scenario(**{**sc.to_dict(), "w_c": -0.2})])
    assert sc.vertical_current() == 0.0
    assert np.max(np.abs(up["z"] - still["z"])) > 0.05
    with pytest.raises(ConfigError, match="sails on the surface"):
        Scenario("otter", "waypoint", w_c=0.1)
    with pytest.raises(ConfigError, match=r"within \+-1"):
        Scenario("remus100", "waypoint", w_c=float("nan"))
    with pytest.raises(ConfigError, match="expected one of robust, mss"):
        Scenario("remus100", "waypoint", fidelity="matlab")
    assert Scenario("npsauv", "waypoint", fidelity="mss").vertical_current() == 0.1
    assert Scenario("npsauv", "waypoint", fidelity="mss").R_switch == 5.0
    assert Scenario("npsauv", "waypoint").R_switch == 10.0
