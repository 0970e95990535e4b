"""Faults injected into a real log, in the log's own columns and units, with an ``ood`` label.

Real logs carry no labelled faults, so the project makes them: calibration picks the alarm logic on
validation logs with injected faults, evaluation scores test logs with them.  An injected fault
changes what the *instruments* report, never the motion: it stands for a sensor fault (a GNSS fix
gone noisy, jumped or frozen; a rudder or propeller *reading* frozen, biased or drifting), not for an
actuator fault that changes how the vessel moves (a stuck rudder turns the vessel; a frozen rudder
reading does not).  docs/cards.md says the same.

Kinds (``KINDS``), from ``onset`` seconds after each mission's first sample, for ``duration`` seconds
(default: to the mission's end):

* ``gnss-noise``: white noise of standard deviation ``magnitude`` [m] added to each position column;
* ``gnss-jump``: the fix jumps by ``magnitude`` [m] in a seeded random direction and stays offset;
* ``gnss-freeze``: the fix holds the value it had at the onset;
* ``control-freeze``: the control reading holds its value at the onset;
* ``control-bias``: ``magnitude`` (in the column's unit in the log) added to the control reading;
* ``control-drift``: the reading drifts by ``magnitude`` per minute (in the column's unit) from the onset.

GNSS magnitudes may be written in ship lengths, ``"0.1L"`` (``card.length_m``).
"""
from __future__ import annotations

import math
import re
from typing import TYPE_CHECKING

from .errors import ConfigError, DataError

if TYPE_CHECKING:                     # the CLI's parser reads KINDS: no NumPy or pandas at import
    import pandas as pd

    from .cards import VesselCard

__all__ = ["KINDS", "inject", "parse_magnitude"]

KINDS = {
    "gnss-noise": "GNSS fix noise, sigma [m or L]",
    "gnss-jump": "GNSS fix jump [m or L]",
    "gnss-freeze": "GNSS fix frozen at the onset (no magnitude)",
    "control-freeze": "a control reading frozen at the onset (no magnitude; --control)",
    "control-bias": "a control reading biased [the column's unit in the log; --control]",
    "control-drift": "a control reading drifting [the column's unit per minute; --control]",
}
_NO_MAGNITUDE = ("gnss-freeze", "control-freeze")


def parse_magnitude(text: str | float | None, kind: str, card: VesselCard) -> float:
    """``--magnitude`` as written -> its value: metres for the GNSS kinds (``"0.1L"``: ship lengths), the
    column's own unit for the control kinds; 0 for the frozen kinds (which take none)."""
    if kind not in KINDS:
        raise ConfigError(f"unknown fault kind {kind!r}; expected one of {', '.join(KINDS)}")
    if kind in _NO_MAGNITUDE:
        if text not in (None, "", 0, 0.0):
            raise ConfigError(f"{kind} takes no magnitude: it holds the value at the onset; drop --magnitude")
        return 0.0
    if text is None:
        raise ConfigError(f"{kind} needs --magnitude ({KINDS[kind]})")
    s = str(text).strip()
    lengths = bool(re.fullmatch(r"[-+0-9.eE]+\s*L", s))
    if lengths and not kind.startswith("gnss"):
        raise ConfigError(f"--magnitude {s!r}: ship lengths (L) measure GNSS faults only; give {kind} in the "
                          "control column's unit in the log")
    try:
        value = float(s[:-1] if lengths else s)
    except ValueError:
        raise ConfigError(f"--magnitude {s!r} is not a number" + (" (or a number of ship lengths, e.g. 0.1L)"
                                                                   if kind.startswith("gnss") else "")) from None
    if not math.isfinite(value) or (kind.startswith("gnss") and value <= 0):
        raise ConfigError(f"--magnitude {s!r}: {kind} needs a finite" + (" positive" if kind.startswith("gnss") else "")
                          + " number")
    return value * card.length_m if lengths else value


