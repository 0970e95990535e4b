"""Experiments: the paper's RQ plans and custom sweeps, run in parallel, stored, resumable.

A run of an experiment = one test mission simulated once (plus its clean twin for false alarms),
scored by every chosen detector in every chosen future-controls mode.  Workers (a local process
pool, or an existing Dask cluster) compute missions; the calling process alone writes the store,
one transaction per mission, so a killed sweep resumes without recomputing or losing a mission.
"""
from __future__ import annotations

import concurrent.futures as cf
import logging
import math
import multiprocessing as mp
import threading
from dataclasses import asdict, dataclass, field, replace
from datetime import datetime, timezone
from functools import lru_cache
from pathlib import Path
from typing import Callable

import numpy as np
import pandas as pd

from ..errors import ConfigError
from .. import validate as V
from ..sim.instruments import check_world
from ..sim.scenario import FIDELITIES, KINDS, PLANS, Disturbance, Scenario, magnitude_of, make_plan
from ..sim.simulate import simulate
from ..twin import DigitalTwin
from ..detect import registry as R
from ..detect.calibration import TwinCalibration
from ..detect.checks import steering_pilots
from ..detect.decision import RULES
from ..detect.envelope import arrival_time, lead_before_arrival
from ..detect.recommend import recommended_twin
from ..twin.installed import twins_dir
from ..twin.windows import FUTURE_CONTROLS
from ..vessels import get_vessel
from ..vessels.base import CURRENT_OBSERVATION
from . import metrics as M
from .calibrate import calibrate
from .store import RunRecord, Store

__all__ = ["ExperimentSpec", "Task", "plan_tasks", "run_experiment", "run_task", "score_mission", "twin_calibration",
           "detectors_of", "plan_vessels", "EXPERIMENT_PLANS", "SWEEP_PARAMETERS", "DEFAULT_DETECTORS"]

log = logging.getLogger(__name__)
EXPERIMENT_PLANS = (*PLANS, "rq4", "sweep")
SWEEP_PARAMETERS = ("magnitude", "onset", "Vc")
DEFAULT_DETECTORS = ("paper", R.RECOMMENDED)    # the paper's four and each twin's recommended detector
DASK_TIMEOUT_S = 15          # how long to try reaching a --cluster scheduler before a clear error [s]
CANCEL_POLL_S = 0.25        # how often a running sweep looks at its cancel flag [s]
Progress = Callable[[int, int], None] | None


