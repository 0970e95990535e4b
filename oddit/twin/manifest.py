"""Reading and checking a twin folder's manifest.json (no torch: ``oddit twins`` lists folders with it).

``read_manifest(folder)`` returns the manifest as a dict or raises ``TwinFormatError`` naming the
file, the field and what would be valid: a missing, unreadable, non-JSON, too deeply nested or
non-object file, a missing or mistyped field, a threshold that is not a finite number, a window or
horizon that is not a positive whole number of seconds, features that do not match the weights'
layer sizes or the scaler.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

from ..errors import TwinFormatError

__all__ = ["read_manifest", "check_manifest", "FORMAT_VERSION", "MAX_MANIFEST_BYTES"]

FORMAT_VERSION = 1
MAX_MANIFEST_BYTES = 50_000_000      # a twin's manifest is kilobytes; refuse anything absurd before parsing
MAX_WINDOW = 3600                    # window and horizon: at most an hour of 1 s samples


def read_manifest(folder: str | Path) -> dict:
    d = Path(folder)
    path = d / "manifest.json"
    try:
        if path.is_symlink() and not path.exists():
            raise TwinFormatError(f"cannot read manifest.json in {d}: a symbolic link that leads to no file "
                                  "(or loops)")
        if not path.is_file():
            what = "a folder" if path.is_dir() else "missing"
            raise TwinFormatError(f"no twin at {d}: manifest.json is {what}")
        if path.stat().st_size > MAX_MANIFEST_BYTES:
            raise TwinFormatError(f"manifest.json in {d} is {path.stat().st_size} bytes; a twin's manifest is small "
                                  "(this is not one)")
        man = json.loads(path.read_text())
    except TwinFormatError:
        raise
    except RecursionError:
        raise TwinFormatError(f"manifest.json in {d} is nested too deeply to be a twin's manifest") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise TwinFormatError(f"corrupted manifest.json in {d}: {e}") from None
    except OSError as e:                  # a symlink loop, no permission, ...
        raise TwinFormatError(f"cannot read manifest.json in {d}: {e.strerror or e}") from None
    return check_manifest(man, d)


def _need(man: dict, key: str, kind, d: Path, what: str):
    if key not in man:
        raise TwinFormatError(f"manifest.json in {d} lacks {key!r} ({what})")
    value = man[key]
    if not isinstance(value, kind) or isinstance(value, bool) and kind is not bool:
        raise TwinFormatError(f"manifest.json in {d}: {key!r} must be {what}; got {value!r:.80}")
    return value


def check_manifest(man, d: Path) -> dict:
    """The manifest if every field the loader reads is there with a valid type and value."""
    from ..vessels import VESSEL_NAMES
    from .windows import FUTURE_CONTROLS

    if not isinstance(man, dict):
        raise TwinFormatError(f"manifest.json in {d} must be a JSON object; got a {type(man).__name__}")
    if man.get("format_version") != FORMAT_VERSION:
        raise TwinFormatError(f"twin format version {man.get('format_version')!r} in {d}; "
                              f"this oddit reads version {FORMAT_VERSION}")
    vessel = _need(man, "vessel", str, d, f"one of {', '.join(VESSEL_NAMES)}, or a card vessel's name")
    if "card" in man:                  # a card vessel: its name is the card's
        if not (isinstance(man["card"], dict) and man["card"].get("name") == vessel):
            raise TwinFormatError(f"manifest.json in {d}: 'card' must be the card of vessel {vessel!r}")
    elif vessel not in VESSEL_NAMES:
        raise TwinFormatError(f"manifest.json in {d}: unknown vessel {vessel!r}; expected one of {', '.join(VESSEL_NAMES)}")
    if man.get("maneuver") is not None and not isinstance(man["maneuver"], str):
        raise TwinFormatError(f"manifest.json in {d}: 'maneuver' must be a text or null; got {man['maneuver']!r:.80}")
    _need(man, "profile", dict, d, "an object of training hyper-parameters")
    mode = _need(man, "future_controls", str, d, f"one of {', '.join(FUTURE_CONTROLS)}")
    if mode not in FUTURE_CONTROLS:
        raise TwinFormatError(f"manifest.json in {d}: future_controls {mode!r}; expected one of {', '.join(FUTURE_CONTROLS)}")
    if _need(man, "reduce", str, d, "max or mean") not in ("max", "mean"):
        raise TwinFormatError(f"manifest.json in {d}: reduce {man['reduce']!r}; expected max or mean")
    for key in ("window", "horizon"):
        n = _need(man, key, int, d, f"a whole number of 1 s samples from 1 to {MAX_WINDOW}")
        if not 1 <= n <= MAX_WINDOW:
            raise TwinFormatError(f"manifest.json in {d}: {key} must be from 1 to {MAX_WINDOW} samples; got {n}")
    _need(man, "seed", int, d, "an integer")
    thr = _need(man, "threshold", (int, float), d, "a finite number")
    if not math.isfinite(thr):
        raise TwinFormatError(f"manifest.json in {d}: threshold must be a finite number; got {thr!r}")
    states = _need(man, "state_features", list, d, "a list of state column names")
    controls = _need(man, "control_features", list, d, "a list of control column names")
    if not all(isinstance(c, str) for c in states + controls):
        raise TwinFormatError(f"manifest.json in {d}: feature names must be texts")
    scaler = _need(man, "scaler", dict, d, "an object with min and max per feature")
    n = len(states) + len(controls)
    for key in ("min", "max"):
        vals = scaler.get(key)
        if not (isinstance(vals, list) and len(vals) == n and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                                  and math.isfinite(x) for x in vals)):
            raise TwinFormatError(f"manifest.json in {d}: scaler {key!r} must hold {n} finite numbers, one per feature")
    net = _need(man, "relinet", dict, d, "the forecaster's layer sizes")
    if net.get("n_outputs") != len(states) or net.get("n_controls") != len(controls):
        raise TwinFormatError(f"manifest.json in {d}: the forecaster's sizes (n_outputs {net.get('n_outputs')!r}, "
                              f"n_controls {net.get('n_controls')!r}) do not match its {len(states)} state and "
                              f"{len(controls)} control features")
    _need(man, "data_hash", str, d, "the training data's hash")
    for key, valid in (("current", ("observed", "unobserved")), ("fidelity", ("robust", "mss")),
                       ("world", ("paper", "realistic"))):
        if key in man and man[key] not in valid:
            raise TwinFormatError(f"manifest.json in {d}: {key} {man[key]!r}; expected one of {', '.join(valid)}")
    return man
