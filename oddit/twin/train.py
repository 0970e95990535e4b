"""Train a twin on the normal training missions of its vessel's plan and save it (CLI and app)."""
from __future__ import annotations

from pathlib import Path

import pandas as pd

from ..errors import ConfigError
from ..sim.scenario import make_plan
from ..sim.simulate import simulate
from ..vessels import get_vessel
from .profiles import get_profile
from .twin import DigitalTwin, Progress

__all__ = ["train_twin"]


def train_twin(vessel: str, maneuver: str, out: str | Path, profile: str = "quick", mode: str = "causal",
               seed: int = 0, plan: str | None = None, data: pd.DataFrame | None = None,
               progress: Progress = None, current: str = "observed", fidelity: str = "robust") -> DigitalTwin:
    """Fit a twin on ``data`` or on the training missions of ``plan`` (rq1 waypoint / rq2 zigzag,
    seeded), then save it atomically to ``out``. ``current``: is the measured Vc a twin input?
    ``fidelity``: the closed-loop setting the plan's missions are simulated with (or, for ``data``,
    the one they were), recorded in the manifest."""
    v = get_vessel(vessel)
    if maneuver not in v.maneuvers:
        raise ConfigError(f"vessel {v.name!r} does not support maneuver {maneuver!r}; "
                          f"expected one of {', '.join(v.maneuvers)}")
    get_profile(profile)
    v.twin_controls(current)
    if data is None:
        plan = plan or ("rq2" if maneuver == "zigzag" else "rq1")
        need = "zigzag" if plan == "rq2" else "waypoint"
        if need != maneuver:
            raise ConfigError(f"plan {plan!r} is a {need} plan; use maneuver {need!r} or another plan")
        data = simulate(make_plan(plan, v.name, seed=seed, fidelity=fidelity).train)
    twin = DigitalTwin(v.name, maneuver, profile=profile, future_controls=mode, seed=seed, current=current,
                       fidelity=fidelity)
    twin.fit(data, progress=progress)
    twin.save(out)
    return twin
