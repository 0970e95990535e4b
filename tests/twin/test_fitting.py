"""The named steps of DigitalTwin.fit, each on its own: prepare, initializer, predictor, DTC, calibrate."""
from dataclasses import replace

import numpy as np
import pytest
import torch

from oddit.errors import DataError
from oddit.twin import DigitalTwin
from oddit.twin.autoencoder import Autoencoder
from oddit.twin.fitting import TrainingSet, train_dtc, train_initializer, train_predictor
from oddit.twin.profiles import PROFILES, Profile
from oddit.twin.relinet import ReLiNet, ReLiNetConfig

FAST = Profile("steps", hidden=16, layers=1, lr=0.01, batch=64, epochs_init=40, epochs_pred=40, stride=1,
               epochs_ae=60, lr_ae=0.01, batch_ae=64)
FAST_DTC = replace(FAST, epochs_ae=30, batch_ae=256)    # 2,250 steps, not 9,000: the same verdict, 8x sooner


def _linear_set(n=192, W=20, H=30, seed=0) -> TrainingSet:
    """Windows of x_t = A x_{t-1} + B u_t (2 states, 1 control) in [0, 1]-ish units."""
    g = torch.Generator().manual_seed(seed)
    A = torch.tensor([[0.95, 0.1], [-0.1, 0.9]])
    B = torch.tensor([[0.05], [0.1]])
    u = torch.rand(n, W + H, 1, generator=g) * 0.5
    x = torch.zeros(n, W + H, 2)
    x[:, 0] = torch.rand(n, 2, generator=g) * 0.5
    for t in range(1, W + H):
        x[:, t] = x[:, t - 1] @ A.T + u[:, t] @ B.T
    rows = torch.cat([x, u], dim=-1).reshape(-1, 3)
    return TrainingSet(x[:, :W], u[:, :W], u[:, W:], x[:, W:], rows, n)


def test_prepare_scales_on_training_data_and_cuts_windows(zigzag_data):
    train = zigzag_data[0]
    absolute = replace(PROFILES["test"], heading="absolute")
    twin = DigitalTwin("mariner", "zigzag", profile=absolute)
    twin.profile_ = absolute
    data = twin._prepare(train, absolute)
    X = train[list(twin.features)].to_numpy(dtype=float)
    np.testing.assert_allclose(twin.scaler_.data_min_, X.min(axis=0))
    n_y, n_u = len(twin.state_features), len(twin.control_features)
    assert data.yw.shape[1:] == (60, n_y) and data.uw.shape[1:] == (60, n_u)
    assert data.uf.shape[1:] == (60, n_u) and data.yf.shape[1:] == (60, n_y)
    assert data.rows.shape == (len(train), n_y + n_u) and data.n_missions == train["mission"].nunique()
    # every mission of 701 samples gives windows at t = 59, 89, ... while t + H stays inside it
    per_mission = len(range(59, 701 - 60, 30))
    assert len(data.yw) == per_mission * data.n_missions
    # causal rule: the horizon's controls are the present control held
    torch.testing.assert_close(data.uf, data.uw[:, -1:].expand_as(data.uf))


def test_a_heading_invariant_twin_sees_psi_relative_to_the_present(zigzag_data):
    """The test profile's heading = "relative": psi scaled on psi - psi_t over each window and horizon
    (found here by a plain loop), 0 at the present sample, and left out of the autoencoder's rows."""
    train = zigzag_data[0]
    twin = DigitalTwin("mariner", "zigzag", profile="test")
    twin.profile_ = PROFILES["test"]
    assert twin.heading == "relative"
    data = twin._prepare(train, PROFILES["test"])
    p = twin.state_features.index("psi")
    lo = hi = 0.0
    for _, g in train.groupby("mission"):
        psi = g["psi"].to_numpy()
        for t in range(59, len(psi) - 60):
            d = psi[t - 59:t + 61] - psi[t]
            lo, hi = min(lo, d.min()), max(hi, d.max())
    np.testing.assert_allclose([twin.scaler_.data_min_[p], twin.scaler_.data_max_[p]], [lo, hi], rtol=1e-9)
    others = [i for i in range(len(twin.features)) if i != p]
    X = train[list(twin.features)].to_numpy(dtype=float)
    np.testing.assert_allclose(twin.scaler_.data_min_[others], X.min(axis=0)[others])
    at_present = data.yw[:, -1, p].numpy() * twin.scaler_.scale_[p] + twin.scaler_.data_min_[p]
    np.testing.assert_allclose(at_present, 0.0, atol=1e-5)             # float32 on a scale of radians
    assert data.yf[..., p].min() >= -1e-6 and data.yf[..., p].max() <= 1 + 1e-6
    n_y, n_u = len(twin.state_features), len(twin.control_features)
    assert data.rows.shape == (len(train), n_y - 1 + n_u) and twin.dtc_features == tuple(
        f for f in twin.features if f != "psi")


