"""Fitting a twin's calibration (``oddit calibrate``, ``oddit twins --fit-thresholds``): it simulates.

What is fitted, on the twin's own plan (rq1 for a waypoint twin, rq2 for a zigzag one, with the
closed-loop fidelity it was trained on; test missions are never simulated here):

- the normal statistics of the scorers that need them, on the *training* missions;
- every detector's ``paper`` decision (mean + 3 std of its training values), on the training missions;
- every detector's ``calibrated`` decision (threshold and alarm logic for a false-alarm budget per
  hour), on the *validation* missions: the normal ones for the budget, the disturbed ones (sensor noise
  or rudder faults, and current spikes where the vessel sees a current) to choose the alarm logic;
- the state envelope, on the training missions;
- the **recommended** detector: of ``registry.candidates_for(twin.world)`` that apply to the twin, the one with the best
  validation AUROC (the disturbed validation missions' point labels against the normal validation
  missions, all scored 0 there), to 3 decimals, then the best validation event recall at its
  calibrated decision, in causal mode; every candidate's figures are kept beside it.

A twin of a card vessel (``oddit.cards``; one ODDIT does not simulate) is calibrated the same way on
its own logs, kept in its folder by ``oddit.twin.card_twin``: the training split for the statistics,
the validation split for the budget, and the validation missions with sensor faults injected
(``missions.log_events``: GNSS noise of 0.1 ship length, each control reading frozen, each angle control's
reading biased 10 deg) to choose the alarm logic and the recommended detector.  Nothing is simulated.
Where its validation split is too short for the budget, every mission is scored out of fold instead
(``oddit.eval.crossfit``: two more twins, each trained on the other missions) and all are validation.

Everything lands in the twin's ``calibration.json`` (``oddit.detect.calibration``); what is stored
already is kept, so a second run only fits what is new.  What an older ODDIT stored that its scorer no
longer loads (normal statistics without what it now needs: ``NotCalibratedError``) is fitted again, with
that detector's decisions and the recommendation that ranked it.
"""
from __future__ import annotations

import logging
from pathlib import Path
from typing import Callable

import numpy as np

from ..detect import registry as R
from ..detect.checks import reads_current
from ..detect.calibration import (CARD_RECOMMENDATION_RULE, RECOMMENDATION_RULE, RECOMMENDED_PER_HOUR,
                                  TwinCalibration, decision_key, read_calibration, read_file, write_file)
from ..detect.decision import RULES, Decision, tune_calibrated
from ..detect.detector import make_detector
from ..detect.envelope import StateEnvelope
from ..errors import ConfigError, NotCalibratedError
from ..twin import DigitalTwin
from . import metrics as M
from .crossfit import CrossFitted, needs_crossfit
from .missions import _LogMissions, _Missions

__all__ = ["calibrate", "fit_decisions", "validation_figures", "choose", "default_detectors", "validate_rule"]

log = logging.getLogger(__name__)
Progress = Callable[[str], None] | None


def validate_rule(rule: str, per_hour: float) -> None:
    """ConfigError unless ``rule`` is a threshold rule and ``per_hour`` a false-alarm budget."""
    if rule not in RULES:
        raise ConfigError(f"unknown threshold rule {rule!r}; expected one of {', '.join(RULES)}")
    if not (isinstance(per_hour, (int, float)) and not isinstance(per_hour, bool) and np.isfinite(per_hour)
            and per_hour >= 0):
        raise ConfigError(f"the false-alarm budget must be a number of episodes per hour >= 0; got {per_hour!r}")


def default_detectors(twin: DigitalTwin) -> tuple[str, ...]:
    """What ``oddit calibrate`` fits for a twin by default: the paper's four, its world's candidates and
    checks on their own, those that apply to its vessel and manoeuvre; for a twin of the realistic
    world also the model-based baseline (the EKF, RQ4's reference there)."""
    w = twin.world
    names = (*R.PAPER, *R.candidates_for(w, twin.card is not None), *R.checks_for(w, twin.card is not None),
             *(R.MODEL_BASED if w == "realistic" else ()))
    return R.applicable_to(tuple(dict.fromkeys(names)), twin)


