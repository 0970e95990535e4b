"""The ``standard`` profile's search: Optuna over the twin's hyper-parameters, on validation only.

Each trial trains a twin on the plan's training missions with sampled hyper-parameters (ReLiNet
hidden size and layers, learning rate, the two phases' epochs, window stride, the autoencoder's
layout and its epochs, and whether a causal forecaster trains on held or logged controls) and
scores it on the plan's *validation* missions (normal and disturbed; the test missions are never
read): the objective is ODDIT's AUROC against the point labels there, in the chosen
future-controls mode.  A trial whose training would pass the time budget (30 min: the
standard profile's limit on this 2-core machine) is stopped and pruned.  The study lives in an
Optuna journal file, so a search stopped at any point resumes where it was, and every trial (its
parameters, value, training seconds, state) stays on record.
"""
from __future__ import annotations

import json
import time
from dataclasses import asdict
from datetime import datetime, timezone
from pathlib import Path
from typing import Callable

import numpy as np

from ..errors import ConfigError
from ..twin import profiles as _profiles
from ..twin.profiles import TRAIN_CONTROLS, Profile

__all__ = ["search", "starting_points", "START_FROM", "profile_from", "write_standard", "validation_auroc",
           "quick_baseline", "BUDGET_S", "AE_LAYOUTS"]

BUDGET_S = 30 * 60           # the standard profile's training budget per twin on this machine [s]
AE_LAYOUTS = {"64-32-16-8": (64, 32, 16, 8), "32-16-8": (32, 16, 8), "128-64-32-16": (128, 64, 32, 16),
              "64-32-16": (64, 32, 16)}


class _OverBudget(Exception):
    pass


def profile_from(params: dict) -> Profile:
    """The Profile of a trial's parameters (batch sizes and the autoencoder's learning rate as quick's)."""
    return Profile("standard", hidden=int(params["hidden"]), layers=int(params["layers"]), lr=float(params["lr"]),
                   batch=128, epochs_init=int(params["epochs_init"]), epochs_pred=int(params["epochs_pred"]),
                   stride=int(params["stride"]), epochs_ae=int(params["epochs_ae"]), lr_ae=0.002, batch_ae=256,
                   ae_widths=AE_LAYOUTS[params["ae_layout"]], train_controls=params.get("train_controls", "held"))


def _suggest(trial) -> dict:
    return {"hidden": trial.suggest_categorical("hidden", [32, 64, 96, 128]),
            "layers": trial.suggest_int("layers", 1, 2),
            "lr": trial.suggest_float("lr", 5e-4, 5e-3, log=True),
            "epochs_init": trial.suggest_int("epochs_init", 10, 60, step=10),
            "epochs_pred": trial.suggest_int("epochs_pred", 20, 160, step=20),
            "stride": trial.suggest_categorical("stride", [3, 5, 10, 20]),
            "epochs_ae": trial.suggest_int("epochs_ae", 20, 60, step=10),
            "ae_layout": trial.suggest_categorical("ae_layout", list(AE_LAYOUTS)),
            "train_controls": trial.suggest_categorical("train_controls", list(TRAIN_CONTROLS))}


def _data(vessel: str, maneuver: str, current: str, seed: int):
    """Training and validation missions of the twin's plan (with their scenarios, for plan mode)."""
    from .missions import validation_events
    from ..sim.scenario import make_plan
    from ..sim.simulate import simulate
    from ..twin import DigitalTwin

    plan = make_plan("rq2" if maneuver == "zigzag" else "rq1", vessel, seed=seed)
    probe = DigitalTwin(vessel, maneuver, current=current)
    events = validation_events(probe, seed)
    normal = plan.validation_normal
    return (simulate(plan.train), plan.train), (simulate(normal), normal), (simulate(events), events)


