"""Mission logs a user brings (another simulator, a real vessel): read, check, resample, keep.

A log holds the canonical columns that ``oddit simulate`` writes (``oddit.vessels.columns``: SI,
radians, propellers in rpm): ``t`` [s], the positions ``x``, ``y``, the vessel's feature states and
its controls (``Vc`` where a twin takes the measured current).  Optional: ``mission`` (several
missions in one file; default one), ``ood`` (1 while a disturbance is known to be active: the
labels that date an onset) and ``disturbance``, ``wp``, ``z``.  The twins work on 1 s samples: a
log sampled faster on a regular grid is interpolated to 1 s.  As a vessel card's log is (``oddit.resample``,
docs/cards.md), nothing a careful user would keep is refused: a row with an empty, NaN or text value is
dropped, a gap longer than 2.5 samples (and 1.5 s) splits its mission in two (``mission/1``, ``mission/2``: no
window spans it), and the notes say what was dropped or split.

Logs are kept in one folder only, ``uploads_dir()`` (``$ODDIT_UPLOADS`` or the checkout's
``data/uploads``), as the checked Parquet beside a small JSON description; nothing is written
anywhere else.  Limits: ``MAX_BYTES`` per file, ``MAX_ROWS`` rows, 24 h per mission.
"""
from __future__ import annotations

import hashlib
import io
import json
import os
import re
from dataclasses import asdict, dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from .errors import ConfigError, DataError
from .validate import MAX_DURATION_S
from .vessels import VESSEL_NAMES, get_vessel
from .vessels.columns import UNITS

if TYPE_CHECKING:
    from .cards import VesselCard

__all__ = ["MAX_BYTES", "MAX_ROWS", "LIMITS", "LogInfo", "read_log", "check_log", "guess_vessel", "save_log",
           "stored_logs", "load_log", "uploads_dir", "normal_only", "training_data", "save_card_logs", "card_vessels",
           "card_vessels_dir"]

MAX_BYTES = 50 * 2**20           # one uploaded file [bytes]; the app's upload limit says the same
MAX_ROWS = 2_000_000              # rows of one log after resampling (about 23 days at 1 Hz)
LIMITS = (f"CSV or Parquet, at most {MAX_BYTES // 2**20} MB and {MAX_ROWS:,} rows, each mission at most "
          f"{MAX_DURATION_S / 3600:.0f} h, sampled at 1 s or faster on a regular grid")
SAMPLE_S = 1.0                    # the twins' sample time [s]
# plausible magnitudes in the canonical unit: beyond them a column is almost surely in another unit
_DEGREES_LIKE = {"phi": np.pi / 2, "theta": np.pi / 2, "delta_r": np.pi / 2, "delta_s": np.pi / 2,
                 "delta_bp": np.pi / 2, "delta_bs": np.pi / 2, "beta_c": 2 * np.pi + 0.1}
_RATE_LIMIT = 2.0                 # |p|, |q|, |r| above 2 rad/s (115 deg/s): deg/s, not rad/s
_OPTIONAL = ("mission", "ood", "disturbance", "world", "wp", "z", "Vc", "beta_c", "U", "x_meas", "y_meas", "z_meas")


def uploads_dir() -> Path:
    """The one folder where uploaded logs are kept."""
    return Path(os.environ.get("ODDIT_UPLOADS", Path(__file__).resolve().parents[1] / "data" / "uploads"))


@dataclass(frozen=True)
class LogInfo:
    """What a kept log is: its name in the folder, the uploaded file's name, the vessel, missions,
    rows and hours at 1 s, whether it is labelled (an ``ood`` column), and what was done to it."""

    name: str
    original: str
    vessel: str
    missions: int
    rows: int
    hours: float
    labelled: bool
    normal: bool
    notes: tuple[str, ...]
    uploaded: str

    def describe(self) -> str:
        lab = ("labelled, normal only" if self.normal else "labelled, with disturbances") if self.labelled \
            else "unlabelled"
        return (f"{self.original}: {self.vessel}, {self.missions} mission{'s' * (self.missions != 1)}, "
                f"{self.hours:.2f} h, {lab}")


