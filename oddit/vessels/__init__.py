"""The five MSS vessel models, one module each; ``get_vessel(name)`` looks one up."""
from __future__ import annotations

from ..errors import ConfigError
from .base import NAMES, UNITS, Vessel
from .container import CONTAINER
from .mariner import MARINER
from .npsauv import NPSAUV
from .otter import OTTER
from .remus100 import REMUS100

__all__ = ["Vessel", "VESSELS", "get_vessel", "UNITS", "NAMES"]

VESSELS: dict[str, Vessel] = {v.name: v for v in (CONTAINER, MARINER, NPSAUV, OTTER, REMUS100)}


def get_vessel(name: str) -> Vessel:
    """The vessel registered under ``name``; ConfigError naming the valid ones otherwise."""
    try:
        return VESSELS[name]
    except (KeyError, TypeError):
        raise ConfigError(f"unknown vessel {name!r}; expected one of {', '.join(sorted(VESSELS))}") from None