def _objective(trial, vessel, maneuver, mode, current, seed, data, budget_s, space):
    import optuna

    from ..twin import DigitalTwin

    params = space(trial)
    trial.set_user_attr("params", params)          # every hyper-parameter, the fixed ones too
    (train, train_sc), (normal, normal_sc), (dist, dist_sc) = data
    started = time.perf_counter()

    def progress(done, total):
        spent = time.perf_counter() - started
        if done and spent / done * total > 1.1 * budget_s:      # this trial's training would pass the budget
            raise _OverBudget

    twin = DigitalTwin(vessel, maneuver, profile=profile_from(params), future_controls=mode, seed=seed,
                       current=current)
    try:
        twin.fit(train, progress=progress, plans=train_sc)
    except _OverBudget:
        trial.set_user_attr("fit_seconds", round(time.perf_counter() - started, 1))
        raise optuna.TrialPruned(f"training would take more than {budget_s / 60:.0f} min") from None
    trial.set_user_attr("fit_seconds", twin.metrics_["fit_seconds"])
    value = validation_auroc(twin, data, mode)
    trial.set_user_attr("validation_auroc", value)
    return value


def validation_auroc(twin, data, mode: str) -> float:
    """ODDIT's AUROC of ``twin`` on the validation missions of ``data`` (``_data``: normal ones score 0
    labels, the disturbed ones their point labels), the search's objective."""
    from ..detect.registry import ODDIT, make_scorer
    from . import metrics as M

    _, (normal, normal_sc), (dist, dist_sc) = data
    oddit = make_scorer(ODDIT, twin, mode)
    s = [oddit.score(d, twin.forecasts(d, mode, sc) if mode == "plan" else None)
         for d, sc in ((normal, normal_sc), (dist, dist_sc))]
    y = np.r_[np.zeros(len(s[0])), s[1]["ood"].to_numpy()]
    return M.auroc(y, np.r_[s[0]["score"].to_numpy(), s[1]["score"].to_numpy()])


def quick_baseline(vessel: str, maneuver: str, mode: str = "causal", current: str = "observed",
                   seed: int = 0) -> float | None:
    """The installed quick twin's validation AUROC, the same objective on the same missions (None when
    no such twin is installed): a standard profile is shipped only if it beats this."""
    from ..twin import DigitalTwin
    from ..twin.installed import profile_twins

    folder = profile_twins("quick").get(f"{vessel}-{maneuver}" + ("" if current == "observed" else f"-{current}"))
    if folder is None:
        return None
    twin = DigitalTwin.load(folder)
    if twin.future_controls != mode and mode == "plan":
        return None                  # a plan search has no installed plan twin to compare with
    return validation_auroc(twin, _data(vessel, maneuver, current, seed), mode)


START_FROM = ("quick", "best", "standard")


def _params_of(p: Profile) -> dict:
    """A profile as the search's parameters, less ``train_controls`` (the inverse of ``profile_from``)."""
    layout = next((k for k, v in AE_LAYOUTS.items() if tuple(v) == tuple(p.ae_widths)), None)
    if layout is None:
        raise ConfigError(f"autoencoder layout {'-'.join(map(str, p.ae_widths))} is not in the search space; "
                          f"expected one of {', '.join(AE_LAYOUTS)}")
    return {"hidden": p.hidden, "layers": p.layers, "lr": p.lr, "epochs_init": p.epochs_init,
            "epochs_pred": p.epochs_pred, "stride": p.stride, "epochs_ae": p.epochs_ae, "ae_layout": layout}


def starting_points(study, start_from: str, twin: str | None = None) -> list[dict]:
    """The trials ``--start-from`` adds: quick's values, the study's best trial's, or the twin's recorded
    standard profile's (``standard``: a new study, e.g. on a fresh clone, whose journal is not here, starts
    from what is shipped), once with each ``train_controls``, less those the study has finished or has
    waiting (a trial from before the choice was searched trained on held controls); a pruned one is
    tried again (the time budget is wall time, so a loaded machine prunes what a quiet one finishes)."""
    import optuna

    if start_from not in START_FROM:
        raise ConfigError(f"unknown start {start_from!r}; expected one of {', '.join(START_FROM)}")
    if start_from == "quick":
        base = _params_of(_profiles.PROFILES["quick"])
    elif start_from == "standard":
        recorded = _profiles.standard_profiles()
        if twin not in recorded:
            raise ConfigError(f"--start-from standard: no standard profile is recorded for {twin} in "
                              f"{_profiles.STANDARD_FILE.name} (recorded: {', '.join(sorted(recorded)) or 'none'}); "
                              "start from quick instead")
        base = _params_of(recorded[twin])
    else:
        done = [t for t in study.trials if t.value is not None]
        if not done:
            raise ConfigError(f"--start-from best: study {study.study_name!r} has no finished trial yet")
        base = dict(max(done, key=lambda t: t.value).params)
        base.pop("train_controls", None)
    keep = (optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.WAITING, optuna.trial.TrialState.RUNNING)
    had = [{"train_controls": "held", **(t.params or t.system_attrs.get("fixed_params", {}))}   # waiting: enqueued
           for t in study.trials if t.state in keep]
    return [p for p in ({**base, "train_controls": c} for c in TRAIN_CONTROLS) if p not in had]