# ---------------------------------------------------------------- reading and checking
def read_log(data: bytes, filename: str) -> pd.DataFrame:
    """Parse an uploaded file's bytes as CSV or Parquet (by its suffix); a clear error otherwise."""
    suffix = Path(filename).suffix.lower()
    if suffix not in (".csv", ".parquet"):
        raise DataError(f"{filename!r} is not a log this app reads: give a .csv or .parquet file ({LIMITS})")
    if len(data) > MAX_BYTES:
        raise DataError(f"{filename!r} is {len(data) / 2**20:.1f} MB; the limit is {MAX_BYTES // 2**20} MB per file "
                        "(split the log into files of fewer missions)")
    if not data:
        raise DataError(f"{filename!r} is empty")
    try:
        df = pd.read_parquet(io.BytesIO(data)) if suffix == ".parquet" else pd.read_csv(io.BytesIO(data))
    except Exception as e:  # noqa: BLE001 - any reader failure is a data error for the user
        raise DataError(f"cannot read {filename!r} as {suffix[1:].upper()}: {e}") from None
    if df.empty:
        raise DataError(f"{filename!r} has a header but no rows")
    return df


def guess_vessel(columns) -> str | None:
    """The vessel a log is from by its columns: none of them foreign to it, and most of its canonical
    outputs present (so that a log missing a column still names its vessel, and then the column); None
    if no vessel or several fit equally."""
    cols = set(columns)
    score = {}
    for n in sorted(VESSEL_NAMES):
        out = set(get_vessel(n).outputs)
        if not (set(UNITS) & cols) - out - {"t", *_OPTIONAL}:
            score[n] = len(out & cols) / len(out)
    best = max(score.values(), default=0.0)
    fits = [n for n, x in score.items() if x == best]
    return fits[0] if best > 0.5 and len(fits) == 1 else None


def _a(vessel: str) -> str:
    return ("an " if vessel[0] in "aeiou" else "a ") + vessel


def _required(vessel: str) -> list[str]:
    v = get_vessel(vessel)
    return ["t", "x", "y", *v.feature_states, *v.twin_controls("unobserved")]


