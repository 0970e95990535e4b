"""Train a twin on the normal training missions of its vessel's plan and save it (CLI and app)."""
from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pandas as pd

from ..errors import ConfigError
from ..sim.scenario import make_plan
from ..sim.simulate import simulate
from ..vessels import get_vessel
from .profiles import CURRENT_AXES, TRAIN_CONTROLS, check_heading, get_profile
from .twin import DigitalTwin, Progress, _device

__all__ = ["train_twin", "checkpoint_path"]


def train_twin(vessel: str, maneuver: str, out: str | Path, profile: str = "quick", mode: str = "causal",
               seed: int = 0, plan: str | None = None, data: pd.DataFrame | None = None,
               progress: Progress = None, current: str = "observed", fidelity: str = "robust", world: str = "paper",
               checkpoint_every: int | None = None, resume: bool = False, device: str = "cpu",
               trained_on: str | None = None, train_controls: str | None = None,
               heading: str | None = None, current_axes: str | None = None) -> DigitalTwin:
    """Fit a twin on ``data`` or on the training missions of ``plan`` (rq1 waypoint / rq2 zigzag,
    seeded), then save it atomically to ``out``. ``current``: is the measured Vc a twin input?
    ``fidelity``: the closed-loop setting the plan's missions are simulated with (or, for ``data``,
    the one they were), recorded in the manifest; ``world`` likewise (``oddit.sim.instruments``).

    ``checkpoint_every``: save the fit's state to ``checkpoint_path(out)`` every N epochs; ``resume``
    continues from that file (an interrupted ``paper`` fit loses at most N epochs).  The file is
    removed once the twin is saved.  Without ``resume`` an existing checkpoint is refused, never
    overwritten.  ``trained_on``: what the data is, in words, for the manifest (default: the plan and
    seed, or "a data file").  ``train_controls``, ``heading``, ``current_axes``: override the profile's
    (``Profile``)."""
    v = get_vessel(vessel)
    if maneuver not in v.maneuvers:
        raise ConfigError(f"vessel {v.name!r} does not support maneuver {maneuver!r}; "
                          f"expected one of {', '.join(v.maneuvers)}")
    prof = get_profile(profile, f"{v.name}-{maneuver}" + ("" if current == "observed" else f"-{current}"))
    if train_controls is not None:
        if train_controls not in TRAIN_CONTROLS:
            raise ConfigError(f"unknown training controls {train_controls!r}; expected one of "
                              f"{', '.join(TRAIN_CONTROLS)}")
        if mode != "causal" and train_controls == "held":
            raise ConfigError(f"a {mode} twin always trains on the logged controls; held training controls are for "
                              "causal twins (--mode causal)")
    changes = {"train_controls": train_controls} if train_controls is not None and mode == "causal" else {}
    if heading is not None:
        changes["heading"] = check_heading(heading)
    if current_axes is not None:
        if current_axes not in CURRENT_AXES:
            raise ConfigError(f"unknown current axes {current_axes!r}; expected one of {', '.join(CURRENT_AXES)}")
        changes["current_axes"] = current_axes
    if changes:
        profile = replace(prof, **changes)
    v.twin_controls(current)
    _device(device)
    ck = checkpoint_path(out)                  # checked before any simulation or training
    if ck.exists() and not resume:
        raise ConfigError(f"{ck} holds an interrupted fit: resume it (--resume) or delete it to start afresh")
    if resume and not ck.exists():
        raise ConfigError(f"nothing to resume: no checkpoint {ck} (train with --checkpoint-every N to write one)")
    if checkpoint_every is not None and (isinstance(checkpoint_every, bool) or not isinstance(checkpoint_every, int)
                                         or checkpoint_every < 1):
        raise ConfigError(f"--checkpoint-every needs a whole number of epochs >= 1; got {checkpoint_every!r}")
    scenarios = None
    if mode == "plan":
        from .plan import check_plan_pilot
        check_plan_pilot(v.name, maneuver)
        if data is not None:
            raise ConfigError("a plan twin is trained on a plan's simulated missions (it needs their waypoints or "
                              "zigzag rules); give --plan instead of a data file, or train in causal mode")
    if data is None:
        plan = plan or ("rq2" if maneuver == "zigzag" else "rq1")
        need = "zigzag" if plan == "rq2" else "waypoint"
        if need != maneuver:
            raise ConfigError(f"plan {plan!r} is a {need} plan; use maneuver {need!r} or another plan")
        scenarios = make_plan(plan, v.name, seed=seed, fidelity=fidelity, world=world).train
        data = simulate(scenarios)
        trained_on = trained_on or f"plan {plan}, seed {seed}: {len(scenarios)} simulated normal missions"
    twin = DigitalTwin(v.name, maneuver, profile=profile, future_controls=mode, seed=seed, current=current,
                       fidelity=fidelity, world=world)
    use = checkpoint_every is not None or resume
    twin.trained_on_ = trained_on or "a data file"
    twin.fit(data, progress=progress, plans=scenarios, checkpoint=ck if use else None,
             checkpoint_every=checkpoint_every or 5, resume=resume, device=device)
    twin.save(out)
    ck.unlink(missing_ok=True)
    return twin


def checkpoint_path(out: str | Path) -> Path:
    """Where ``train_twin`` keeps the checkpoint of the twin it saves to ``out``: beside it."""
    out = Path(out)
    return out.with_name(out.name + ".checkpoint.pt")
