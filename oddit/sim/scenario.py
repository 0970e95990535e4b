"""Scenario and Disturbance specs, the waypoint-path generator and the paper's data plans.

Everything is SI and radians; a ``Scenario`` round-trips through JSON.  All
randomness comes from the scenario's ``seed`` (onset, sensor noise) or the
generator's ``seed`` (paths), so the same seed gives the same data.
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import validate as V
from ..errors import ConfigError
from ..vessels import get_vessel
from .instruments import WORLDS, check_world
from .mission import (FIDELITIES, MSS_W_C, ZIGZAG_RUDDER_LIMIT, MissionPlan,
                      check_vertical_current)

__all__ = ["Disturbance", "DisturbanceKind", "Magnitude", "KINDS", "Scenario", "PathSpec", "PATH_DEFAULTS",
           "generate_waypoints", "valid_disturbances", "DataPlan", "make_plan", "PLANS", "DISTURBANCES",
           "ZIGZAG_RUDDER_LIMIT", "FIDELITIES", "MSS_R_SWITCH", "MSS_W_C", "check_vertical_current", "MissionPlan",
           "free_scenario", "PLAN_PATHS", "FREE_PATHS", "magnitude_of", "POSITION_KINDS", "RUDDER_KINDS",
           "SENSOR_MULTIPLES"]
SPIKE_CURRENT = 0.65                      # current during an RQ3 spike [m/s]
VC_NOISE = 0.004                          # std of the measured current speed (the paper's rows: 0.5005, 0.4974, 0.5050) [m/s]
W_PLUS_H = 120.0                          # twin window + horizon: earliest useful onset [s]
# Closed-loop fidelity: "robust" (the project's choices, default) or "mss" (every closed-loop choice as
# the MSS SIM scripts make it); docs/simulator.md lists each difference
MSS_R_SWITCH = {"mariner": 400.0, "remus100": 5.0, "npsauv": 5.0, "otter": 5.0}  # SIM scripts' R_switch [m]


@dataclass(frozen=True)
class Magnitude:
    """How a disturbance's magnitude is entered: its name, the unit a person types (m, deg, m/s),
    the offered range, default and step in that unit; ``degrees`` = typed in deg, kept in rad."""

    label: str
    unit: str
    lo: float
    hi: float
    default: float
    step: float
    degrees: bool = False

    def to_si(self, value: float) -> float:
        """Typed value -> the SI value ``Disturbance.magnitude`` holds (rad for an angle)."""
        return math.radians(value) if self.degrees else float(value)

    def from_si(self, value: float) -> float:
        """``Disturbance.magnitude`` -> the value in the unit a person reads."""
        return math.degrees(value) if self.degrees else float(value)


@dataclass(frozen=True)
class DisturbanceKind:
    """One kind of disturbance: its name, what it is in words, and its magnitude (None for "none")."""

    name: str
    label: str
    magnitude: Magnitude | None = None


KINDS: dict[str, DisturbanceKind] = {k.name: k for k in (
    DisturbanceKind("none", "none (normal mission)"),
    DisturbanceKind("sensor", "sensor noise on the position fixes",
                    Magnitude("Noise sigma", "m", 0.5, 10.0, 5.0, 0.5)),
    # the fault drives the rudder past the normal zigzag limit (35 deg) and stays below 90 deg
    DisturbanceKind("actuator", "actuator fault (rudder stuck hard over)",
                    Magnitude("Faulty rudder angle", "deg", 36.0, 80.0, 45.0, 1.0, degrees=True)),
    DisturbanceKind("current", "ocean-current spike", Magnitude("Current during the spike", "m/s", 0.55, 1.5, 0.65, 0.05)),
    DisturbanceKind("gnss-jump", "position fix jumps", Magnitude("Jump", "m", 1.0, 100.0, 10.0, 1.0)),
    DisturbanceKind("gnss-freeze", "position fix frozen"),
    DisturbanceKind("gnss-drift", "position fix drifts away", Magnitude("Drift rate", "m/s", 0.01, 1.0, 0.1, 0.01)),
    DisturbanceKind("rudder-stuck", "rudder stuck at its present angle"),
    DisturbanceKind("rudder-rate", "rudder slowed to a fraction of its rate",
                    Magnitude("Rate, fraction of nominal", "x", 0.05, 0.9, 0.25, 0.05)),
    DisturbanceKind("rudder-offset", "rudder offset from its command",
                    Magnitude("Offset", "deg", 1.0, 20.0, 5.0, 0.5, degrees=True)),
    DisturbanceKind("thruster", "propeller at a fraction of its thrust (the Otter's left one)",
                    Magnitude("Thrust, fraction of nominal", "x", 0.0, 0.9, 0.5, 0.05)),
)}
DISTURBANCES = tuple(KINDS)
# the sensor disturbance in the realistic world: the position fix's error at k x the suite's nominal
REALISTIC_SENSOR = Magnitude("Position error, multiple of nominal", "x nominal", 1.5, 10.0, 4.0, 0.5)
POSITION_KINDS = ("sensor", "gnss-jump", "gnss-freeze", "gnss-drift")
RUDDER_KINDS = ("actuator", "rudder-stuck", "rudder-rate", "rudder-offset")
THRUSTER_VESSELS = ("npsauv", "otter", "remus100")
# valid magnitudes [SI] per kind, beyond the offered range: (lo, hi, unit, lo open, hi open); None: no magnitude
_MAGNITUDE_RANGE = {"sensor": (0.0, 1000.0, "m (paper) or x nominal (realistic)", True, False),
                    "current": (0.0, 5.0, "m/s", True, False), "gnss-jump": (0.0, 10_000.0, "m", True, False),
                    "gnss-drift": (0.0, 10.0, "m/s", True, False), "rudder-rate": (0.0, 1.0, "x nominal", True, True),
                    "thruster": (0.0, 1.0, "x nominal", False, True)}


def magnitude_of(kind: str, world: str = "paper") -> Magnitude | None:
    """How a kind's magnitude is entered in a world (the sensor's is a multiple of nominal in ``realistic``)."""
    if kind == "sensor" and world == "realistic":
        return REALISTIC_SENSOR
    return KINDS[kind].magnitude


@dataclass(frozen=True)
class Disturbance:
    """An out-of-distribution episode.

    kind : one of ``DISTURBANCES`` (``oddit simulate --help`` lists them in words).
    magnitude : sensor: noise std sigma [m] (paper world) or the position error's multiple of the
        nominal instruments' (realistic); actuator: extreme rudder angle [rad]; current: current speed
        during the window [m/s] (realistic: the random-walk current plus magnitude - nominal);
        gnss-jump [m]; gnss-drift [m/s]; rudder-rate and thruster: a fraction of nominal (0-1);
        rudder-offset [rad]; gnss-freeze and rudder-stuck take none (0).
    onset : start of the window [s]; None draws it from the scenario seed.
    duration : length of the window [s].
    rate_hz : sensor noise (paper world): None (default, the paper) draws a fresh sample at every
        integration step; a number draws GNSS-like fixes at that rate [Hz], each held until the next.
    """

    kind: str = "none"
    magnitude: float = 0.0
    onset: float | None = None
    duration: float = 120.0
    rate_hz: float | None = None

    def validate(self, world: str | None = None) -> None:
        """Raise ``ConfigError`` naming what is wrong and what is valid; ``world`` (where known) names the
        sensor magnitude's one unit."""
        if self.kind not in DISTURBANCES:
            raise ConfigError(f"unknown disturbance {self.kind!r}; expected one of {', '.join(DISTURBANCES)}")
        if self.kind == "none":
            return
        m = self.magnitude
        if self.kind in ("actuator", "rudder-offset"):
            lo = 0.0 if self.kind == "actuator" else -math.pi / 2
            if isinstance(m, bool) or not isinstance(m, (int, float)) or not (lo < m < math.pi / 2) or m == 0:
                shown = f"{math.degrees(m):g} deg ({m:g} rad)" if isinstance(m, (int, float)) else repr(m)
                what = ("an actuator fault's magnitude is a rudder angle in (0, 90) deg" if self.kind == "actuator"
                        else "a rudder offset is an angle in (-90, 90) deg, not 0")
                raise ConfigError(f"{what}; got {shown}")
        elif self.kind in _MAGNITUDE_RANGE:
            lo, hi, unit, lo_open, hi_open = _MAGNITUDE_RANGE[self.kind]
            if self.kind == "sensor" and world in ("paper", "realistic"):
                unit = "m" if world == "paper" else "x nominal"
            V.finite(f"the {self.kind} disturbance's magnitude", m, lo, hi, unit, lo_open=lo_open, hi_open=hi_open)
        elif m != 0:
            raise ConfigError(f"the {self.kind} disturbance takes no magnitude (give 0); got {m!r}")
        V.finite("disturbance duration", self.duration, 0.0, V.MAX_DURATION_S, "s", lo_open=True)
        if self.rate_hz is not None:
            V.finite("sensor noise rate_hz", self.rate_hz, 0.0, 1000.0, "Hz", lo_open=True)
        if self.onset is not None:
            V.finite("disturbance onset", self.onset, 0.0, V.MAX_DURATION_S, "s")


