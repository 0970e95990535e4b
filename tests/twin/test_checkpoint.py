"""Training checkpoints: a fit stopped and resumed ends with the weights of one never stopped."""
import numpy as np
import pytest
import torch

from oddit.errors import ConfigError, TwinFormatError
from oddit.twin import DigitalTwin
from oddit.twin.profiles import PROFILES


class Stop(Exception):
    pass


def _stop_after(n):
    def progress(done, total):
        if done == n:
            raise Stop
    return progress


def _weights(tw):
    return [p.detach().numpy().copy() for p in list(tw.relinet_.parameters()) + list(tw.autoencoder_.parameters())]


@pytest.mark.parametrize("stop_at", [2, 5, 9])   # epochs 1-2 initializer, 3-6 predictor, 7-10 autoencoder
def test_a_resumed_fit_equals_an_uninterrupted_one(zigzag_data, tmp_path, stop_at):
    train = zigzag_data[0]
    prof = PROFILES["test"]                           # 2 + 4 + 4 epochs
    whole = DigitalTwin("mariner", "zigzag", profile=prof, seed=3).fit(train)
    ck = tmp_path / "fit.ckpt"
    with pytest.raises(Stop):
        DigitalTwin("mariner", "zigzag", profile=prof, seed=3).fit(train, progress=_stop_after(stop_at),
                                                                    checkpoint=ck, checkpoint_every=1)
    assert ck.exists() and not ck.with_name(ck.name + ".part").exists()
    seen = []
    back = DigitalTwin("mariner", "zigzag", profile=prof, seed=3).fit(
        train, progress=lambda d, t: seen.append(d), checkpoint=ck, checkpoint_every=1, resume=True)
    assert seen[0] == stop_at and seen[-1] == 10       # it picked up after the last saved epoch
    for a, b in zip(_weights(whole), _weights(back)):
        np.testing.assert_array_equal(a, b)
    assert back.history_ == whole.history_ and back.threshold_ == whole.threshold_


def test_a_checkpoint_of_another_fit_or_a_broken_one_is_refused(zigzag_data, tmp_path):
    train = zigzag_data[0]
    ck = tmp_path / "fit.ckpt"
    with pytest.raises(Stop):
        DigitalTwin("mariner", "zigzag", profile="test", seed=3).fit(train, progress=_stop_after(3), checkpoint=ck,
                                                                     checkpoint_every=1)
    with pytest.raises(ConfigError, match="belongs to another fit .*seed '3' there, '4' now"):
        DigitalTwin("mariner", "zigzag", profile="test", seed=4).fit(train, checkpoint=ck, resume=True)
    with pytest.raises(ConfigError, match="data_hash"):
        DigitalTwin("mariner", "zigzag", profile="test", seed=3).fit(train.iloc[:-200], checkpoint=ck, resume=True)
    ck.write_bytes(ck.read_bytes()[:100])
    with pytest.raises(TwinFormatError, match="cannot read training checkpoint .* delete it"):
        DigitalTwin("mariner", "zigzag", profile="test", seed=3).fit(train, checkpoint=ck, resume=True)
    with pytest.raises(ConfigError, match="whole N >= 1"):
        DigitalTwin("mariner", "zigzag", profile="test").fit(train, checkpoint=ck, checkpoint_every=0)


def test_device_choices_are_checked(zigzag_data):
    if torch.cuda.is_available():
        pytest.skip("this machine has a GPU: the refusal below is for machines without one")
    with pytest.raises(ConfigError, match="torch sees no GPU"):
        DigitalTwin("mariner", "zigzag", profile="test").fit(zigzag_data[0], device="cuda")
    with pytest.raises(ConfigError, match="unknown device 'tpu'"):
        DigitalTwin("mariner", "zigzag", profile="test").fit(zigzag_data[0], device="tpu")


def test_oddit_train_resumes_an_interrupted_fit(tmp_path):
    """The CLI's way: a fit stopped after its checkpoint resumes with --resume to the same twin."""
    from oddit.twin.train import checkpoint_path, train_twin
    from tests.test_cli import oddit

    out = tmp_path / "tw"
    base = ["train", "--vessel", "mariner", "--maneuver", "zigzag", "--profile", "test", "--no-calibrate", "--out", str(out)]
    with pytest.raises(Stop):
        train_twin("mariner", "zigzag", out, profile="test", checkpoint_every=1, progress=_stop_after(5))
    ck = checkpoint_path(out)
    assert ck.exists() and not out.exists()
    refused = oddit(*base)                                   # it would overwrite the interrupted fit
    assert refused.returncode == 2 and "holds an interrupted fit: resume it (--resume)" in refused.stderr
    assert ck.exists()
    assert oddit(*base, "--resume").returncode == 0
    assert not ck.exists() and (out / "manifest.json").exists()
    whole = DigitalTwin.load(train_twin("mariner", "zigzag", tmp_path / "whole", profile="test").save(tmp_path / "w2"))
    np.testing.assert_array_equal(_weights(DigitalTwin.load(out))[0], _weights(whole)[0])
    other = [*base[:-1], str(tmp_path / "other")]
    assert "nothing to resume" in oddit(*other, "--resume").stderr
    assert "whole number of epochs >= 1" in oddit(*other, "--checkpoint-every", "0").stderr