def check_log(df: pd.DataFrame, vessel: str) -> tuple[pd.DataFrame, tuple[str, ...]]:
    """The log in canonical form for ``vessel`` (sorted, numeric, headings unwrapped, 1 s samples),
    and notes on what was changed.  Raises DataError naming every missing or bad column and what
    would be valid; nothing of the input is changed in place."""
    if vessel not in VESSEL_NAMES:
        raise ConfigError(f"unknown vessel {vessel!r}; expected one of {', '.join(sorted(VESSEL_NAMES))}")
    v = get_vessel(vessel)
    need = _required(vessel)
    missing = [c for c in need if c not in df.columns]
    if missing:
        raise DataError(f"the log lacks column(s) {', '.join(missing)} that {_a(vessel)} log needs "
                        f"(required: {', '.join(need)}; optional: {', '.join(_OPTIONAL)}; units as in "
                        "docs/dashboard.md: SI, radians, rpm)")
    foreign = sorted((set(UNITS) & set(df.columns)) - set(v.outputs) - {"t", *_OPTIONAL})
    if foreign:
        guess = guess_vessel(df.columns)
        raise DataError(f"the log has column(s) {', '.join(foreign)} that {_a(vessel)} does not have"
                        + (f"; it looks like {_a(guess)} log" if guess else "")
                        + f" ({vessel} columns: {', '.join(v.outputs)})")
    notes: list[str] = []
    numeric = [c for c in df.columns if c in UNITS or c in ("ood", "wp")]
    out = df.copy()
    for c in numeric:
        out[c] = pd.to_numeric(out[c], errors="coerce").astype(float)
    bad = ~np.isfinite(out[numeric].to_numpy())          # empty, NaN, infinite or text: the row is dropped
    if bad.any():
        per_column = {c: int(n) for c, n in zip(numeric, bad.sum(axis=0)) if n}
        rows = bad.any(axis=1)
        if rows.mean() > 0.5:
            c = max(per_column, key=per_column.get)
            i = int(np.flatnonzero(bad[:, numeric.index(c)])[0])
            raise DataError(f"column {c} must hold finite numbers ({UNITS.get(c, '0/1')}); {per_column[c]} of "
                            f"{len(out)} rows do not (row {i} holds {df[c].iat[i]!r}), more than half the log")
        out = out[~rows]
        notes.append(f"dropped {int(rows.sum())} row(s) with empty, NaN, infinite or non-numeric values ("
                     + ", ".join(f"{c}: {n}" for c, n in per_column.items()) + ")")
    if "mission" not in out.columns:
        out.insert(0, "mission", 0)
    if "ood" in out.columns and not out["ood"].isin((0.0, 1.0)).all():
        raise DataError("column ood labels the seconds a disturbance is active: 0 or 1 only")
    for c, limit in _DEGREES_LIKE.items():
        if c in out.columns and (peak := float(out[c].abs().max())) > limit:
            raise DataError(f"column {c} ({get_vessel(vessel).describe(c)}) reaches {peak:.4g}: that looks like "
                            f"degrees; the log must give it in radians (at most {limit:.3g} rad)")
    for c in ("p", "q", "r"):
        if c in out.columns and (peak := float(out[c].abs().max())) > _RATE_LIMIT:
            raise DataError(f"column {c} ({get_vessel(vessel).describe(c)}) reaches {peak:.4g}: that looks like "
                            f"deg/s; the log must give it in rad/s (at most {_RATE_LIMIT:g} rad/s for these vessels)")
    frames = []
    for m, g in out.groupby("mission", sort=False):
        frames += _one_mission(g, m, notes)
    if len(frames) > out["mission"].nunique():       # a gap split a mission: every mission named as text
        frames = [f.assign(mission=f["mission"].astype(str)) for f in frames]
    out = pd.concat(frames, ignore_index=True)
    if len(out) > MAX_ROWS:
        raise DataError(f"the log has {len(out):,} rows at 1 s; the limit is {MAX_ROWS:,} "
                        "(split it into several files)")
    if "ood" in out.columns:
        out["ood"] = out["ood"].round().astype(np.int8)
    out.attrs["vessel"] = vessel
    return out, tuple(dict.fromkeys(notes))


def _one_mission(g: pd.DataFrame, m, notes: list[str]) -> list[pd.DataFrame]:
    """One mission sorted by time, split at gaps (``_segments``), each part's heading unwrapped and its
    samples put on the 1 s grid."""
    g = g.sort_values("t", kind="stable")
    t = g["t"].to_numpy()
    if len(t) >= 2 and not (np.diff(t) <= 0).any():
        parts = _segments(g, m, notes)
        if len(parts) > 1:
            return [_on_grid(p, f"{m}/{k}", notes) for k, p in enumerate(parts, 1)]
    return [_on_grid(g, m, notes)]


def _segments(g: pd.DataFrame, m, notes: list[str]) -> list[pd.DataFrame]:
    """A mission cut at every gap longer than max(1.5 s, 2.5 samples), as a vessel card's log is
    (``oddit.resample``): no window spans a gap.  Parts too short to keep are dropped, and said."""
    t = g["t"].to_numpy()
    dt = np.diff(t)
    limit = max(1.5 * SAMPLE_S, 2.5 * float(np.median(dt)))
    cuts = np.flatnonzero(dt > limit) + 1
    if not cuts.size:
        return [g]
    bounds = [0, *cuts, len(g)]
    parts = [p for a, b in zip(bounds[:-1], bounds[1:]) if len(p := g.iloc[a:b]) >= 2]
    notes.append(f"mission {m!r}: {cuts.size} gap(s) longer than {limit:g} s (the first after t = {t[cuts[0] - 1]:g} s) "
                 f"split it into {len(parts)} missions ({m}/1 ...)"
                 + (f"; {cuts.size + 1 - len(parts)} part(s) of one sample dropped" if len(parts) < cuts.size + 1 else ""))
    if not parts:
        raise DataError(f"mission {m!r} is all gaps: no two samples within {limit:g} s of each other")
    return parts