def valid_disturbances(vessel: str, maneuver: str) -> tuple[str, ...]:
    """Disturbance kinds a (vessel, manoeuvre) mission can have: the position-fix kinds need the
    waypoint guidance (they act on the measured positions it steers by), the rudder kinds a rudder,
    a thruster fault a propeller the model sets the thrust of, a current spike a vessel whose model
    sees the current.  Every kind exists in both worlds."""
    v = get_vessel(vessel)
    return ("none", *(POSITION_KINDS if maneuver == "waypoint" else ()),
            *(RUDDER_KINDS if "delta_r" in v.controls else ()), *(("current",) if v.supports_current else ()),
            *(("thruster",) if vessel in THRUSTER_VESSELS else ()))


@dataclass(frozen=True)
class Scenario(MissionPlan):
    """One mission: its plan (``MissionPlan``: vessel, manoeuvre, route or zigzag rule, pilot settings,
    normal environment), a time limit, the disturbance and the seed.

    waypoints : as the plan's; None draws a path from the seed (``generate_waypoints``).
    R_switch : as the plan's; None takes the vessel's path default (MSS's with fidelity "mss").
    duration : time limit [s]; a waypoint mission ends earlier at its last waypoint.
    vc_noise : paper world: std of the noise on the *measured* current speed in the ``Vc`` column
        [m/s] (the physics sees the true current); 0 records it exactly. Only for vessels that see a
        current. The realistic world measures the current with the vessel's current sensor instead.
    disturbance : the out-of-distribution episode (``Disturbance``; "none" by default).
    seed : every random draw of the mission (the path when none is given, onset, noise).
    stop_at_last_waypoint : end a waypoint mission at its last waypoint (once no disturbance is to
        come); False sails on along the last bearing until ``duration``, as the SIM scripts do.
    """

    duration: float = 3600.0
    vc_noise: float = VC_NOISE
    disturbance: Disturbance = field(default_factory=Disturbance)
    seed: int = 0
    stop_at_last_waypoint: bool = True

    def __post_init__(self) -> None:
        self._check_pilot()
        V.duration(self.duration)
        V.seed(self.seed)
        if not isinstance(self.stop_at_last_waypoint, bool):
            raise ConfigError(f"stop_at_last_waypoint must be true or false; got {self.stop_at_last_waypoint!r}")
        if not (isinstance(self.vc_noise, (int, float)) and math.isfinite(self.vc_noise) and self.vc_noise >= 0):
            raise ConfigError(f"vc_noise is the std of the measured current [m/s], a number >= 0; got {self.vc_noise!r}")
        d = self.disturbance
        if isinstance(d, dict):
            d = Disturbance(**d)
            object.__setattr__(self, "disturbance", d)
        d.validate(self.world)
        if d.kind not in valid_disturbances(self.vessel, self.maneuver):
            from ..vessels import VESSELS

            if d.kind == "current":
                ok = ", ".join(n for n, w in sorted(VESSELS.items()) if w.supports_current)
                raise ConfigError(f"vessel {self.vessel!r} has no ocean current; the current disturbance needs "
                                  f"one of {ok}")
            if d.kind in RUDDER_KINDS:
                ok = ", ".join(n for n, w in sorted(VESSELS.items()) if "delta_r" in w.controls)
                raise ConfigError(f"vessel {self.vessel!r} has no rudder; the {d.kind} disturbance needs one of {ok}")
            if d.kind == "thruster":
                raise ConfigError(f"the thruster disturbance needs one of {', '.join(THRUSTER_VESSELS)}; "
                                  f"got {self.vessel!r}")
            raise ConfigError(f"the {d.kind} disturbance acts on the positions the waypoint guidance sees; "
                              f"use maneuver 'waypoint' (got {self.maneuver!r})")
        if d.kind == "sensor" and d.rate_hz is not None and self.world == "realistic":
            raise ConfigError("rate_hz is the paper world's sensor-noise option; in the realistic world the "
                              "position fixes come at the instruments' own rate (oddit.sim.instruments)")
        if d.kind != "none" and d.onset is not None and d.onset + d.duration > self.duration:
            raise ConfigError(f"the disturbance window ({d.onset:g} s + {d.duration:g} s) must end within the "
                              f"mission's time limit of {self.duration:g} s: valid onsets are 0 to "
                              f"{self.duration - d.duration:g} s, or give a longer duration (a waypoint mission "
                              "keeps sailing its last leg until the window has passed)")
        if self.maneuver == "waypoint":
            if self.waypoints is None:
                object.__setattr__(self, "waypoints", generate_waypoints(self.vessel, 1, self.seed, stream=FREE_PATHS)[0])
            if self.R_switch is None:
                object.__setattr__(self, "R_switch", MSS_R_SWITCH[self.vessel] if self.fidelity == "mss"
                                   else PATH_DEFAULTS[self.vessel].R_switch)
        self._check_plan()

    @property
    def plan(self) -> MissionPlan:
        """What the vessel knows of this mission before it sails: everything but the disturbance and the seed."""
        from .mission import plan_of

        return plan_of(self)

    def expected_duration(self) -> float:
        """Rough mission length used to place a random onset [s]."""
        if self.maneuver != "waypoint":
            return self.duration
        return min(self.duration, self.path_length() / PATH_DEFAULTS[self.vessel].cruise_speed)

    def rng(self, stream: int) -> np.random.Generator:
        """Independent random stream ``stream`` of this scenario (0: onset, 1: sensor noise or a fix's jump or
        drift direction, 2: measured current (paper world), 3: the realistic world's instruments and sea)."""
        return np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(stream,)))

    def onset(self) -> float:
        """Disturbance onset [s]: as given, else uniform in [120 s, 0.85 expected end - window - 60 s] from the seed."""
        d = self.disturbance
        if d.kind == "none":
            return math.inf
        if d.onset is not None:
            return float(d.onset)
        hi = max(W_PLUS_H, 0.85 * self.expected_duration() - d.duration - 60.0)
        return float(np.floor(self.rng(0).uniform(W_PLUS_H, hi)))

    # ---- serialisation (to_dict, to_json: the plan's, with every field) ----
    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> "Scenario":
        d = dict(d)
        try:
            if "disturbance" in d and isinstance(d["disturbance"], dict):
                d["disturbance"] = Disturbance(**d["disturbance"])
            return cls(**d)
        except TypeError as e:
            raise ConfigError(f"bad scenario fields: {e}") from None

    @classmethod
    def from_json(cls, text: str) -> "Scenario":
        return cls.from_dict(json.loads(text))


