"""The five MSS vessel models, one module each; ``get_vessel(name)`` looks one up.

Importing this package is light (no Numba): a vessel's module, with its compiled kernels, is
loaded the first time the vessel is asked for, so ``oddit --help`` and argument errors stay fast.
"""
from __future__ import annotations

import importlib

from ..errors import ConfigError
from .columns import MEASURED, NAMES, UNITS

__all__ = ["Vessel", "VESSELS", "VESSEL_NAMES", "get_vessel", "UNITS", "NAMES", "MEASURED"]

VESSEL_NAMES = ("container", "mariner", "npsauv", "otter", "remus100")   # module oddit.vessels.<name>
_loaded: dict = {}


def get_vessel(name: str):
    """The vessel registered under ``name``; ConfigError naming the valid ones otherwise."""
    if name not in VESSEL_NAMES:
        raise ConfigError(f"unknown vessel {name!r}; expected one of {', '.join(VESSEL_NAMES)}")
    if name not in _loaded:
        _loaded[name] = getattr(importlib.import_module(f"{__name__}.{name}"), name.upper())
    return _loaded[name]


def __getattr__(attr: str):
    """``VESSELS`` (every vessel, loaded on first use) and ``Vessel`` (the contract)."""
    if attr == "VESSELS":
        return {n: get_vessel(n) for n in VESSEL_NAMES}
    if attr == "Vessel":
        from .base import Vessel

        return Vessel
    raise AttributeError(f"module {__name__!r} has no attribute {attr!r}")
