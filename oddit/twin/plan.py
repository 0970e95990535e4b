"""The ``plan`` future controls: the vessel's own guidance and autopilot, run on the twin's forecast.

At time t a vessel knows its mission plan (the waypoints, or the zigzag rule), the state of its
controller and its measurements up to t.  ``causal`` holds the last control over the horizon, a poor
guess inside a zigzag or a waypoint turn; ``plan`` asks the vessel's own pilot instead:

1. ``PlanRollout`` replays the pilot (the same kernel the simulator flies, ``oddit.sim.pilots``) along
   the log, which gives the controller's state at every logged t.  The log holds no controller
   state; the replay reads the logged outputs, linearly interpolated between rows, at the pilot's
   own step (0.05 s), and only rows up to t.
2. ``advance`` steps the pilot on the twin's *predicted* states, one forecast second at a time:
   20 pilot steps with the last predicted state held, the position dead-reckoned from the predicted
   velocities and attitude (R(phi, theta, psi) [u v w], Fossen eq. 2.18; the logged position at t to
   start from), the actuators through the vessel's own actuator law (``Vessel.actuator_kernel``) and
   the measured current held at its value at t.  The applied controls after that second are what
   the forecaster is fed for it.
3. ``followed`` runs the actuator law on the replayed pilot's commands from the log's first row,
   never reset to the log: where a healthy steering gear would have the rudder at every row.  The
   steering check (``oddit.detect.checks.SteeringCheck``) holds it against the logged one.

Nothing after t is read, which a test checks by perturbing the log after t.

Pilots: the surface vessels' (Mariner waypoint and zigzag, container zigzag, Otter waypoint), whose
replay on the true states gives the logged controls (a test).  Not yet the AUVs': Remus 100's
integral sliding-mode heading law and both AUVs' heading integrators, replayed open loop from the
1 s log, drift from the controller the vessel really ran (the Remus replay saturates its rudder on
straight legs), so their plan controls would be worse than held ones; they need the controller
state logged by the vessel, not rebuilt from the log.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any, Mapping, Sequence

import numpy as np
from numba import njit, prange

from ..errors import ConfigError, DataError, TwinMismatchError
from ..sim.mission import MissionPlan, plan_of
from ..sim.simulate import H_DEFAULT, _bind, _sources_tag
from ..vessels import get_vessel
from ..vessels._kinematics import Rzyx
from ..vessels.base import ENV_BETA_C, ENV_VC

__all__ = ["PlanRollout", "mission_plan", "PLAN_PILOTS", "check_plan_pilot"]

PLAN_PILOTS = (("mariner", "waypoint"), ("mariner", "zigzag"), ("container", "zigzag"), ("otter", "waypoint"))


def check_plan_pilot(vessel: str, maneuver: str | None) -> None:
    """ConfigError unless plan mode can run this vessel's pilot (see the module docstring)."""
    if (vessel, maneuver) not in PLAN_PILOTS:
        raise ConfigError(f"plan mode is not available for the {vessel} {maneuver} pilot: replayed from the log, the "
                          "AUV heading controllers' integrators drift from the ones the vessel ran; plan mode runs "
                          f"{', '.join(f'{v} {m}' for v, m in PLAN_PILOTS)}; use causal")

_pilot = _actuators = None      # bound per (vessel, manoeuvre) by _bind; never called as None


def _replay(T, Y, cs, cp, wps, n_wp, h, POS_IDX, ucmd, CS_OUT):
    """The pilot along a logged mission: CS_OUT[j] = its state at row j, before its step at T[j].

    Y (T, n_out) holds the logged outputs; between two rows they are interpolated linearly and
    the pilot takes round((T[j+1] - T[j]) / h) steps.
    """
    n_out = Y.shape[1]
    y = np.empty(n_out)
    pm = np.zeros(3)
    for j in range(T.size):
        CS_OUT[j] = cs
        if j == T.size - 1:
            break
        dt = T[j + 1] - T[j]
        n_sub = max(1, int(round(dt / h)))
        hs = dt / n_sub
        for s in range(n_sub):
            a = s / n_sub
            for i in range(n_out):
                y[i] = (1.0 - a) * Y[j, i] + a * Y[j + 1, i]
            for i in range(3):
                pm[i] = y[POS_IDX[i]] if POS_IDX[i] >= 0 else 0.0
            _pilot(T[j] + s * hs, y, pm, cs, cp, wps, n_wp, hs, ucmd)