# ---------------------------------------------------------------- waypoint paths
@dataclass(frozen=True)
class PathSpec:
    """Parameters of the waypoint generator (paper section 4.2) [m, rad, m/s]."""

    n_waypoints: int
    R_switch: float
    x_range: tuple[float, float]
    y_range: tuple[float, float]
    z_range: tuple[float, float] | None = None
    min_distance: float = 0.0
    max_slope: float = math.radians(15.0)  # steepest leg an AUV is asked to climb or dive
    cruise_speed: float = 1.0              # for estimating mission length


# Defaults that every generated path completes within an hour (tested).
PATH_DEFAULTS: dict[str, PathSpec] = {
    "mariner": PathSpec(6, 400.0, (-2000.0, 2000.0), (-2000.0, 2000.0), min_distance=1200.0, cruise_speed=7.0),
    "remus100": PathSpec(6, 10.0, (-400.0, 400.0), (-400.0, 400.0), (10.0, 60.0), min_distance=150.0,
                         cruise_speed=2.0),
    "npsauv": PathSpec(7, 10.0, (-400.0, 400.0), (-400.0, 400.0), (10.0, 60.0), min_distance=150.0,
                       cruise_speed=1.6),
    "otter": PathSpec(7, 5.0, (-250.0, 250.0), (-250.0, 250.0), min_distance=80.0, cruise_speed=1.8),
}


