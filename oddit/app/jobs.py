"""Background jobs for the app: experiments and twin training in worker threads, with progress and cancel.

A job runs in a daemon thread (an experiment's missions then go to a process pool or a Dask
cluster), so the page that started it returns at once and other sessions are not blocked.  The
manager is shared by every session of the app process; jobs never touch Streamlit.
"""
from __future__ import annotations

import itertools
import logging
import os
import threading
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import OdditError
from ..eval.experiments import ExperimentSpec, run_experiment
from ..eval.store import Store

__all__ = ["Job", "JobManager", "Cancelled"]

log = logging.getLogger(__name__)


class Cancelled(Exception):
    """Raised inside a job when its cancel flag is set."""


@dataclass
class Job:
    """One background job; ``done``/``total`` advance as it works; ``result`` is an experiment id or a twin folder."""

    id: int
    kind: str                  # "experiment" | "train"
    label: str
    total: int = 0
    done: int = 0
    status: str = "running"    # running | done | cancelled | failed
    error: str | None = None
    result: object = None
    started: float = field(default_factory=time.time)
    finished: float | None = None
    cancel_event: threading.Event = field(default_factory=threading.Event, repr=False)
    thread: threading.Thread | None = field(default=None, repr=False)

    @property
    def fraction(self) -> float:
        return min(self.done / self.total, 1.0) if self.total else 0.0

    @property
    def running(self) -> bool:
        return self.status == "running"

    @property
    def state(self) -> str:
        """What a page shows: the status, or "cancelling…" from the click on Cancel until the job has
        stopped (a mission in progress finishes first: seconds)."""
        return "cancelling…" if self.running and self.cancel_event.is_set() else self.status

    def cancel(self) -> None:
        self.cancel_event.set()

    def progress(self, done: int, total: int) -> None:
        self.done, self.total = int(done), int(total)
        if self.cancel_event.is_set() and self.kind == "train":
            raise Cancelled


class JobManager:
    """Starts and lists jobs; thread-safe.  ``workers`` = processes per experiment (default: $ODDIT_JOBS_WORKERS or all cores)."""

    def __init__(self, store: Store, workers: int | None = None):
        self.store = store
        env = os.environ.get("ODDIT_JOBS_WORKERS")
        self.workers = workers or (int(env) if env else None)
        self._jobs: dict[int, Job] = {}
        self._ids = itertools.count(1)
        self._lock = threading.Lock()

    def jobs(self) -> list[Job]:
        with self._lock:
            return sorted(self._jobs.values(), key=lambda j: -j.id)

    def _start(self, kind: str, label: str, target, result=None) -> Job:
        with self._lock:
            job = Job(next(self._ids), kind, label, result=result)
            self._jobs[job.id] = job

        def body():
            try:
                job.result = target(job)
                job.status = "cancelled" if job.cancel_event.is_set() else "done"
            except Cancelled:
                job.status = "cancelled"
            except OdditError as e:
                job.status, job.error = "failed", str(e)
            except Exception as e:  # noqa: BLE001 - shown on the page, logged in full
                log.error("job %s failed:\n%s", job.id, traceback.format_exc())
                job.status, job.error = "failed", f"{type(e).__name__}: {e}"
            finally:
                job.finished = time.time()

        job.thread = threading.Thread(target=body, name=f"oddit-job-{job.id}", daemon=True)
        job.thread.start()
        return job

    def start_experiment(self, spec: ExperimentSpec | None = None, cluster: str | None = None,
                         resume: int | None = None) -> Job:
        """Run (or ``resume`` a stored) experiment into the manager's store; the job's result is its id."""
        if resume is not None:
            exp = self.store.experiment(resume)
            label = f"resume #{resume} {exp['name']} ({exp['plan']})"
        else:
            spec.validate()
            resume = self.store.create_experiment(spec.name, spec.plan, spec.to_dict())   # its id is known at once
            label = f"#{resume} {spec.name} ({spec.plan})"

        def target(job: Job):
            return run_experiment(store=self.store, resume=resume, workers=self.workers, cluster=cluster,
                                  progress=job.progress, cancel=job.cancel_event)

        job = self._start("experiment", label, target, result=resume)
        return job

    def start_training(self, vessel: str, maneuver: str, out: str | Path, profile: str = "quick",
                       mode: str = "causal", seed: int = 0, current: str = "observed",
                       fidelity: str = "robust", data=None, trained_on: str | None = None,
                       world: str = "paper") -> Job:
        """Train and save a twin, then fit its calibration (``oddit.eval.calibrate``: its decisions on the
        validation missions and its recommended detector, which the pages read); the job's result is its
        folder.  Cancel stops the training between epochs (nothing saved).  ``data``: train on these
        missions (e.g. a user's logs, ``oddit.logs``) instead of the plan's."""
        from ..eval.calibrate import calibrate
        from ..twin.train import train_twin

        def target(job: Job):
            twin = train_twin(vessel, maneuver, out, profile=profile, mode=mode, seed=seed, progress=job.progress,
                              current=current, fidelity=fidelity, data=data, trained_on=trained_on, world=world)
            calibrate(twin, out, modes=(twin.future_controls,))
            return str(out)

        extra = ("" if current == "observed" else f", current {current}") + \
            ("" if fidelity == "robust" else f", {fidelity} closed loop") + \
            ("" if world == "paper" else f", {world} world") + \
            ("" if data is None else f", on {trained_on or 'your data'}")
        return self._start("train", f"train {vessel}-{maneuver} ({profile}, {mode}, seed {seed}{extra})", target)

    def start_card_training(self, card, logs: str | Path, out: str | Path, profile: str = "quick",
                            seed: int = 0) -> Job:
        """Train a card vessel's twin on its kept logs (``oddit.twin.card_twin``: split by mission) and fit its
        calibration on them (nothing simulated); the job's result is the twin's folder."""
        from ..eval.calibrate import calibrate
        from ..twin.card_twin import train_card_twin

        def target(job: Job):
            twin = train_card_twin(card, [logs], out, profile=profile, seed=seed, progress=job.progress,
                                   say=lambda text: None)
            calibrate(twin, out, modes=(twin.future_controls,))
            return str(out)

        return self._start("train", f"train {card.name} ({profile}, causal, seed {seed}, on its own logs)", target)
