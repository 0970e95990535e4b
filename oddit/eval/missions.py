"""The missions a twin's calibration is fitted on, and each detector's scores on them.

- ``_Missions``: a simulated twin's own plan (rq1 for a waypoint twin, rq2 for a zigzag one, with the
  closed-loop fidelity and world it was trained on), simulated once; the disturbed validation missions
  are the plan's and, where the vessel sees a current, RQ3's spikes (``validation_events``).
- ``_LogMissions``: a card twin's own logs (the training and validation splits kept in its folder),
  the disturbed validation missions made by injecting sensor faults into them (``log_events``).
- ``oddit.eval.crossfit.CrossFitted``: a card twin's, every mission scored out of fold.

Each gives ``scored(detector, part)``, the detector's scores on the normal validation missions or the
disturbed ones, which ``oddit.eval.calibrate`` fits decisions and chooses the recommendation on.
"""
from __future__ import annotations

import inspect
import math
from functools import cached_property
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import ConfigError, DataError
from ..sim.scenario import ZIGZAG_ANGLES, make_plan
from ..twin import DigitalTwin
from ..vessels import UNITS, get_vessel

__all__ = ["validation_events", "log_events", "EVENT_S"]


# How many times the plan's own normal validation missions (30 waypoint paths, 8-18 h by vessel; 8 zigzag runs
# per rudder angle, 10.7 h) a twin's false-alarm budget is fitted on, per world.  In the realistic world a
# mission's random-walk current and instrument errors shape its whole normal tail, so alarm episodes come by
# mission, and on the plan's own split the threshold was left to the luck of the draw.  Chosen on validation
# alone (bench/studies/calibration_hours.py): with the margin for clustered episodes (decision.DISPERSION),
# twice the split broke the budget on unseen validation missions for at most 4 % of draws on every realistic
# waypoint twin studied (7.5 % on the zigzag ones, the least of the sizes tried) and used more of it than the
# split alone.  The plan's own missions come first; the rest are further missions of the same validation
# stream (never a training or test mission).
CALIBRATION_SCALE = {"paper": 1, "realistic": 2}
_SPLIT = {k: p.default for k, p in inspect.signature(make_plan).parameters.items() if k in ("n_val_normal", "zigzag_val")}


def _split_key(twin: DigitalTwin) -> str:
    """The plan's count of normal validation missions for this twin's manoeuvre."""
    return "zigzag_val" if twin.maneuver == "zigzag" else "n_val_normal"


def _plan(twin: DigitalTwin, seed: int):
    """The twin's own plan, simulated with the closed-loop fidelity and in the world it was trained on, with
    ``CALIBRATION_SCALE`` times the plan's own normal validation missions."""
    key = _split_key(twin)
    return make_plan("rq2" if twin.maneuver == "zigzag" else "rq1", twin.vessel, seed=seed, fidelity=twin.fidelity,
                     world=twin.world, **{key: CALIBRATION_SCALE[twin.world] * _SPLIT[key]})


def validation_events(twin: DigitalTwin, seed: int) -> list:
    """The disturbed validation missions the alarm logic is chosen on: the plan's, and for a waypoint
    twin of a vessel that sees a current also RQ3's current spikes (the same normal validation paths)."""
    out = list(_plan(twin, seed).validation_disturbed)
    if twin.maneuver != "zigzag" and get_vessel(twin.vessel).supports_current:
        out += make_plan("rq3", twin.vessel, seed=seed, fidelity=twin.fidelity, world=twin.world).validation_disturbed
    return out


EVENT_S = 300.0                   # how long an injected validation fault of a card twin lasts (or to the mission's end) [s]


def log_events(validation: pd.DataFrame, twin: DigitalTwin, seed: int) -> tuple[pd.DataFrame, dict, list[str]]:
    """The card twin's disturbed validation missions: each validation mission with one injected sensor
    fault per kind (GNSS noise of sigma 0.1 ship length where the card has positions; each control
    reading frozen; each angle control's reading biased 10 deg), the onset seeded after the first
    window and a minute before the end.  Returns the frame (missions 0..n-1, with ``ood``), their
    (onset, end) windows [s] and what each is, in words."""
    from ..inject import inject

    card = twin.card.canonical()
    kinds = ([("gnss-noise", None, 0.1 * card.length_m)] if card.positions else []) + \
        [("control-freeze", c, 0.0) for c in card.controls] + \
        [("control-bias", c, math.radians(10.0)) for c in card.controls if UNITS.get(c) == "rad"]
    rng = np.random.default_rng(seed)
    frames, windows, what = [], {}, []
    first = twin.window + twin.horizon
    for m, g in validation.groupby("mission", sort=True):
        t = g["t"].to_numpy()
        if len(t) < first + 120:
            continue
        for kind, control, size in kinds:
            onset = float(rng.uniform(t[first] - t[0], t[-60] - t[0]))
            end = min(onset + EVENT_S, t[-1] - t[0] + 1.0)
            k = len(frames)
            f = inject(g, card, kind, onset, size, control, end - onset, seed=int(rng.integers(2**31)))
            frames.append(f.assign(mission=k))
            windows[k] = (t[0] + onset, t[0] + end)
            what.append(f"{kind}{f' {control}' if control else ''} on {m} from {onset:.0f} s")
    if not frames:
        raise DataError(f"no validation mission is long enough ({first + 120} s) to inject a fault into")
    out = pd.concat(frames, ignore_index=True)
    out.attrs["vessel"] = twin.vessel
    return out, windows, what


