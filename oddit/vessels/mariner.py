"""Mariner-class cargo vessel, 3 DOF + rudder (MSS ``mariner.m`` at HEAD 736a3d1).

Chislett & Stroem-Tejsen 1965: L = 160.93 m, 17 045 t, nominal speed
U0 = 7.7175 m/s (15 kn).  States ``[u v r x y psi delta_r]``; command
``[delta_r]`` [rad].  There is no thrust input and no current.

Two state changes of variables against MSS (same dynamics):
- the state holds the surge speed u itself; MSS holds Delta u = u - U0;
- the rudder state is in the canonical sign (+delta_r gives +r), i.e. minus
  the MSS rudder x(7), since MSS steers with delta_c = -ui internally.

Rudder (as in MSS): the command is clipped at ``env[ENV_DELTA_MAX]`` (MSS:
40 deg) and followed with a unit time constant, its rate clipped at 5 deg/s.

Deliberate deviation: the speed used for the prime system is clamped at
U >= 1e-3 m/s so the kernel never divides by zero (MSS has no guard).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ._kinematics import sat, state_from_canonical
from .base import ENV_BETA_W, ENV_DELTA_MAX, ENV_VW, Vessel
from .wind import blendermann_load, relative_wind, wind_area

__all__ = ["MARINER", "rhs", "outputs"]

# --- main data and limits (MSS mariner.m) ---
L_PP = 160.93                # length between perpendiculars [m]
U0 = 7.7175                  # nominal speed, origin of the surge perturbation [m/s]
RHO_WATER = 1025.0           # water density of the prime system [kg/m^3]
# Wind (the realistic world): Blendermann's "cargo vessel, loaded" with above-water areas estimated for a
# C4 Mariner (beam 23.2 m x 15 m frontal, 172 m overall x 11 m lateral, centroid 5 m aft), docs/simulator.md.
WIND_AREA = wind_area("cargo vessel, loaded", AFw=350.0, ALw=1900.0, s_L=-5.0, L_oa=171.8)
DELTA_MAX = np.deg2rad(40.0)  # MSS rudder limit [rad]
DDELTA_MAX = np.deg2rad(5.0)  # rudder rate limit [rad/s]
U_MIN = 1e-3                 # speed floor of the guard [m/s]

# --- prime-system inertia ---
M_P = 798e-5                 # ship mass [-]
IZ_P = 39.2e-5               # yaw inertia [-]
XG_P = -0.023                # longitudinal CG [-]
X_UDOT = -42e-5              # [-]
Y_VDOT = -748e-5             # [-]
Y_RDOT = -9.354e-5           # [-]
N_VDOT = 4.646e-5            # [-]
N_RDOT = -43.8e-5            # [-]

# --- surge derivatives, prime ---
X_U = -184e-5                # [-]
X_UU = -110e-5               # [-]
X_UUU = -215e-5              # [-]
X_VV = -899e-5               # [-]
X_RR = 18e-5                 # [-]
X_DD = -95e-5                # [-]
X_UDD = -190e-5              # [-]
X_RV = 798e-5                # [-]
X_VD = 93e-5                 # [-]
X_UVD = 93e-5                # [-]

# --- sway derivatives, prime ---
Y_V = -1160e-5               # [-]
Y_R = -499e-5                # [-]
Y_VVV = -8078e-5             # [-]
Y_VVR = 15356e-5             # [-]
Y_VU = -1160e-5              # [-]
Y_RU = -499e-5               # [-]
Y_D = 278e-5                 # [-]
Y_DDD = -90e-5               # [-]
Y_UD = 556e-5                # [-]
Y_UUD = 278e-5               # [-]
Y_VDD = -4e-5                # [-]
Y_VVD = 1190e-5              # [-]
Y_0 = -4e-5                  # [-]
Y_0U = -8e-5                 # [-]
Y_0UU = -4e-5                # [-]

# --- yaw derivatives, prime ---
N_V = -264e-5                # [-]
N_R = -166e-5                # [-]
N_VVV = 1636e-5              # [-]
N_VVR = -5483e-5             # [-]
N_VU = -264e-5               # [-]
N_RU = -166e-5               # [-]
N_D = -139e-5                # [-]
N_DDD = 45e-5                # [-]
N_UD = -278e-5               # [-]
N_UUD = -139e-5              # [-]
N_VDD = 13e-5                # [-]
N_VVD = -489e-5              # [-]
N_0 = 3e-5                   # [-]
N_0U = 6e-5                  # [-]
N_0UU = 3e-5                 # [-]

# --- constant mass terms ---
M11 = M_P - X_UDOT
M22 = M_P - Y_VDOT
M23 = M_P * XG_P - Y_RDOT
M32 = M_P * XG_P - N_VDOT
M33 = IZ_P - N_RDOT
DET22 = M22 * M33 - M23 * M32


@njit(cache=True)
def rhs(x, u, env, xdot):
    """Mariner state derivative; x (7,), u (1,) [rad], env (ENV_SIZE,)."""
    us, vs, psi = x[0], x[1], x[5]
    U = max(np.sqrt(us * us + vs * vs), U_MIN)
    d_model = -x[6]                                    # MSS rudder sign

    # actuator in the canonical sign (the MSS saturations are symmetric)
    delta_c = sat(u[0], env[ENV_DELTA_MAX])
    xdot[6] = sat(delta_c - x[6], DDELTA_MAX)

    # prime states (surge perturbation about U0)
    up = (us - U0) / U
    vp = vs / U
    rp = x[2] * L_PP / U
    d = d_model
    d2 = d * d

    X = (X_U * up + X_UU * up * up + X_UUU * up**3 + X_VV * vp * vp + X_RR * rp * rp + X_RV * rp * vp
         + X_DD * d2 + X_UDD * up * d2 + X_VD * vp * d + X_UVD * up * vp * d)
    Y = (Y_V * vp + Y_R * rp + Y_VVV * vp**3 + Y_VVR * vp * vp * rp + Y_VU * vp * up + Y_RU * rp * up
         + Y_D * d + Y_DDD * d * d2 + Y_UD * up * d + Y_UUD * up * up * d + Y_VDD * vp * d2
         + Y_VVD * vp * vp * d + (Y_0 + Y_0U * up + Y_0UU * up * up))
    N = (N_V * vp + N_R * rp + N_VVV * vp**3 + N_VVR * vp * vp * rp + N_VU * vp * up + N_RU * rp * up
         + N_D * d + N_DDD * d * d2 + N_UD * up * d + N_UUD * up * up * d + N_VDD * vp * d2
         + N_VVD * vp * vp * d + (N_0 + N_0U * up + N_0UU * up * up))

    if env[ENV_VW] > 0.0:                              # wind load, dimensional, into the prime system
        gamma_r, V_r = relative_wind(us, vs, psi, env[ENV_VW], env[ENV_BETA_W])
        Xw, Yw, Nw = blendermann_load(gamma_r, V_r, WIND_AREA)
        q = 0.5 * RHO_WATER * L_PP * L_PP * U * U
        X += Xw / q
        Y += Yw / q
        N += Nw / (q * L_PP)

    s1 = U * U / L_PP
    cpsi, spsi = np.cos(psi), np.sin(psi)
    xdot[0] = X * s1 / M11
    xdot[1] = (M33 * Y - M23 * N) * s1 / DET22
    xdot[2] = (M22 * N - M32 * Y) * s1 / (L_PP * DET22)
    xdot[3] = cpsi * us - spsi * vs
    xdot[4] = spsi * us + cpsi * vs
    xdot[5] = x[2]


@njit(cache=True)
def outputs(x, u, env, y):
    """Canonical outputs: x y u v r psi, then the applied (state) delta_r [rad]."""
    y[0] = x[3]; y[1] = x[4]
    y[2] = x[0]; y[3] = x[1]; y[4] = x[2]; y[5] = x[5]
    y[6] = x[6]


@njit(cache=True)
def actuators(a, u, env, h, applied):
    """One step h [s] of the rudder servo of ``rhs`` (first order, T = 1 s, rate <= 5 deg/s) on the
    actuator state a (delta_r [rad]); the applied values go to ``applied``.  The twin's plan mode
    runs it on its forecast (the simulator integrates the same law inside ``rhs``)."""
    a[0] += h * sat(sat(u[0], env[ENV_DELTA_MAX]) - a[0], DDELTA_MAX)
    applied[0] = a[0]


_STATES = ("u", "v", "r", "x", "y", "psi", "delta_r")


def x0(**canonical: float) -> np.ndarray:
    """Model state from canonical values (missing ones are 0; u is the full surge speed)."""
    return state_from_canonical(_STATES, canonical)


MARINER = Vessel(
    name="mariner",
    length_m=L_PP,
    title="Mariner-class cargo vessel",
    dof=3,
    states=_STATES,
    controls=("delta_r",),
    outputs=("x", "y", "u", "v", "r", "psi", "delta_r"),
    feature_states=("u", "v", "r", "psi"),
    feature_controls=("delta_r",),
    maneuvers=("waypoint", "zigzag"),
    supports_current=False,
    delta_max=DELTA_MAX,
    limits={"delta_r": DELTA_MAX},
    rates={"delta_r": "first order, T = 1 s, |rate| <= 5 deg/s"},
    rhs_kernel=rhs,
    output_kernel=outputs,
    actuator_kernel=actuators,
    x0=x0,
    default_initial={"u": U0},
)