def fit_decisions(twin: DigitalTwin, detectors: tuple[str, ...], modes: tuple[str, ...] = ("causal",),
                  seed: int = 0, rule: str = "paper", per_hour: float = 1.0,
                  states: dict[tuple[str, str], dict] | None = None,
                  missions: _Missions | None = None, tail: bool = True) -> dict[tuple[str, str], Decision]:
    """Every detector's ``Decision`` in every mode under ``rule``, each on its own alarm statistic.
    ``states``: (detector, mode) -> the normal statistics of a scorer that needs them, for the
    calibrated rule; the paper rule fits them on the training plan.  ``tail``: the calibrated rule
    extrapolates the tail on validation too short for the budget (``decision.tune_calibrated``)."""
    validate_rule(rule, per_hour)
    data = missions or _Missions(twin, seed)
    out = {}
    for m in modes:
        for d in detectors:
            det = make_detector(d, twin, m)
            if rule == "paper":
                out[(d, m)] = det.fit(data.train, data.forecasts("train", det.scorer.forecast_mode or m)).decision_
                continue
            if det.scorer.needs_state:
                if not states or (d, m) not in states:
                    raise ConfigError(f"{d} needs its normal statistics in {m} mode to be calibrated")
                det.scorer.with_state(states[(d, m)])
            out[(d, m)] = tune_calibrated(data.scored(det, "normal"), data.scored(det, "disturbed"), data.windows,
                                          per_hour, tail=tail)
    return out


def validation_figures(twin: DigitalTwin, calibration: TwinCalibration, detectors: tuple[str, ...],
                       seed: int = 0, missions: _Missions | None = None) -> dict[str, dict]:
    """Per detector, causal mode, its calibrated decision: validation AUROC (the disturbed validation
    missions' point labels, the normal validation missions all 0), event recall (an alarm inside the
    disturbance window), the threshold, and the false-alarm episodes per hour on the normal validation
    missions (which the budget was fitted on: a check of the fit, not a test figure)."""
    data = missions or _Missions(twin, seed)
    windows = data.windows
    out = {}
    for d in detectors:
        det = calibration.detector(d, twin, "causal", "calibrated")
        rn = data.scored(det, "normal")
        dn, join = det.decide(rn), det.decision_.logic.min_gap
        episodes = sum(M.alarm_episodes(g["t"].to_numpy(), g["alarm"].to_numpy(), join)
                       for _, g in dn.groupby("mission"))
        rd = det.decide(data.scored(det, "disturbed"))
        y = np.r_[rd["ood"].to_numpy(), np.zeros(len(rn))]
        hits = sum(np.isfinite(M.detection_delay(g["t"].to_numpy(), g["alarm"].to_numpy(), *windows[m]))
                   for m, g in rd.groupby("mission"))
        out[d] = {"auroc": M.auroc(y, np.r_[rd["score"].to_numpy(), rn["score"].to_numpy()]),
                  "recall": hits / len(windows), "threshold": det.threshold_,
                  "false_alarms_per_hour": episodes / max(len(rn) / 3600.0, 1e-9)}
    return out


def choose(figures: dict[str, dict], card: bool = False) -> str:
    """The recommended detector among ``figures`` (in candidate order): ``RECOMMENDATION_RULE``, or for a
    card vessel's twin ``CARD_RECOMMENDATION_RULE`` (recall first, among the candidates that rank
    better than chance; none does: the paper's ODDIT)."""
    if card:
        better = [d for d in figures if figures[d]["auroc"] > 0.5]
        if not better:
            return R.ODDIT if R.ODDIT in figures else next(iter(figures))
        return max(better, key=lambda d: (figures[d]["recall"], round(figures[d]["auroc"], 3)))
    return max(figures, key=lambda d: (round(figures[d]["auroc"], 3), figures[d]["recall"]))