def _on_grid(g: pd.DataFrame, m, notes: list[str]) -> pd.DataFrame:
    """One gap-free mission, its heading unwrapped and its samples put on the 1 s grid."""
    g = g.assign(mission=m) if g["mission"].iat[0] != m else g
    t = g["t"].to_numpy()
    if len(t) < 2:
        raise DataError(f"mission {m!r} has {len(t)} row; a log needs at least two samples per mission")
    dt = np.diff(t)
    if (dt <= 0).any():
        i = int(np.flatnonzero(dt <= 0)[0])
        raise DataError(f"mission {m!r} repeats the time t = {t[i]:g} s; each time may appear once per mission")
    if t[-1] - t[0] > MAX_DURATION_S:
        raise DataError(f"mission {m!r} lasts {(t[-1] - t[0]) / 3600:.1f} h; the limit is "
                        f"{MAX_DURATION_S / 3600:.0f} h per mission")
    step = float(np.median(dt))
    if step > SAMPLE_S * 1.01:
        raise DataError(f"mission {m!r} is sampled every {step:g} s; the twins need a sample every {SAMPLE_S:g} s "
                        "(or faster, which is interpolated to 1 s)")
    psi = g["psi"].to_numpy()
    turn = np.abs(np.angle(np.exp(1j * np.diff(psi)))) / dt         # heading change per second [rad/s]
    if float(turn.max()) > _RATE_LIMIT:
        i = int(np.argmax(turn))
        raise DataError(f"column psi (heading) changes by {turn[i]:.3g} per second at t = {t[i]:g} s of mission {m!r}: "
                        "that looks like degrees; the log must give the heading in radians")
    rdt = 0.5 * (g["r"].to_numpy()[1:] + g["r"].to_numpy()[:-1]) * dt      # the yaw rate's turn [rad]
    if float(rdt @ rdt) > 1e-4:                 # the vessel turned: dpsi must follow r (psi' = r, nearly)
        k = float(np.angle(np.exp(1j * np.diff(psi))) @ rdt) / float(rdt @ rdt)
        if k > 10.0:
            raise DataError(f"column psi (heading) turns {k:.0f} times faster than the yaw rate r says in mission "
                            f"{m!r}: that looks like degrees; the log must give the heading in radians")
    unwrapped = np.unwrap(psi)
    unwrapped -= 2 * np.pi * np.round(unwrapped[0] / (2 * np.pi))   # starts in [-pi, pi], as a simulated mission
    if np.abs(unwrapped - psi).max() > 1e-9:
        notes.append("heading made continuous from a start in [-π, π] (the twins' convention; the log's jumped "
                     "by full turns or started beyond π)")
    g = g.assign(psi=unwrapped)
    if abs(step - SAMPLE_S) <= 1e-6 * SAMPLE_S and np.allclose(dt, SAMPLE_S, rtol=1e-6, atol=1e-9):
        return g.reset_index(drop=True)
    grid = np.arange(t[0], t[-1] + 1e-9, SAMPLE_S)
    res = pd.DataFrame({"mission": m, "t": grid})
    for c in g.columns:
        if c in ("mission", "t"):
            continue
        if c in ("ood", "wp", "disturbance") or not pd.api.types.is_numeric_dtype(g[c]):
            res[c] = g[c].to_numpy()[np.searchsorted(t, grid, side="right") - 1]    # labels: the last value
        else:
            res[c] = np.interp(grid, t, g[c].to_numpy(dtype=float))
    notes.append(f"resampled from {step:g} s to {SAMPLE_S:g} s samples (linear interpolation; labels held)")
    return res


