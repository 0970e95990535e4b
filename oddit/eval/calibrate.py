"""A twin's calibration: every detector's alarm decision under each threshold rule, in each
future-controls mode, and the state envelope that dates OOD arrival; kept beside the twin.

- ``paper``: mean + 3 std on the twin's normal *training* plan (``oddit.twin.thresholds``);
- ``calibrated``: threshold and alarm logic on that plan's *validation* missions (normal ones for
  the false-alarm budget, disturbed ones to choose the logic: sensor noise or faults, and current
  spikes where the vessel sees a current); test missions are never used.

Fitting simulates and scores the plan (tens of seconds to minutes), so the result is written to
``calibration.json`` in the twin's folder, tied to the twin's manifest (its SHA-256), the seed and
``CALIBRATION_VERSION``; anything else is refitted. A folder that cannot be written only loses the
saving.
"""
from __future__ import annotations

import hashlib
import json
import logging
import math
import os
from pathlib import Path

import numpy as np

from ..errors import ConfigError
from ..sim.scenario import make_plan
from ..twin import DigitalTwin
from ..twin.detectors import DETECTORS, SCORERS, make_detector
from ..twin.envelope import StateEnvelope
from ..twin.thresholds import RULES, Decision, tune_calibrated
from ..vessels import get_vessel

__all__ = ["fit_decisions", "validation_events", "stored_decisions", "stored_envelope", "stored_states",
           "CALIBRATION_FILE", "CALIBRATION_VERSION"]

log = logging.getLogger(__name__)
CALIBRATION_FILE = "calibration.json"
CALIBRATION_VERSION = 6   # bump when a rule changes (5: logic tuned on validation; 6: causal alarm logic)


def _plan(twin: DigitalTwin, seed: int):
    """The twin's own plan, simulated with the closed-loop fidelity it was trained on."""
    return make_plan("rq2" if twin.maneuver == "zigzag" else "rq1", twin.vessel, seed=seed,
                     fidelity=getattr(twin, "fidelity", "robust"))


def validation_events(twin: DigitalTwin, seed: int) -> list:
    """The disturbed validation missions the alarm logic is chosen on: the plan's, and for a waypoint
    twin of a vessel that sees a current also RQ3's current spikes (the same normal validation paths)."""
    out = list(_plan(twin, seed).validation_disturbed)
    if twin.maneuver != "zigzag" and get_vessel(twin.vessel).supports_current:
        out += make_plan("rq3", twin.vessel, seed=seed, fidelity=getattr(twin, "fidelity", "robust")).validation_disturbed
    return out


def _check_rule(rule: str, per_hour: float) -> None:
    if rule not in RULES:
        raise ConfigError(f"unknown threshold rule {rule!r}; expected one of {', '.join(RULES)}")
    if not (isinstance(per_hour, (int, float)) and math.isfinite(per_hour) and per_hour >= 0):
        raise ConfigError(f"the false-alarm budget must be a number of episodes per hour >= 0; got {per_hour!r}")


def fit_decisions(twin: DigitalTwin, detectors: tuple[str, ...] = DETECTORS, modes: tuple[str, ...] = ("causal",),
                  seed: int = 0, rule: str = "paper", per_hour: float = 1.0,
                  states: dict[tuple[str, str], dict] | None = None) -> dict[tuple[str, str], Decision]:
    """Every detector's ``Decision`` in every mode under ``rule``, each on its own alarm statistic.
    ``states``: (detector, mode) -> the normal statistics of a scorer that needs them (``SCORERS``,
    ``stored_states``), for the calibrated rule; the paper rule fits them on the training plan."""
    from ..sim.simulate import simulate   # here: scoring with a stored calibration loads no simulator

    _check_rule(rule, per_hour)
    _check_detectors(detectors)
    plan = _plan(twin, seed)
    if rule == "paper":
        data = simulate(plan.train)
    else:
        events = validation_events(twin, seed)
        normal, disturbed = simulate(plan.validation_normal), simulate(events)
        windows = {i: (s.onset(), s.onset() + s.disturbance.duration) for i, s in enumerate(events)}
    out = {}
    for m in modes:
        if rule == "paper":
            shared = twin.forecasts(data, m, plan.train)   # one DTM pass, shared by the detectors of this mode
            for d in detectors:
                out[(d, m)] = Decision("paper", make_detector(d, twin, m).fit(data, shared).threshold_)
            continue
        fn, fd = twin.forecasts(normal, m, plan.validation_normal), twin.forecasts(disturbed, m, events)
        for d in detectors:
            det = make_detector(d, twin, m)
            if det.needs_fit:
                if not states or (d, m) not in states:
                    raise ConfigError(f"{d} needs its normal statistics in {m} mode (stored_states) to be calibrated")
                det.with_state(states[(d, m)])
            out[(d, m)] = tune_calibrated(det.raw_scores(normal, fn), det.raw_scores(disturbed, fd), windows, per_hour)
    return out


def _check_detectors(detectors: tuple[str, ...]) -> None:
    unknown = [d for d in detectors if d not in DETECTORS + SCORERS]
    if unknown:
        raise ConfigError(f"unknown detector {unknown[0]!r}; expected one of {', '.join(DETECTORS + SCORERS)}")