def _follow(T, Y, CS, cp, wps, n_wp, ENV, h, POS_IDX, ACT_IDX, PRED):
    """PRED[j] = the applied controls at row j of a healthy actuator: the vessel's actuator law run
    from the logged row 0 on the commands of the pilot (its controller state CS[j - 1] at row j - 1,
    the logged outputs interpolated linearly between rows j - 1 and j), never reset to the log; it
    reads rows up to j only."""
    n_out, n_u = Y.shape[1], PRED.shape[1]
    y = np.empty(n_out)
    pm = np.zeros(3)
    ucmd = np.zeros(n_u)
    a = np.empty(n_u)
    for k in range(n_u):
        a[k] = Y[0, ACT_IDX[k]]
        PRED[0, k] = a[k]
    for j in range(1, T.size):
        cs = CS[j - 1].copy()
        for k in range(n_u):
            PRED[j, k] = PRED[j - 1, k]
        dt = T[j] - T[j - 1]
        n_sub = max(1, int(round(dt / h)))
        hs = dt / n_sub
        for s in range(n_sub):
            al = s / n_sub
            for i in range(n_out):
                y[i] = (1.0 - al) * Y[j - 1, i] + al * Y[j, i]
            for i in range(3):
                pm[i] = y[POS_IDX[i]] if POS_IDX[i] >= 0 else 0.0
            _pilot(T[j - 1] + s * hs, y, pm, cs, cp, wps, n_wp, hs, ucmd)
            _actuators(a, ucmd, ENV[j - 1], hs, PRED[j])


def _advance(T0, Y, CS, A, APPLIED, POS, cp, wps, n_wp, ENV, h, n_sub, POS_IDX, VEL_IDX, ACT_IDX):
    """One forecast second of the pilot for every window i (in place): n_sub pilot and actuator
    steps of h on Y[i] (the outputs, features held at the last forecast), the position POS[i]
    dead-reckoned, the actuator state A[i] and the applied controls APPLIED[i] updated."""
    N, n_u = APPLIED.shape
    for i in prange(N):
        y = Y[i].copy()
        ucmd = np.zeros(n_u)
        pm = np.zeros(3)
        vel = np.zeros(6)
        for k in range(6):
            vel[k] = y[VEL_IDX[k]] if VEL_IDX[k] >= 0 else 0.0
        R = Rzyx(vel[3], vel[4], vel[5])
        for s in range(n_sub):
            for k in range(3):
                pm[k] = POS[i, k]
                if POS_IDX[k] >= 0:
                    y[POS_IDX[k]] = POS[i, k]
            for k in range(n_u):
                if ACT_IDX[k] >= 0:
                    y[ACT_IDX[k]] = APPLIED[i, k]
            _pilot(T0[i] + s * h, y, pm, CS[i], cp, wps, n_wp, h, ucmd)
            _actuators(A[i], ucmd, ENV[i], h, APPLIED[i])
            for k in range(3):
                POS[i, k] += h * (R[k, 0] * vel[0] + R[k, 1] * vel[1] + R[k, 2] * vel[2])
        T0[i] += n_sub * h


@functools.cache
def _kernels(vessel: str, maneuver: str):
    """The replay and advance kernels with this pilot and actuator law bound (cached by Numba)."""
    from ..sim.pilots import get_pilot

    pilot, v = get_pilot(vessel, maneuver), get_vessel(vessel)
    tag = f"{vessel}_{maneuver}_{_sources_tag()}"
    replay = njit(cache=True)(_bind(_replay, f"_replay_{tag}", _pilot=pilot.kernel))
    advance = njit(parallel=True, cache=True)(_bind(_advance, f"_advance_{tag}", _pilot=pilot.kernel,
                                                    _actuators=v.actuator_kernel, Rzyx=Rzyx))
    follow = njit(cache=True)(_bind(_follow, f"_follow_{tag}", _pilot=pilot.kernel, _actuators=v.actuator_kernel))
    return replay, advance, follow


def mission_plan(plans: Sequence[Any] | Mapping[int, Any] | None, mission, vessel: str, maneuver: str,
                 who: str = "plan mode") -> MissionPlan:
    """The plan mission ``mission`` was flown with (``plans`` indexed by mission id, as ``oddit.sim.simulate``
    numbers them; a Scenario gives its plan alone); ConfigError if none is given for it, TwinMismatchError
    if it is another vessel's or manoeuvre's.  ``who`` needs it (for the message)."""
    if plans is None:
        raise ConfigError(f"{who} runs the vessel's own pilot, so it needs each mission's plan: pass plans= (the "
                          "MissionPlan of each mission id, e.g. the scenarios given to oddit.sim.simulate, or a log's "
                          "plan file), or score in 'causal' mode")
    try:
        plan = plans[int(mission)]
    except (KeyError, IndexError, TypeError, ValueError):
        raise ConfigError(f"{who} needs the plan of mission {mission!r}; plans= has none for it") from None
    plan = plan_of(plan)
    if (plan.vessel, plan.maneuver) != (vessel, maneuver):
        raise TwinMismatchError(f"mission {mission} was flown by a {plan.vessel} {plan.maneuver} plan; this twin "
                                f"is a {vessel} {maneuver} twin")
    return plan


