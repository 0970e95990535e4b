"""DigitalTwin: threshold, causality, public frames, persistence, bad input, detection."""
import dataclasses
import json

import numpy as np
import pandas as pd
import pytest
import torch

from oddit.detect.registry import ODDIT, make_scorer
from oddit.errors import ConfigError, DataError, NotFittedError, TwinFormatError, TwinMismatchError
from oddit.sim.scenario import Scenario
from oddit.sim.simulate import simulate
from oddit.twin import DigitalTwin
from oddit.twin.profiles import PROFILES
from oddit.twin.relinet import ReLiNet, ReLiNetConfig
from oddit.twin.fitting import predictor_loss, run_epoch


def _scores(twin, missions, mode=None):
    """The paper's ODDIT scores of ``missions`` (the largest step error over each forecast)."""
    return make_scorer(ODDIT, twin, mode).score(missions)


def test_threshold_is_mean_plus_three_std(twin):
    e = twin.train_errors_
    assert twin.threshold_ == pytest.approx(e.mean() + 3 * e.std())
    assert twin.metrics_["train_missions"] == 8


def test_public_frames(twin, zigzag_data):
    """The twin's per-mission frames: forecasts (rows of the present t), step errors streamed or whole,
    the forecast in original units and each feature's share of the worst step's error."""
    fault = zigzag_data[1]
    fc = twin.forecasts(fault)
    (mf,) = fc.missions
    assert mf.rows[0] == twin.window - 1 and len(mf.rows) == 701 - twin.window + 1
    assert mf.pred.shape == (len(mf.rows), twin.horizon, 4) and mf.step_errors.shape == (len(mf.rows), twin.horizon)
    (m, g, rows, err), = twin.step_errors(fault)                       # streamed: the same numbers
    np.testing.assert_allclose(err, mf.step_errors.astype(np.float32), rtol=1e-6, atol=1e-9)   # the same chunks
    f = twin.forecasts(fault.iloc[:200]).frame()
    assert list(f.columns) == ["mission", "t", "ood", "forecast", "step_errors", "contrib"]
    assert f["forecast"].iloc[0].shape == (60, 4) and f["t"].iloc[0] == twin.window - 1
    np.testing.assert_allclose(np.stack(f["contrib"]).sum(axis=1), 1.0, rtol=1e-5)
    (_, _, errors), = twin.row_errors(fault)
    assert errors.shape == (len(fault),) and np.isfinite(errors).all()


def test_fault_raises_the_score_inside_window(twin, zigzag_data):
    """Against the same mission without the fault, over the same seconds (the fault's zigzag leaves the
    training headings, which a heading-invariant twin does not see: its motion must tell)."""
    s, clean = _scores(twin, zigzag_data[1]), _scores(twin, zigzag_data[2])
    inside = s[(s.t >= 300) & (s.t < 420)]
    assert (inside["score"] > twin.threshold_).any()
    active = (s.ood == 1).to_numpy()
    assert s.loc[active, "score"].mean() > 1.5 * clean.loc[active, "score"].mean()


def _scores_before_and_after_a_changed_future(twin, clean, t0=400, **kw):
    """Scores of ``clean`` and of a copy changed after t0, and the rows up to t0."""
    future = clean.copy()
    future.loc[future.t > t0, ["u", "v", "r", "psi", "delta_r"]] *= 1.7
    a, b = _scores(twin, clean, **kw), _scores(twin, future, **kw)
    return a, b, a.t <= t0


def test_causal_scoring_never_reads_the_future(twin, zigzag_data):
    a, b, upto = _scores_before_and_after_a_changed_future(twin, zigzag_data[2])
    np.testing.assert_array_equal(a.loc[upto, "score"].to_numpy(), b.loc[upto, "score"].to_numpy())
    ra, rb, _ = _scores_before_and_after_a_changed_future(twin, zigzag_data[2], mode="recorded")
    assert not np.array_equal(ra.loc[upto, "score"], rb.loc[upto, "score"])   # recorded mode does look ahead


def test_save_load_identical(twin, zigzag_data, tmp_path):
    twin.save(tmp_path / "tw")
    back = DigitalTwin.load(tmp_path / "tw")
    pd.testing.assert_frame_equal(_scores(twin, zigzag_data[1]), _scores(back, zigzag_data[1]))
    man = json.loads((tmp_path / "tw" / "manifest.json").read_text())
    assert man["format_version"] == 1 and man["future_controls"] == "causal" and man["data_hash"]
    assert man["fidelity"] == "robust" and back.fidelity == "robust"
    # a twin saved before the fidelity setting was trained on robust missions, and reads so
    del man["fidelity"]
    (tmp_path / "tw" / "manifest.json").write_text(json.dumps(man))
    assert DigitalTwin.load(tmp_path / "tw").fidelity == "robust"
    with pytest.raises(ConfigError, match="expected one of robust, mss"):
        DigitalTwin("mariner", fidelity="simulink")


