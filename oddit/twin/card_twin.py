"""A twin of a card vessel (one ODDIT does not simulate), learnt from its normal logs alone.

``read_logs`` reads every CSV or Parquet file named (a folder: every such file in it) through the
vessel's card (``oddit.resample``), each file one or more missions, and refuses labelled faults
(training takes normal data only).  ``split_missions`` splits the missions, seeded, into training
and validation (a third of the missions, at least one), by mission: no mission is in both.
``train_card_twin`` fits the twin on the training missions and keeps both splits in the twin's
folder (``train.parquet``, ``validation.parquet``), where its calibration reads them
(``oddit.eval.calibrate``): nothing is simulated for a card vessel.
"""
from __future__ import annotations

import logging
from dataclasses import replace
from pathlib import Path

import numpy as np
import pandas as pd

from ..cards import VesselCard
from ..errors import ConfigError, DataError
from ..resample import read_with_card
from .profiles import TRAIN_CONTROLS, check_heading, get_profile
from .twin import DigitalTwin, Progress

__all__ = ["read_logs", "split_missions", "train_card_twin", "validation_hours_needed", "SPLITS",
           "VALIDATION_SHARE", "CARD_TRAIN_CONTROLS"]

log = logging.getLogger(__name__)
SPLITS = ("train.parquet", "validation.parquet")       # in the twin's folder
VALIDATION_SHARE = 1 / 3                               # of the missions, at least one
# A card twin's forecaster learns its vessel's response to the logged controls (the response check reads
# it; on the container's logs renamed, validation caught 3 of 3 rudder-reading biases so, 1 of 3 trained
# on held controls), and is scored causal as ever.
CARD_TRAIN_CONTROLS = "logged"
_SUFFIXES = (".csv", ".parquet")


def _files(paths) -> list[Path]:
    out = []
    for p in map(Path, paths):
        if p.is_dir():
            found = sorted(f for f in p.iterdir() if f.suffix.lower() in _SUFFIXES)
            if not found:
                raise DataError(f"folder {str(p)!r} holds no .csv or .parquet log")
            out += found
        elif p.is_file():
            if p.suffix.lower() not in _SUFFIXES:
                raise DataError(f"{str(p)!r} is not a log ODDIT reads: give .csv or .parquet files")
            out.append(p)
        else:
            raise DataError(f"no log at {str(p)!r}")
    if not out:
        raise DataError("give at least one log (--data LOG_OR_DIR ...)")
    return out


def read_logs(paths, card: VesselCard, normal: bool = True) -> tuple[pd.DataFrame, list[str]]:
    """Every log named, read through ``card`` into one canonical frame (missions ``file:mission``), and
    what reading did, in words.  ``normal``: refuse seconds labelled ood = 1 (a twin trains on normal
    data only)."""
    frames, notes = [], []
    for f in _files(paths):
        try:
            raw = pd.read_parquet(f) if f.suffix.lower() == ".parquet" else pd.read_csv(f)
        except Exception as e:  # noqa: BLE001 - any reader failure is the user's data error
            raise DataError(f"cannot read {f.name!r}: {e}") from None
        try:
            df, rep = read_with_card(raw, card, source=f.stem)
        except DataError as e:
            raise DataError(f"{f.name}: {e}") from None
        if normal and "ood" in df.columns and (df["ood"] == 1).any():
            raise DataError(f"{f.name} has {int((df['ood'] == 1).sum())} seconds labelled ood = 1; a twin trains on "
                            "normal logs only: give logs without a fault")
        if "mission" in card.columns:
            df["mission"] = f.stem + ":" + df["mission"].astype(str)
            df["source"] = f.stem + ":" + df["source"].astype(str)
        frames.append(df)
        notes += [f"{f.name}: {n}" for n in rep.notes()]
    out = pd.concat(frames, ignore_index=True)
    out.attrs["vessel"] = card.name
    return out, notes