def _key(rule: str, per_hour: float) -> str:
    return "paper" if rule == "paper" else f"calibrated_{per_hour:g}_per_hour"


def _read(folder: Path, sha: str, seed: int) -> dict:
    try:
        saved = json.loads((folder / CALIBRATION_FILE).read_text())
    except (OSError, ValueError):
        return {}
    if (not isinstance(saved, dict) or saved.get("manifest_sha256") != sha or saved.get("seed") != seed
            or saved.get("version") != CALIBRATION_VERSION):
        return {}
    return saved


def _write(folder: Path, saved: dict) -> None:
    tmp = folder / f".{CALIBRATION_FILE}.{os.getpid()}.tmp"
    try:
        tmp.write_text(json.dumps(saved, indent=1))
        os.replace(tmp, folder / CALIBRATION_FILE)
    except OSError as e:
        log.info("calibration of %s not saved: %s", folder, e)
        tmp.unlink(missing_ok=True)


def _open(twin: DigitalTwin, path: str | Path, seed: int) -> tuple[Path, dict]:
    folder = Path(path)
    sha = hashlib.sha256((folder / "manifest.json").read_bytes()).hexdigest()
    saved = _read(folder, sha, seed)
    head = {"manifest_sha256": sha, "seed": seed, "version": CALIBRATION_VERSION}
    return folder, {**head, **{k: v for k, v in saved.items() if k not in head}}


def stored_decisions(twin: DigitalTwin, path: str | Path, modes: tuple[str, ...] = ("causal",), seed: int = 0,
                     rule: str = "calibrated", per_hour: float = 1.0,
                     detectors: tuple[str, ...] = DETECTORS) -> dict[tuple[str, str], Decision]:
    """``fit_decisions`` for ``detectors``, read from (or fitted once into) the twin folder ``path``;
    a detector not stored yet is fitted alone (the stored ones are kept)."""
    _check_rule(rule, per_hour)
    _check_detectors(detectors)
    key = _key(rule, per_hour)
    got: dict[str, dict] = {}               # mode -> detector -> decision (dict), whether saved or not
    for m in modes:
        _, saved = _open(twin, path, seed)
        got[m] = dict(saved.get(key, {}).get(m, {}))
        need = tuple(d for d in detectors if d not in got[m])
        if not need:
            continue
        states = stored_states(twin, path, need, (m,), seed) if rule != "paper" else None   # may write the file
        fitted = {d: dec.to_dict() for (d, _), dec in fit_decisions(twin, need, (m,), seed, rule, per_hour,
                                                                      states).items()}
        got[m].update(fitted)
        folder, saved = _open(twin, path, seed)           # as it is now on disk, then this mode's decisions added
        saved.setdefault(key, {}).setdefault(m, {}).update(fitted)
        _write(folder, saved)
    return {(d, m): Decision.from_dict(rule, got[m][d]) for m in modes for d in detectors}


def stored_states(twin: DigitalTwin, path: str | Path, detectors: tuple[str, ...], modes: tuple[str, ...] = ("causal",),
                  seed: int = 0) -> dict[tuple[str, str], dict]:
    """The normal statistics of the scorers among ``detectors`` that need them (``StepNormalizedDetector``:
    per-step mean and spread; ``InnovationDetector``: innovation covariance), fitted once on the twin's
    normal training plan and kept in the twin's calibration file."""
    _check_detectors(detectors)
    need = [d for d in detectors if make_detector(d, twin).needs_fit]
    if not need:
        return {}
    folder, saved = _open(twin, path, seed)
    kept = saved.setdefault("scorers", {})
    todo = [(d, m) for m in modes for d in need if d not in kept.get(m, {})]
    if todo:
        from ..sim.simulate import simulate

        plan = _plan(twin, seed)
        data = simulate(plan.train)
        for m in dict.fromkeys(m for _, m in todo):
            shared = twin.forecasts(data, m, plan.train)
            for d in (d for d, mm in todo if mm == m):
                kept.setdefault(m, {})[d] = make_detector(d, twin, m).fit(data, shared).state()
        _write(folder, saved)
    return {(d, m): kept[m][d] for m in modes for d in need}


def stored_envelope(twin: DigitalTwin, path: str | Path, seed: int = 0) -> StateEnvelope:
    """The vessel's normal state envelope (``oddit.twin.envelope``) on the twin's training plan, kept
    in the same file."""
    folder, saved = _open(twin, path, seed)
    env = StateEnvelope(twin.vessel)
    got = saved.get("envelope")
    if isinstance(got, dict) and got.get("features") == list(env.features):
        env.lower_, env.upper_ = np.asarray(got["lower"], dtype=float), np.asarray(got["upper"], dtype=float)
        return env
    from ..sim.simulate import simulate

    env.fit(simulate(_plan(twin, seed).train))
    saved["envelope"] = {"features": list(env.features), "q": env.q, "margin": env.margin,
                         "lower": env.lower_.tolist(), "upper": env.upper_.tolist()}
    _write(folder, saved)
    return env