def normal_only(df: pd.DataFrame) -> None:
    """Training takes normal data only: refuse a log whose labels say a disturbance was active."""
    if "ood" in df.columns and (df["ood"] == 1).any():
        i = int(np.flatnonzero(df["ood"].to_numpy() == 1)[0])
        raise DataError(f"this log has {int((df['ood'] == 1).sum())} seconds labelled ood = 1 (the first at "
                        f"t = {df['t'].iat[i]:g} s of mission {df['mission'].iat[i]!r}); a twin is trained on "
                        "normal missions only: give logs without a disturbance")
    if "disturbance" in df.columns and (df["disturbance"].astype(str) != "none").any():
        kinds = sorted(set(df["disturbance"].astype(str)) - {"none"})
        raise DataError(f"this log names disturbance(s) {', '.join(kinds)}; a twin is trained on normal missions "
                        "only: give logs without a disturbance")


# ---------------------------------------------------------------- keeping
_SAFE = re.compile(r"[^A-Za-z0-9_-]+")


def save_log(data: bytes, filename: str, vessel: str | None = None) -> LogInfo:
    """Read, check and keep an uploaded log in ``uploads_dir()``; the same bytes uploaded twice are kept
    once.  ``vessel``: None = the one whose columns the log has (an error if that is unclear)."""
    df = read_log(data, filename)
    if vessel is None:
        vessel = guess_vessel(df.columns)
        if vessel is None:
            raise DataError(f"cannot tell which vessel {filename!r} is from by its columns; choose the vessel "
                            f"(its columns: {', '.join(map(str, df.columns[:30]))})")
    log, notes = check_log(df, vessel)
    digest = hashlib.sha256(data).hexdigest()[:10]
    stem = _SAFE.sub("_", Path(filename).stem).strip("_")[:40] or "log"
    name = f"{stem}-{vessel}-{digest}"
    folder = uploads_dir()
    kept = next((i for i in stored_logs() if i.name == name), None)
    if kept is not None:            # the same bytes kept before: keep its first upload time
        return kept
    folder.mkdir(parents=True, exist_ok=True)
    t = log.groupby("mission", sort=False)["t"]
    info = LogInfo(name, Path(filename).name[:120], vessel, int(log["mission"].nunique()), len(log),
                   round(float((t.max() - t.min() + SAMPLE_S).sum()) / 3600, 4), "ood" in log.columns,
                   "ood" in log.columns and not (log["ood"] == 1).any(), notes,
                   datetime.now(timezone.utc).isoformat(timespec="seconds"))
    part = folder / f".{name}.parquet.part"
    log.to_parquet(part, index=False)
    os.replace(part, folder / f"{name}.parquet")
    (folder / f"{name}.json").write_text(json.dumps(asdict(info), indent=1))
    return info


def stored_logs() -> list[LogInfo]:
    """Every kept log, newest first (a description that cannot be read is left out)."""
    out = []
    for p in uploads_dir().glob("*.json"):
        try:
            d = json.loads(p.read_text())
            d["notes"] = tuple(d.get("notes", ()))
            info = LogInfo(**d)
        except (OSError, ValueError, TypeError):
            continue
        if (p.parent / f"{info.name}.parquet").is_file():
            out.append(info)
    return sorted(out, key=lambda i: i.uploaded, reverse=True)


def load_log(name: str) -> tuple[LogInfo, pd.DataFrame]:
    """A kept log by name: its description and its frame (checked when it was kept)."""
    for info in stored_logs():
        if info.name == name:
            df = pd.read_parquet(uploads_dir() / f"{name}.parquet")
            df.attrs["vessel"] = info.vessel
            return info, df
    names = [i.name for i in stored_logs()]
    raise ConfigError(f"no kept log {name!r}; kept logs: {', '.join(names) or '(none)'}")