def test_same_seed_same_twin(zigzag_data):
    a = DigitalTwin("mariner", profile="test", seed=3).fit(zigzag_data[0])
    state = torch.get_rng_state()
    b = DigitalTwin("mariner", profile="test", seed=3).fit(zigzag_data[0])
    assert torch.equal(state, torch.get_rng_state())          # the global RNG is left alone
    assert a.threshold_ == b.threshold_


def test_mismatch_and_bad_input(twin, zigzag_data, tmp_path):
    remus = simulate([Scenario("remus100", "zigzag", duration=150.0)])
    with pytest.raises(TwinMismatchError, match="remus100"):
        twin.forecasts(remus)
    remus.attrs.clear()
    with pytest.raises(TwinMismatchError, match="p, phi, q, theta, w"):
        twin.forecasts(remus)
    with pytest.raises(TwinMismatchError, match="delta_r"):
        twin.check(zigzag_data[1].drop(columns="delta_r"))
    bad = zigzag_data[1].copy()
    bad.loc[5, "u"] = np.nan
    with pytest.raises(DataError, match="NaN .* u"):
        list(twin.step_errors(bad))
    with pytest.raises(NotFittedError):
        DigitalTwin("mariner").forecasts(zigzag_data[1])
    with pytest.raises(ConfigError, match="causal, recorded"):
        twin.forecasts(zigzag_data[1], mode="future")
    fc = twin.forecasts(zigzag_data[1])
    with pytest.raises(ConfigError, match="made in 'causal' mode of 701 rows cannot score 701 rows in 'recorded'"):
        fc.require(twin, zigzag_data[1], "recorded")                  # forecasts of another mode are refused
    with pytest.raises(DataError, match="normal"):
        DigitalTwin("mariner", profile="test").fit(zigzag_data[1])
    with pytest.raises(ConfigError, match="paper, quick, test"):
        DigitalTwin("mariner", profile="fast").fit(zigzag_data[0])