@dataclass(frozen=True)
class ExperimentSpec:
    """What to run.

    plan : rq1 | rq2 | rq3 | rq4 (= rq1-rq3 of each vessel) | sweep
    vessels : vessels (default: every vessel the plan supports)
    detectors, modes : detector names or groups (``oddit.detect.registry``: ``paper``, ``candidates``,
        ``recommended``, each twin's own) and future-controls modes to score with
    n_test, zigzag_tests : test paths per vessel (rq1/rq3) and fault runs per (delta, extreme) (rq2)
    twins : "vessel-maneuver" (or "vessel-waypoint-unobserved") -> twin folder (default: the installed twin
        validation ranks best for it, ``oddit.detect.recommend``)
    sweep : {"vessel", "maneuver", "disturbance", "parameter" (magnitude|onset|Vc), "values", "n_paths",
             "magnitude" (when the parameter is not the magnitude)}
    rules : threshold rules every run is decided under (``oddit.detect.decision``); the first is the
        headline, the paper's is reported beside it
    per_hour : the calibrated rule's false-alarm budget [episodes per hour]
    currents : RQ3 twin variants: "observed" (Vc a twin input, the paper) and/or "unobserved" (left
        out, with a logged warning, for a vessel without an installed unobserved twin)
    noise_rate_hz : RQ1 sensor noise: None = a fresh sample every integration step (the paper's),
        a number = GNSS-like fixes at that rate, held in between
    fidelity : closed-loop setting of the test missions (``Scenario.fidelity``); every twin must have
        been trained on missions of the same setting
    world : "paper" | "realistic" (``oddit.sim.instruments``): the world of the test missions; every
        twin must be of the same world (the default twins are the installed ones of that world)
    eval_seed : 0 = the plan's own test missions; k >= 1 = a fresh draw of them (``make_plan``), the
        twins and their calibrations unchanged: repeat an experiment over evaluation seeds
    """

    name: str
    plan: str
    vessels: tuple[str, ...] = ()
    detectors: tuple[str, ...] = DEFAULT_DETECTORS
    modes: tuple[str, ...] = ("causal",)
    seed: int = 0
    n_test: int = 10
    zigzag_tests: int = 3
    twins: dict[str, str] = field(default_factory=dict)
    sweep: dict | None = None
    rules: tuple[str, ...] = ("calibrated", "paper")
    per_hour: float = 1.0
    currents: tuple[str, ...] = ("observed", "unobserved")
    noise_rate_hz: float | None = None
    fidelity: str = "robust"
    world: str = "paper"
    eval_seed: int = 0

    def validate(self) -> None:
        if self.plan not in EXPERIMENT_PLANS:
            raise ConfigError(f"unknown plan {self.plan!r}; expected one of {', '.join(EXPERIMENT_PLANS)}")
        R.expand(self.detectors, recommended=R.ODDIT)         # every name read by the grammar
        for m in self.modes:
            if m not in FUTURE_CONTROLS:
                raise ConfigError(f"unknown future-controls mode {m!r}; expected one of {', '.join(FUTURE_CONTROLS)}")
        for v in self.vessels:
            get_vessel(v)
        V.seed(self.seed)
        V.seed(self.eval_seed, "eval_seed (evaluation seed)")
        V.count("n_test (test paths per vessel)", self.n_test, 1)
        V.count("zigzag_tests (fault runs per rudder angle and extreme angle)", self.zigzag_tests, 1, 100)
        if not self.modes or not self.detectors:
            raise ConfigError(f"an experiment needs at least one detector ({R.grammar()}) and one mode of "
                              f"{', '.join(FUTURE_CONTROLS)}")
        for r in self.rules:
            if r not in RULES:
                raise ConfigError(f"unknown threshold rule {r!r}; expected one of {', '.join(RULES)}")
        if not self.rules:
            raise ConfigError(f"an experiment needs at least one threshold rule of {', '.join(RULES)}")
        if not (isinstance(self.per_hour, (int, float)) and math.isfinite(self.per_hour) and self.per_hour >= 0):
            raise ConfigError(f"per_hour is a false-alarm budget in episodes per hour >= 0; got {self.per_hour!r}")
        r = self.noise_rate_hz
        if r is not None and not (isinstance(r, (int, float)) and math.isfinite(r) and r > 0):
            raise ConfigError(f"noise_rate_hz is a rate of sensor fixes [Hz] > 0, or None for every step; got {r!r}")
        if self.fidelity not in FIDELITIES:
            raise ConfigError(f"unknown fidelity {self.fidelity!r}; expected one of {', '.join(FIDELITIES)}")
        check_world(self.world)
        if self.world == "realistic" and self.noise_rate_hz is not None:
            raise ConfigError("noise_rate_hz is the paper world's sensor-noise option; the realistic world's fixes "
                              "come at the instruments' own rate")
        for c in self.currents:
            if c not in CURRENT_OBSERVATION:
                raise ConfigError(f"unknown current variant {c!r}; expected one of {', '.join(CURRENT_OBSERVATION)}")
        if self.plan == "sweep":
            sw = self.sweep or {}
            if sw.get("parameter") not in SWEEP_PARAMETERS:
                raise ConfigError(f"sweep parameter must be one of {', '.join(SWEEP_PARAMETERS)}; "
                                  f"got {sw.get('parameter')!r}")
            kind = sw.get("disturbance", "sensor")
            if kind not in KINDS or kind == "none":
                raise ConfigError(f"a sweep's disturbance is one of {', '.join(k for k in KINDS if k != 'none')}; "
                                  f"got {kind!r}")
            if magnitude_of(kind, self.world) is None and sw.get("parameter") == "magnitude":
                ok = ", ".join(k for k in KINDS if magnitude_of(k, self.world) is not None)
                raise ConfigError(f"{kind} has no magnitude to sweep: sweep its onset, or a kind with a magnitude "
                                  f"({ok})")
            if not sw.get("values"):
                raise ConfigError("a sweep needs a non-empty list of values")
            if len(sw["values"]) > V.MAX_PATHS:
                raise ConfigError(f"a sweep takes at most {V.MAX_PATHS} values; got {len(sw['values'])}")
            for x in sw["values"]:
                V.finite(f"sweep value of {sw['parameter']}", x)
            V.count("sweep n_paths (paths per value)", sw.get("n_paths", 3), 1, 100)

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> "ExperimentSpec":
        d = dict(d)
        for k in ("vessels", "detectors", "modes", "rules", "currents"):
            if k in d:
                d[k] = tuple(d[k])
        return cls(**d)