@dataclass
class PlanRollout:
    """One mission's pilot, ready to be run forward from any logged time (see the module docstring).

    ``plan``: the mission's ``MissionPlan`` (a Scenario gives its plan alone).  ``frame``: the mission's rows sorted by t, with every output of the vessel (positions
    included: the guidance needs them) and, where the vessel sees a current, Vc and beta_c.  The
    pilot is replayed on the true positions, not the measured ones (``x_meas`` ...): with the
    paper's noise, a fresh sample every 0.05 s step, the one sample per second a 1 s log keeps is
    not the noise the vessel's pilot reacted to, and replayed on it the pilot's controls are
    further from the logged ones than on the true positions (measured: Mariner, sigma = 6 m, mean
    rudder error one second ahead 0.033 against 0.026 rad); with 1 Hz fixes they are closer (0.025
    against 0.054 rad).  Sensor noise is the position check's (``oddit.detect.checks``).
    """

    plan: MissionPlan
    frame: Any
    h: float = H_DEFAULT

    def __post_init__(self):
        sc = self.plan = plan_of(self.plan)
        v = get_vessel(sc.vessel)
        from ..sim.pilots import get_pilot

        pilot = get_pilot(sc.vessel, sc.maneuver)
        need = list(v.outputs) + (["Vc", "beta_c"] if v.supports_current else [])
        missing = [c for c in need if c not in self.frame.columns]
        if missing:
            raise DataError(f"plan mode runs the {v.name} pilot on the log, which needs column(s) "
                            f"{', '.join(missing)} (positions included); give the whole log or score in 'causal' mode")
        self.vessel = v
        self._replay, self._advance, self._follow = _kernels(sc.vessel, sc.maneuver)
        self.t = self.frame["t"].to_numpy(dtype=float)
        self.Y = np.ascontiguousarray(self.frame[list(v.outputs)].to_numpy(dtype=float))
        self.cp = pilot.params(sc).astype(float)
        self.wps = np.asarray(sc.waypoints, dtype=float).reshape(-1, 3) if sc.waypoints else np.zeros((1, 3))
        self.n_wp = len(sc.waypoints) if sc.waypoints else 1
        self.env = v.env(sc.current(), sc.beta_c, sc.rudder_limit(), sc.vertical_current())
        if v.supports_current:
            self.vc = self.frame["Vc"].to_numpy(dtype=float)
            self.beta_c = self.frame["beta_c"].to_numpy(dtype=float)
        idx = {c: i for i, c in enumerate(v.outputs)}
        self.pos_idx = np.array([idx.get(c, -1) for c in ("x", "y", "z")], dtype=np.int64)
        self.vel_idx = np.array([idx.get(c, -1) for c in ("u", "v", "w", "phi", "theta", "psi")], dtype=np.int64)
        self.act_idx = np.array([idx.get(c, -1) for c in v.controls], dtype=np.int64)
        cs = pilot.init_state(sc, sc.initial_state()).astype(float)
        self.CS = np.zeros((len(self.t), cs.size))
        self._replay(self.t, self.Y, cs, self.cp, self.wps, self.n_wp, self.h, self.pos_idx,
                     np.zeros(len(v.controls)), self.CS)

    def followed(self) -> np.ndarray:
        """(rows, n_controls) the applied controls a healthy actuator would have at every logged row:
        the vessel's actuator law run from row 0 as logged on the commands of the pilot replayed along
        the log (``_follow``): where the steering gear should be, to hold against where it is."""
        out = np.zeros((len(self.t), len(self.act_idx)))
        self._follow(self.t, self.Y, self.CS, self.cp, self.wps, self.n_wp, self._env(np.arange(len(self.t))),
                     self.h, self.pos_idx, self.act_idx, out)
        return out

    def _env(self, idx: np.ndarray) -> np.ndarray:
        """(len(idx), n_env) the scenario's environment at rows ``idx``, the current as measured there."""
        env = np.repeat(self.env[None], len(idx), axis=0)
        if self.vessel.supports_current:
            env[:, ENV_VC] = self.vc[idx]
            env[:, ENV_BETA_C] = self.beta_c[idx]
        return env

    def start(self, idx: np.ndarray) -> "_Batch":
        """The pilot at the present rows ``idx``: controller state, position, actuators as logged."""
        Y = self.Y[idx].copy()
        applied = Y[:, self.act_idx].copy()
        pos = np.where(self.pos_idx >= 0, Y[:, np.maximum(self.pos_idx, 0)], 0.0)
        return _Batch(self, self.t[idx].copy(), Y, self.CS[idx].copy(), applied.copy(), applied, pos, self._env(idx))


@dataclass
class _Batch:
    """The pilots of a batch of windows of one mission, run forward second by second."""

    plan: PlanRollout
    t0: np.ndarray
    Y: np.ndarray
    CS: np.ndarray
    A: np.ndarray
    applied: np.ndarray
    pos: np.ndarray
    env: np.ndarray

    def advance(self, states: np.ndarray, state_names: Sequence[str], dt: float = 1.0) -> np.ndarray:
        """Applied controls (N, n_controls) after ``dt`` seconds of the pilot with the vessel's states
        held at ``states`` (N, len(state_names), physical units: the forecast of the last second)."""
        p = self.plan
        cols = [p.vessel.outputs.index(c) for c in state_names]
        self.Y[:, cols] = states
        n_sub = max(1, int(round(dt / p.h)))
        p._advance(self.t0, self.Y, self.CS, self.A, self.applied, self.pos, p.cp, p.wps, p.n_wp, self.env,
                   dt / n_sub, n_sub, p.pos_idx, p.vel_idx, p.act_idx)
        return self.applied
