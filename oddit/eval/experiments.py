"""Experiments: the paper's RQ plans and custom sweeps, run in parallel, stored, resumable.

A run of an experiment = one test mission simulated once (plus its clean twin for false alarms),
scored by every chosen detector in every chosen future-controls mode.  Workers (a local process
pool, or an existing Dask cluster) compute missions; the calling process alone writes the store,
one transaction per mission, so a killed sweep resumes without recomputing or losing a mission.
"""
from __future__ import annotations

import concurrent.futures as cf
import hashlib
import json
import logging
import multiprocessing as mp
import os
import threading
from dataclasses import asdict, dataclass, field, replace
from datetime import datetime, timezone
from functools import lru_cache
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from . import metrics as M
from ..twin.detectors import DETECTORS, make_detector
from ..errors import ConfigError
from ..sim.scenario import KINDS, PLANS, Disturbance, Scenario, make_plan
from ..sim.simulate import simulate
from .store import RunRecord, Store
from ..twin import DigitalTwin
from ..twin.installed import default_twin_path
from ..twin.thresholds import RULES, calibrated_threshold
from ..twin.windows import FUTURE_CONTROLS
from ..vessels import get_vessel

__all__ = ["ExperimentSpec", "Task", "plan_tasks", "run_experiment", "run_task", "score_mission", "fit_thresholds",
           "stored_thresholds", "plan_vessels", "EXPERIMENT_PLANS", "SWEEP_PARAMETERS"]

log = logging.getLogger(__name__)
EXPERIMENT_PLANS = (*PLANS, "rq4", "sweep")
SWEEP_PARAMETERS = ("magnitude", "onset", "Vc")
Progress = Callable[[int, int], None] | None


@dataclass(frozen=True)
class ExperimentSpec:
    """What to run.

    plan : rq1 | rq2 | rq3 | rq4 (= rq1-rq3 of each vessel) | sweep
    vessels : vessels (default: every vessel the plan supports)
    detectors, modes : detector names and future-controls modes to score with
    n_test, zigzag_tests : test paths per vessel (rq1/rq3) and fault runs per (delta, extreme) (rq2)
    twins : "vessel-maneuver" -> twin folder (default: the shipped twins)
    sweep : {"vessel", "maneuver", "disturbance", "parameter" (magnitude|onset|Vc), "values", "n_paths",
             "magnitude" (when the parameter is not the magnitude)}
    """

    name: str
    plan: str
    vessels: tuple[str, ...] = ()
    detectors: tuple[str, ...] = DETECTORS
    modes: tuple[str, ...] = ("causal",)
    seed: int = 0
    n_test: int = 10
    zigzag_tests: int = 3
    twins: dict[str, str] = field(default_factory=dict)
    sweep: dict | None = None

    def validate(self) -> None:
        if self.plan not in EXPERIMENT_PLANS:
            raise ConfigError(f"unknown plan {self.plan!r}; expected one of {', '.join(EXPERIMENT_PLANS)}")
        for d in self.detectors:
            if d not in DETECTORS:
                raise ConfigError(f"unknown detector {d!r}; expected one of {', '.join(DETECTORS)}")
        for m in self.modes:
            if m not in FUTURE_CONTROLS:
                raise ConfigError(f"unknown future-controls mode {m!r}; expected one of {', '.join(FUTURE_CONTROLS)}")
        for v in self.vessels:
            get_vessel(v)
        if self.plan == "sweep":
            sw = self.sweep or {}
            if sw.get("parameter") not in SWEEP_PARAMETERS:
                raise ConfigError(f"sweep parameter must be one of {', '.join(SWEEP_PARAMETERS)}; "
                                  f"got {sw.get('parameter')!r}")
            if not sw.get("values"):
                raise ConfigError("a sweep needs a non-empty list of values")

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "ExperimentSpec":
        d = dict(d)
        for k in ("vessels", "detectors", "modes"):
            d[k] = tuple(d.get(k, ()))
        return cls(**d)


@dataclass(frozen=True)
class Task:
    """One test mission of an experiment (index = its ``mission`` number in the store)."""

    index: int
    plan: str
    scenario: dict
    twin: str
    magnitude: float        # the group value in natural units: sigma [m], angle [deg], Vc [m/s], sweep value


def _plans_for(vessel: str, plan: str) -> list[str]:
    v = get_vessel(vessel)
    if plan != "rq4":
        return [plan]
    out = []
    if "waypoint" in v.maneuvers:
        out.append("rq1")
    if "zigzag" in v.maneuvers:
        out.append("rq2")
    if v.supports_current:
        out.append("rq3")
    return out