def search(vessel: str, maneuver: str, study_path: str | Path, *, mode: str = "causal", current: str = "observed",
           trials: int = 20, timeout_s: float | None = None, seed: int = 0, budget_s: float = BUDGET_S,
           progress: Callable[[int, int], None] | None = None, space: Callable | None = None,
           start_from: str | None = None):
    """Run (or resume) the search in the journal file ``study_path``; returns the Optuna study.

    ``trials``: how many trials the study should have in the end (finished ones count); the
    sampler is seeded (TPE, ``seed``), so a search resumed continues the same sequence of choices.
    ``space``: trial -> parameters, instead of the standard search space (tests use a tiny one).
    ``start_from``: "quick", "best" or "standard": run ``starting_points`` first (they count among ``trials``).
    """
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    from ..vessels import get_vessel

    v = get_vessel(vessel)
    if maneuver not in v.maneuvers:
        raise ConfigError(f"vessel {vessel!r} does not support maneuver {maneuver!r}; expected one of "
                          f"{', '.join(v.maneuvers)}")
    if mode == "plan":
        from ..twin.plan import check_plan_pilot
        check_plan_pilot(vessel, maneuver)
    twin = f"{vessel}-{maneuver}" + ("" if current == "observed" else f"-{current}")
    name = f"{twin}-{mode}"
    Path(study_path).parent.mkdir(parents=True, exist_ok=True)
    storage = JournalStorage(JournalFileBackend(str(study_path)))
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    study = optuna.create_study(study_name=name, storage=storage, direction="maximize", load_if_exists=True,
                                sampler=optuna.samplers.TPESampler(seed=seed, n_startup_trials=5))
    if start_from is not None:
        for p in starting_points(study, start_from, twin):
            study.enqueue_trial(p)
    done = len([t for t in study.trials if t.state.is_finished()])
    todo = max(0, trials - done)
    if todo:
        data = _data(vessel, maneuver, current, seed)
        cb = [lambda st, tr: progress(len([t for t in st.trials if t.state.is_finished()]), trials)] if progress else []
        study.optimize(lambda t: _objective(t, vessel, maneuver, mode, current, seed, data, budget_s, space or _suggest),
                       n_trials=todo, timeout=timeout_s, callbacks=cb, catch=())
    return study


def trials_table(study) -> list[dict]:
    """Every trial of the study: number, state, value (validation AUROC), training seconds, parameters."""
    return [{"number": t.number, "state": t.state.name, "value": t.value,
             "fit_seconds": t.user_attrs.get("fit_seconds"), **t.params} for t in study.trials]


def write_standard(twin: str, study, path: Path | None = None, baseline: float | None = None,
                   seed: int = 0) -> tuple[dict, bool]:
    """Record the study's best trial as ``twin``'s standard profile (with what it was chosen on), unless
    the profile recorded already scored higher on the same validation missions (the same ``seed``):
    another study's, e.g. one whose journal is not on this machine.  Returns the entry now recorded and
    whether it is this study's."""
    path = path or _profiles.STANDARD_FILE
    best = study.best_trial
    saved = json.loads(path.read_text()) if path.exists() else {}
    old = saved.get(twin)
    if old is not None and old.get("seed", 0) == seed and old["validation_auroc"] > best.value:
        return old, False
    entry = {"profile": asdict(profile_from(best.user_attrs.get("params", best.params))), "validation_auroc": best.value,
             "quick_validation_auroc": baseline, "fit_seconds": best.user_attrs.get("fit_seconds"),
             "study": study.study_name, "trials": len(study.trials), "seed": seed,
             "searched": datetime.now(timezone.utc).isoformat(timespec="seconds")}
    entry["profile"]["ae_widths"] = list(entry["profile"]["ae_widths"])
    saved[twin] = entry
    path.write_text(json.dumps(saved, indent=1, sort_keys=True) + "\n")
    return entry, True
