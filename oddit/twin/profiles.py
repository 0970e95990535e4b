"""Training profiles: ``paper`` (the paper's settings), ``quick`` (shipped twins), ``test`` (CI)."""
from __future__ import annotations

from dataclasses import asdict, dataclass

from ..errors import ConfigError

__all__ = ["Profile", "PROFILES", "get_profile"]


@dataclass(frozen=True)
class Profile:
    """Hyper-parameters of one twin training.

    stride : step between training windows [samples of 1 s].
    epochs_init, epochs_pred : initializer and predictor epochs; epochs_ae : autoencoder epochs.
    """

    name: str
    hidden: int
    layers: int
    lr: float
    batch: int
    epochs_init: int
    epochs_pred: int
    stride: int
    epochs_ae: int
    lr_ae: float
    batch_ae: int
    dropout: float = 0.0

    def to_dict(self) -> dict:
        return asdict(self)


PROFILES = {
    "paper": Profile("paper", hidden=256, layers=2, lr=0.0025, batch=256, epochs_init=600, epochs_pred=1000,
                     stride=1, epochs_ae=100, lr_ae=0.001, batch_ae=128, dropout=0.25),
    "quick": Profile("quick", hidden=64, layers=2, lr=0.0025, batch=128, epochs_init=30, epochs_pred=60,
                     stride=10, epochs_ae=30, lr_ae=0.002, batch_ae=256),
    "test": Profile("test", hidden=16, layers=1, lr=0.005, batch=64, epochs_init=2, epochs_pred=4,
                    stride=30, epochs_ae=4, lr_ae=0.005, batch_ae=256),
}


def get_profile(profile: str | Profile) -> Profile:
    if isinstance(profile, Profile):
        return profile
    try:
        return PROFILES[profile]
    except (KeyError, TypeError):
        raise ConfigError(f"unknown profile {profile!r}; expected one of {', '.join(PROFILES)}") from None
