"""Physics of the five vessels: MSS reference trajectories and per-vessel properties."""
import math

import numpy as np
import pandas as pd
import pytest

from oddit.sim.scenario import PATH_DEFAULTS, Scenario, generate_waypoints
from oddit.sim.simulate import simulate, simulate_open_loop
from oddit.vessels import VESSELS, get_vessel
from oddit.errors import ConfigError

# steady straight-line commands and a turning command per vessel (canonical units: rad, rpm)
STRAIGHT = {
    "mariner": ({"delta_r": 0.0}, {"u": 7.7175}),
    "container": ({"delta_r": 0.0, "n": 80.0}, {"u": 7.0, "n": 70.0}),
    "remus100": ({"delta_r": 0.0, "delta_s": 0.0, "n": 1300.0}, {"u": 1.5, "z": 10.0}),
    "npsauv": ({"delta_r": 0.0, "delta_s": 0.0, "delta_bp": 0.0, "delta_bs": 0.0, "n": 1300.0},
               {"u": 1.0, "z": 20.0, "n": 1300.0}),
    "otter": ({"n_left": 764.0, "n_right": 764.0}, {}),
}
TURN = {"mariner": {"delta_r": math.radians(10)}, "container": {"delta_r": math.radians(10)},
        "remus100": {"delta_r": math.radians(10)}, "npsauv": {"delta_r": math.radians(10)},
        "otter": {"n_left": 764.0, "n_right": 478.0}}


def _open(vessel, cmd, initial, duration, step_at=None, step_cmd=None):
    rows = [{"t": 0.0, **cmd}]
    if step_at is not None:
        rows.append({"t": step_at, **{**cmd, **step_cmd}})
    return simulate_open_loop(vessel, pd.DataFrame(rows), initial=initial, duration=duration)


def test_mariner_zigzag_matches_mss(validation_dir):
    ref = pd.read_csv(validation_dir / "mariner_zigzag_20_20.csv")
    sc = Scenario("mariner", "zigzag", duration=600.0, zigzag_delta=math.radians(20), delta_max=math.radians(40))
    ours = simulate([sc])
    for c in ref.columns:
        assert np.max(np.abs(ours[c].to_numpy() - ref[c].to_numpy())) < 1e-6 * max(1.0, ref[c].abs().max()), c
    psi = np.degrees(ours["psi"].to_numpy())
    assert psi.max() - 20 == pytest.approx(7.787, abs=0.01)          # 1st overshoot [deg]
    assert np.hypot(ours.u, ours.v).iloc[-1] == pytest.approx(6.659, abs=1e-3)


def test_remus100_open_loop_matches_mss(validation_dir):
    ref = pd.read_csv(validation_dir / "remus100_open_loop.csv")
    ours = _open("remus100", STRAIGHT["remus100"][0], {"u": 1.5, "z": 10.0}, 200.0,
                 step_at=20.0, step_cmd={"delta_r": math.radians(10)})
    for c in ref.columns:
        assert np.max(np.abs(ours[c].to_numpy() - ref[c].to_numpy())) < 1e-5, c
    assert ours["r"].iloc[-1] == pytest.approx(0.12698, abs=1e-5)


def test_otter_open_loop_matches_mss(validation_dir):
    ref = pd.read_csv(validation_dir / "otter_open_loop.csv")
    rpm = 60 / (2 * math.pi)
    ours = _open("otter", {"n_left": 80 * rpm, "n_right": 80 * rpm}, {}, 300.0,
                 step_at=100.0, step_cmd={"n_right": 50 * rpm})
    ours[["n_left", "n_right"]] /= rpm
    for c in ref.columns:
        assert np.max(np.abs(ours[c].to_numpy() - ref[c].to_numpy())) < 1e-6 * max(1.0, ref[c].abs().max()), c
    assert ours["v"].iloc[:100].abs().max() == 0.0   # exact symmetry kept


@pytest.mark.parametrize("vessel", sorted(VESSELS))
def test_straight_run_settles(vessel):
    cmd, init = STRAIGHT[vessel]
    df = _open(vessel, cmd, init, 900.0)
    u = df["u"].to_numpy()
    assert np.isfinite(df.drop(columns="t").to_numpy()).all()
    assert 0.5 < u[-1] < 10.0
    assert abs(u[-1] - u[-61]) < 1e-3 * u[-1]       # steady over the last minute
    r = df["r"].to_numpy()
    assert abs(r[-1] - r[-61]) < 1e-4            # no drift in yaw rate either
    if vessel != "mariner":                      # the Mariner's bias terms Y0, N0 turn it slowly (MSS)
        assert abs(r[-1]) < 1e-3


@pytest.mark.parametrize("vessel", sorted(VESSELS))
def test_positive_rudder_gives_positive_yaw_rate_and_steady_turn(vessel):
    cmd, init = STRAIGHT[vessel]
    df = _open(vessel, cmd, init, 900.0, step_at=60.0, step_cmd=TURN[vessel])
    r = df["r"].to_numpy()
    assert r[-1] > 1e-3
    last = r[-120:]
    assert last.std() < 0.02 * abs(last.mean())    # constant yaw rate in the steady turn


