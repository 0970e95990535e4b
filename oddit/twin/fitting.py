"""The training steps of ``DigitalTwin.fit``, each a function of its own (and tested on its own).

1. ``TrainingSet``: the normalised windows and rows the steps train on (``DigitalTwin._prepare``);
2. ``train_initializer``: ReLiNet's initializer LSTM, one step ahead over the window;
3. ``train_predictor``: the predictor LSTM on the multi-step MSE, the initializer frozen;
4. ``train_dtc``: the autoencoder (DTC) on normal [state, control] rows;
5. calibration (``DigitalTwin._calibrate``): the threshold from the training forecasts.

Every step draws its mini-batches from the one ``torch.Generator`` it is given and returns the
mean loss per epoch, so a fit's history is the concatenation of the steps' returns.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, NamedTuple

import torch
from torch import nn

from .autoencoder import Autoencoder
from .profiles import Profile
from .relinet import ReLiNet

__all__ = ["TrainingSet", "Resume", "initializer_loss", "predictor_loss", "reconstruction_loss", "run_epoch",
           "train_initializer", "train_predictor", "train_dtc"]

Tick = Callable[[], None]


@dataclass(frozen=True)
class TrainingSet:
    """Normalised training samples (float32 tensors).

    yw (n, W, Y), uw (n, W, U): the windows; uf (n, H, U): the horizon's controls under the twin's
    future-controls rule; yf (n, H, Y): the states to forecast; rows (m, Y + U): every normal
    [state, control] sample, for the DTC; n_missions: how many missions they came from.
    """

    yw: torch.Tensor
    uw: torch.Tensor
    uf: torch.Tensor
    yf: torch.Tensor
    rows: torch.Tensor
    n_missions: int


def initializer_loss(net: ReLiNet, yw: torch.Tensor, uw: torch.Tensor) -> torch.Tensor:
    """One-step-ahead MSE of the initializer over the window (it predicts y_{k+1} from y_k, u_{k+1})."""
    return nn.functional.mse_loss(net.initializer(yw, uw)[0], yw[:, 1:])


def predictor_loss(net: ReLiNet, yw: torch.Tensor, uw: torch.Tensor, uf: torch.Tensor,
                   yf: torch.Tensor) -> torch.Tensor:
    """Multi-step MSE of the forecast over the horizon."""
    return nn.functional.mse_loss(net(yw, uw, uf), yf)


def reconstruction_loss(ae: Autoencoder, rows: torch.Tensor) -> torch.Tensor:
    """MSE of the autoencoder's reconstruction of normal rows."""
    return nn.functional.mse_loss(ae(rows), rows)


def run_epoch(loss: Callable[..., torch.Tensor], model: nn.Module, tensors: tuple[torch.Tensor, ...],
              batch: int, opt: torch.optim.Optimizer, gen: torch.Generator) -> float:
    """One epoch of ``loss(model, *batch_of_each_tensor)`` over shuffled mini-batches; the mean loss."""
    n = len(tensors[0])
    perm = torch.randperm(n, generator=gen)
    total, count = 0.0, 0
    for i in range(0, n, batch):
        b = perm[i:i + batch]
        opt.zero_grad()
        value = loss(model, *(t[b] for t in tensors))
        value.backward()
        opt.step()
        total += value.item() * len(b)
        count += len(b)
    return total / max(count, 1)


def _no_tick() -> None:
    pass


class Resume(NamedTuple):
    """Where a phase picks up from a checkpoint: epochs already done, the optimiser's state, the history."""

    epoch: int
    opt_state: dict
    history: list[float]


OnEpoch = Callable[[int, torch.optim.Optimizer, list], None] | None


def _phase(loss, model: nn.Module, tensors: tuple, params: list, lr: float, batch: int, epochs: int,
           gen: torch.Generator, tick: Tick, resume: Resume | None, on_epoch: OnEpoch) -> list[float]:
    """``epochs`` epochs of Adam at ``lr`` on ``params``, from ``resume`` if given; ``on_epoch(epoch,
    opt, history)`` after each (the checkpoint hook)."""
    opt = torch.optim.Adam(params, lr=lr)
    history, first = [], 0
    if resume is not None:
        opt.load_state_dict(resume.opt_state)
        history, first = list(resume.history), resume.epoch
    for epoch in range(first, epochs):
        history.append(run_epoch(loss, model, tensors, batch, opt, gen))
        tick()
        if on_epoch is not None:
            on_epoch(epoch + 1, opt, history)
    return history


def _initializer_parameters(net: ReLiNet) -> list[nn.Parameter]:
    return list(net.init_lstm.parameters()) + list(net.init_head.parameters())


def train_initializer(net: ReLiNet, data: TrainingSet, prof: Profile, gen: torch.Generator,
                      tick: Tick = _no_tick, resume: Resume | None = None, on_epoch: OnEpoch = None) -> list[float]:
    """Phase 1: the initializer LSTM and its head, ``prof.epochs_init`` epochs of Adam at ``prof.lr``."""
    return _phase(initializer_loss, net, (data.yw, data.uw), _initializer_parameters(net), prof.lr, prof.batch,
                  prof.epochs_init, gen, tick, resume, on_epoch)


def train_predictor(net: ReLiNet, data: TrainingSet, prof: Profile, gen: torch.Generator,
                    tick: Tick = _no_tick, resume: Resume | None = None, on_epoch: OnEpoch = None) -> list[float]:
    """Phase 2: the predictor on the multi-step MSE; the initializer is frozen (no gradient)."""
    for p in _initializer_parameters(net):
        p.requires_grad_(False)
    return _phase(predictor_loss, net, (data.yw, data.uw, data.uf, data.yf),
                  [p for p in net.parameters() if p.requires_grad], prof.lr, prof.batch, prof.epochs_pred, gen,
                  tick, resume, on_epoch)


def train_dtc(ae: Autoencoder, rows: torch.Tensor, prof: Profile, gen: torch.Generator,
              tick: Tick = _no_tick, resume: Resume | None = None, on_epoch: OnEpoch = None) -> list[float]:
    """The DTC: ``prof.epochs_ae`` epochs of Adam at ``prof.lr_ae`` on normal [state, control] rows."""
    return _phase(reconstruction_loss, ae, (rows,), list(ae.parameters()), prof.lr_ae, prof.batch_ae,
                  prof.epochs_ae, gen, tick, resume, on_epoch)