def split_missions(frame: pd.DataFrame, seed: int = 0, min_samples: int = 120) -> tuple[pd.DataFrame, pd.DataFrame, str]:
    """(training, validation, the split in words): segments shorter than ``min_samples`` (a window and
    its horizon) are left out, the missions left (``source``: the segments of one mission split by gaps
    stay together) shuffled (seeded) and a third of them, at least one, held out."""
    sizes = frame.groupby("mission", sort=False).size()
    short = sizes[sizes < min_samples]
    frame = frame[frame["mission"].isin(sizes[sizes >= min_samples].index)]
    key = "source" if "source" in frame.columns else "mission"
    usable = list(pd.unique(frame[key]))
    if len(usable) < 2:
        raise DataError(f"the logs hold {len(usable)} mission(s) of at least {min_samples} s (a window and its "
                        f"horizon){f'; {len(short)} shorter segment(s) left out' if len(short) else ''}: a twin needs two or more, "
                        "one to train on and one to validate on (give more logs, or split a long trial into missions)")
    order = np.random.default_rng(seed).permutation(len(usable))
    n_val = max(1, int(round(VALIDATION_SHARE * len(usable))))
    val = {usable[i] for i in order[:n_val]}
    train = frame[frame[key].isin(set(usable) - val)].reset_index(drop=True)
    validation = frame[frame[key].isin(val)].reset_index(drop=True)
    for part in (train, validation):
        part.attrs["vessel"] = frame.attrs.get("vessel")
    hours = lambda d: len(d) / 3600.0  # noqa: E731 - samples of 1 s
    words = (f"{len(usable) - n_val} training mission(s), {hours(train):.2f} h; {n_val} validation mission(s) "
             f"({', '.join(sorted(map(str, val)))}), {hours(validation):.2f} h; split by mission, seed {seed}"
             + (f"; {len(short)} segment(s) under {min_samples} s left out" if len(short) else ""))
    return train, validation, words


def validation_hours_needed(per_hour: float = 1.0) -> float:
    """Normal validation hours a false-alarm budget of ``per_hour`` needs to be fitted empirically: about
    three expected alarms' worth (``detect.decision.hours_needed`` has it exactly, 2.996 h for 1/h;
    under it the calibrated rule extrapolates the tail)."""
    return 3.0 / max(per_hour, 1e-9)


def train_card_twin(card: VesselCard, paths, out: str | Path, profile: str = "quick", mode: str = "causal",
                    seed: int = 0, current: str = "observed", progress: Progress = None,
                    say=print, train_controls: str | None = None, heading: str | None = None) -> DigitalTwin:
    """Fit a twin of ``card``'s vessel on the normal logs ``paths`` (split by mission), save it to ``out``
    with both splits beside it, and return it.  ``say`` gets what reading and splitting did, and a
    warning where the validation split is too short for a budget of 1 false alarm per hour."""
    if profile == "standard":
        raise ConfigError("the standard profiles are searched per simulated twin; a card vessel trains with "
                          "quick, paper or test")
    prof = get_profile(profile, card.name)
    train_controls = train_controls or CARD_TRAIN_CONTROLS
    if train_controls is not None:
        if train_controls not in TRAIN_CONTROLS:
            raise ConfigError(f"unknown training controls {train_controls!r}; expected one of {', '.join(TRAIN_CONTROLS)}")
        prof = replace(prof, train_controls=train_controls)
    if heading is not None:
        prof = replace(prof, heading=check_heading(heading))
    frame, notes = read_logs(paths, card)
    for n in notes:
        say(n)
    twin = DigitalTwin(card.name, None, profile=prof, future_controls=mode, seed=seed, current=current,
                       world="realistic", card=card)
    train, validation, words = split_missions(frame, seed, twin.window + twin.horizon)
    say(words)
    need = validation_hours_needed(1.0)
    if (have := len(validation) / 3600.0) < need:
        every = (len(train) + len(validation)) / 3600.0
        say(f"warning: {have:.2f} validation hours; a budget of 1 false alarm per hour needs about {need:.0f} h to be "
            f"fitted (give about {need - have:.1f} h more of normal logs), so calibration scores every mission out of "
            f"fold ({every:.2f} h, with two more twins trained on the other missions: cross-fitted)"
            + (", and its calibrated threshold is extrapolated from the tail of those scores, a rough estimate"
               if every < need else ""))
    twin.trained_on_ = f"logs through card {card.name!r}: {words}"
    twin.fit(train, progress=progress)
    folder = twin.save(out)
    for name, part in zip(SPLITS, (train, validation)):
        part.to_parquet(folder / name, index=False)
    return twin
