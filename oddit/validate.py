"""One validation layer for every boundary (scenarios, plans, experiments, CLI arguments, links).

Each check returns the clean value or raises ``ConfigError`` naming the setting, the valid range in
the unit the user works in, and what was given. The library calls these, so the CLI, the app and
the Python API refuse the same inputs with the same words.
"""
from __future__ import annotations

import math
from numbers import Integral, Real

from .errors import ConfigError

__all__ = ["finite", "integer", "seed", "duration", "count", "MAX_DURATION_S", "MAX_SEED", "MAX_PATHS"]

MAX_DURATION_S = 86_400.0    # one mission is at most 24 h of simulated time [s]
MAX_SEED = 2**32 - 1         # seeds are non-negative 32-bit integers
MAX_PATHS = 1000             # missions or paths of one kind in a plan (more is a job for several plans)


def _fmt(x: float) -> str:
    return f"{x:g}"


def finite(name: str, value, lo: float | None = None, hi: float | None = None, unit: str = "", *,
           lo_open: bool = False, hi_open: bool = False) -> float:
    """``value`` as a float if it is a finite number within [lo, hi] (open ends where asked)."""
    u = f" {unit}" if unit else ""
    if isinstance(value, bool) or not isinstance(value, Real) or not math.isfinite(float(value)):
        rng = _range(lo, hi, lo_open, hi_open)
        raise ConfigError(f"{name} must be a finite number{rng}{u}; got {value!r}")
    v = float(value)
    if (lo is not None and (v < lo or (lo_open and v == lo))) or (hi is not None and (v > hi or (hi_open and v == hi))):
        raise ConfigError(f"{name} must be{_range(lo, hi, lo_open, hi_open)}{u}; got {_fmt(v)}{u}")
    return v


def _range(lo, hi, lo_open, hi_open) -> str:
    """' in [lo, hi]', ' > lo', ... as the message says it."""
    if lo is None and hi is None:
        return ""
    if hi is None:
        return f" {'>' if lo_open else '>='} {_fmt(lo)}"
    if lo is None:
        return f" {'<' if hi_open else '<='} {_fmt(hi)}"
    return f" in {'(' if lo_open else '['}{_fmt(lo)}, {_fmt(hi)}{')' if hi_open else ']'}"


def integer(name: str, value, lo: int | None = None, hi: int | None = None) -> int:
    """``value`` as an int if it is a whole number within [lo, hi]."""
    ok = isinstance(value, Integral) and not isinstance(value, bool)
    if not ok and isinstance(value, float) and math.isfinite(value) and value.is_integer():
        ok, value = True, int(value)
    if not ok or (lo is not None and value < lo) or (hi is not None and value > hi):
        rng = (f" from {lo} to {hi}" if lo is not None and hi is not None else
               f" >= {lo}" if lo is not None else f" <= {hi}" if hi is not None else "")
        raise ConfigError(f"{name} must be an integer{rng}; got {value!r}")
    return int(value)


def seed(value, name: str = "seed") -> int:
    return integer(name, value, 0, MAX_SEED)


def duration(value, name: str = "duration") -> float:
    """A mission's time limit [s]: positive, at most 24 h."""
    return finite(name, value, 0.0, MAX_DURATION_S, "s", lo_open=True)


def count(name: str, value, lo: int = 0, hi: int = MAX_PATHS) -> int:
    return integer(name, value, lo, hi)
