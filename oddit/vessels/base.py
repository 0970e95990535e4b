"""The vessel contract shared by the five models.

A vessel is physics only: a Numba kernel ``rhs(x, u, env, xdot)`` for one
state vector, plus declarations (states, controls, features, limits).  It
never integrates, holds no controller state and never takes degrees.

``env`` is a small float vector of exogenous inputs, indexed by the
constants below; ``u`` holds actuator *commands* in the canonical sign
convention (positive rudder gives positive yaw rate) and canonical units
(rad, rpm).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
from numba import njit, prange

from ..errors import ConfigError
from .columns import NAMES, UNITS

__all__ = ["Vessel", "ENV_VC", "ENV_BETA_C", "ENV_DELTA_MAX", "ENV_WC", "ENV_THRUST", "ENV_VW", "ENV_BETA_W", "ENV_SIZE",
           "CURRENT_OBSERVATION"]

ENV_VC = 0         # current speed Vc [m/s]
ENV_BETA_C = 1     # current direction beta_c, the NED direction it flows toward [rad]
ENV_DELTA_MAX = 2  # rudder saturation limit in force [rad] (raised for zigzag and faults)
ENV_WC = 3         # vertical current w_c in BODY heave [m/s] (the AUVs, as MSS's w_c; 0 for surface vessels)
ENV_THRUST = 4     # fraction of its nominal thrust a propeller gives (1 normally; the "thruster" fault lowers it:
                   # the Otter's left propeller, the AUVs' propeller; unused by the ships)
ENV_VW = 5         # true wind speed V_w [m/s] (the surface vessels in the realistic world; 0: no wind load)
ENV_BETA_W = 6     # wind direction beta_w, the NED direction it blows toward [rad] (oddit.vessels.wind)
ENV_SIZE = 7
CURRENT_OBSERVATION = ("observed", "unobserved")   # does a twin get the measured current Vc as an input?


@njit(parallel=True)  # not cached (a kernel argument); only Vessel.rhs uses it, missions use oddit.sim.simulate
def _batch_rhs(kernel, X, U, E):
    out = np.empty_like(X)
    for i in prange(X.shape[0]):
        kernel(X[i], U[i], E[i], out[i])
    return out


@njit
def _batch_map(kernel, X, U, E, n_out):
    out = np.empty((X.shape[0], n_out))
    for i in range(X.shape[0]):
        kernel(X[i], U[i], E[i], out[i])
    return out


@dataclass(frozen=True)
class Vessel:
    """Declarations and kernels of one vessel model.

    Attributes
    ----------
    name : str
        Registry key (``"remus100"``).
    length_m : float
        Length [m] (between perpendiculars for the ships): what tolerances and injected faults scale with.
    title : str
        Human-readable name.
    dof : int
        Degrees of freedom of the model.
    states : tuple of str
        Model state vector, in kernel order (may include actuator states).
    controls : tuple of str
        Actuator commands in kernel order, canonical names (rad, rpm).
    outputs : tuple of str
        Canonical columns the vessel reports (positions, velocities, angles,
        then the *applied* actuator values), see ``output_kernel``.
    feature_states, feature_controls : tuple of str
        What the digital twin uses (SPEC section 2). ``Vc`` is appended to the
        controls by the twin where ``supports_current``.
    maneuvers : tuple of str
        Supported manoeuvres (``"waypoint"``, ``"zigzag"``).
    supports_current : bool
        Whether the model takes an ocean current.
    delta_max : float
        MSS rudder limit [rad] (0 for a vessel without rudder).
    limits : dict
        Actuator limits per control, canonical units (rad, rpm), informative.
    rates : dict
        Actuator rate limits or time constants, informative.
    rhs_kernel : numba dispatcher
        ``rhs(x, u, env, xdot)``, x of shape (n_states,).
    output_kernel : numba dispatcher
        ``outputs(x, u, env, y)`` writes the canonical ``outputs`` of state x.
    actuator_kernel : numba dispatcher
        ``actuators(a, u, env, h, applied)``: one step h [s] of the actuator laws of ``rhs`` on the
        actuator state a (in ``controls`` order), the applied values written to ``applied``; the
        twin's plan mode runs the vessel's autopilot through it on its forecast.
    x0 : callable
        ``x0(**canonical) -> ndarray (n_states,)``, canonical values to a model state.
    default_initial : dict
        Canonical initial values a scenario starts from unless it says otherwise.
    underwater : bool
        An AUV: it dives, so its track is drawn in 3-D (north, east, depth).
    plot_states : tuple of str
        The states a page shows first for this vessel.
    """

    name: str
    length_m: float
    title: str
    dof: int
    states: tuple[str, ...]
    controls: tuple[str, ...]
    outputs: tuple[str, ...]
    feature_states: tuple[str, ...]
    feature_controls: tuple[str, ...]
    maneuvers: tuple[str, ...]
    supports_current: bool
    delta_max: float
    limits: dict[str, float]
    rates: dict[str, str]
    rhs_kernel: Any = field(repr=False)
    output_kernel: Any = field(repr=False)
    actuator_kernel: Any = field(repr=False)
    x0: Callable[..., np.ndarray] = field(repr=False)
    default_initial: dict[str, float] = field(default_factory=dict)
    underwater: bool = False
    plot_states: tuple[str, ...] = ("u", "r", "psi")

    @property
    def n_states(self) -> int:
        return len(self.states)

    @property
    def features(self) -> tuple[str, ...]:
        """All twin features: states, then controls (and Vc where the vessel sees a current)."""
        return self.feature_states + self.twin_controls()

    def twin_controls(self, current: str = "observed") -> tuple[str, ...]:
        """The twin's control-side inputs: the controls, then the measured current speed Vc where the
        vessel sees a current and the twin is told it (``current="observed"``); ``"unobserved"``
        leaves Vc out, so a twin must notice the current from the motion."""
        if current not in CURRENT_OBSERVATION:
            raise ConfigError(f"unknown current observation {current!r}; expected one of "
                              f"{', '.join(CURRENT_OBSERVATION)}")
        return self.feature_controls + (("Vc",) if self.supports_current and current == "observed" else ())

    @staticmethod
    def describe(column: str) -> str:
        """A canonical column in words with its unit, e.g. ``"surge speed u [m/s]"``."""
        name, unit = NAMES.get(column), UNITS.get(column)
        return f"{name + ' ' if name else ''}{column}{f' [{unit}]' if unit else ''}"

    def env(self, Vc: float = 0.0, beta_c: float = 0.0, delta_max: float | None = None,
            w_c: float = 0.0, thrust: float = 1.0, Vw: float = 0.0, beta_w: float = 0.0) -> np.ndarray:
        """Environment vector for the kernels [m/s, rad, rad, m/s, -, m/s, rad]."""
        e = np.zeros(ENV_SIZE)
        e[ENV_VC] = Vc
        e[ENV_BETA_C] = beta_c
        e[ENV_DELTA_MAX] = self.delta_max if delta_max is None else delta_max
        e[ENV_WC] = w_c
        e[ENV_THRUST] = thrust
        e[ENV_VW] = Vw
        e[ENV_BETA_W] = beta_w
        return e

    def _broadcast(self, x, u, env):
        X = np.atleast_2d(np.asarray(x, dtype=float))
        n = X.shape[0]
        U = np.broadcast_to(np.atleast_2d(np.asarray(u, dtype=float)), (n, len(self.controls)))
        E = self.env() if env is None else np.asarray(env, dtype=float)
        E = np.broadcast_to(np.atleast_2d(E), (n, ENV_SIZE))
        return np.ascontiguousarray(X), np.ascontiguousarray(U), np.ascontiguousarray(E)

    def rhs(self, x: np.ndarray, u: np.ndarray, env: np.ndarray | None = None) -> np.ndarray:
        """State derivative for a batch.

        Parameters
        ----------
        x : ndarray of shape (n_missions, n_states)
        u : ndarray of shape (n_missions, n_controls) or (n_controls,)
            Actuator commands (rad, rpm), positive rudder gives positive yaw rate.
        env : ndarray of shape (n_missions, 5) or (5,), optional
            [Vc, beta_c, delta_max, w_c, thrust fraction]; default: no current, MSS rudder limit.

        Returns
        -------
        xdot : ndarray of shape (n_missions, n_states)
        """
        X, U, E = self._broadcast(x, u, env)
        return _batch_rhs(self.rhs_kernel, X, U, E)

    def output(self, x: np.ndarray, u: np.ndarray, env: np.ndarray | None = None) -> np.ndarray:
        """Canonical outputs (``self.outputs``) of a batch of states, shape (n_missions, n_outputs)."""
        X, U, E = self._broadcast(x, u, env)
        return _batch_map(self.output_kernel, X, U, E, len(self.outputs))
