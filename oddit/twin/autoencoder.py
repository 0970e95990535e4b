"""The DTC: a dense autoencoder on one normalised step [state, control]."""
from __future__ import annotations

import torch
from torch import nn

from .inference import AE_WIDTHS as WIDTHS

__all__ = ["Autoencoder"]



class Autoencoder(nn.Module):
    """Encoder 64-32-16-8, decoder 8-16-32-64 (the paper's; ``widths`` for another layout), RReLU
    inside, Sigmoid output (inputs in [0, 1])."""

    def __init__(self, n_features: int, widths: tuple[int, ...] = WIDTHS):
        super().__init__()
        widths = tuple(int(w) for w in widths)
        layers: list[nn.Module] = []
        dims = (n_features, *widths)
        for a, b in zip(dims[:-1], dims[1:]):
            layers += [nn.Linear(a, b), nn.RReLU()]
        dec = (*widths[::-1], n_features)
        for a, b in zip(dec[:-2], dec[1:-1]):
            layers += [nn.Linear(a, b), nn.RReLU()]
        layers += [nn.Linear(dec[-2], dec[-1]), nn.Sigmoid()]
        self.net = nn.Sequential(*layers)
        self.n_features = n_features

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)