def calibrate(twin: DigitalTwin, folder: str | Path, detectors: tuple[str, ...] | None = None,
              modes: tuple[str, ...] = ("causal", "recorded"), rules: tuple[str, ...] = RULES,
              per_hour: float = 1.0, seed: int = 0, recommend: bool = True,
              progress: Progress = None, tail: bool = True, crossfit: bool | None = None) -> TwinCalibration:
    """Fit what the twin folder's calibration lacks (see the module docstring) and write it: the
    normal statistics, both rules' decisions of ``detectors`` (default ``default_detectors``; with
    ``recommend`` the candidates too) in ``modes``, the envelope, and (``recommend``) the recommended
    detector.  ``tail=False``: the calibrated thresholds stay empirical on validation too short for the
    budget (the rule before the tail; ``decision.tune_calibrated``).  ``crossfit`` (a card twin; None:
    where its validation split is too short for the budget): the calibrated rule and the recommendation
    are fitted on every mission scored out of fold (``oddit.eval.crossfit``).  Returns the calibration of
    those detectors as ``read_calibration`` gives it."""
    folder = Path(folder)
    for r in rules:
        validate_rule(r, per_hour)
    names = default_detectors(twin) if detectors is None else R.expand(detectors)
    left = [why for n in names if (why := R.unavailable_why(n, twin.vessel, twin.maneuver, reads_current(twin)))]
    if left:
        raise ConfigError("; ".join(left))
    candidates = R.applicable_to(R.candidates_for(twin.world, twin.card is not None), twin)
    say = progress or (lambda text: log.info("%s: %s", folder.name, text))
    if crossfit and twin.card is None:
        raise ConfigError(f"cross-fitting is for a card vessel's twin (calibrated on its own logs); {folder.name} is "
                          "calibrated on its simulated validation missions")
    data = _Missions(twin, seed) if twin.card is None else _log_missions(twin, folder, seed, crossfit, say)
    saved = read_file(folder, seed)
    basis = data.describe()
    stale = [k for k in saved if k.startswith("calibrated_") or k == "recommended"]
    budgets: tuple[float, ...] = ()
    if saved.get("validation_basis", {"folds": 1}) != basis and stale:
        # fitted on other validation missions: every calibrated decision stored and the recommendation, again
        say("the validation missions changed (cross-fitting on or off, more normal missions): the calibrated "
            "decisions and the recommendation fitted again")
        again = {(d, m) for k in stale if k != "recommended" for m, ds in saved[k].items() for d in ds}
        names = tuple(dict.fromkeys((*names, *sorted(d for d, _ in again))))
        modes = tuple(dict.fromkeys((*modes, *sorted(m for _, m in again))))
        budgets = tuple(float(k.removeprefix("calibrated_").removesuffix("_per_hour")) for k in stale
                        if k.startswith("calibrated_"))
        rules = tuple(dict.fromkeys(("calibrated", *rules)))
        recommend = recommend or "recommended" in saved
        for key in stale:
            saved.pop(key)
    saved["validation_basis"] = basis
    if recommend:                         # the recommendation is chosen on the candidates' causal calibrated decisions
        names, modes = tuple(dict.fromkeys((*names, *candidates))), tuple(dict.fromkeys(("causal", *modes)))
        rules = tuple(dict.fromkeys(("calibrated", *rules)))
    dropped = _drop_stale(twin, saved)
    if dropped:
        say(f"normal statistics of an older ODDIT fitted again, with their decisions: {', '.join(dropped)}")
    kept = saved.setdefault("scorers", {})
    need = [(d, m) for m in modes for d in names if make_detector(d, twin, m).scorer.needs_state
            and d not in kept.get(m, {})]
    if need:
        say(f"normal statistics of {len(need)} scorer(s) on the training missions")
        for d, m in need:
            det = make_detector(d, twin, m)
            kept.setdefault(m, {})[d] = det.scorer.fit(data.train, data.forecasts("train", det.scorer.forecast_mode
                                                                                 or m)).state()
        write_file(folder, saved)
    states = {(d, m): kept[m][d] for m in kept for d in kept[m]}
    fits = [(rule, per_hour, names, modes) for rule in rules]
    fits += [("calibrated", b, names, modes) for b in budgets if b != per_hour]   # the other budgets stored
    if recommend and per_hour != RECOMMENDED_PER_HOUR:    # the recommendation's own budget, whatever was asked
        fits.append(("calibrated", RECOMMENDED_PER_HOUR, candidates, ("causal",)))
    for rule, budget, fit_names, fit_modes in fits:
        stored = saved.setdefault(decision_key(rule, budget), {})
        for m in fit_modes:
            todo = tuple(d for d in fit_names if d not in stored.get(m, {}))
            if not todo:
                continue
            say(f"{rule} decisions of {len(todo)} detector(s) in {m} mode" +
                ("" if rule == "paper" else f" ({budget:g} false alarm(s) per hour)"))
            got = fit_decisions(twin, todo, (m,), seed, rule, budget, states, data, tail)
            stored.setdefault(m, {}).update({d: dec.to_dict() for (d, _), dec in got.items()})
            write_file(folder, saved)
    env = StateEnvelope.of(twin)
    if not (isinstance(saved.get("envelope"), dict) and saved["envelope"].get("features") == list(env.features)):
        say("state envelope on the training missions")
        env.fit(data.train)
        saved["envelope"] = {"features": list(env.features), "q": env.q, "margin": env.margin,
                             "lower": env.lower_.tolist(), "upper": env.upper_.tolist()}
        write_file(folder, saved)
    if recommend:
        rec = saved.get("recommended") or {}
        if rec.get("candidates") != list(candidates) or rec.get("per_hour") != RECOMMENDED_PER_HOUR:
            say(f"the recommended detector among {len(candidates)} candidates, on the validation missions")
            cal = read_calibration(twin, folder, ("causal",), ("calibrated",), RECOMMENDED_PER_HOUR, seed, candidates)
            figures = validation_figures(twin, cal, candidates, seed, data)
            card = twin.card is not None
            saved["recommended"] = {"detector": choose(figures, card), "mode": "causal", "rule": "calibrated",
                                    "per_hour": RECOMMENDED_PER_HOUR,
                                    "chosen_by": CARD_RECOMMENDATION_RULE if card else RECOMMENDATION_RULE,
                                    "candidates": list(candidates), "validation": figures,
                                    "validation_normal_hours": round(data.normal_hours, 3),
                                    "validation_events": len(data.events)}
            write_file(folder, saved)
    return read_calibration(twin, folder, tuple(modes), tuple(rules), per_hour, seed, names)