def test_corrupted_twin_folders(twin, tmp_path):
    with pytest.raises(TwinFormatError, match="manifest.json is missing"):
        DigitalTwin.load(tmp_path / "nothing")
    d = twin.save(tmp_path / "tw")
    w = (d / "weights.npz").read_bytes()
    (d / "weights.npz").write_bytes(w[: len(w) // 2])
    with pytest.raises(TwinFormatError, match="cannot read twin"):
        DigitalTwin.load(d)
    (d / "manifest.json").write_text("{not json")
    with pytest.raises(TwinFormatError, match="corrupted manifest"):
        DigitalTwin.load(d)


def _linear_data(n=256, T=90, seed=0):
    g = torch.Generator().manual_seed(seed)
    A = torch.tensor([[0.95, 0.1], [-0.1, 0.9]])
    B = torch.tensor([[0.05], [0.1]])
    u = torch.rand(n, T, 1, generator=g) * 0.5
    x = torch.zeros(n, T, 2)
    x[:, 0] = torch.rand(n, 2, generator=g) * 0.5
    for t in range(1, T):
        x[:, t] = x[:, t - 1] @ A.T + u[:, t] @ B.T
    return x, u


def test_relinet_fits_a_linear_system():
    x, u = _linear_data()
    W, H = 30, 60
    yw, uw, uf, yf = x[:, :W], u[:, :W], u[:, W:], x[:, W:W + H]
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        net = ReLiNet(ReLiNetConfig(2, 1, hidden=16, layers=1))
        opt = torch.optim.Adam(net.parameters(), lr=0.01)
        gen = torch.Generator().manual_seed(0)
        for _ in range(60):             # mse / hold 0.001 here (150 epochs: 0.0000; 40 at twice the lr: 0.02)
            run_epoch(predictor_loss, net, (yw, uw, uf, yf), 64, opt, gen)
    with torch.no_grad():
        mse = torch.nn.functional.mse_loss(net(yw, uw, uf), yf).item()
        hold = torch.nn.functional.mse_loss(yw[:, -1:].expand_as(yf), yf).item()
    assert mse < 0.05 * hold


def test_stable_variant_eigenvalues_inside_unit_circle():
    torch.manual_seed(0)
    net = ReLiNet(ReLiNetConfig(3, 2, hidden=8, layers=1, stable=True, state_dim=4))
    with torch.no_grad():
        A, _ = net.matrices(torch.randn(5, 7, 8) * 10)
    eig = torch.linalg.eigvals(A).abs()
    assert A.shape == (5, 7, 4, 4) and (eig < 1).all()


def test_a_twin_without_the_measured_current(tmp_path):
    """RQ3's second variant: Vc is not an input, so the twin scores missions without a Vc column and
    must notice a current from the motion; the choice is saved with the twin."""
    data = simulate([Scenario("otter", "waypoint", duration=300.0, seed=s) for s in range(2)])
    observed = DigitalTwin("otter", "waypoint", profile="test")
    blind = DigitalTwin("otter", "waypoint", profile="test", current="unobserved")
    assert observed.control_features[-2:] == ("u_c", "v_c") and "Vc" not in blind.features
    assert blind.features == observed.features[:-2]
    blind.fit(data)
    scored = _scores(blind, data.drop(columns=["Vc", "beta_c"]))
    assert len(scored) and np.isfinite(scored["score"]).all()
    again = DigitalTwin.load(blind.save(tmp_path / "blind"))
    assert again.current == "unobserved" and again.features == blind.features
    assert json.loads((tmp_path / "blind" / "manifest.json").read_text())["current"] == "unobserved"
    with pytest.raises(ConfigError, match="observed, unobserved"):
        DigitalTwin("otter", "waypoint", current="guessed")
    with pytest.raises(TwinMismatchError, match="Vc"):
        observed.fit(data).forecasts(data.drop(columns=["Vc"]))


def test_a_current_in_body_axes(tmp_path):
    """``current_axes="body"`` (the quick and test profiles) feeds the current as the vessel feels it,
    u_c = Vc cos(beta_c - psi) and v_c = Vc sin(beta_c - psi), from the logged Vc, beta_c and psi;
    ``speed`` keeps the paper's Vc alone.  A heading-invariant twin with it scores a mission turned
    through any angle (heading, current direction and positions together) as the mission itself."""
    speed = DigitalTwin("otter", "waypoint", profile=dataclasses.replace(PROFILES["test"], current_axes="speed"))
    assert speed.control_features[-1] == "Vc" and speed.columns == speed.features
    body = DigitalTwin("otter", "waypoint", profile="test")
    assert body.control_features[-2:] == ("u_c", "v_c")
    assert {"Vc", "beta_c", "psi"} <= set(body.columns) and not {"u_c", "v_c"} & set(body.columns)
    # by hand: a 0.5 m/s current toward east (beta_c = 90 deg) on a vessel heading north pushes it to
    # starboard (v_c = 0.5), on one heading east it is all along the heading (u_c = 0.5)
    row = {c: 0.0 for c in body.columns} | {"Vc": 0.5, "beta_c": np.pi / 2}
    g = pd.DataFrame([row | {"psi": 0.0}, row | {"psi": np.pi / 2}])
    X = body._raw(g)
    i = body.features.index("u_c")
    np.testing.assert_allclose(X[:, i:i + 2], [[0.0, 0.5], [0.5, 0.0]], atol=1e-12)
    data = simulate([Scenario("otter", "waypoint", duration=300.0, seed=s, Vc=0.3, beta_c=0.4) for s in range(2)])
    body.fit(data)
    turned = data.copy()
    a = 1.1                                              # rad; north and east turned with the vessel
    for x, y in (("x", "y"), ("x_meas", "y_meas")):
        turned[x], turned[y] = (data[x] * np.cos(a) - data[y] * np.sin(a), data[x] * np.sin(a) + data[y] * np.cos(a))
    turned["psi"], turned["beta_c"] = data["psi"] + a, data["beta_c"] + a
    np.testing.assert_allclose(_scores(body, turned)["score"], _scores(body, data)["score"], rtol=1e-4, atol=1e-6)
    again = DigitalTwin.load(body.save(tmp_path / "body"))
    assert again.features == body.features
    with pytest.raises(TwinMismatchError, match="beta_c"):
        again.forecasts(data.drop(columns=["beta_c"]))


LOGGED = dataclasses.replace(PROFILES["test"], name="test-logged", stride=1, train_controls="logged")


@pytest.fixture(scope="module")
def logged_twin(zigzag_data):
    return DigitalTwin("mariner", "zigzag", profile=LOGGED, seed=0).fit(zigzag_data[0])


def test_logged_training_controls_are_the_recorded_ones(zigzag_data):
    """train_controls="logged": the forecaster's horizon controls in training are u_{t+1..t+H} of the log."""
    tw = DigitalTwin("mariner", "zigzag", profile=LOGGED, seed=0)
    data = tw._prepare(zigzag_data[0], LOGGED)
    first = zigzag_data[0][zigzag_data[0]["mission"] == zigzag_data[0]["mission"].min()].sort_values("t")
    U = tw.scaler_.transform(first[list(tw.features)].to_numpy())[:, len(tw.state_features):]
    W, H = tw.window, tw.horizon
    np.testing.assert_allclose(data.uf[0].numpy(), U[W:W + H], rtol=1e-6, atol=1e-6)   # window ends at row W-1
    held = DigitalTwin("mariner", "zigzag", profile="test", seed=0)._prepare(zigzag_data[0], PROFILES["test"])
    np.testing.assert_allclose(held.uf[0].numpy(), np.repeat(U[W - 1:W], H, axis=0), rtol=1e-6, atol=1e-6)


def test_logged_twin_scores_causally(logged_twin, zigzag_data):
    a, b, upto = _scores_before_and_after_a_changed_future(logged_twin, zigzag_data[2])
    np.testing.assert_array_equal(a.loc[upto, "score"].to_numpy(), b.loc[upto, "score"].to_numpy())
    assert logged_twin.future_controls == "causal"


def test_logged_twin_threshold_is_on_held_control_forecasts(logged_twin, zigzag_data):
    """Its paper threshold is mean + 3 std of the step errors of the forecasts it is scored with (the
    control held), over the training windows: here recomputed from its forecasts of the training missions."""
    train = zigzag_data[0]
    s = logged_twin.forecasts(train).frame(with_forecast=False, with_contributions=False)
    keep = s["t"] <= s["mission"].map(train.groupby("mission")["t"].max()) - logged_twin.horizon   # t + H logged
    err = np.concatenate(s.loc[keep, "step_errors"].to_list())
    assert logged_twin.threshold_ == pytest.approx(err.mean() + 3 * err.std(), rel=1e-4)


def test_train_controls_saved_and_old_twins_read_held(logged_twin, tmp_path):
    logged_twin.save(tmp_path / "tw")
    assert DigitalTwin.load(tmp_path / "tw").profile_.train_controls == "logged"
    man = json.loads((tmp_path / "tw" / "manifest.json").read_text())
    del man["profile"]["train_controls"]                 # a twin saved before the field
    (tmp_path / "tw" / "manifest.json").write_text(json.dumps(man))
    assert DigitalTwin.load(tmp_path / "tw").profile_.train_controls == "held"
    with pytest.raises(ConfigError, match="train_controls 'future'; expected one of held, logged"):
        dataclasses.replace(PROFILES["test"], train_controls="future")


def _turned(missions, angle):
    """The same missions sailed ``angle`` [rad] further clockwise, heading written wrapped to (-pi, pi]
    (the positions are not twin features)."""
    out = missions.copy()
    out["psi"] = np.angle(np.exp(1j * (out["psi"] + angle)))
    return out


def test_a_heading_invariant_twin_scores_every_heading_alike(twin, zigzag_data):
    """The test profile's twin (heading = relative) gives the same step errors, row errors and forecasts
    (turned by the same angle) on a mission sailed on any other heading, wrapped or not; a twin of the
    paper's absolute heading does not (the issue it solves)."""
    fault = zigzag_data[1]
    assert twin.heading == "relative" and "psi" not in twin.dtc_features
    for angle in (2.0, -3.0, 40.0):
        turned = _turned(fault, angle)
        (*_, a), = twin.step_errors(fault)
        (*_, b), = twin.step_errors(turned)
        np.testing.assert_allclose(b, a, rtol=0, atol=1e-4)           # float32 on headings of a few radians
        (*_, ra), = twin.row_errors(fault)
        (*_, rb), = twin.row_errors(turned)
        np.testing.assert_allclose(rb, ra, rtol=0, atol=1e-6)
        fa, fb = (np.stack(twin.forecasts(m).frame()["forecast"]) for m in (fault, turned))
        p = twin.state_features.index("psi")
        d = np.angle(np.exp(1j * (fb[..., p] - fa[..., p] - angle)))  # the forecast heading, turned alike
        np.testing.assert_allclose(d, 0.0, atol=1e-3)
        others = [i for i in range(fa.shape[-1]) if i != p]
        np.testing.assert_allclose(fb[..., others], fa[..., others], rtol=0, atol=1e-4)
    absolute = DigitalTwin("mariner", "zigzag", profile=dataclasses.replace(PROFILES["test"], heading="absolute"),
                           seed=0).fit(zigzag_data[0])
    (*_, a), = absolute.step_errors(fault)
    (*_, b), = absolute.step_errors(_turned(fault, 2.0))
    assert np.abs(b - a).max() > 0.1


def test_the_heading_setting_is_kept_and_checked(twin, tmp_path):
    twin.save(tmp_path / "tw")
    man = json.loads((tmp_path / "tw" / "manifest.json").read_text())
    assert man["profile"]["heading"] == "relative"
    assert DigitalTwin.load(tmp_path / "tw").heading == "relative"
    del man["profile"]["heading"]                                   # a twin saved before the setting
    (tmp_path / "tw" / "manifest.json").write_text(json.dumps(man))
    with pytest.raises(TwinFormatError):          # its autoencoder takes psi: the weights do not fit an absolute twin
        DigitalTwin.load(tmp_path / "tw")
    with pytest.raises(ConfigError, match="heading 'north'.*absolute, relative"):
        dataclasses.replace(PROFILES["test"], heading="north")