PLAN_PATHS, FREE_PATHS = 2, 5    # the random streams of the plans' paths and of a scenario's own path


def generate_waypoints(vessel: str, n_paths: int = 1, seed: int = 0, spec: PathSpec | None = None,
                       start: tuple[float, float, float] | None = None,
                       stream: int = PLAN_PATHS) -> list[list[list[float]]]:
    """Random waypoint paths: ``n_paths`` lists of [x, y, z] [m], each starting at ``start``.

    Points are uniform in the spec's ranges, at least ``min_distance`` from the previous one,
    and (3-D) no steeper than ``max_slope``.  ``stream``: the plans draw theirs from ``PLAN_PATHS``;
    a scenario given no waypoints draws its own from ``FREE_PATHS``, so that no seed flies a plan's path.
    """
    get_vessel(vessel)
    if spec is None:
        if vessel not in PATH_DEFAULTS:
            raise ConfigError(f"vessel {vessel!r} does not support maneuver 'waypoint'; "
                              f"expected one of {', '.join(sorted(PATH_DEFAULTS))}")
        spec = PATH_DEFAULTS[vessel]
    if n_paths < 1 or spec.n_waypoints < 2:
        raise ConfigError(f"need n_paths >= 1 and n_waypoints >= 2; got {n_paths}, {spec.n_waypoints}")
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(stream,)))
    z0 = spec.z_range[0] if spec.z_range else 0.0
    p0 = np.array(start if start is not None else (0.0, 0.0, z0), dtype=float)
    paths = []
    for _ in range(n_paths):
        pts = [p0]
        while len(pts) < spec.n_waypoints:
            for _attempt in range(10_000):
                p = np.array([rng.uniform(*spec.x_range), rng.uniform(*spec.y_range),
                              rng.uniform(*spec.z_range) if spec.z_range else 0.0])
                d_h = np.hypot(*(p[:2] - pts[-1][:2]))
                if d_h < max(spec.min_distance, 2.5 * spec.R_switch):
                    continue
                if spec.z_range and abs(p[2] - pts[-1][2]) > d_h * math.tan(spec.max_slope):
                    continue
                break
            else:
                raise ConfigError("could not place a waypoint: ranges too small for min_distance")
            pts.append(p)
        paths.append([[round(float(c), 3) for c in p] for p in pts])
    return paths


