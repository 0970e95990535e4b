"""The NumPy forward passes compute what the torch modules compute (the expected values come from torch)."""
import numpy as np
import pytest
import torch

from oddit.errors import TwinFormatError
from oddit.twin import DigitalTwin
from oddit.twin.autoencoder import Autoencoder
from oddit.twin.inference import AutoencoderForward, ReLiNetForward, set_num_threads
from oddit.twin.relinet import ReLiNet, ReLiNetConfig


def _state(module):
    return {k: v.detach().numpy().copy() for k, v in module.state_dict().items()}


def _randomised(module, seed):
    """Weights well away from the near-identity initialisation, so every path is exercised."""
    g = torch.Generator().manual_seed(seed)
    with torch.no_grad():
        for p in module.parameters():
            p.copy_(0.3 * torch.randn(p.shape, generator=g))
    return module.eval()


@pytest.mark.parametrize("cfg", [ReLiNetConfig(3, 2, hidden=8, layers=1),
                                 ReLiNetConfig(4, 3, hidden=16, layers=2),
                                 ReLiNetConfig(3, 2, hidden=8, layers=2, stable=True, state_dim=5, learn_output=True)])
def test_relinet_forward_and_rollout_equal_torch(cfg):
    torch.manual_seed(0)
    net = _randomised(ReLiNet(cfg), 1)
    rng = np.random.default_rng(2)
    N, W, H = 1100, 12, 9                      # more rows than a block: the threaded path runs
    yw = rng.random((N, W, cfg.n_outputs), dtype=np.float32)
    uw = rng.random((N, W, cfg.n_controls), dtype=np.float32)
    uf = rng.random((N, H, cfg.n_controls), dtype=np.float32)
    with torch.no_grad():
        want = net(*map(torch.from_numpy, (yw, uw, uf))).numpy()
        want_roll, _ = net.rollout(torch.from_numpy(yw), torch.from_numpy(uw), H,
                                   lambda k, y: torch.from_numpy(uf[:, k]) + 0.1 * y[:, :cfg.n_controls])
    fwd = ReLiNetForward(cfg, _state(net))
    got = fwd(yw, uw, uf)
    assert got.shape == want.shape and got.dtype == np.float32
    np.testing.assert_allclose(got, want, rtol=1e-4, atol=1e-5)
    got_roll, used = fwd.rollout(yw, uw, H, lambda k, y: uf[:, k] + 0.1 * y[:, :cfg.n_controls])
    np.testing.assert_allclose(got_roll, want_roll, rtol=1e-4, atol=1e-5)
    np.testing.assert_allclose(used[:, 0], uf[:, 0] + 0.1 * yw[:, -1, :cfg.n_controls], rtol=1e-6)


def test_autoencoder_forward_equals_torch():
    torch.manual_seed(0)
    ae = _randomised(Autoencoder(7, (12, 6, 3)), 3)
    z = np.random.default_rng(4).random((1500, 5, 7), dtype=np.float32) * 3 - 1
    with torch.no_grad():
        want = ae(torch.from_numpy(z)).numpy()
    got = AutoencoderForward(_state(ae), 7, (12, 6, 3))(z)
    np.testing.assert_allclose(got, want, rtol=1e-5, atol=1e-6)


def test_numbers_do_not_depend_on_the_thread_count():
    """One or two threads give the same forecasts to float32 round-off: BLAS may split a product's sums
    differently with another thread count (seen on an AMD EPYC with AVX2: 1e-7 relative), so the test
    states its tolerance, 1e-5 relative, far below any threshold's margin."""
    torch.manual_seed(0)
    cfg = ReLiNetConfig(3, 2, hidden=8, layers=2)
    fwd = ReLiNetForward(cfg, _state(_randomised(ReLiNet(cfg), 5)))
    rng = np.random.default_rng(6)
    args = (rng.random((1300, 10, 3), dtype=np.float32), rng.random((1300, 10, 2), dtype=np.float32),
            rng.random((1300, 6, 2), dtype=np.float32))
    try:
        set_num_threads(1)
        one = fwd(*args)
        set_num_threads(2)
        two = fwd(*args)
    finally:
        set_num_threads(2)
    np.testing.assert_allclose(one, two, rtol=1e-5, atol=1e-7)


def test_misshapen_or_non_finite_weights_are_refused(twin, tmp_path):
    """A weights file that does not match the manifest, or holds NaN, is named, not run."""
    import shutil

    twin_dir = twin.save(tmp_path / "good")
    with np.load(twin_dir / "weights.npz") as z:
        arrays = {k: z[k] for k in z.files}
    for name, change in {"shape": lambda a: a.update({"relinet/to_B.bias": np.zeros(3, np.float32)}),
                         "nan": lambda a: a["autoencoder/net.0.bias"].__setitem__(0, np.nan),
                         "missing": lambda a: a.pop("relinet/to_A.weight")}.items():
        d = twin_dir.parent / f"bad-{name}"
        shutil.copytree(twin_dir, d)
        bad = {k: v.copy() for k, v in arrays.items()}
        change(bad)
        np.savez(d / "weights.npz", **bad)
        with pytest.raises(TwinFormatError, match="cannot read twin") as e:
            DigitalTwin.load(d)
        assert {"shape": "to_B.bias", "nan": "not a finite", "missing": "to_A.weight"}[name] in str(e.value)



def test_a_twin_saved_with_torch_weights_still_loads(twin, zigzag_data, tmp_path):
    """Twins saved before weights.npz keep working: weights.pt is read with weights_only."""
    d = twin.save(tmp_path / "old")
    (d / "weights.npz").unlink()
    torch.save({"relinet": twin.relinet_.state_dict(), "autoencoder": twin.autoencoder_.state_dict()}, d / "weights.pt")
    old = DigitalTwin.load(d)
    assert [e.tolist() for *_, e in old.step_errors(zigzag_data[1])] == \
        [e.tolist() for *_, e in twin.step_errors(zigzag_data[1])]
