"""Vessel cards: what a vessel's logs hold, in a small TOML file a user writes (or drafts from a log).

A card names the vessel, its length [m], which canonical quantity each log column is (``[columns]``:
canonical name = the log's column), the unit each is written in (``[units]``: converted on read to
the canonical unit of ``oddit.vessels.columns.UNITS``: SI, radians, rpm) and which of them a twin takes
(``[features]``: states, controls, positions and optionally the current).  The five simulated vessels
have cards of their own (``builtin_card``), so their logs and a user's take the same path.

    name = "my-vessel"
    length_m = 3.0
    [columns]
    t = "time [s]"
    psi = "heading [deg]"
    [units]
    psi = "deg"
    [features]
    states = ["u", "v", "r", "psi"]
    controls = ["delta_r", "n"]
    positions = ["x", "y"]

Optional keys: ``current`` in ``[features]`` (the canonical current column, ``Vc``), and ``[log]``
with ``sample_s`` (the twin's sample time, default 1 s), ``gap_s`` (a longer gap between samples
splits a mission; default 5 s) and ``resample`` (``mean`` over each sample interval, the default,
or ``interpolate``: see ``oddit.resample``).
"""
from __future__ import annotations

import json
import re
import tomllib
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd

from .errors import ConfigError, DataError
from .vessels.columns import NAMES, UNITS

__all__ = ["VesselCard", "CardVessel", "card_rows", "card_from_rows", "TABLE_ROLES", "load_card", "card_from", "save_card", "card_toml", "draft_card", "builtin_card", "convert",
           "UNIT_FACTORS", "RESAMPLE_METHODS"]