def test_prepare_refuses_disturbed_or_short_data(zigzag_data):
    twin = DigitalTwin("mariner", "zigzag", profile="test")
    with pytest.raises(DataError, match="ood = 1"):
        twin._prepare(zigzag_data[1], PROFILES["test"])
    with pytest.raises(DataError, match="window \\+ horizon = 120"):
        twin._prepare(zigzag_data[0][zigzag_data[0].t < 100], PROFILES["test"])


def test_initializer_learns_one_step_ahead_and_touches_nothing_else():
    data = _linear_set()
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        net = ReLiNet(ReLiNetConfig(2, 1, hidden=16, layers=1))
    before = {k: v.clone() for k, v in net.state_dict().items()}
    ticks = []
    hist = train_initializer(net, data, FAST, torch.Generator().manual_seed(0), lambda: ticks.append(1))
    assert len(hist) == len(ticks) == FAST.epochs_init
    assert hist[-1] < 0.2 * hist[0]
    changed = {k for k, v in net.state_dict().items() if not torch.equal(v, before[k])}
    assert changed and all(k.startswith(("init_lstm", "init_head")) for k in changed)


def test_predictor_beats_holding_the_last_state_with_the_initializer_frozen():
    data = _linear_set()
    gen = torch.Generator().manual_seed(0)
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        net = ReLiNet(ReLiNetConfig(2, 1, hidden=16, layers=1))
        train_initializer(net, data, FAST, gen)
        frozen = {k: v.clone() for k, v in net.state_dict().items() if k.startswith(("init_lstm", "init_head"))}
        hist = train_predictor(net, data, FAST, gen)
    assert len(hist) == FAST.epochs_pred and hist[-1] < hist[0]
    assert all(torch.equal(net.state_dict()[k], v) for k, v in frozen.items())
    with torch.no_grad():
        mse = torch.nn.functional.mse_loss(net(data.yw, data.uw, data.uf), data.yf).item()
    hold = torch.nn.functional.mse_loss(data.yw[:, -1:].expand_as(data.yf), data.yf).item()
    assert mse < 0.5 * hold


def test_dtc_reconstructs_normal_rows_better_than_off_manifold_rows():
    data = _linear_set()
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(0)
        ae = Autoencoder(3)
        hist = train_dtc(ae, data.rows, FAST_DTC, torch.Generator().manual_seed(0))
    assert len(hist) == FAST_DTC.epochs_ae and hist[-1] < hist[0]
    ae.eval()
    with torch.no_grad():
        normal = torch.linalg.vector_norm(ae(data.rows) - data.rows, dim=-1).mean()
        odd = data.rows.clone()
        odd[:, 2] += 0.6                     # a control far outside its training range
        off = torch.linalg.vector_norm(ae(odd) - odd, dim=-1).mean()
    assert off > 2 * normal


def test_calibrate_threshold_from_the_training_forecasts(twin, zigzag_data):
    """mean + 3 std of the step errors, recomputed here from the twin's own networks by hand."""
    data = twin._prepare(zigzag_data[0], PROFILES["test"])
    twin._calibrate(data)
    with torch.no_grad():
        pred = twin.relinet_(data.yw, data.uw, data.uf)
        keep = [i for i, f in enumerate(twin.state_features) if f != "psi"]   # a heading-invariant DTC
        z = torch.cat([pred[..., keep], data.uf], dim=-1)
        err = torch.sqrt(((z - twin.autoencoder_(z)) ** 2).sum(dim=-1)).numpy().ravel()
    assert twin.threshold_ == pytest.approx(float(err.mean() + 3 * err.std()), rel=1e-5)
    assert twin.metrics_["train_windows"] == len(data.yw)


def test_fit_reports_progress_once_per_epoch(zigzag_data):
    seen = []
    prof = PROFILES["test"]
    DigitalTwin("mariner", "zigzag", profile="test", seed=3).fit(zigzag_data[0], progress=lambda d, n: seen.append((d, n)))
    total = prof.epochs_init + prof.epochs_pred + prof.epochs_ae
    assert seen == [(i, total) for i in range(1, total + 1)]