def _drop_stale(twin: DigitalTwin, saved: dict) -> list[str]:
    """Drop from ``saved`` (a calibration file's content) the normal statistics its scorers no longer load
    (``with_state`` raises ``NotCalibratedError``), and the decisions of every detector whose statistics
    were dropped or are missing though it needs them, in that mode, under every rule, and the recommendation
    where one of them was a candidate.  Returns the dropped ``detector (mode)``s."""
    kept = saved.get("scorers", {})
    rules = [k for k in saved if k == "paper" or k.startswith("calibrated_")]
    stored = {(d, m) for k in rules for m, ds in saved[k].items() for d in ds} | {(d, m) for m in kept for d in kept[m]}
    stale = []
    for d, m in sorted(stored, key=lambda x: (x[1], x[0])):
        try:
            scorer = make_detector(d, twin, m).scorer
        except ConfigError:
            continue                       # a detector this twin cannot run: left for the reader to refuse
        if not scorer.needs_state:
            continue
        try:
            scorer.with_state(kept[m][d])
        except (KeyError, NotCalibratedError):     # decisions without their statistics, or statistics of old
            stale.append((d, m))
    for d, m in stale:
        kept.get(m, {}).pop(d, None)
        for k in rules:
            saved[k].get(m, {}).pop(d, None)
    rec = saved.get("recommended")
    if isinstance(rec, dict) and any(m == rec.get("mode", "causal") and d in rec.get("candidates", ()) for d, m in stale):
        saved.pop("recommended")
    return [f"{d} ({m})" for d, m in stale]


def _log_missions(twin: DigitalTwin, folder: Path, seed: int, crossfit: bool | None, say) -> _LogMissions:
    """A card twin's calibration missions: its kept splits, cross-fitted where ``crossfit`` says (None:
    where the validation split is too short for the budget; ``oddit.eval.crossfit``)."""
    data = _LogMissions(twin, folder, seed)
    if crossfit or (crossfit is None and needs_crossfit(data.normal, RECOMMENDED_PER_HOUR)):
        say("validation too short for the budget: every mission scored out of fold (cross-fitted)")
        return CrossFitted(twin, folder, seed, say)
    return data