def training_data(names: list[str], vessel: str, current: str = "observed",
                  min_samples: int = 120) -> tuple[pd.DataFrame, str]:
    """The kept logs ``names`` as one frame of normal training missions for a ``vessel`` twin (mission
    ids become ``log:mission``), and what it is in words for the twin's manifest.  Refuses a log of
    another vessel, disturbed seconds, a missing feature (``Vc`` for a twin that takes the current) and
    missions shorter than ``min_samples`` (the twin's window + horizon)."""
    if not names:
        raise ConfigError("choose at least one kept log to train on")
    v = get_vessel(vessel)
    need = [*v.feature_states, *v.twin_controls(current)]
    frames, hours = [], 0.0
    for name in names:
        info, df = load_log(name)
        if info.vessel != vessel:
            raise DataError(f"log {info.original!r} is from {_a(info.vessel)}; a {vessel} twin trains on {vessel} "
                            "logs only")
        missing = [c for c in need if c not in df.columns]
        if missing:
            raise DataError(f"log {info.original!r} lacks {', '.join(missing)}, which a {vessel} twin with the current "
                            f"{current} takes" + ("; train with the current unobserved" if "Vc" in missing else ""))
        try:
            normal_only(df)
        except DataError as e:
            raise DataError(f"log {info.original!r}: {e}") from None
        n = df.groupby("mission", sort=False).size()
        if (short := n[n < min_samples]).size:
            raise DataError(f"log {info.original!r}: mission {short.index[0]!r} has {int(short.iloc[0])} samples; a twin "
                            f"needs at least {min_samples} s per mission (window + horizon)")
        frames.append(df.assign(mission=[f"{name}:{m}" for m in df["mission"]]))
        hours += info.hours
    out = pd.concat(frames, ignore_index=True)
    out.attrs["vessel"] = vessel
    what = (f"uploaded logs {', '.join(names)} ({out['mission'].nunique()} missions, {hours:.2f} h; "
            "taken as normal)")
    return out, what


# ---------------------------------------------------------------- a vessel of your own (oddit.cards)
def card_vessels_dir() -> Path:
    """Where a card vessel's uploads are kept: ``uploads_dir()/cards/<vessel>/`` (its card and its logs)."""
    return uploads_dir() / "cards"


def save_card_logs(files: list[tuple[str, bytes]], card_text: str | None = None,
                   name: str = "my-vessel") -> tuple["VesselCard", Path, list[str]]:
    """Keep a card vessel's uploaded logs (``files``: (file name, bytes)) with its card in
    ``card_vessels_dir()/<card name>/``, each log checked by reading it through the card; without
    ``card_text`` (the card's TOML) one is drafted from the first log and the notes say what was guessed.
    Returns the card, its folder and the notes.  Nothing is kept when a file or the card is refused."""
    import shutil
    import tomllib

    from .cards import VesselCard, card_toml, draft_card
    from .resample import read_with_card

    if not files:
        raise DataError("give at least one log of the vessel (CSV or Parquet)")
    frames = [(Path(f).name, read_log(data, f)) for f, data in files]
    notes: list[str] = []
    if card_text:
        try:
            card = VesselCard.from_dict(tomllib.loads(card_text), where="the uploaded card")
        except tomllib.TOMLDecodeError as e:
            raise ConfigError(f"the uploaded card is not TOML: {e}") from None
    else:
        card, guessed = draft_card(frames[0][1], name=name)
        notes += [f"card drafted from {frames[0][0]}: {k}: {v}" for k, v in guessed.items()]
    for fname, df in frames:
        try:
            _, rep = read_with_card(df, card, source=Path(fname).stem)
        except DataError as e:
            raise DataError(f"{fname}: {e}") from None
        notes += [f"{fname}: {n}" for n in rep.notes()]
    folder = card_vessels_dir() / card.name
    part = folder.with_name(f".{card.name}.part")
    shutil.rmtree(part, ignore_errors=True)
    (part / "logs").mkdir(parents=True)
    for (fname, _), (_, data) in zip(frames, files):
        (part / "logs" / (_SAFE.sub("_", Path(fname).stem).strip("_")[:60] + Path(fname).suffix.lower())).write_bytes(data)
    (part / "card.toml").write_text(card_toml(card))
    if folder.exists():               # the vessel's earlier uploads: kept beside the new ones
        for old in (folder / "logs").glob("*"):
            if not (part / "logs" / old.name).exists():
                shutil.copy2(old, part / "logs" / old.name)
        shutil.rmtree(folder)
    os.replace(part, folder)
    return card, folder, notes


