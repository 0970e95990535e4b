"""Training checkpoints, so that a long fit (the ``paper`` profile: hours) survives an interruption.

A checkpoint holds everything the rest of the fit depends on: the phase and the epochs done in it,
both networks' weights, the running optimiser's state, the loss history, the mini-batch generator's
and torch's global random state (model initialisation, RReLU and dropout draw from it).  A fit
resumed from it therefore ends with the same weights as one never stopped (a test checks it to the
bit).  It is written atomically (a ``.part`` file, then a rename) and read with
``torch.load(weights_only=True)``; it names the data, profile and options it belongs to, and a
resume with other ones is refused.
"""
from __future__ import annotations

import os
from pathlib import Path

import torch

from ..errors import ConfigError, TwinFormatError

__all__ = ["Checkpointer", "PHASES"]

PHASES = ("init", "pred", "ae")     # the fit's training phases, in order


class Checkpointer:
    """Saves a fit's state every ``every`` epochs to ``path``; ``load`` gives the last one back.

    ``meta``: what the checkpoint belongs to (data hash, profile, options), strings and numbers only.
    """

    def __init__(self, path: str | os.PathLike, every: int = 5, meta: dict | None = None):
        if not isinstance(every, int) or isinstance(every, bool) or every < 1:
            raise ConfigError(f"checkpoint every N epochs needs a whole N >= 1; got {every!r}")
        self.path, self.every, self.meta = Path(path), every, {k: str(v) for k, v in (meta or {}).items()}

    def due(self, epoch: int, total: int) -> bool:
        """Save after this epoch (1-based within its phase)?  Every ``every`` epochs and at a phase's end."""
        return epoch % self.every == 0 or epoch == total

    def save(self, phase: str, epoch: int, net, ae, opt, gen: torch.Generator, history: dict) -> None:
        state = {"meta": self.meta, "phase": phase, "epoch": epoch, "net": net.state_dict(),
                 "ae": ae.state_dict() if ae is not None else {}, "opt": opt.state_dict(),
                 "gen": gen.get_state(), "rng": torch.get_rng_state(),
                 "history": {k: list(map(float, v)) for k, v in history.items()}}
        part = self.path.with_name(self.path.name + ".part")
        self.path.parent.mkdir(parents=True, exist_ok=True)
        torch.save(state, part)
        os.replace(part, self.path)

    def load(self) -> dict | None:
        """The last checkpoint, or None if there is none yet; ConfigError if it belongs to another fit."""
        if not self.path.exists():
            return None
        try:
            state = torch.load(self.path, weights_only=True)
            meta = state["meta"]
        except Exception as e:  # noqa: BLE001 - truncated file, not a checkpoint
            raise TwinFormatError(f"cannot read training checkpoint {self.path}: {type(e).__name__}: {str(e)[:200]}; "
                                  "delete it to start the fit afresh") from None
        differ = sorted(k for k in set(meta) | set(self.meta) if meta.get(k) != self.meta.get(k))
        if differ:
            raise ConfigError(f"checkpoint {self.path} belongs to another fit ({', '.join(differ)} differ: "
                              + "; ".join(f"{k} {meta.get(k)!r} there, {self.meta.get(k)!r} now" for k in differ[:3])
                              + "); resume with the same data and options, or delete it to start afresh")
        if state.get("phase") not in PHASES:
            raise TwinFormatError(f"training checkpoint {self.path} names an unknown phase {state.get('phase')!r}")
        return state