# ---------------------------------------------------------------- data plans
@dataclass(frozen=True)
class DataPlan:
    """Training (normal), test and validation scenarios of one recipe for one vessel.

    The three sets are disjoint: validation missions run on paths and seeds of their own (normal
    ones, and disturbed ones with their own random onsets). Thresholds, alarm logic and tuning may
    see train + validation; test is only ever reported.
    """

    name: str
    vessel: str
    train: list[Scenario]
    test: list[Scenario]
    validation: list[Scenario] = field(default_factory=list)

    @property
    def validation_normal(self) -> list[Scenario]:
        return [s for s in self.validation if s.disturbance.kind == "none"]

    @property
    def validation_disturbed(self) -> list[Scenario]:
        return [s for s in self.validation if s.disturbance.kind != "none"]


SENSOR_SIGMAS = (2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0)          # [m]
SENSOR_MULTIPLES = SENSOR_SIGMAS   # realistic world: the fix error at 2..8 x nominal, beside the paper's sigma rows
ZIGZAG_ANGLES = tuple(math.radians(a) for a in (10, 15, 20, 30))   # normal delta [rad]
EXTREME_ANGLES = tuple(math.radians(a) for a in (40, 45, 50))      # faulty rudder [rad]
PLANS = ("rq1", "rq2", "rq3")


def _varied_zigzag(vessel: str, delta: float, rng: np.random.Generator) -> dict:
    """A zigzag's start and switching heading varied by ``rng``: initial speed within 10 % of the
    vessel's default, initial heading anywhere, switching heading delta x 0.75..1.25."""
    u0 = get_vessel(vessel).default_initial.get("u", 1.0)
    u, psi0, k = u0 * (1 + 0.1 * rng.uniform(-1, 1)), rng.uniform(-math.pi, math.pi), rng.uniform(0.75, 1.25)
    return {"zigzag_psi_sw": round(float(k * delta), 6), "initial": {"u": round(float(u), 4), "psi": round(float(psi0), 6)}}