def card_log_columns(vessel: str) -> list[str]:
    """The columns of a kept card vessel's first log (what its card may map), in the log's order."""
    logs_ = sorted((card_vessels_dir() / vessel / "logs").glob("*"))
    if not logs_:
        return []
    p = logs_[0]
    if p.suffix.lower() == ".parquet":
        import pyarrow.parquet as pq

        return [str(c) for c in pq.read_schema(p).names]
    return [str(c) for c in pd.read_csv(p, nrows=0).columns]


def replace_card(card: "VesselCard") -> list[str]:
    """Keep ``card`` as the card of the kept vessel of its name, once every kept log of it reads through
    it (``oddit.resample.read_with_card``; the error names the file); returns what reading them did."""
    from .cards import card_toml
    from .resample import read_with_card

    folder = card_vessels_dir() / card.name
    if not (folder / "card.toml").is_file():
        raise ConfigError(f"no kept vessel {card.name!r}; kept: {', '.join(c.name for c, _, _ in card_vessels()) or '(none)'}")
    notes = []
    for p in sorted((folder / "logs").glob("*")):
        try:
            _, rep = read_with_card(read_log(p.read_bytes(), p.name), card, source=p.stem)
        except DataError as e:
            raise DataError(f"{p.name}: {e}") from None
        notes += [f"{p.name}: {n}" for n in rep.notes()]
    part = folder / ".card.toml.part"
    part.write_text(card_toml(card))
    os.replace(part, folder / "card.toml")
    return notes


def card_vessels() -> list[tuple["VesselCard", Path, int]]:
    """Every kept card vessel: (its card, its folder, how many logs), by name; unreadable ones left out."""
    from .cards import load_card

    out = []
    for f in sorted(card_vessels_dir().glob("*/card.toml")):
        try:
            out.append((load_card(f), f.parent, len(list((f.parent / "logs").glob("*")))))
        except (ConfigError, OSError):
            continue
    return out


CARD_LOG = "card:"        # a card vessel's kept log is named card:<vessel>/<file>


def card_logs() -> list[str]:
    """The names (``card:<vessel>/<file>``) of every kept card vessel's logs, by vessel and file."""
    return [f"{CARD_LOG}{card.name}/{p.name}" for card, folder, _ in card_vessels()
            for p in sorted((folder / "logs").glob("*")) if p.suffix.lower() in (".csv", ".parquet")]


def load_card_log(name: str) -> tuple[LogInfo, pd.DataFrame, "VesselCard"]:
    """A card vessel's kept log (``card_logs``) read through its card (``oddit.resample.read_with_card``):
    its description, its frame in canonical columns and units (one ``mission`` per segment between
    gaps) and the card."""
    from .resample import read_with_card

    kept = card_logs()
    if name not in kept:
        raise ConfigError(f"no kept card-vessel log {name!r}; kept: {', '.join(kept) or '(none)'}")
    vessel, file = name[len(CARD_LOG):].split("/", 1)
    card, folder, _ = next(c for c in card_vessels() if c[0].name == vessel)
    path = folder / "logs" / file
    frame, rep = read_with_card(read_log(path.read_bytes(), file), card, source=path.stem)
    t = frame.groupby("mission", sort=False)["t"]
    info = LogInfo(name, file, card.name, int(frame["mission"].nunique()), len(frame),
                   round(float((t.max() - t.min() + card.sample_s).sum()) / 3600, 4), "ood" in frame.columns,
                   "ood" in frame.columns and not (frame["ood"] == 1).any(), tuple(rep.notes()),
                   datetime.fromtimestamp(path.stat().st_mtime, timezone.utc).isoformat(timespec="seconds"))
    frame.attrs["vessel"] = card.name
    return info, frame, card