@dataclass(frozen=True)
class Task:
    """One test mission of an experiment (index = its ``mission`` number in the store)."""

    index: int
    plan: str
    scenario: dict
    twin: str
    magnitude: float        # the group value in natural units: sigma [m], angle [deg], Vc [m/s], sweep value
    current: str = "observed"   # does the twin get the measured current (RQ3's two variants)?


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


def _twin_for(spec: ExperimentSpec, vessel: str, maneuver: str, current: str = "observed") -> str:
    """The spec's twin of a vessel+manoeuvre name, else the installed one validation ranks best (a
    folder that does not exist where none is installed: its load says so)."""
    key = f"{vessel}-{maneuver}" + ("" if current == "observed" else f"-{current}")
    return spec.twins.get(key) or str(recommended_twin(key, world=spec.world) or twins_dir() / key)


def plan_tasks(spec: ExperimentSpec) -> list[Task]:
    """The experiment's missions in a fixed order (the same spec always gives the same tasks); plan
    mode is checked against every pilot the missions fly before anything runs."""
    spec.validate()
    tasks = _tasks(spec)
    pairs = sorted({(t.scenario["vessel"], t.scenario["maneuver"]) for t in tasks})
    if "plan" in spec.modes:
        left = [f"{v} {m}" for v, m in pairs if "plan" not in modes_for(spec.modes, v, m)]
        if left and len(left) == len(pairs):
            from ..twin.plan import check_plan_pilot
            check_plan_pilot(*pairs[0])                 # nothing could be scored in plan mode: say why
        if left:
            log.warning("plan mode runs the Mariner, container and Otter pilots; the %s runs are scored in the "
                        "other modes only", ", ".join(left))
    steered = [d for d in spec.detectors if d not in R.GROUPS and d != R.RECOMMENDED and R.needs_plan(d)]
    if steered:
        left = [f"{v} {m}" for v, m in pairs if not R.applicable(tuple(steered), v, m)]
        if left and len(steered) == len(spec.detectors):
            raise ConfigError(f"{', '.join(steered)} replay the vessel's pilot and rudder servo, which runs for "
                              f"{steering_pilots()}; the {', '.join(left)} runs would have no detector: add one "
                              "without the steering check, e.g. oddit")
        if left:
            log.warning("the steering scorers (%s) run for %s; the %s runs are scored by the other detectors only",
                        ", ".join(steered), steering_pilots(), ", ".join(left))
    return tasks


def modes_for(modes: tuple[str, ...], vessel: str, maneuver: str) -> tuple[str, ...]:
    """The experiment's modes that apply to a vessel's pilot (plan mode: ``oddit.twin.plan.PLAN_PILOTS``)."""
    from ..twin.plan import PLAN_PILOTS

    return tuple(m for m in modes if m != "plan" or (vessel, maneuver) in PLAN_PILOTS)