# unit as written -> (canonical unit, factor to it); lower case, spaces removed
UNIT_FACTORS: dict[str, tuple[str, float]] = {
    "s": ("s", 1.0), "sec": ("s", 1.0), "ms": ("s", 1e-3), "min": ("s", 60.0),
    "m": ("m", 1.0), "km": ("m", 1e3), "ft": ("m", 0.3048), "nmi": ("m", 1852.0),
    "m/s": ("m/s", 1.0), "kn": ("m/s", 1852 / 3600), "kt": ("m/s", 1852 / 3600), "knots": ("m/s", 1852 / 3600),
    "knot": ("m/s", 1852 / 3600), "km/h": ("m/s", 1 / 3.6), "cm/s": ("m/s", 0.01),
    "rad": ("rad", 1.0), "deg": ("rad", np.pi / 180), "degrees": ("rad", np.pi / 180), "°": ("rad", np.pi / 180),
    "rad/s": ("rad/s", 1.0), "deg/s": ("rad/s", np.pi / 180), "deg/min": ("rad/s", np.pi / 180 / 60),
    "°/s": ("rad/s", np.pi / 180), "°/min": ("rad/s", np.pi / 180 / 60),
    "rpm": ("rpm", 1.0), "rps": ("rpm", 60.0), "hz": ("rpm", 60.0), "1/s": ("rpm", 60.0),
}
RESAMPLE_METHODS = ("mean", "interpolate")
ROLES = ("states", "controls", "positions")
_SYNONYMS: dict[str, tuple[str, ...]] = {    # words a log's header uses for a canonical column (lower case)
    "t": ("t", "time", "timestamp", "seconds", "sec", "elapsed"),
    "x": ("x", "north", "northing", "pos_n", "n_pos", "x_n"),
    "y": ("y", "east", "easting", "pos_e", "e_pos", "y_e"),
    "z": ("z", "depth", "down"),
    "u": ("u", "surge", "surge_speed", "speed_surge"),
    "v": ("v", "sway", "sway_speed", "speed_sway"),
    "w": ("w", "heave", "heave_speed"),
    "p": ("p", "roll_rate", "rollrate"),
    "q": ("q", "pitch_rate", "pitchrate"),
    "r": ("r", "yaw_rate", "yawrate", "rot", "rate_of_turn", "turn_rate"),
    "phi": ("phi", "roll"),
    "theta": ("theta", "pitch"),
    "psi": ("psi", "heading", "hdg", "yaw", "true_heading"),
    "delta_r": ("delta_r", "rudder", "rudder_angle", "rudder_position"),
    "delta_s": ("delta_s", "stern_plane", "sternplane"),
    "n": ("n", "propeller", "prop", "rpm", "shaft_speed", "propeller_speed", "prop_speed"),
    "n_left": ("n_left", "port_propeller", "propeller_port", "left_propeller", "prop_port", "port_rpm"),
    "n_right": ("n_right", "starboard_propeller", "propeller_starboard", "right_propeller", "prop_stbd",
                "stbd_rpm", "starboard_rpm"),
    "Vc": ("vc", "current", "current_speed"),
    "mission": ("mission", "run", "trial", "segment"),
    "ood": ("ood",),
}
_STATE_ORDER = ("u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "z")
_CONTROL_ORDER = ("delta_r", "delta_s", "delta_bp", "delta_bs", "n", "n_left", "n_right")
_LABELS = ("mission", "ood")                  # columns a card may map that are not measurements


def _canonical_unit(name: str) -> str:
    return UNITS.get(name, "")


@dataclass(frozen=True)
class VesselCard:
    """One vessel's card (see the module's docstring); ``columns`` and ``units`` keyed by canonical name."""

    name: str
    length_m: float
    columns: dict[str, str]
    units: dict[str, str] = field(default_factory=dict)
    states: tuple[str, ...] = ()
    controls: tuple[str, ...] = ()
    positions: tuple[str, ...] = ("x", "y")
    current: str | None = None
    sample_s: float = 1.0
    gap_s: float = 5.0
    resample: str = "mean"

    def __post_init__(self) -> None:
        problems = []
        if not re.fullmatch(r"[a-z0-9][a-z0-9_-]{0,39}", self.name or ""):
            problems.append(f"name {self.name!r}: 1-40 lower-case letters, digits, '-' or '_'")
        if not (isinstance(self.length_m, (int, float)) and np.isfinite(self.length_m) and self.length_m > 0):
            problems.append(f"length_m {self.length_m!r}: the vessel's length, a positive number of metres")
        if "t" not in self.columns:
            problems.append("[columns] lacks t: the log's time column (in s, or a unit of time)")
        features = (*self.states, *self.controls, *self.positions, *((self.current,) if self.current else ()))
        unmapped = [c for c in features if c not in self.columns]
        if unmapped:
            problems.append(f"[features] names {', '.join(unmapped)}, which [columns] does not map to a log column")
        if not self.states:
            problems.append("[features] states is empty: name the state columns a twin forecasts (e.g. u, v, r)")
        if not self.controls:
            problems.append("[features] controls is empty: name the control columns (e.g. delta_r, n)")
        if len(set(features)) != len(features):
            problems.append("[features] names a column in two roles")
        if len(set(self.columns.values())) != len(self.columns):
            problems.append("[columns] maps two canonical names to the same log column")
        for c, unit in self.units.items():
            if c not in self.columns:
                problems.append(f"[units] {c}: not a column of [columns]")
            elif (why := _unit_problem(c, unit)):
                problems.append(f"[units] {c} = {unit!r}: {why}")
        if not (np.isfinite(self.sample_s) and self.sample_s > 0):
            problems.append(f"sample_s {self.sample_s!r}: a positive number of seconds")
        if not (np.isfinite(self.gap_s) and self.gap_s >= self.sample_s):
            problems.append(f"gap_s {self.gap_s!r}: seconds, at least sample_s ({self.sample_s:g})")
        if self.resample not in RESAMPLE_METHODS:
            problems.append(f"resample {self.resample!r}: one of {', '.join(RESAMPLE_METHODS)}")
        if problems:
            raise ConfigError(f"vessel card {self.name!r} is not valid: " + "; ".join(problems))

    @property
    def measured(self) -> tuple[str, ...]:
        """Every measured canonical column the card maps (time, features and any others), labels excluded."""
        return tuple(c for c in self.columns if c not in _LABELS)

    def unit(self, column: str) -> str:
        """The unit ``column`` is written in in the log (the canonical unit where the card says none)."""
        return self.units.get(column, _canonical_unit(column))

    def describe(self, column: str) -> str:
        """A canonical column in words with the log's own name, e.g. ``heading psi (log: "hdg [deg]")``."""
        words = NAMES.get(column, column)
        return f"{words} {column} (log: {self.columns.get(column, '?')!r}, in {self.unit(column) or 'no unit'})"

    def canonical(self) -> "VesselCard":
        """This card for the frame ``read_with_card`` makes of its logs: canonical names and units, a
        ``mission`` column, and the positions as measured (``x_meas``...; what faults are injected into)."""
        from .vessels.columns import MEASURED

        cols = {c: MEASURED.get(c, c) if c in self.positions else c for c in ("mission", *self.columns)}
        return replace(self, columns=cols, units={})

    def to_dict(self) -> dict:
        d = {"name": self.name, "length_m": float(self.length_m), "columns": dict(self.columns),
             "units": dict(self.units),
             "features": {"states": list(self.states), "controls": list(self.controls),
                          "positions": list(self.positions), **({"current": self.current} if self.current else {})},
             "log": {"sample_s": float(self.sample_s), "gap_s": float(self.gap_s), "resample": self.resample}}
        return d

    @classmethod
    def from_dict(cls, d: dict, where: str = "the card") -> "VesselCard":
        known = {"name", "length_m", "columns", "units", "features", "log"}
        if unknown := sorted(set(d) - known):
            raise ConfigError(f"{where} has unknown key(s) {', '.join(unknown)}; a card holds {', '.join(sorted(known))}")
        for key in ("name", "length_m", "columns", "features"):
            if key not in d:
                raise ConfigError(f"{where} lacks {key!r} (a card holds name, length_m, [columns], [units], "
                                  "[features] and optionally [log])")
        feats, log = dict(d["features"]), dict(d.get("log", {}))
        if unknown := sorted(set(feats) - {*ROLES, "current"}):
            raise ConfigError(f"{where}: [features] has unknown key(s) {', '.join(unknown)}; expected "
                              "states, controls, positions and optionally current")
        if unknown := sorted(set(log) - {"sample_s", "gap_s", "resample"}):
            raise ConfigError(f"{where}: [log] has unknown key(s) {', '.join(unknown)}; expected sample_s, gap_s, resample")
        columns = {str(k): str(v) for k, v in dict(d["columns"]).items()}
        try:
            sample_s, gap_s = float(log.get("sample_s", 1.0)), float(log.get("gap_s", 5.0))
            length_m = float(d["length_m"])
        except (TypeError, ValueError):
            raise ConfigError(f"{where}: length_m, [log] sample_s and gap_s must be numbers") from None
        return cls(name=str(d["name"]), length_m=length_m, columns=columns,
                   units={str(k): str(v) for k, v in dict(d.get("units", {})).items()},
                   states=tuple(feats.get("states", ())), controls=tuple(feats.get("controls", ())),
                   positions=tuple(feats.get("positions", ("x", "y"))), current=feats.get("current"),
                   sample_s=sample_s, gap_s=gap_s,
                   resample=str(log.get("resample", "mean")))


@dataclass(frozen=True)
class CardVessel:
    """What the pages ask of a vessel (``oddit.vessels.base.Vessel``'s title, describe, plot_states,
    underwater, limits) for a card vessel, whose frames are in canonical columns and units."""

    card: VesselCard

    @property
    def name(self) -> str:
        return self.card.name

    @property
    def title(self) -> str:
        return f"{self.card.name} (your vessel card, {self.card.length_m:g} m)"

    @property
    def plot_states(self) -> tuple[str, ...]:
        return tuple(c for c in ("u", "r", "psi") if c in self.card.states) or self.card.states[:3]

    @property
    def underwater(self) -> bool:
        return "z" in self.card.columns

    @property
    def limits(self) -> dict[str, float]:
        return {}                      # a card states no actuator limits: dials scale on the log's range

    @staticmethod
    def describe(column: str) -> str:
        from .vessels.base import Vessel

        return Vessel.describe(column)


def _unit_problem(column: str, unit: str) -> str | None:
    """Why ``unit`` cannot be read into ``column``'s canonical unit, or None."""
    want = _canonical_unit(column)
    key = unit.strip().lower().replace(" ", "")
    if column in _LABELS:
        return "a label column has no unit"
    if not want:                       # a column ODDIT has no quantity for: taken as written
        return None
    if key not in UNIT_FACTORS:
        valid = sorted(u for u, (c, _) in UNIT_FACTORS.items() if c == want)
        return f"unknown unit; {NAMES.get(column, column)} may be in {', '.join(valid)}"
    if UNIT_FACTORS[key][0] != want:
        valid = sorted(u for u, (c, _) in UNIT_FACTORS.items() if c == want)
        return f"not a unit of {NAMES.get(column, column)} ({want}); valid: {', '.join(valid)}"
    return None


def convert(values: np.ndarray, column: str, unit: str) -> np.ndarray:
    """``values`` of ``column`` written in ``unit``, in the canonical unit (unchanged where it has none)."""
    want = _canonical_unit(column)
    if not want or not unit:
        return values
    return values * UNIT_FACTORS[unit.strip().lower().replace(" ", "")][1]


# ---------------------------------------------------------------- a card as a table (the app's form)
TABLE_ROLES = ("time", "state", "control", "position", "current", "label", "other")


def card_rows(card: VesselCard) -> list[dict]:
    """One row per mapped column: quantity (canonical name), log column, unit (as in the log), role."""
    def role(c: str) -> str:
        return ("time" if c == "t" else "state" if c in card.states else "control" if c in card.controls
                else "position" if c in card.positions else "current" if c == card.current
                else "label" if c in _LABELS else "other")

    return [{"quantity": c, "log column": col, "unit": card.unit(c), "role": role(c)} for c, col in card.columns.items()]


def card_from_rows(card: VesselCard, rows: list[dict], length_m: float | None = None) -> VesselCard:
    """``card`` with the mapping, units and roles of ``rows`` (``card_rows``'s form, edited) and its
    length; ConfigError naming the row or the card's problem (``VesselCard``'s checks)."""
    columns, units, roles = {}, {}, {r: [] for r in TABLE_ROLES}
    for i, r in enumerate(rows, 1):
        q, col = str(r.get("quantity") or "").strip(), str(r.get("log column") or "").strip()
        if not q and not col:
            continue                                  # an empty row of the editor
        if not q or not col:
            raise ConfigError(f"row {i}: give both the quantity and its log column (got {q or '-'!r}, {col or '-'!r})")
        if q in columns:
            raise ConfigError(f"row {i}: quantity {q!r} is mapped twice")
        role = str(r.get("role") or "other")
        if role not in TABLE_ROLES:
            raise ConfigError(f"row {i}: role {role!r}; expected one of {', '.join(TABLE_ROLES)}")
        columns[q] = col
        unit = str(r.get("unit") or "").strip()
        if unit and unit != _canonical_unit(q):
            units[q] = unit
        roles[role].append(q)
    if len(roles["current"]) > 1:
        raise ConfigError(f"only one column can be the current; got {', '.join(roles['current'])}")
    return replace(card, length_m=card.length_m if length_m is None else float(length_m), columns=columns,
                   units=units, states=tuple(roles["state"]), controls=tuple(roles["control"]),
                   positions=tuple(roles["position"]), current=(roles["current"] or [None])[0])


# ---------------------------------------------------------------- files
def load_card(path: str | Path) -> VesselCard:
    """Read a card from a TOML file (or JSON, by its suffix); ConfigError naming what is wrong."""
    p = Path(path)
    if not p.is_file():
        raise ConfigError(f"no vessel card at {str(path)!r}; draft one with `oddit vessel-card --from LOG`")
    try:
        d = json.loads(p.read_text()) if p.suffix.lower() == ".json" else tomllib.loads(p.read_text())
    except (tomllib.TOMLDecodeError, ValueError, UnicodeDecodeError) as e:
        raise ConfigError(f"cannot read vessel card {p.name!r}: {e}") from None
    return VesselCard.from_dict(d, where=f"vessel card {p.name!r}")


def card_from(spec: str) -> VesselCard:
    """``--card``: a card file, or the name of a simulated vessel (its own card)."""
    from .vessels import VESSEL_NAMES

    if spec in VESSEL_NAMES and not Path(spec).is_file():
        return builtin_card(spec)
    if not Path(spec).is_file():
        raise ConfigError(f"--card {spec!r} is neither a card file nor a simulated vessel "
                          f"({', '.join(VESSEL_NAMES)}); draft a card with `oddit vessel-card --from LOG`")
    return load_card(spec)


def _toml_str(s: str) -> str:
    return json.dumps(s, ensure_ascii=False)          # a TOML basic string (same escapes as JSON)


def card_toml(card: VesselCard, comments: dict[str, str] | None = None) -> str:
    """The card as TOML text; ``comments`` (canonical column -> note) are written beside its mapping."""
    d, comments = card.to_dict(), comments or {}
    lines = [f"name = {_toml_str(d['name'])}", f"length_m = {d['length_m']!r}", "", "[columns]"]
    for k, v in d["columns"].items():
        note = f"  # {comments[k]}" if k in comments else ""
        lines.append(f"{k} = {_toml_str(v)}{note}")
    lines += ["", "[units]", *(f"{k} = {_toml_str(v)}" for k, v in d["units"].items()), "", "[features]"]
    for k, v in d["features"].items():
        lines.append(f"{k} = " + (f"[{', '.join(map(_toml_str, v))}]" if isinstance(v, list) else _toml_str(v)))
    log = d["log"]
    lines += ["", "[log]", f"sample_s = {log['sample_s']!r}", f"gap_s = {log['gap_s']!r}",
              f"resample = {_toml_str(log['resample'])}", ""]
    return "\n".join(lines)


def save_card(card: VesselCard, path: str | Path, comments: dict[str, str] | None = None) -> Path:
    """Write the card as TOML (checked by reading it back)."""
    p = Path(path)
    text = card_toml(card, comments)
    if VesselCard.from_dict(tomllib.loads(text)) != card:
        raise AssertionError("a card did not survive its TOML round trip")     # a bug here, not the user's
    p.write_text(text)
    return p


# ---------------------------------------------------------------- drafting from a log
_UNIT_IN_NAME = re.compile(r"^(?P<base>.*?)[\s_]*[\[(](?P<unit>[^\])]+)[\])]\s*$")
_UNIT_SUFFIX = re.compile(r"^(?P<base>.+?)[\s_](?P<unit>deg|rad|rps|rpm|kn|kts?|knots|ms|mps|degs|rads)$", re.I)
_SUFFIX_UNITS = {"mps": "m/s", "degs": "deg/s", "rads": "rad/s", "kts": "kn"}


def _split_header(column: str) -> tuple[str, str | None]:
    """A header's base name (lower case, words joined by ``_``) and its unit where it states one."""
    unit = None
    if m := _UNIT_IN_NAME.match(column):
        base, unit = m["base"], m["unit"].strip()
    elif m := _UNIT_SUFFIX.match(column):
        base, unit = m["base"], _SUFFIX_UNITS.get(m["unit"].lower(), m["unit"].lower())
    else:
        base = column
    return re.sub(r"[\s\-.]+", "_", base.strip().lower()).strip("_"), unit


def _guess_unit(canonical: str, values: np.ndarray) -> tuple[str, str]:
    """The unit a column with none stated is most likely in, judged by its values, and why."""
    want = _canonical_unit(canonical)
    finite = values[np.isfinite(values)]
    peak = float(np.abs(finite).max()) if finite.size else 0.0
    if want == "rad" and peak > 2 * np.pi + 0.1:
        return "deg", f"no unit stated; values up to {peak:.4g} are degrees, not radians"
    if want == "rad/s" and peak > 2.0:
        return "deg/s", f"no unit stated; values up to {peak:.4g} are deg/s, not rad/s"
    return want, f"no unit stated; taken as {want or 'written'}"


_RATE_UNITS = ("rad/s", "deg/s", "deg/min")


def _rate_unit_from_heading(df: pd.DataFrame, columns: dict, units: dict) -> tuple[str, str] | None:
    """The yaw rate's unit judged against the heading's change (psi' = r, nearly), where the vessel turned."""
    num = lambda c: pd.to_numeric(df[columns[c]], errors="coerce").to_numpy(dtype=float)  # noqa: E731
    t, psi, r = num("t") * UNIT_FACTORS.get(units.get("t", "s"), ("s", 1.0))[1], num("psi"), num("r")
    psi = psi * UNIT_FACTORS.get(units.get("psi", "rad"), ("rad", 1.0))[1]
    ok = np.isfinite(t) & np.isfinite(psi) & np.isfinite(r)
    t, psi, r = t[ok], np.unwrap(psi[ok]), r[ok]
    if len(t) < 3 or not (np.diff(t) > 0).all():
        return None
    dpsi, rdt = np.diff(psi), 0.5 * (r[1:] + r[:-1]) * np.diff(t)
    if float(np.abs(dpsi).sum()) < 0.1:             # it turned less than 6 deg: nothing to judge by
        return None
    k = float(rdt @ dpsi) / float(dpsi @ dpsi)      # the yaw rate's number per rad/s of turn
    if k <= 0:
        return None
    unit = min(_RATE_UNITS, key=lambda u: abs(np.log(k * UNIT_FACTORS[u][1])))
    if abs(np.log(k * UNIT_FACTORS[unit][1])) > np.log(2):
        return None
    return unit, f"no unit stated; judged {unit} against the heading's change (r is {k:.3g} x the turn rate in rad/s)"


def draft_card(df: pd.DataFrame, name: str = "my-vessel", length_m: float = 10.0) -> tuple[VesselCard, dict[str, str]]:
    """A card drafted from a log's header and values, and per canonical column what was guessed.

    Each column whose name (without its unit) is a known word for a canonical quantity is mapped
    to it; units are read from ``[unit]``, ``(unit)`` or a ``_deg``-like suffix, else judged from the
    values.  Time is mapped or the draft fails; states are the velocities and angles found, controls
    the actuators found.  The length cannot be read from a log: it is ``length_m`` until the user
    sets it (the notes say so)."""
    columns, units, notes = {}, {}, {}
    units_stated: set[str] = set()
    taken: set[str] = set()
    for col in df.columns:
        base, unit = _split_header(str(col))
        hit = next((c for c, words in _SYNONYMS.items() if base in words and c not in columns), None)
        if hit is None or col in taken:
            continue
        columns[hit], taken = str(col), taken | {col}
        if hit in _LABELS:
            notes[hit] = "label column"
            continue
        if unit is not None:
            units[hit] = unit
            units_stated.add(hit)
            notes[hit] = f"unit {unit!r} from the header"
            if (why := _unit_problem(hit, unit)):
                notes[hit] += f" (cannot be read: {why}; fix [units] {hit})"
                units.pop(hit)
        else:
            values = pd.to_numeric(df[col], errors="coerce").to_numpy(dtype=float)
            guess, why = _guess_unit(hit, values)
            if guess:
                units[hit] = guess
            notes[hit] = why
    for c, measured in (("x", "x_meas"), ("y", "y_meas"), ("z", "z_meas")):
        if measured in df.columns and columns.get(c) == c:     # an `oddit simulate` log: the position measured
            taken = (taken - {c}) | {measured}
            columns[c] = measured
            notes[c] = f"{measured}: the measured position (a real vessel's log holds only that)"
    if "r" in columns and "r" not in units_stated and {"psi", "t"} <= set(columns):
        if judged := _rate_unit_from_heading(df, columns, units):
            units["r"], notes["r"] = judged
    if "t" not in columns:
        raise DataError("cannot tell which column is time: name it t, time or timestamp (its header's words were "
                        f"{', '.join(map(str, df.columns[:20]))}), or write the card's [columns] t by hand")
    states = tuple(c for c in _STATE_ORDER if c in columns and c != "z")
    controls = tuple(c for c in _CONTROL_ORDER if c in columns)
    positions = tuple(c for c in ("x", "y") if c in columns)
    current = "Vc" if "Vc" in columns else None
    unused = [str(c) for c in df.columns if c not in taken]
    if unused:
        notes["(unmapped)"] = f"column(s) not recognised, left out: {', '.join(unused[:20])}"
    notes["length_m"] = f"not in a log: set to {length_m:g} m; write the vessel's length"
    try:
        card = VesselCard(name=name, length_m=length_m, columns=columns, units=units, states=states,
                          controls=controls, positions=positions, current=current)
    except ConfigError as e:
        raise DataError(f"the drafted card needs editing by hand: {e}") from None
    return card, notes


# ---------------------------------------------------------------- the simulated vessels' own cards
def builtin_card(vessel: str, current: str = "observed") -> VesselCard:
    """The card of one of the five simulated vessels: its canonical columns as they are, in canonical units."""
    from .vessels import get_vessel

    v = get_vessel(vessel)
    controls = v.twin_controls(current)
    cols = ("t", "x", "y", *v.feature_states, *controls)
    return VesselCard(name=vessel, length_m=v.length_m, columns={c: c for c in dict.fromkeys(cols)},
                      states=v.feature_states, controls=tuple(c for c in controls if c != "Vc"),
                      positions=("x", "y"), current="Vc" if "Vc" in controls else None)
