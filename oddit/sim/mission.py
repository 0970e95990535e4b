"""A mission's plan: what the vessel knows of its mission before it sails, and nothing else.

``MissionPlan`` holds the route (waypoints and radius of acceptance) or the zigzag rule, the pilot's
settings, the start, the normal environment the pilot is tuned for and the closed-loop fidelity.  It
holds no disturbance and no seed: the scorers that replay a vessel's own pilot (plan mode, the
steering check) are given plans, never a ``Scenario``, so none of them can see what is injected or
draw it again.  A ``Scenario`` is a plan with a time limit, a disturbance and a seed; ``plan_of``
takes any of the two to the plan alone.  Plans round-trip through JSON (``oddit simulate
--plan-out``, ``oddit score --plan``).  SI units and radians throughout.
"""
from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from .. import validate as V
from ..errors import ConfigError, DataError
from ..vessels import get_vessel
from .instruments import DEFAULT_WORLD, check_world

__all__ = ["MissionPlan", "plan_of", "read_plans", "ZIGZAG_RUDDER_LIMIT", "NORMAL_CURRENT", "DEFAULT_BETA_C",
           "FIDELITIES", "MSS_W_C", "W_C_MAX", "check_vertical_current"]

ZIGZAG_RUDDER_LIMIT = math.radians(35.0)  # normal rudder limit in zigzag scenarios (deviation from MSS) [rad]
NORMAL_CURRENT = 0.5                      # normal current speed for vessels that see one [m/s]
DEFAULT_BETA_C = math.radians(30.0)       # current direction of the MSS examples [rad]
FIDELITIES = ("robust", "mss")
MSS_W_C = {"remus100": 0.1, "npsauv": 0.1}  # SIM scripts' vertical current [m/s]
W_C_MAX = 1.0                             # largest vertical current accepted [m/s]
# a Scenario's fields beyond its plan: read past (a scenario's JSON gives its plan), never kept
SCENARIO_ONLY = {"duration", "vc_noise", "disturbance", "seed", "stop_at_last_waypoint"}


def check_vertical_current(vessel: str, w_c: float) -> float:
    """``w_c`` [m/s] if it is a vertical current the vessel can have, else ConfigError naming what is valid."""
    if not (isinstance(w_c, (int, float)) and not isinstance(w_c, bool) and math.isfinite(w_c)
            and abs(w_c) <= W_C_MAX):
        raise ConfigError(f"w_c is a vertical current in m/s within +-{W_C_MAX:g}; got {w_c!r}")
    if w_c != 0 and not get_vessel(vessel).underwater:
        raise ConfigError(f"vessel {vessel!r} sails on the surface; a vertical current w_c needs an AUV "
                          "(npsauv, remus100)")
    return float(w_c)