def _tasks(spec: ExperimentSpec) -> list[Task]:
    tasks: list[Task] = []
    if spec.plan == "sweep":
        sw = spec.sweep
        vessel, maneuver, kind = sw["vessel"], sw.get("maneuver", "waypoint"), sw.get("disturbance", "sensor")
        base = make_plan("rq2" if maneuver == "zigzag" else "rq1", vessel, seed=spec.seed,
                         n_test=int(sw.get("n_paths", 3)), zigzag_tests=1, fidelity=spec.fidelity,
                         world=spec.world, eval_seed=spec.eval_seed)
        paths = base.test[:: len(base.test) // int(sw.get("n_paths", 3)) or 1][: int(sw.get("n_paths", 3))]
        for value in sw["values"]:
            for j, sc in enumerate(paths):
                spec_m = magnitude_of(kind, spec.world)          # None: a kind without one (not swept over it)
                mag = 0.0 if spec_m is None else float(
                    sw.get("magnitude", value if sw["parameter"] == "magnitude" else spec_m.default))
                mag_si = 0.0 if spec_m is None else spec_m.to_si(mag)
                onset = float(value) if sw["parameter"] == "onset" else None
                kw = {"Vc": float(value)} if sw["parameter"] == "Vc" else {}
                s = replace(sc, disturbance=Disturbance(kind, mag_si, onset=onset), seed=sc.seed + j, **kw)
                tasks.append(Task(len(tasks), "sweep", s.to_dict(), _twin_for(spec, vessel, maneuver), float(value)))
        return tasks
    for vessel in spec.vessels or plan_vessels(spec.plan):
        for plan in _plans_for(vessel, spec.plan):
            p = make_plan(plan, vessel, seed=spec.seed, n_test=spec.n_test, zigzag_tests=spec.zigzag_tests,
                          noise_rate_hz=spec.noise_rate_hz, fidelity=spec.fidelity, world=spec.world,
                          eval_seed=spec.eval_seed)
            maneuver = "zigzag" if plan == "rq2" else "waypoint"
            currents = spec.currents if plan == "rq3" else ("observed",)
            for current in currents:
                twin = _twin_for(spec, vessel, maneuver, current)
                if current != "observed" and not Path(twin, "manifest.json").exists():
                    log.warning("no %s-current twin for %s (%s): its RQ3 variant is left out; train one with "
                                "`oddit train --current %s`", current, vessel, twin, current)
                    continue
                for sc in p.test:
                    d = sc.disturbance
                    m = magnitude_of(d.kind, spec.world)
                    mag = m.from_si(d.magnitude) if m else 0.0
                    tasks.append(Task(len(tasks), plan, sc.to_dict(), twin, round(mag, 6), current))
    return tasks


# ---------------------------------------------------------------- worker side
def _init_worker() -> None:
    """One thread per worker process for the twins' forward passes and for BLAS: the pool already uses
    every core (BLAS's own threads beside it made every worker wait on the others: 4-8x slower)."""
    from threadpoolctl import threadpool_limits

    from ..twin.inference import set_num_threads

    set_num_threads(1)
    threadpool_limits(1)            # for the life of the worker process


def _dask_task(*args) -> list["RunRecord"]:
    """``run_task`` on a Dask worker, BLAS held to one thread for the task (the worker's other threads
    run other missions; a process-wide limit as ``_init_worker``'s would outlive the task there)."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(1):
        return run_task(*args)


@lru_cache(maxsize=16)
def _load_twin(path: str) -> DigitalTwin:
    return DigitalTwin.load(path)


def run_task(task: Task, detectors: tuple[str, ...], modes: tuple[str, ...],
             calibration: TwinCalibration) -> list[RunRecord]:
    """Simulate one mission (and its clean version), score it with every detector, mode and rule."""
    started = datetime.now(timezone.utc)
    sc = Scenario.from_dict(task.scenario)
    data = simulate([sc, replace(sc, disturbance=Disturbance())])
    mission = data[data.mission == 0].reset_index(drop=True)
    clean = data[data.mission == 1].assign(mission=0).reset_index(drop=True)
    mission.attrs["vessel"] = clean.attrs["vessel"] = sc.vessel
    return score_mission(_load_twin(task.twin), sc, mission, clean, detectors, modes, calibration,
                         twin_path=task.twin, mission_index=task.index, magnitude=task.magnitude, started=started)


def twin_calibration(twin: DigitalTwin, path: str | Path, modes: tuple[str, ...], rules: tuple[str, ...] = RULES,
                     per_hour: float = 1.0, seed: int = 0, detectors: tuple[str, ...] = DEFAULT_DETECTORS) -> TwinCalibration:
    """The twin's calibration for ``detectors`` (names or groups; ``recommended`` brings the twin's
    recommendation), ``rules`` and ``modes``: read from its folder, with whatever it lacks fitted first
    (``oddit.eval.calibrate``: an experiment may simulate)."""
    names = tuple(d for d in detectors if d != R.RECOMMENDED)
    return calibrate(twin, path, R.applicable_to(R.expand(names), twin) if names else (),
                     modes, rules, per_hour, seed, recommend=R.RECOMMENDED in detectors)


def detectors_of(names: tuple[str, ...], calibration: TwinCalibration, vessel: str, maneuver: str,
                 current: bool = True) -> tuple[str, ...]:
    """The detectors ``names`` (groups expanded, ``recommended`` = the twin's) that can score the twin's missions
    (``current``: whether the twin reads the measured current)."""
    return R.applicable(R.expand(names, calibration.recommended), vessel, maneuver, current)


def _event(s: pd.DataFrame, alarm: np.ndarray, onset: float, end: float, ref, arrival: float, join_s: int) -> dict:
    ev = M.event_metrics(s["t"], alarm, onset, end, *((ref[0]["t"], ref[1]) if ref is not None else (None, None)),
                         join_s=join_s)
    ev["arrival"] = arrival
    ev["lead_before_arrival"] = lead_before_arrival(ev["first_alarm"], arrival)
    return ev


def score_mission(twin: DigitalTwin, sc: Scenario, mission: pd.DataFrame, clean: pd.DataFrame,
                  detectors: tuple[str, ...], modes: tuple[str, ...], calibration: TwinCalibration, *,
                  twin_path: str, mission_index: int = 0, magnitude: float | None = None,
                  started: datetime | None = None) -> list[RunRecord]:
    """Score a simulated mission (and its undisturbed twin ``clean``, for false alarms per hour) with
    every detector in every mode under every rule of ``calibration``; one RunRecord each with metrics,
    the event (with OOD arrival: when the true state left its normal envelope) and, for the paper's
    ODDIT and the twin's recommended detector, the trace.  The detectors are given the mission's plan
    (``Scenario.plan``), never its disturbance."""
    started = started or datetime.now(timezone.utc)
    if magnitude is None:
        d = sc.disturbance
        m = magnitude_of(d.kind, sc.world)
        magnitude = round(m.from_si(d.magnitude) if m is not None else 0.0, 6)
    onset = sc.onset()
    end = onset + sc.disturbance.duration
    env = calibration.envelope(twin)
    arrival = arrival_time(mission["t"], env.outside(mission), onset, end) if env is not None else math.nan
    current = getattr(twin, "current", "observed") if get_vessel(sc.vessel).supports_current else "observed"
    profile = twin.manifest()["profile"]["name"]
    clean_h = (len(clean) / 3600.0) if len(clean) else 0.0
    records = []
    for mode in modes:
        plans = [sc.plan]                                  # for plan mode and the steering check
        shared = (twin.forecasts(mission, mode, plans), twin.forecasts(clean, mode, plans))   # one DTM pass per frame
        dets = {name: calibration.detector(name, twin, mode) for name in detectors}
        raw = {name: (d.scorer.score(mission, shared[0]), d.scorer.score(clean, shared[1])) for name, d in dets.items()}
        for rule in calibration.rules:
            decided = {name: tuple(dets[name].set_decision(calibration.decisions[(rule, name, mode)]).decide(f)
                                   for f in raw[name]) for name in detectors}
            ref = decided.get(R.REACTIVE, (None,))[0]
            for name, (s, c) in decided.items():
                logic = calibration.decisions[(rule, name, mode)].logic
                a, a_clean, y, score = s["alarm"].to_numpy(), c["alarm"].to_numpy(), s["ood"].to_numpy(), s["score"].to_numpy()
                ev = _event(s, a, onset, end, None if ref is None else (ref, ref["alarm"].to_numpy()), arrival,
                            logic.min_gap)
                fa_clean = M.alarm_episodes(c["t"], a_clean, logic.min_gap)
                metrics = {"auroc": M.auroc(y, score), "tnr_at_tpr95": M.tnr_at_tpr(y, score),
                           "n_rows": len(s), "n_correct": int((a == y).sum()),
                           "n_ood": int(y.sum()), "detected": float(ev["detected"]), "delay": ev["delay"],
                           "false_alarms_per_hour": M.false_alarms_per_hour(c["t"], a_clean, logic.min_gap),
                           "false_alarms_clean": float(fa_clean), "clean_hours": clean_h,
                           "false_alarms_before_onset": ev["false_alarms_before_onset"],
                           "threshold": float(calibration.decisions[(rule, name, mode)].threshold),
                           "left_envelope": float(math.isfinite(arrival)),
                           "recommended": float(name == calibration.recommended)}
                if math.isfinite(arrival):
                    metrics["arrival_after_onset"] = arrival - onset
                    metrics["warned_before_arrival"] = float(ev["detected"] and ev["first_alarm"] <= arrival)
                    metrics["lead_before_arrival"] = ev["lead_before_arrival"]
                    # the lead beyond what an alarm at the onset itself gets (<= 0 for any alarm at or after it)
                    metrics["lead_beyond_onset_alarm"] = ev["lead_before_arrival"] - (arrival - onset)
                if "lead" in ev:
                    metrics["lead"] = ev["lead"]
                trace = None
                if name in (R.ODDIT, calibration.recommended):
                    pos = mission.set_index("t").reindex(s["t"])
                    trace = s[["t", "score", "ood", "threshold", "alarm"]].assign(
                        **{col: pos[col].to_numpy() if col in pos else np.nan for col in ("x", "y", "z", "psi")})
                records.append(RunRecord(
                    None, mission_index, sc.vessel, sc.maneuver, sc.disturbance.kind, magnitude, name, mode,
                    twin_path, profile, sc.seed, sc.to_dict(), metrics,
                    [ev], trace, started, datetime.now(timezone.utc), rule=rule, current=current,
                    world=sc.world))
    return records


# ---------------------------------------------------------------- driver
def _calibrations(spec: ExperimentSpec, tasks: list[Task]) -> dict[str, TwinCalibration]:
    """Per twin of the tasks: its decisions under the spec's rules and modes, and its envelope."""
    out = {}
    for tw in sorted({t.twin for t in tasks}):
        twin = _load_twin(tw)
        out[tw] = twin_calibration(twin, tw, modes_for(spec.modes, twin.vessel, twin.maneuver), spec.rules,
                                   spec.per_hour, spec.seed, spec.detectors)
    return out


def _check_twin_fidelity(spec: ExperimentSpec, tasks: list[Task]) -> None:
    """A twin trained on missions of another closed-loop fidelity or world than the experiment's is
    refused (read from the manifests, before anything is stored or computed)."""
    from ..errors import TwinFormatError
    from ..twin.manifest import read_manifest

    for tw in sorted({t.twin for t in tasks}):
        try:
            man = read_manifest(tw)
        except TwinFormatError:
            continue                    # a missing or broken twin fails with its own message on load
        fid, world = man.get("fidelity", "robust"), man.get("world", "paper")
        if world != spec.world:
            raise ConfigError(f"twin {tw} is of the {world} world but the experiment runs {spec.world} missions; "
                              f"train one with `oddit train --world {spec.world}` and give it in the spec's twins, "
                              f"or run the experiment with world {world!r}")
        if fid != spec.fidelity:
            raise ConfigError(f"twin {tw} was trained on {fid!r}-fidelity missions but the experiment runs "
                              f"{spec.fidelity!r} ones; train one with `oddit train --fidelity {spec.fidelity}` and give "
                              f"it in the spec's twins, or run the experiment with fidelity {fid!r}")


def run_experiment(spec: ExperimentSpec | None = None, store: Store | None = None, *, resume: int | None = None,
                   workers: int | None = None, cluster: str | None = None, progress: Progress = None,
                   cancel: threading.Event | None = None) -> int:
    """Run (or resume) an experiment into ``store``; returns its experiment_id.

    workers : local processes (default: CPU count); ``cluster`` : address of an existing Dask
    scheduler (dask.distributed), used instead of the local pool.  ``cancel`` stops submitting and
    returns once running missions are stored; finished missions are never lost.
    """
    if workers is not None and not (isinstance(workers, int) and not isinstance(workers, bool) and 1 <= workers <= 256):
        raise ConfigError(f"workers is a number of local processes from 1 to 256 (None = one per CPU); got {workers!r}")
    if cluster is not None and not (isinstance(cluster, str) and cluster.strip()):
        raise ConfigError(f"cluster is the address of a Dask scheduler, e.g. tcp://127.0.0.1:8786; got {cluster!r}")
    store = store or Store()
    if resume is not None:
        exp = store.experiment(resume)
        if "rules" not in exp["config"]:
            raise ConfigError(f"experiment {resume} was started by an older oddit (before the threshold rules, the "
                              "per-step sensor noise and the new zigzag and validation plans): its remaining missions "
                              "would not be the ones it started with. Start a new experiment instead")
        spec = ExperimentSpec.from_dict(exp["config"])
        experiment_id = resume
    else:
        if spec is None:
            raise ConfigError("run_experiment needs a spec or resume=EXPERIMENT_ID")
        spec.validate()
        _check_twin_fidelity(spec, plan_tasks(spec))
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
    try:
        return _run_tasks(spec, store, experiment_id, tasks, done, todo, workers, cluster, progress, cancel)
    except KeyboardInterrupt:
        store.finish_experiment(experiment_id, "cancelled")
        raise
    except BaseException:
        store.finish_experiment(experiment_id, "failed")          # never left 'running' by an error
        raise


def _run_tasks(spec: ExperimentSpec, store: Store, experiment_id: int, tasks: list[Task], done: set[int],
               todo: list[Task], workers: int | None, cluster: str | None, progress: Progress,
               cancel: threading.Event | None) -> int:
    cal = _calibrations(spec, todo)
    n_done = len(done)
    reads = lambda t: t.current == "observed" and get_vessel(t.scenario["vessel"]).supports_current  # noqa: E731

    def store_result(records: list[RunRecord]) -> None:
        nonlocal n_done
        store.save_runs([replace(r, experiment_id=experiment_id) for r in records])
        n_done += 1
        if progress:
            progress(n_done, len(tasks))

    args = [(t, detectors_of(spec.detectors, cal[t.twin], *pair, reads(t)), modes_for(spec.modes, *pair), cal[t.twin])
            for t in todo for pair in [(t.scenario["vessel"], t.scenario["maneuver"])]]
    if cluster:
        from dask.distributed import Client, as_completed

        try:
            client = Client(cluster, timeout=f"{DASK_TIMEOUT_S}s")
        except (OSError, TimeoutError, ValueError) as e:
            raise ConfigError(f"cannot reach the Dask scheduler at {cluster!r} ({type(e).__name__}: "
                              f"{str(e).splitlines()[0][:160] if str(e) else 'no answer'}); start one with "
                              "`dask scheduler` or drop --cluster to run on local processes") from None
        with client:
            futures = [client.submit(_dask_task, *a, pure=False) for a in args]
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
        pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker)
        pending = {pool.submit(run_task, *a) for a in args}
        try:
            # the cancel flag is polled, not read between results: a Cancel stops the sweep within a
            # poll, and the missions then running are dropped (finished missions are all stored)
            while pending and not (cancel is not None and cancel.is_set()):
                finished, pending = cf.wait(pending, timeout=CANCEL_POLL_S, return_when=cf.FIRST_COMPLETED)
                for fut in finished:
                    store_result(fut.result())
        finally:
            stopped = cancel is not None and cancel.is_set()
            pool.shutdown(wait=not stopped, cancel_futures=True)    # cancelled: the workers' last missions end alone
    cancelled = cancel is not None and cancel.is_set()
    store.finish_experiment(experiment_id, "cancelled" if cancelled else
                            ("done" if len(store.done_missions(experiment_id)) == len(tasks) else "partial"))
    return experiment_id
