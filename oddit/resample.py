"""A log as it comes, read through its vessel card onto the twin's sample grid.

``read_with_card(df, card)`` renames the log's columns to canonical names, converts their units,
and puts each mission on a regular grid of ``card.sample_s`` seconds:

* **Resampling.** ``mean`` (the default): the samples nearest each grid instant (within half a sample
  time) are averaged, and those means, placed at their samples' mean time, are interpolated onto the
  grid (an anti-aliasing average for logs sampled faster, with no lag on irregular steps; a log on the
  grid already is unchanged); an instant with no sample near it is interpolated between its
  neighbours, and the first and last instants take the samples' own line.
  ``interpolate``: linear interpolation at every grid instant.  Headings are unwrapped first, so a
  mean never averages across ±π.  The ``ood`` label is 1 at an instant where any sample near it is 1.
* **Gaps.** A step between samples longer than ``card.gap_s`` splits the mission into segments
  (``mission/1``, ``mission/2``, ...): no grid instant is made up inside a gap, so no window spans one.
* **Missing values.** A row with NaN (or text) in a column the card maps is dropped; the rows left
  either side are joined where the hole is no longer than ``gap_s`` and split otherwise.  A repeated
  time keeps its first row.

Nothing is refused that a careful user would have kept; what was dropped or split is counted in
the returned ``ReadReport``.  Refused (``DataError``): a missing column, a column with no number at
all, values that cannot be in the unit the card says, a log with no usable segment.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from .cards import VesselCard, convert
from .errors import DataError
from .vessels.columns import MEASURED, NAMES, UNITS

__all__ = ["ReadReport", "read_with_card", "resample_segment", "log_seconds"]

_ANGLES = {c for c, u in UNITS.items() if u == "rad"} - {"psi", "beta_c"}   # bounded angles [rad]
_RATES = {c for c, u in UNITS.items() if u == "rad/s"}


@dataclass
class ReadReport:
    """What reading a log did: counts of what was dropped, split and resampled, in words by ``notes``."""

    rows: int = 0                       # rows read
    missing_rows: int = 0               # rows dropped for a NaN or non-number in a mapped column
    missing_by_column: dict[str, int] = field(default_factory=dict)
    repeated_times: int = 0             # rows dropped because their time repeated an earlier one
    gaps: int = 0                       # gaps longer than gap_s that split a mission
    longest_gap_s: float = 0.0
    segments: int = 0                   # segments kept
    short_segments: int = 0             # segments of fewer than two grid samples, dropped
    step_s: float = float("nan")        # median step between the log's samples [s]
    method: str = "mean"
    hours: float = 0.0                  # hours on the grid, all segments

    def notes(self) -> list[str]:
        out = []
        if self.missing_rows:
            cols = ", ".join(f"{c} {n}" for c, n in self.missing_by_column.items())
            out.append(f"{self.missing_rows} row(s) with missing or non-numeric values dropped ({cols})")
        if self.repeated_times:
            out.append(f"{self.repeated_times} row(s) repeating an earlier time dropped (the first kept)")
        if self.gaps:
            out.append(f"{self.gaps} gap(s) longer than the card's gap_s split missions (longest {self.longest_gap_s:g} s); "
                       "no window spans a gap")
        if self.short_segments:
            out.append(f"{self.short_segments} segment(s) shorter than two samples dropped")
        out.append(f"sampled every {self.step_s:g} s (median), put on the card's grid by {self.method}: "
                   f"{self.segments} segment(s), {self.hours:.2f} h")
        return out


def _numeric(df: pd.DataFrame, card: VesselCard) -> pd.DataFrame:
    """The mapped columns under canonical names, as floats in canonical units (NaN where not a number)."""
    missing = [c for c, col in card.columns.items() if col not in df.columns]
    if missing:
        raise DataError("the log lacks column(s) " + ", ".join(f"{card.columns[c]!r} ({c})" for c in missing)
                        + f" that card {card.name!r} maps; the log's columns are "
                        + ", ".join(map(repr, map(str, df.columns[:30]))))
    out = pd.DataFrame(index=df.index)
    for c, col in card.columns.items():
        raw = df[col]
        if c == "mission":
            out[c] = raw.astype(str)
            continue
        if c == "t":
            out[c] = log_seconds(df, card)
            continue
        values = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=float)
        if not np.isfinite(values).any():
            raise DataError(f"column {col!r} ({c}) holds no number; card {card.name!r} maps it to "
                            f"{NAMES.get(c, c)} [{card.unit(c) or 'no unit'}]")
        out[c] = convert(values, c, card.unit(c))
    _plausible(out, card)
    return out


def log_seconds(df: pd.DataFrame, card: VesselCard) -> np.ndarray:
    """The log's time column in seconds (NaN where it is not a time): numbers in the card's unit of
    time, or date-times as seconds since the first."""
    raw = df[card.columns["t"]]
    values = pd.to_numeric(raw, errors="coerce").to_numpy(dtype=float)
    if np.isfinite(values).mean() > 0.5 or pd.api.types.is_numeric_dtype(raw):
        return convert(values, "t", card.unit("t"))
    stamp = pd.to_datetime(raw, errors="coerce", utc=True, format="mixed")
    if stamp.notna().mean() > 0.5:
        return (stamp - stamp.min()).dt.total_seconds().to_numpy(dtype=float)
    raise DataError(f"column {card.columns['t']!r} (t) holds no time: give seconds, or date-times")


def _plausible(out: pd.DataFrame, card: VesselCard) -> None:
    """Values that cannot be in the unit the card says: name the column and the unit that fits."""
    for c in out.columns:
        if c in _ANGLES and (peak := float(np.nanmax(np.abs(out[c])))) > np.pi / 2 + 1e-6:
            raise DataError(f"{card.describe(c)} reaches {peak:.4g} rad after conversion: that is no "
                            f"{NAMES.get(c, c)}; is it in degrees? (set [units] {c} = \"deg\")")
        if c in _RATES and (peak := float(np.nanmax(np.abs(out[c])))) > 2.0:
            raise DataError(f"{card.describe(c)} reaches {peak:.4g} rad/s after conversion (over 115 deg/s); "
                            f"is it in deg/s? (set [units] {c} = \"deg/s\")")


def resample_segment(t: np.ndarray, values: dict[str, np.ndarray], step: float, method: str,
                     labels: tuple[str, ...] = ("ood",)) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """One gap-free segment (times ``t`` [s], increasing) on the grid ``t[0] + k * step``."""
    grid = t[0] + step * np.arange(int(np.floor((t[-1] - t[0]) / step + 1e-9)) + 1)
    k = np.floor((t - t[0]) / step + 0.5).astype(int)                # the grid instant nearest each sample
    keep = k < len(grid)
    k, n = k[keep], len(grid)
    count = np.bincount(k, minlength=n)
    out = {}
    for c, x in values.items():
        x = x[keep]
        if c in labels:
            hit = np.bincount(k, weights=(x > 0.5).astype(float), minlength=n) > 0
            held = x[np.clip(np.searchsorted(t[keep], grid, side="right") - 1, 0, len(x) - 1)] > 0.5
            out[c] = np.where(count > 0, hit, held).astype(np.int8)
            continue
        lin = np.interp(grid, t[keep], x)
        if method == "mean":             # each bin's mean at its mean time, then onto the grid: no lag
            full = count > 0
            tbar = (np.bincount(k, weights=t[keep], minlength=n) / np.maximum(count, 1))[full]
            xbar = (np.bincount(k, weights=x, minlength=n) / np.maximum(count, 1))[full]
            inside = (grid >= tbar[0]) & (grid <= tbar[-1])
            out[c] = np.where(inside, np.interp(grid, tbar, xbar), lin)     # the ends: the samples' own line
        else:
            out[c] = lin
    return grid, out


def read_with_card(df: pd.DataFrame, card: VesselCard, source: str = "log") -> tuple[pd.DataFrame, ReadReport]:
    """The log ``df`` in canonical columns on the card's grid, one ``mission`` per segment, and a report.

    ``mission`` names are ``source`` (or the log's own mission label), with ``/k`` for the k-th segment
    of a mission split by gaps, and ``source`` the mission it came from; ``t`` keeps the log's own times [s].  The positions are copied to
    ``x_meas``, ``y_meas`` (``z_meas``): a log's positions are what its instruments measured."""
    rep = ReadReport(rows=len(df), method=card.resample)
    num = _numeric(df, card)
    if "mission" not in num.columns:
        num.insert(0, "mission", source)
    value_cols = [c for c in num.columns if c not in ("mission", "t")]
    bad = num[["t", *value_cols]].isna() | ~np.isfinite(num[["t", *value_cols]].fillna(0.0))
    rep.missing_by_column = {card.columns[c]: int(n) for c, n in bad.sum().items() if n}
    rep.missing_rows = int(bad.any(axis=1).sum())
    num = num[~bad.any(axis=1)]
    frames, steps = [], []
    for m, g in num.groupby("mission", sort=False):
        g = g.sort_values("t", kind="stable")
        dup = g["t"].duplicated()
        rep.repeated_times += int(dup.sum())
        g = g[~dup]
        t = g["t"].to_numpy()
        if len(t) < 2:
            rep.short_segments += 1
            continue
        dt = np.diff(t)
        steps.append(dt)
        cuts = np.flatnonzero(dt > card.gap_s) + 1
        rep.gaps += len(cuts)
        if len(cuts):
            rep.longest_gap_s = max(rep.longest_gap_s, float(dt.max()))
        pieces = np.split(np.arange(len(t)), cuts)
        for j, idx in enumerate(pieces, start=1):
            if len(idx) < 2:
                rep.short_segments += 1
                continue
            vals = {c: g[c].to_numpy()[idx] for c in value_cols}
            if "psi" in vals:
                vals["psi"] = np.unwrap(vals["psi"])
            grid, res = resample_segment(t[idx], vals, card.sample_s, card.resample)
            if len(grid) < 2:
                rep.short_segments += 1
                continue
            name = str(m) if len(pieces) == 1 else f"{m}/{j}"
            frames.append(pd.DataFrame({"mission": name, "source": str(m), "t": grid, **res}))
    if not frames:
        raise DataError(f"no usable stretch of log {source!r}: every mission is shorter than two samples after "
                        f"dropping {rep.missing_rows} row(s) with missing values and splitting at gaps over "
                        f"{card.gap_s:g} s")
    out = pd.concat(frames, ignore_index=True)
    for c in card.positions:           # a log's positions are what its instruments measured (the position check's)
        out[MEASURED[c]] = out[c]
    rep.segments = len(frames)
    rep.step_s = float(np.median(np.concatenate(steps))) if steps else float("nan")
    rep.hours = round(len(out) * card.sample_s / 3600, 4)
    out.attrs["vessel"] = card.name
    return out, rep