def plan_vessels(plan: str) -> tuple[str, ...]:
    """Vessels a plan can run on (rq4: every vessel; it takes each one's rq1-rq3 that apply)."""
    from ..vessels import VESSELS

    ok = []
    for name, v in sorted(VESSELS.items()):
        if (plan in ("rq1", "rq3") and "waypoint" not in v.maneuvers) or (plan == "rq3" and not v.supports_current) \
                or (plan == "rq2" and "zigzag" not in v.maneuvers):
            continue
        ok.append(name)
    return tuple(ok)


def _twin_for(spec: ExperimentSpec, vessel: str, maneuver: str) -> str:
    key = f"{vessel}-{maneuver}"
    return spec.twins.get(key) or str(default_twin_path(vessel, maneuver))


def plan_tasks(spec: ExperimentSpec) -> list[Task]:
    """The experiment's missions in a fixed order (the same spec always gives the same tasks)."""
    spec.validate()
    tasks: list[Task] = []
    if spec.plan == "sweep":
        sw = spec.sweep
        vessel, maneuver, kind = sw["vessel"], sw.get("maneuver", "waypoint"), sw.get("disturbance", "sensor")
        base = make_plan("rq2" if maneuver == "zigzag" else "rq1", vessel, seed=spec.seed,
                         n_test=int(sw.get("n_paths", 3)), zigzag_tests=1)
        paths = base.test[:: len(base.test) // int(sw.get("n_paths", 3)) or 1][: int(sw.get("n_paths", 3))]
        for value in sw["values"]:
            for j, sc in enumerate(paths):
                spec_m = KINDS[kind].magnitude
                mag = float(sw.get("magnitude", value if sw["parameter"] == "magnitude" else spec_m.default))
                mag_si = spec_m.to_si(mag)
                onset = float(value) if sw["parameter"] == "onset" else None
                kw = {"Vc": float(value)} if sw["parameter"] == "Vc" else {}
                s = replace(sc, disturbance=Disturbance(kind, mag_si, onset=onset), seed=sc.seed + j, **kw)
                tasks.append(Task(len(tasks), "sweep", s.to_dict(), _twin_for(spec, vessel, maneuver), float(value)))
        return tasks
    for vessel in spec.vessels or plan_vessels(spec.plan):
        for plan in _plans_for(vessel, spec.plan):
            p = make_plan(plan, vessel, seed=spec.seed, n_test=spec.n_test, zigzag_tests=spec.zigzag_tests)
            maneuver = "zigzag" if plan == "rq2" else "waypoint"
            for sc in p.test:
                d = sc.disturbance
                mag = KINDS[d.kind].magnitude.from_si(d.magnitude)
                tasks.append(Task(len(tasks), plan, sc.to_dict(), _twin_for(spec, vessel, maneuver), round(mag, 6)))
    return tasks


# ---------------------------------------------------------------- worker side
def _init_worker() -> None:
    """One torch thread per worker process: the pool already uses every core."""
    import torch

    torch.set_num_threads(1)


@lru_cache(maxsize=16)
def _load_twin(path: str) -> DigitalTwin:
    return DigitalTwin.load(path)


def run_task(task: Task, detectors: tuple[str, ...], modes: tuple[str, ...],
             thresholds: dict[tuple[str, str], float]) -> list[RunRecord]:
    """Simulate one mission (and its clean version), score it with every detector and mode."""
    started = datetime.now(timezone.utc)
    sc = Scenario.from_dict(task.scenario)
    data = simulate([sc, replace(sc, disturbance=Disturbance())])
    mission = data[data.mission == 0].reset_index(drop=True)
    clean = data[data.mission == 1].assign(mission=0).reset_index(drop=True)
    mission.attrs["vessel"] = clean.attrs["vessel"] = sc.vessel
    return score_mission(_load_twin(task.twin), sc, mission, clean, detectors, modes, thresholds,
                         twin_path=task.twin, mission_index=task.index, magnitude=task.magnitude, started=started)


def score_mission(twin: DigitalTwin, sc: Scenario, mission: pd.DataFrame, clean: pd.DataFrame,
                  detectors: tuple[str, ...], modes: tuple[str, ...], thresholds: dict[tuple[str, str], float], *,
                  twin_path: str, mission_index: int = 0, magnitude: float | None = None,
                  started: datetime | None = None) -> list[RunRecord]:
    """Score a simulated mission (and its undisturbed twin ``clean``, for false alarms per hour) with
    every detector in every mode; one RunRecord each with metrics, the event and (ODDIT) the trace."""
    started = started or datetime.now(timezone.utc)
    if magnitude is None:
        d = sc.disturbance
        magnitude = round(KINDS[d.kind].magnitude.from_si(d.magnitude) if d.kind != "none" else 0.0, 6)
    onset = sc.onset()
    end = onset + sc.disturbance.duration
    records = []
    for mode in modes:
        scored = {}
        shared = (twin.forecasts(mission, mode), twin.forecasts(clean, mode))   # one DTM pass per frame
        for name in detectors:
            det = make_detector(name, twin, mode)
            det.threshold_ = thresholds[(name, mode)]
            scored[name] = (det.score(mission, shared[0]), det.score(clean, shared[1]))
        ref = scored.get("reactive")
        for name, (s, c) in scored.items():
            y, score = s["ood"].to_numpy(), s["score"].to_numpy()
            ev = M.event_metrics(s["t"], s["alarm"], onset, end,
                                 *((ref[0]["t"], ref[0]["alarm"]) if ref is not None else (None, None)))
            metrics = {"auroc": M.auroc(y, score), "tnr_at_tpr95": M.tnr_at_tpr(y, score),
                       "n_rows": len(s), "n_correct": int((s["alarm"].to_numpy() == y).sum()),
                       "n_ood": int(y.sum()), "detected": float(ev["detected"]), "delay": ev["delay"],
                       "false_alarms_per_hour": M.false_alarms_per_hour(c["t"], c["alarm"]),
                       "false_alarms_before_onset": ev["false_alarms_before_onset"]}
            if "lead" in ev:
                metrics["lead"] = ev["lead"]
            trace = None
            if name == "oddit":
                pos = mission.set_index("t").reindex(s["t"])
                trace = s[["t", "score", "threshold", "alarm", "ood"]].assign(
                    **{c: pos[c].to_numpy() if c in pos else np.nan for c in ("x", "y", "z", "psi")})
            records.append(RunRecord(
                None, mission_index, sc.vessel, sc.maneuver, sc.disturbance.kind, magnitude, name, mode,
                twin_path, twin.manifest()["profile"]["name"], sc.seed, sc.to_dict(), metrics,
                [ev], trace, started, datetime.now(timezone.utc)))
    return records


def fit_thresholds(twin: DigitalTwin, detectors: tuple[str, ...] = DETECTORS, modes: tuple[str, ...] = ("causal",),
                   seed: int = 0, rule: str = "paper", per_hour: float = 1.0) -> dict[tuple[str, str], float]:
    """Every detector's threshold in every mode under ``rule`` (``oddit.twin.thresholds``): ``paper`` on
    the twin's normal training plan (``seed``), ``calibrated`` on that plan's validation normal missions
    for ``per_hour`` false-alarm episodes per hour, on each detector's own alarm statistic."""
    if rule not in RULES:
        raise ConfigError(f"unknown threshold rule {rule!r}; expected one of {', '.join(RULES)}")
    plan = make_plan("rq2" if twin.maneuver == "zigzag" else "rq1", twin.vessel, seed=seed)
    data = simulate(plan.train if rule == "paper" else plan.validation_normal)
    out = {}
    for m in modes:
        shared = twin.forecasts(data, m)       # one DTM pass, shared by the detectors of this mode
        for d in detectors:
            det = make_detector(d, twin, m)
            out[(d, m)] = (det.fit(data, shared).threshold_ if rule == "paper"
                           else calibrated_threshold(det.raw_scores(data, shared), per_hour))
    return out


THRESHOLDS_FILE = "thresholds.json"
THRESHOLD_RULES_VERSION = 3     # bump when a threshold rule changes (2: DTM-E per state; 3: calibrated from above)


def stored_thresholds(twin: DigitalTwin, path: str | Path, modes: tuple[str, ...] = ("causal",),
                      seed: int = 0, rule: str = "paper", per_hour: float = 1.0) -> dict[tuple[str, str], float]:
    """``fit_thresholds`` for every detector under ``rule``, kept beside the twin (``thresholds.json``:
    the paper rule under "thresholds", each calibrated budget under its own key).

    Fitting means simulating and scoring the twin's whole training plan (seconds, and a few hundred
    MB at its peak), so the app does it once per twin, not once per process.  The file is tied to
    the twin's manifest (its SHA-256), the seed and THRESHOLD_RULES_VERSION; anything else is refitted.  A folder that
    cannot be written only loses the saving."""
    folder = Path(path)
    sha = hashlib.sha256((folder / "manifest.json").read_bytes()).hexdigest()
    try:
        saved = json.loads((folder / THRESHOLDS_FILE).read_text())
        saved = saved if isinstance(saved, dict) else {}
        if (saved.get("manifest_sha256") != sha or saved.get("seed") != seed
                or saved.get("rules_version") != THRESHOLD_RULES_VERSION):
            saved = {}
    except (OSError, ValueError):
        saved = {}
    key = "thresholds" if rule == "paper" else f"calibrated_{per_hour:g}_per_hour"
    by_mode = saved.setdefault(key, {})
    missing = tuple(m for m in modes if set(by_mode.get(m, {})) != set(DETECTORS))
    if missing:
        fitted = fit_thresholds(twin, DETECTORS, missing, seed, rule, per_hour)
        for (d, m), v in fitted.items():
            by_mode.setdefault(m, {})[d] = float(v)
        tmp = folder / f".{THRESHOLDS_FILE}.{os.getpid()}.tmp"
        try:
            head = {"manifest_sha256": sha, "seed": seed, "rules_version": THRESHOLD_RULES_VERSION}
            tmp.write_text(json.dumps({**head, **{k: v for k, v in saved.items() if k not in head}}, indent=1))
            os.replace(tmp, folder / THRESHOLDS_FILE)
        except OSError as e:
            log.info("thresholds of %s not saved: %s", folder, e)
            tmp.unlink(missing_ok=True)
    return {(d, m): by_mode[m][d] for m in modes for d in DETECTORS}


# ---------------------------------------------------------------- driver
def _thresholds(spec: ExperimentSpec, tasks: list[Task]) -> dict[str, dict[tuple[str, str], float]]:
    """Per twin of the tasks: every detector's threshold in every mode."""
    return {tw: fit_thresholds(_load_twin(tw), spec.detectors, spec.modes, spec.seed)
            for tw in sorted({t.twin for t in tasks})}


def run_experiment(spec: ExperimentSpec | None = None, store: Store | None = None, *, resume: int | None = None,
                   workers: int | None = None, cluster: str | None = None, progress: Progress = None,
                   cancel: threading.Event | None = None) -> int:
    """Run (or resume) an experiment into ``store``; returns its experiment_id.

    workers : local processes (default: CPU count); ``cluster`` : address of an existing Dask
    scheduler (dask.distributed), used instead of the local pool.  ``cancel`` stops submitting and
    returns once running missions are stored; finished missions are never lost.
    """
    store = store or Store()
    if resume is not None:
        exp = store.experiment(resume)
        spec = ExperimentSpec.from_dict(exp["config"])
        experiment_id = resume
    else:
        if spec is None:
            raise ConfigError("run_experiment needs a spec or resume=EXPERIMENT_ID")
        spec.validate()
        experiment_id = store.create_experiment(spec.name, spec.plan, spec.to_dict())
    tasks = plan_tasks(spec)
    done = store.done_missions(experiment_id)
    todo = [t for t in tasks if t.index not in done]
    log.info("experiment %s: %d missions, %d already stored", experiment_id, len(tasks), len(done))
    if progress:
        progress(len(done), len(tasks))
    if not todo:
        store.finish_experiment(experiment_id)
        return experiment_id
    thr = _thresholds(spec, todo)
    n_done = len(done)

    def store_result(records: list[RunRecord]) -> None:
        nonlocal n_done
        store.save_runs([replace(r, experiment_id=experiment_id) for r in records])
        n_done += 1
        if progress:
            progress(n_done, len(tasks))

    args = [(t, spec.detectors, spec.modes, thr[t.twin]) for t in todo]
    if cluster:
        from dask.distributed import Client, as_completed

        with Client(cluster) as client:
            futures = [client.submit(run_task, *a, pure=False) for a in args]
            for fut in as_completed(futures):
                store_result(fut.result())
                if cancel is not None and cancel.is_set():
                    client.cancel(futures)
                    break
    elif workers == 1:
        for a in args:
            if cancel is not None and cancel.is_set():
                break
            store_result(run_task(*a))
    else:
        ctx = mp.get_context("spawn")
        with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker) as pool:
            futures = [pool.submit(run_task, *a) for a in args]
            try:
                for fut in cf.as_completed(futures):
                    store_result(fut.result())
                    if cancel is not None and cancel.is_set():
                        break
            finally:
                for f in futures:
                    f.cancel()
    cancelled = cancel is not None and cancel.is_set()
    store.finish_experiment(experiment_id, "cancelled" if cancelled else
                            ("done" if len(store.done_missions(experiment_id)) == len(tasks) else "partial"))
    return experiment_id