class _Scored:
    """What ``fit_decisions`` and ``validation_figures`` read from a set of missions: a detector's scores."""

    def scored(self, det, part: str) -> pd.DataFrame:
        """``det``'s scores (mission, t, score, and ood on the disturbed part) on ``part`` ("normal":
        the normal validation missions, "disturbed": the validation events)."""
        return det.scorer.score(getattr(self, part), self.forecasts(part, det.scorer.forecast_mode or det.mode))

    @property
    def normal_hours(self) -> float:
        """Hours of the normal validation missions the budget is fitted on (1 s samples)."""
        return len(self.normal) / 3600.0

    def describe(self) -> dict:
        """What the validation is, for the calibration file: one fold (the validation split)."""
        return {"folds": 1}


class _LogMissions(_Scored):
    """A card twin's missions: the training and validation splits kept in its folder, the disturbed
    validation missions made by ``log_events``, and their forecasts per mode (no plans)."""

    def __init__(self, twin: DigitalTwin, folder: Path, seed: int):
        from ..twin.card_twin import SPLITS

        self.twin, self.seed, self._fc = twin, seed, {}
        missing = [n for n in SPLITS if not (Path(folder) / n).is_file()]
        if missing:
            raise ConfigError(f"card twin {Path(folder).name!r} lacks {', '.join(missing)} (its training and validation "
                              "logs, which `oddit train --card` keeps in its folder): train it again")
        self.train, self.normal = (pd.read_parquet(Path(folder) / n) for n in SPLITS)
        for part in (self.train, self.normal):
            part.attrs["vessel"] = twin.vessel
        self.disturbed, self.windows, self.events = log_events(self.normal, twin, seed)

    def forecasts(self, part: str, mode: str):
        if (part, mode) not in self._fc:
            self._fc[(part, mode)] = self.twin.forecasts(getattr(self, part), mode)
        return self._fc[(part, mode)]


class _Missions(_Scored):
    """The twin's plan simulated once: training and validation missions and their forecasts per mode."""

    def __init__(self, twin: DigitalTwin, seed: int):
        self.twin, self.seed, self._fc = twin, seed, {}

    @cached_property
    def plan(self):
        return _plan(self.twin, self.seed)

    @cached_property
    def events(self) -> list:
        return validation_events(self.twin, self.seed)

    @cached_property
    def train(self):
        from ..sim.simulate import simulate
        return simulate(self.plan.train)

    @cached_property
    def normal(self):
        from ..sim.simulate import simulate
        return simulate(self.plan.validation_normal)

    @cached_property
    def disturbed(self):
        from ..sim.simulate import simulate
        return simulate(self.events)

    @property
    def windows(self) -> dict:
        return {i: (s.onset(), s.onset() + s.disturbance.duration) for i, s in enumerate(self.events)}

    def describe(self) -> dict:
        """What the validation is, for the calibration file: one fold, and its normal missions where they are
        not the plan's own split (``CALIBRATION_SCALE``; a file without them had that split)."""
        n = len(self.plan.validation_normal)
        own = _SPLIT[_split_key(self.twin)] * (len(ZIGZAG_ANGLES) if self.twin.maneuver == "zigzag" else 1)
        return {"folds": 1} | ({"normal_missions": n} if n != own else {})

    def forecasts(self, part: str, mode: str):
        """One DTM pass per part and mode, shared by every detector (with the missions' plans)."""
        if (part, mode) not in self._fc:
            plans = {"train": self.plan.train, "normal": self.plan.validation_normal, "disturbed": self.events}[part]
            self._fc[(part, mode)] = self.twin.forecasts(getattr(self, part), mode, plans)
        return self._fc[(part, mode)]