@dataclass(frozen=True)
class MissionPlan:
    """The plan of one mission (see the module docstring).

    waypoints : list of [x, y, z] [m], the first one the start position (waypoint manoeuvre; required).
    R_switch : radius of acceptance [m] (waypoint manoeuvre; required).
    zigzag_delta, zigzag_psi_sw : rudder angle and switching heading [rad]; psi_sw None = delta.
    zigzag_t_exec : time the zigzag starts [s].
    initial : canonical initial values (u, z, psi, n, ...); missing ones take the vessel's defaults,
        and a waypoint mission heads for its second waypoint unless psi is given.
    Vc, beta_c : normal current speed [m/s] and direction [rad]; Vc None = 0.5 for vessels that see a
        current, else 0.
    delta_max : normal rudder limit [rad]; None = the MSS limit, or max(MSS, 35 deg) for zigzag.
    guidance : overrides of the pilot's settings (see ``oddit.sim.pilots.GUIDANCE_DEFAULTS``).
    fidelity : closed-loop choices, ``"robust"`` (ours) or ``"mss"`` (the MSS SIM scripts'; docs/simulator.md).
    w_c : vertical current in BODY heave [m/s] (AUVs only); None = 0 (robust) or the SIM scripts' 0.1 m/s (mss).
    world : ``"paper"`` (exact instruments, a constant current) or ``"realistic"`` (the vessel's
        instrument suite and a random-walk current; ``oddit.sim.instruments``). The pilot steers on
        what the instruments say, so the world is part of the plan.
    waves : realistic world, surface vessels: add first-order wave-induced motion to the vessel's
        position, heading and velocities (``oddit.sim.instruments.WAVES``); off by default.
    """

    vessel: str
    maneuver: str
    waypoints: list[list[float]] | None = None
    R_switch: float | None = None
    zigzag_delta: float = math.radians(20.0)
    zigzag_psi_sw: float | None = None
    zigzag_t_exec: float = 10.0
    initial: dict[str, float] = field(default_factory=dict)
    Vc: float | None = None
    beta_c: float = DEFAULT_BETA_C
    delta_max: float | None = None
    guidance: dict[str, float] = field(default_factory=dict)
    fidelity: str = "robust"
    w_c: float | None = None
    world: str = DEFAULT_WORLD
    waves: bool = False

    def __post_init__(self) -> None:
        self._check_pilot()
        self._check_plan()

    def _check_pilot(self) -> None:
        """The vessel and its manoeuvre exist (the first check, so that its message comes first)."""
        from .pilots import get_pilot  # pilots import vessels only

        get_vessel(self.vessel)
        get_pilot(self.vessel, self.maneuver)

    def _check_plan(self) -> None:
        from .pilots import GUIDANCE_DEFAULTS

        v = get_vessel(self.vessel)
        V.finite("zigzag_delta (rudder angle, rad)", self.zigzag_delta, 0.0, math.pi / 2, lo_open=True, hi_open=True)
        if self.zigzag_psi_sw is not None:
            V.finite("zigzag_psi_sw (switching heading, rad)", self.zigzag_psi_sw, 0.0, math.pi, lo_open=True)
        V.finite("zigzag_t_exec", self.zigzag_t_exec, 0.0, V.MAX_DURATION_S, "s")
        if self.Vc is not None:
            V.finite("current speed Vc", self.Vc, 0.0, 5.0, "m/s")
        V.finite("current direction beta_c (rad)", self.beta_c, -4 * math.pi, 4 * math.pi)
        if self.delta_max is not None:
            V.finite("rudder limit delta_max (rad)", self.delta_max, 0.0, math.pi / 2, lo_open=True, hi_open=True)
        if self.R_switch is not None:
            V.finite("R_switch", self.R_switch, 0.0, None, "m", lo_open=True)
        if not isinstance(self.initial, dict) or not isinstance(self.guidance, dict):
            raise ConfigError("initial and guidance are mappings of name -> number")
        for k, x in {**self.initial, **self.guidance}.items():
            V.finite(f"{k!r} (initial value or guidance setting)", x)
        if self.fidelity not in FIDELITIES:
            raise ConfigError(f"unknown fidelity {self.fidelity!r}; expected one of {', '.join(FIDELITIES)}")
        if self.w_c is not None:
            check_vertical_current(self.vessel, self.w_c)
        check_world(self.world)
        if not isinstance(self.waves, bool):
            raise ConfigError(f"waves must be true or false; got {self.waves!r}")
        if self.waves:
            from .instruments import WAVES

            if self.world != "realistic" or self.vessel not in WAVES:
                raise ConfigError(f"waves are an option of the realistic world's surface vessels "
                                  f"({', '.join(WAVES)}); got world {self.world!r}, vessel {self.vessel!r}")
        unknown = set(self.initial) - set(v.outputs)
        if unknown:
            raise ConfigError(f"unknown initial value(s) {sorted(unknown)} for {self.vessel}; "
                              f"expected names among {', '.join(v.outputs)}")
        bad = set(self.guidance) - set(GUIDANCE_DEFAULTS[(self.vessel, self.maneuver)])
        if bad:
            raise ConfigError(f"unknown guidance setting(s) {sorted(bad)} for {self.vessel}-{self.maneuver}; "
                              f"expected among {sorted(GUIDANCE_DEFAULTS[(self.vessel, self.maneuver)])}")
        if self.maneuver == "waypoint":
            if self.waypoints is None or self.R_switch is None:
                raise ConfigError("a waypoint plan needs its waypoints (a list of [x, y, z] [m]) and R_switch [m]")
            arr = np.asarray(self.waypoints, dtype=float)
            if arr.ndim != 2 or arr.shape[0] < 2 or arr.shape[1] not in (2, 3) or not np.isfinite(arr).all():
                raise ConfigError("waypoints must be a list of at least 2 finite [x, y] or [x, y, z] points [m]")
            if arr.shape[1] == 2:
                arr = np.c_[arr, np.zeros(len(arr))]
            object.__setattr__(self, "waypoints", arr.tolist())
            legs = np.linalg.norm(np.diff(arr, axis=0), axis=1)
            if not self.R_switch > 0 or legs.min() <= self.R_switch:
                raise ConfigError(f"R_switch must be positive and shorter than the shortest leg "
                                  f"({legs.min():.1f} m); got {self.R_switch!r}")

    # ---- derived values (pure functions of the fields) ----
    @property
    def psi_sw(self) -> float:
        return self.zigzag_delta if self.zigzag_psi_sw is None else self.zigzag_psi_sw

    @property
    def guidance_settings(self) -> dict[str, float]:
        from .pilots import GUIDANCE_DEFAULTS

        return {**GUIDANCE_DEFAULTS[(self.vessel, self.maneuver)], **self.guidance}

    def initial_state(self) -> dict[str, float]:
        """Canonical initial values with defaults filled in (start at the first waypoint)."""
        v = get_vessel(self.vessel)
        x0 = {**v.default_initial}
        if self.maneuver == "waypoint":
            w = self.waypoints
            x0.update(x=w[0][0], y=w[0][1])
            if "z" in v.outputs:
                x0["z"] = w[0][2]
            x0["psi"] = math.atan2(w[1][1] - w[0][1], w[1][0] - w[0][0])
        x0.update(self.initial)
        return x0

    def current(self) -> float:
        """Normal current speed of the mission [m/s]."""
        if self.Vc is not None:
            return float(self.Vc)
        return NORMAL_CURRENT if get_vessel(self.vessel).supports_current else 0.0

    def vertical_current(self) -> float:
        """Vertical current w_c of the mission [m/s] (BODY heave; 0 for surface vessels)."""
        if self.w_c is not None:
            return float(self.w_c)
        return MSS_W_C.get(self.vessel, 0.0) if self.fidelity == "mss" else 0.0

    def rudder_limit(self) -> float:
        """Normal rudder limit in force [rad]."""
        if self.delta_max is not None:
            return float(self.delta_max)
        v = get_vessel(self.vessel)
        return max(v.delta_max, ZIGZAG_RUDDER_LIMIT) if self.maneuver == "zigzag" else v.delta_max

    def path_length(self) -> float:
        w = np.asarray(self.waypoints)
        return float(np.linalg.norm(np.diff(w, axis=0), axis=1).sum())

    # ---- serialisation ----
    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def to_json(self) -> str:
        return json.dumps(self.to_dict())

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "MissionPlan":
        if not isinstance(d, dict):
            raise ConfigError(f"a mission plan is a JSON object of the plan's fields; got {type(d).__name__}")
        names = {f.name for f in fields(MissionPlan)}
        unknown = set(d) - names - SCENARIO_ONLY
        if unknown:
            raise ConfigError(f"unknown mission plan field(s) {', '.join(sorted(unknown))}; a plan has "
                              f"{', '.join(sorted(names))}")
        try:
            return MissionPlan(**{k: v for k, v in d.items() if k in names})
        except TypeError as e:
            raise ConfigError(f"bad mission plan fields: {e}; a plan has {', '.join(sorted(names))}") from None


def plan_of(mission: Any) -> MissionPlan:
    """The plan alone of a ``MissionPlan`` or a ``Scenario`` (its disturbance and seed left behind)."""
    if type(mission) is MissionPlan:
        return mission
    if isinstance(mission, MissionPlan):
        return MissionPlan(**{f.name: getattr(mission, f.name) for f in fields(MissionPlan)})
    raise ConfigError(f"expected a mission plan (oddit.sim.mission.MissionPlan, or a Scenario); got "
                      f"{type(mission).__name__}")


def read_plans(path: str | Path) -> list[MissionPlan]:
    """The plans in a JSON file (``oddit simulate --plan-out``): one plan, or a list of them in mission order."""
    p = Path(path)
    try:
        data = json.loads(p.read_text())
    except OSError as e:
        raise DataError(f"cannot read the plan file {path}: {e.strerror or e}") from None
    except ValueError as e:
        raise DataError(f"the plan file {path} is not JSON ({e}); write one with `oddit simulate --plan-out`") from None
    items = data if isinstance(data, list) else [data]
    if not items:
        raise DataError(f"the plan file {path} holds no plan")
    return [MissionPlan.from_dict(d) for d in items]