def _control_column(card: VesselCard, control: str | None) -> str:
    """The canonical name of ``control`` (canonical or the log's own name), one of the card's controls."""
    if control is None:
        raise ConfigError(f"control faults name the control with --control: one of {', '.join(card.controls)}")
    by_log = {v: k for k, v in card.columns.items()}
    name = by_log.get(control, control)
    if name not in card.controls:
        raise ConfigError(f"--control {control!r} is not a control of card {card.name!r}; expected one of "
                          + ", ".join(f"{c} ({card.columns[c]!r})" for c in card.controls))
    return name


def inject(log: pd.DataFrame, card: VesselCard, kind: str, onset: float, magnitude: float = 0.0,
           control: str | None = None, duration: float | None = None, seed: int = 0) -> pd.DataFrame:
    """A copy of ``log`` (the log's own columns) with the fault written into its columns and ``ood`` set
    1 where it is active (an existing ``ood`` label is kept where it is 1).  ``onset`` and ``duration``
    [s] count from each mission's first sample; ``magnitude`` as ``parse_magnitude`` gives it."""
    import numpy as np
    import pandas as pd

    from .cards import UNIT_FACTORS
    from .resample import log_seconds

    if kind not in KINDS:
        raise ConfigError(f"unknown fault kind {kind!r}; expected one of {', '.join(KINDS)}")
    if not (np.isfinite(onset) and onset >= 0):
        raise ConfigError(f"--onset {onset!r}: seconds from each mission's start, a finite number >= 0")
    if duration is not None and not (np.isfinite(duration) and duration > 0):
        raise ConfigError(f"--duration {duration!r}: a positive number of seconds")
    if kind.startswith("gnss"):
        targets = list(card.positions)
        if not targets:
            raise ConfigError(f"card {card.name!r} maps no positions ([features] positions); GNSS faults need them")
    else:
        targets = [_control_column(card, control)]
    cols = [card.columns[c] for c in targets]
    missing = [c for c in cols if c not in log.columns]
    if missing:
        raise DataError(f"the log lacks column(s) {', '.join(map(repr, missing))} that card {card.name!r} maps")
    out = log.copy()
    t = log_seconds(log, card)
    mission = log[card.columns["mission"]].astype(str).to_numpy() if "mission" in card.columns \
        else np.zeros(len(log), dtype=object)
    rng = np.random.default_rng(seed)
    frames = pd.DataFrame({"t": t, "mission": mission}).groupby("mission", sort=False)["t"]
    since = t - frames.transform("min").to_numpy()                  # seconds from the mission's start
    active = since >= onset
    if duration is not None:
        active &= since < onset + duration
    if not active.any():
        longest = float(np.nanmax(frames.transform("max").to_numpy() - frames.transform("min").to_numpy()))
        raise ConfigError(f"--onset {onset:g} s is after the end of every mission (the longest lasts {longest:g} s)")
    for c, canon in zip(cols, targets):
        x = pd.to_numeric(out[c], errors="coerce").to_numpy(dtype=float).copy()
        per_log_unit = UNIT_FACTORS[card.unit(canon).lower().replace(" ", "")][1] if kind.startswith("gnss") \
            and card.unit(canon) else 1.0                            # metres per unit of the log's column
        if kind == "gnss-noise":
            x[active] += rng.normal(0.0, magnitude, int(active.sum())) / per_log_unit
        elif kind == "gnss-jump":
            if c == cols[0]:
                angle = rng.uniform(0.0, 2 * np.pi)
            x[active] += magnitude * (np.cos(angle) if c == cols[0] else np.sin(angle)) / per_log_unit
        else:
            for m in pd.unique(mission[active]):
                rows = np.flatnonzero(active & (mission == m))
                if kind in ("gnss-freeze", "control-freeze"):
                    before = np.flatnonzero((mission == m) & (since <= since[rows[0]]) & np.isfinite(x))
                    x[rows] = x[before[np.argmax(t[before])]] if before.size else np.nan
                elif kind == "control-bias":
                    x[rows] += magnitude
                else:                                                   # control-drift, per minute
                    x[rows] += magnitude * (since[rows] - onset) / 60.0
        out[c] = x
    prior = out["ood"].to_numpy() if "ood" in out.columns else 0
    out["ood"] = (active | (np.asarray(prior) == 1)).astype(np.int8)
    return out
