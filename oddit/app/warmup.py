"""Warm-up: load (or, on a fresh machine, compile) every simulator kernel and the twin's code once, in the
background, so that the first Live twin a person opens does not wait for Numba's compiler.

``warm_up(progress)`` runs the steps in this process; ``WarmUp`` runs them in a thread and says
how far it got (the dashboard shows that).  ``oddit warmup`` and ``make run``/``make test`` call
``warm_up`` so that later processes load every kernel from Numba's on-disk cache.
"""
from __future__ import annotations

import threading
import time
from typing import Callable, Sequence

__all__ = ["STEPS", "warm_up", "vessel_parts", "WarmUp", "shared"]


def _pairs() -> list[tuple[str, str]]:
    from ..vessels import VESSEL_NAMES, get_vessel

    return [(v, m) for v in VESSEL_NAMES for m in get_vessel(v).maneuvers]


def _simulator(vessel: str, maneuver: str) -> None:
    from ..sim.scenario import Scenario
    from ..sim.simulate import simulate

    simulate([Scenario(vessel, maneuver, duration=5.0)])      # loads or compiles the batch runner


def _plan_pilot(vessel: str, maneuver: str) -> None:
    """Plan mode's kernels: the pilot replayed along a short log, followed, and run one second ahead."""
    import numpy as np

    from ..sim.scenario import Scenario
    from ..sim.simulate import simulate
    from ..twin.plan import PlanRollout

    sc = Scenario(vessel, maneuver, duration=5.0)
    rollout = PlanRollout(sc, simulate([sc]))
    rollout.followed()
    rollout.start(np.array([0])).advance(rollout.Y[:1, :1], rollout.vessel.outputs[:1])


def _models(vessel: str) -> None:
    """The model's own integrators: the EKF's prediction and the open-loop runner (``oddit simulate --controls``)."""
    import numpy as np
    import pandas as pd

    from ..sim.simulate import propagate, simulate_open_loop
    from ..vessels import get_vessel

    v = get_vessel(vessel)
    propagate(vessel, v.x0()[None], np.zeros((1, len(v.controls))), v.env()[None], 1.0)
    simulate_open_loop(vessel, pd.DataFrame({"t": [0.0], v.controls[0]: [0.0]}), duration=2.0)


def _libraries() -> None:
    """What every dashboard page imports: tables, plots, the Live twin's session."""
    import pandas  # noqa: F401
    import plotly.graph_objects  # noqa: F401

    from ..eval import plots  # noqa: F401
    from . import live  # noqa: F401


def _twin() -> None:
    import threadpoolctl  # noqa: F401 - the forward passes' thread limit

    from ..twin import inference  # noqa: F401 - the forward passes (NumPy: torch is for training only)
    from ..detect.decision import AlarmLogic

    logic = AlarmLogic(2, 3)
    logic.episodes(logic.apply([True, True]))      # the alarm logic's compiled state machine and episode count


def _steps(vessels: Sequence[str] | None = None, common: bool | None = None) -> list[tuple[str, Callable[[], None]]]:
    """Every step, or (``vessels``) those vessels' kernels, with the libraries and the twin's code if ``common``
    (default: when every vessel is warmed)."""
    from ..twin.plan import PLAN_PILOTS
    from ..vessels import VESSEL_NAMES

    keep = set(VESSEL_NAMES if vessels is None else vessels)
    return ([("the dashboard's libraries", _libraries), ("the twin's forecaster and alarm logic", _twin)]
            * (vessels is None if common is None else common)
            + [(f"the {v} {m} simulator", lambda v=v, m=m: _simulator(v, m)) for v, m in _pairs() if v in keep]
            + [(f"the {v} {m} plan pilot", lambda v=v, m=m: _plan_pilot(v, m)) for v, m in PLAN_PILOTS if v in keep]
            + [(f"the {v} model's integrators", lambda v=v: _models(v)) for v in VESSEL_NAMES if v in keep])


STEPS = 18  # the libraries, the twin, seven (vessel, manoeuvre) simulators, four plan pilots, five models

# How long each vessel's kernels take to compile relative to one another (measured on a fresh cache, 2026-12-24:
# mariner 108 s, remus100 49, container 34, otter 31, npsauv 28), to share them out between processes.
_COMPILE_WEIGHT = {"mariner": 108, "remus100": 49, "container": 34, "otter": 31, "npsauv": 28}


def vessel_parts(n: int) -> list[list[str]]:
    """The vessels in at most ``n`` groups of about equal compile time (longest first, each to the lightest group):
    ``oddit warmup --jobs n`` compiles each group in its own process (the vessels share only a few small kernels,
    the guidance laws, which a process compiles when its cache lacks them)."""
    from ..vessels import VESSEL_NAMES

    parts: list[list[str]] = [[] for _ in range(max(1, min(n, len(VESSEL_NAMES))))]
    load = [0.0] * len(parts)
    for v in sorted(VESSEL_NAMES, key=lambda v: -_COMPILE_WEIGHT.get(v, 50)):
        i = load.index(min(load))
        parts[i].append(v)
        load[i] += _COMPILE_WEIGHT.get(v, 50)
    return parts


def warm_up(progress: Callable[[int, int, str], None] | None = None, vessels: Sequence[str] | None = None,
            common: bool | None = None) -> float:
    """Run every step (``vessels``, ``common``: as ``_steps``); ``progress(done, total, what)`` before each.
    Returns the wall seconds."""
    t0 = time.perf_counter()
    steps = _steps(vessels, common)
    for i, (what, step) in enumerate(steps):
        if progress:
            progress(i, len(steps), what)
        step()
    if progress:
        progress(len(steps), len(steps), "done")
    return time.perf_counter() - t0


class WarmUp:
    """``warm_up`` in a daemon thread: ``done``, ``fraction``, ``current`` (what it is doing), ``error``.

    ``delay_s``: seconds to wait first, so that the page a person opened (which loads what it needs
    itself) is not slowed by a warm-up competing for the interpreter."""

    def __init__(self, delay_s: float = 0.0) -> None:
        self.delay_s = delay_s
        self.done_steps, self.total, self.current = 0, STEPS, "starting"
        self.error: str | None = None
        self.seconds: float | None = None
        self._finished = threading.Event()
        self._thread = threading.Thread(target=self._run, name="oddit-warmup", daemon=True)
        self._thread.start()

    def _progress(self, done: int, total: int, what: str) -> None:
        self.done_steps, self.total, self.current = done, total, what

    def _run(self) -> None:
        try:
            time.sleep(self.delay_s)
            self.seconds = warm_up(self._progress)
        except Exception as e:  # noqa: BLE001 - shown on the page; the pages then compile on demand
            self.error = f"{type(e).__name__}: {e}"
        finally:
            self._finished.set()

    @property
    def done(self) -> bool:
        return self._finished.is_set()

    @property
    def fraction(self) -> float:
        return 1.0 if self.done else self.done_steps / max(self.total, 1)

    def wait(self, timeout: float | None = None) -> bool:
        return self._finished.wait(timeout)


_shared: WarmUp | None = None
_shared_lock = threading.Lock()


def shared(delay_s: float = 0.0) -> WarmUp:
    """This process's one warm-up, started on the first call (``delay_s`` applies to that call only):
    ``serve.py`` (``make run``) starts it with the server, before any browser connects; under a plain
    ``streamlit run app.py`` the first view starts it."""
    global _shared
    with _shared_lock:
        if _shared is None:
            _shared = WarmUp(delay_s)
        return _shared