@pytest.mark.parametrize("vessel", ["mariner", "container", "remus100"])
def test_zigzag_overshoots_finite_and_repeatable(vessel):
    sc = Scenario(vessel, "zigzag", duration=900.0, zigzag_delta=math.radians(20))
    a, b = simulate([sc]), simulate([sc])
    pd.testing.assert_frame_equal(a, b)
    psi = np.degrees(a["psi"].to_numpy())
    assert 20 < psi.max() < 60 and -60 < psi.min() < -20
    assert np.degrees(a["delta_r"].abs().max()) == pytest.approx(20, abs=1e-6)


@pytest.mark.parametrize("vessel,maneuver", [(v, m) for v in sorted(VESSELS) for m in VESSELS[v].maneuvers])
def test_one_hour_is_finite_and_bounded(vessel, maneuver):
    sc = Scenario(vessel, maneuver, duration=3600.0, seed=7)
    df = simulate([sc])
    vals = df.drop(columns=["disturbance", "world"]).to_numpy(dtype=float)
    assert np.isfinite(vals).all()
    assert df["u"].abs().max() < 12.0
    angles = [c for c in ("phi", "theta") if c in VESSELS[vessel].outputs]   # what this vessel reports
    assert len(angles) == {3: 0, 4: 1, 6: 2}[VESSELS[vessel].dof]
    for c in angles:
        assert df[c].abs().max() < math.radians(45), c
    if VESSELS[vessel].underwater:
        assert -5 < df["z"].min() and df["z"].max() < 200


@pytest.mark.parametrize("vessel", sorted(PATH_DEFAULTS))
def test_guidance_reaches_every_waypoint(vessel):
    paths = generate_waypoints(vessel, 6, seed=11)
    scs = [Scenario(vessel, "waypoint", waypoints=p) for p in paths]
    df = simulate(scs)
    for i, sc in enumerate(scs):
        d = df[df.mission == i]
        w = np.asarray(sc.waypoints)
        assert d["wp"].iloc[-1] == len(w) - 1, f"path {i} unfinished"
        assert d["t"].iloc[-1] < 3600.0
        dims = ["x", "y", "z"] if "z" in d and vessel != "otter" else ["x", "y"]
        P = d[dims].to_numpy()
        step = float(np.hypot(d["u"], d["v"]).max())        # 1 s sampling can miss the closest point
        for k in range(1, len(w)):
            closest = np.linalg.norm(P - w[k, :len(dims)], axis=1).min()
            assert closest <= sc.R_switch + step, (i, k, closest)


def test_batch_rhs_equals_single_calls():
    for v in VESSELS.values():
        rng = np.random.default_rng(0)
        X = np.tile(v.x0(**{**v.default_initial, "u": 1.0}), (3, 1)) + 0.01 * rng.standard_normal((3, v.n_states))
        U = np.zeros((3, len(v.controls)))
        batch = v.rhs(X, U)
        for i in range(3):
            np.testing.assert_array_equal(batch[i], v.rhs(X[i], U[i])[0])


def test_vessel_declarations():
    for name, v in VESSELS.items():
        assert v.name == name
        assert set(v.feature_states) <= set(v.outputs) and set(v.feature_controls) <= set(v.controls)
        assert ("Vc" in v.features) == v.supports_current
    assert get_vessel("npsauv").features[-1] == "Vc"
    with pytest.raises(ConfigError, match="expected one of container, mariner, npsauv, otter, remus100"):
        get_vessel("oter")


def test_remus_coriolis_closed_form_equals_matrix_form():
    from oddit.vessels import remus100 as rm
    from oddit.vessels._kinematics import Hmtrx, Smtrx, m2c

    rng = np.random.default_rng(1)
    for _ in range(5):
        nu = rng.normal(size=6)
        nu_r = nu - np.r_[rng.normal(size=2), 0, 0, 0, 0]
        w = nu[3:6]
        crb_cg = np.zeros((6, 6))
        crb_cg[:3, :3] = rm.MASS * Smtrx(w)
        crb_cg[3:, 3:] = -Smtrx(np.diag(rm.I_DIAG) @ w)
        H = Hmtrx(rm.R_BG)
        CA = m2c(rm.MA, nu_r)
        for i, j in ((4, 2), (4, 0), (5, 0), (5, 1)):
            CA[i, j] = CA[j, i] = 0.0
        np.testing.assert_allclose(rm._coriolis(nu, nu_r), (H.T @ crb_cg @ H + CA) @ nu_r, rtol=1e-12, atol=1e-12)


def test_every_column_has_a_unit_and_a_name():
    from oddit.vessels import NAMES, UNITS, VESSEL_NAMES, VESSELS

    assert tuple(sorted(VESSELS)) == VESSEL_NAMES           # the light name list is the registry's
    for v in VESSELS.values():
        for c in (*v.outputs, *v.features):
            assert c in UNITS and c in NAMES, f"{v.name}: column {c!r} has no unit or name"
        assert set(v.plot_states) <= set(v.feature_states)
    assert {n for n, v in VESSELS.items() if v.underwater} == {"remus100", "npsauv"}
    assert VESSELS["otter"].describe("psi") == "heading psi [rad]"