def free_scenario(vessel: str, maneuver: str, seed: int = 0, **kw) -> Scenario:
    """A mission of no plan, for demonstrations (the Live twin, its presets): a waypoint route drawn
    from the seed on the scenarios' own stream (``FREE_PATHS``), a zigzag started and switched as
    varied from the seed on a stream of its own; no training, validation or test mission of any
    plan flies it (a test).  ``kw``: further Scenario fields (disturbance, duration, zigzag_delta, ...)."""
    if maneuver == "zigzag" and "initial" not in kw and "zigzag_psi_sw" not in kw:
        delta = kw.get("zigzag_delta", Scenario.zigzag_delta)
        kw |= _varied_zigzag(vessel, delta, np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(FREE_PATHS,))))
    return Scenario(vessel, maneuver, seed=seed, **kw)


def _sub_seed(seed: int, *key: int) -> int:
    return int(np.random.SeedSequence(seed, spawn_key=key).generate_state(1)[0])


def make_plan(name: str, vessel: str, seed: int = 0, n_train: int = 20, n_test: int = 10,
              duration: float | None = None, zigzag_runs: int = 5, zigzag_tests: int = 3,
              n_val: int = 7, zigzag_val: int = 8, n_val_normal: int = 30, noise_rate_hz: float | None = None,
              vc_noise: float = VC_NOISE, fidelity: str = "robust", world: str = "paper",
              eval_seed: int = 0) -> DataPlan:
    """The paper's data recipes (paper section 4.3), seeded, with a validation split of our own.

    rq1: ``n_train`` normal waypoint paths; ``n_test`` other paths, each once per sigma in 2..8 m.
    rq2: zigzag at delta in {10, 15, 20, 30} deg, ``zigzag_runs`` normal runs each: the first the
         paper's (switching heading = delta, from heading 0), the others from their seed with initial
         speed within 10 % (the paper), initial heading anywhere and switching heading 0.75..1.25 x delta
         (ours: so that test runs are not near copies of training runs); tests add a 120 s fault at
         {40, 45, 50} deg, ``zigzag_tests`` each, every run varied from its own seed.
    rq3: the rq1 paths at Vc = 0.5 m/s; tests raise Vc to 0.65 m/s for 120 s.
    Validation: ``n_val_normal`` further paths (their own path seed) flown normal, the first
    ``n_val`` of them also disturbed (rq1: sigma cycling through 2..8 m; rq3: the spike); rq2:
    ``zigzag_val`` normal runs per delta and one fault run per (delta, extreme angle). The normal
    ones are many (about 10 normal hours per vessel) because a false-alarm budget of 1 per hour
    can only be calibrated on hours of normal sailing. Every validation mission has its own seed
    (so its own onset); train and test are exactly as without it.
    Noise: ``noise_rate_hz`` None draws sensor noise at every integration step (the paper's), a
    number holds fixes at that rate; ``vc_noise`` is the std of the measured current [m/s].
    ``fidelity``: the closed-loop choices of every mission (``Scenario.fidelity``).
    ``world``: ``"paper"`` or ``"realistic"`` (``oddit.sim.instruments``): the same paths, seeds and
    onsets; in the realistic world rq1's sensor rows are the fix error at 2..8 x nominal (the
    paper's sigma rows beside them) and ``noise_rate_hz`` does not apply.
    ``eval_seed``: 0 (default) gives the plan's own test missions; k >= 1 draws them afresh (new test
    paths or zigzag runs, new seeds and onsets, from ``seed`` and k) and leaves the training and
    validation missions as they are: evaluation seeds for one twin and one calibration.
    """
    v = get_vessel(vessel)
    if name not in PLANS:
        raise ConfigError(f"unknown plan {name!r}; expected one of {', '.join(PLANS)}")
    V.seed(seed)
    V.seed(eval_seed, "eval_seed (evaluation seed)")
    V.count("n_train (normal training paths)", n_train, 1)
    V.count("n_test (test paths)", n_test)
    V.count("n_val (disturbed validation missions)", n_val)
    V.count("n_val_normal (normal validation paths)", n_val_normal)
    V.count("zigzag_runs (normal runs per rudder angle)", zigzag_runs, 1, 100)
    V.count("zigzag_tests (fault runs per rudder angle and extreme angle)", zigzag_tests, 0, 100)
    V.count("zigzag_val (validation runs per rudder angle)", zigzag_val, 0, 100)
    if duration is not None:
        V.duration(duration)
    need = {"rq1": "waypoint", "rq2": "zigzag", "rq3": "waypoint"}[name]
    if need not in v.maneuvers:
        ok = [n for n in ("container", "mariner", "npsauv", "otter", "remus100")
              if need in get_vessel(n).maneuvers and (name != "rq3" or get_vessel(n).supports_current)]
        raise ConfigError(f"plan {name!r} needs maneuver {need!r}, which {vessel!r} does not support; "
                          f"expected one of {', '.join(ok)}")
    if name == "rq3" and not v.supports_current:
        raise ConfigError(f"plan 'rq3' needs an ocean current, which {vessel!r} does not have; "
                          "expected one of npsauv, otter, remus100")
    if fidelity not in FIDELITIES:
        raise ConfigError(f"unknown fidelity {fidelity!r}; expected one of {', '.join(FIDELITIES)}")
    check_world(world)
    if world == "realistic" and noise_rate_hz is not None:
        raise ConfigError("noise_rate_hz is the paper world's sensor-noise option; the realistic world's fixes "
                          "come at the instruments' own rate")
    kw = {"vc_noise": vc_noise} if v.supports_current else {}
    tkey = (5, eval_seed) if eval_seed else (1,)          # the test missions' seeds
    kw["fidelity"] = fidelity
    kw["world"] = world
    if name in ("rq1", "rq3"):
        paths = generate_waypoints(vessel, n_train + n_test, seed=seed)
        test_paths = generate_waypoints(vessel, n_test, seed=_sub_seed(seed, 4, eval_seed)) if eval_seed \
            else paths[n_train:]
        kw |= {} if duration is None else {"duration": duration}
        train = [Scenario(vessel, "waypoint", waypoints=p, seed=_sub_seed(seed, 0, i), **kw)
                 for i, p in enumerate(paths[:n_train])]
        test = []
        for j, p in enumerate(test_paths):
            if name == "rq1":
                for sigma in SENSOR_SIGMAS:
                    test.append(Scenario(vessel, "waypoint", waypoints=p, seed=_sub_seed(seed, *tkey, j, int(sigma)),
                                         disturbance=Disturbance("sensor", sigma, rate_hz=noise_rate_hz), **kw))
            else:
                test.append(Scenario(vessel, "waypoint", waypoints=p, seed=_sub_seed(seed, *tkey, j),
                                     disturbance=Disturbance("current", SPIKE_CURRENT), **kw))
        val = []
        n_paths = max(n_val, n_val_normal)
        for j, p in enumerate(generate_waypoints(vessel, n_paths, seed=_sub_seed(seed, 2)) if n_paths else []):
            if j < n_val_normal:
                val.append(Scenario(vessel, "waypoint", waypoints=p, seed=_sub_seed(seed, 2, j), **kw))
            if j < n_val:
                d = (Disturbance("sensor", SENSOR_SIGMAS[j % len(SENSOR_SIGMAS)], rate_hz=noise_rate_hz) if name == "rq1"
                     else Disturbance("current", SPIKE_CURRENT))
                val.append(Scenario(vessel, "waypoint", waypoints=p, seed=_sub_seed(seed, 3, j), disturbance=d, **kw))
        return DataPlan(name, vessel, train, test, val)
    dur = 1200.0 if duration is None else duration
    cur, u0 = kw, v.default_initial.get("u", 1.0)

    def run(delta: float, s: int, paper: bool = False, **kw) -> Scenario:
        """A zigzag run of seed s: the paper's (psi_sw = delta, heading 0, speed u0) or varied from s."""
        if paper:
            return Scenario(vessel, "zigzag", duration=dur, zigzag_delta=delta, initial={"u": u0}, seed=s, **kw, **cur)
        return Scenario(vessel, "zigzag", duration=dur, zigzag_delta=delta, seed=s,
                        **_varied_zigzag(vessel, delta, np.random.default_rng(s)), **kw, **cur)

    train, test, val = [], [], []
    for a, delta in enumerate(ZIGZAG_ANGLES):
        train += [run(delta, _sub_seed(seed, 0, a, i), paper=i == 0) for i in range(zigzag_runs)]
        test += [run(delta, _sub_seed(seed, *tkey, a, e, i), disturbance=Disturbance("actuator", extreme))
                 for e, extreme in enumerate(EXTREME_ANGLES) for i in range(zigzag_tests)]
        val += [run(delta, _sub_seed(seed, 2, a, i)) for i in range(zigzag_val)]
        val += [run(delta, _sub_seed(seed, 3, a, e), disturbance=Disturbance("actuator", extreme))
                for e, extreme in enumerate(EXTREME_ANGLES if zigzag_val else ())]
    return DataPlan(name, vessel, train, test, val)
