"""Container ship, 4 DOF + shaft (MSS ``container.m`` at HEAD 736a3d1; Son & Nomoto 1982).

L = 175 m, B = 25.4 m, draft 8.5 m, displacement 21 222 m^3.  States
``[u v r x y psi p phi delta_r n]`` with the rudder angle [rad] and the
shaft speed [rpm] as model states; commands ``[delta_r, n]`` [rad, rpm].
The model has no current or wind input.

Actuators (as in MSS): the rudder command is clipped at ``env[ENV_DELTA_MAX]``
(MSS: 10 deg) and followed with a unit time constant, its rate clipped at
5 deg/s; the shaft command is clipped at 160 rpm and followed with the time
constant Tm = 5.65/n s (n in rps, n > 0.3) or 18.83 s.  MSS already uses the
canonical sign: +delta_r gives +r.

The prime-system mass matrix of (v, p, r) is constant, so its inverse is
computed once at import (same cofactor expressions as MSS).

Deliberate deviation: MSS stops with an error for U <= 0 or n <= 0.  Here
the speed is clamped at U >= 1e-3 m/s, the shaft speed used in the advance
ratio at n >= 1e-3 rps, and the advance ratio J and the prime rudder inflow
speed uR at magnitudes >= 1e-9, so the kernel never divides by zero.  These
floors only act where MSS would stop (U or n <= 0) or at u = 0 exactly, and
are never reached in the validation cases.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ._kinematics import sat, state_from_canonical
from .base import ENV_BETA_W, ENV_DELTA_MAX, ENV_VW, Vessel
from .wind import blendermann_load, relative_wind, wind_area

__all__ = ["CONTAINER", "rhs", "outputs"]

# --- main dimensions and limits (MSS container.m) ---
L_PP = 175.0                 # length between perpendiculars [m]
RHO = 1025.0                 # water density [kg/m^3]
# Wind (the realistic world): Blendermann's "container ship, loaded" with above-water areas estimated for the
# S175 with a deck load (beam 25.4 m x 20 m frontal, 186 m overall x 15 m lateral, centroid 5 m aft), docs/simulator.md.
WIND_AREA = wind_area("container ship, loaded", AFw=500.0, ALw=2800.0, s_L=-5.0, L_oa=186.0)
G = 9.81                     # acceleration of gravity [m/s^2]
NABLA = 21222.0              # displaced volume [m^3]
A_R = 33.0376                # rudder area [m^2]
DELTA_AR = 1.8219            # rudder aspect ratio [-]
D_PROP = 6.533               # propeller diameter [m]
GM_P = 0.3 / L_PP            # metacentric height, prime [-]
T_DED = 0.175                # thrust deduction [-]
DELTA_MAX = np.deg2rad(10.0)  # MSS rudder limit [rad]
DDELTA_MAX = np.deg2rad(5.0)  # rudder rate limit [rad/s]
N_MAX = 160.0                # shaft speed limit [rpm]
U_MIN = 1e-3                 # speed floor of the guard [m/s]
N_MIN = 1e-3                 # shaft-speed floor in the advance ratio [rps]
J_MIN = 1e-9                 # advance-ratio floor [-]
UR_MIN = 1e-9                # rudder inflow-speed floor, prime [-]

# --- prime-system inertia ---
M_P = 0.00792                # ship mass [-]
MX_P = 0.000238              # added mass in surge [-]
MY_P = 0.007049              # added mass in sway [-]
IX_P = 0.0000176             # roll inertia [-]
IZ_P = 0.000456              # yaw inertia [-]
JX_P = 0.0000034             # added roll inertia [-]
JZ_P = 0.000419              # added yaw inertia [-]
ALPHA_Y = 0.05               # sway-yaw added-mass coupling arm [-]
L_X = 0.0313                 # roll arm of the surge added mass [-]
L_Y = 0.0313                 # roll arm of the sway added mass [-]

# --- hydrodynamic derivatives, prime ---
X_UU = -0.0004226            # [-]
X_VR = -0.00311              # [-]
X_RR = 0.00020               # [-]
X_PHIPHI = -0.00020          # [-]
X_VV = -0.00386              # [-]
# 12-term lists in the order v, r, p, phi, vvv, rrr, vvr, vrr, vvphi, vphiphi, rrphi, rphiphi
Y_12 = np.array([-0.0116, 0.00242, 0.0, -0.000063, -0.109, 0.00177,
                 0.0214, -0.0405, 0.04605, 0.00304, 0.009325, -0.001368])
K_12 = np.array([0.0003026, -0.000063, -0.0000075, -0.000021, 0.002843, -0.0000462,
                 -0.000588, 0.0010565, -0.0012012, -0.0000793, -0.000243, 0.00003569])
N_12 = np.array([-0.0038545, -0.00222, 0.000213, -0.0001424, 0.001492, -0.00229,
                 -0.0424, 0.00156, -0.019058, -0.0053766, -0.0038592, 0.0024195])

# --- propeller and rudder ---
KK = 0.631                   # rudder inflow factor k [-]
EPSILON = 0.921              # wake ratio at the rudder [-]
X_R = -0.5                   # rudder position, prime [-]
W_P = 0.184                  # wake fraction [-]
TAU_P = 1.09                 # wake correction tau [-]
X_P = -0.526                 # propeller position, prime [-]
C_PV = 0.0                   # wake sway coefficient [-]
C_PR = 0.0                   # wake yaw coefficient [-]
GAMMA_R = 0.088              # flow straightening gamma [-]
C_RR = -0.156                # rudder inflow r coefficient [-]
C_RRRR = -0.275              # rudder inflow r^3 coefficient [-]
C_RRRV = 1.96                # rudder inflow r^2 v coefficient [-]
C_RX = 0.71                  # rudder surge-force factor [-]
A_H = 0.237                  # hull interaction factor [-]
Z_R = 0.033                  # rudder height, prime [-]
X_H = -0.48                  # hull interaction position, prime [-]
KT_0 = 0.527                 # thrust coefficient at J = 0 [-]
KT_J = -0.455                # thrust coefficient slope [-]
FN_COEF = 6.13 * DELTA_AR / (DELTA_AR + 2.25) * A_R / L_PP**2  # rudder normal-force factor [-]


def _inertia():
    """Surge mass and the inverse of the (v, p, r) prime mass matrix."""
    m11 = M_P + MX_P
    m22 = M_P + MY_P
    m32 = -MY_P * L_Y
    m42 = MY_P * ALPHA_Y
    m33 = IX_P + JX_P
    m44 = IZ_P + JZ_P
    det = m22 * m33 * m44 - m32**2 * m44 - m42**2 * m33
    minv = np.array([
        [m33 * m44, -m32 * m44, -m42 * m33],
        [-m32 * m44, m22 * m44 - m42**2, m32 * m42],
        [-m42 * m33, m32 * m42, m22 * m33 - m32**2],
    ]) / det
    return m11, minv


M11, MINV = _inertia()
Y_V, Y_R, Y_P, Y_PHI, Y_VVV, Y_RRR, Y_VVR, Y_VRR, Y_VVPHI, Y_VPHIPHI, Y_RRPHI, Y_RPHIPHI = Y_12
K_V, K_R, K_P, K_PHI, K_VVV, K_RRR, K_VVR, K_VRR, K_VVPHI, K_VPHIPHI, K_RRPHI, K_RPHIPHI = K_12
N_V, N_R, N_P, N_PHI, N_VVV, N_RRR, N_VVR, N_VRR, N_VVPHI, N_VPHIPHI, N_RRPHI, N_RPHIPHI = N_12
MV00, MV01, MV02 = MINV[0]
MV10, MV11, MV12 = MINV[1]
MV20, MV21, MV22 = MINV[2]


@njit(cache=True)
def rhs(x, u, env, xdot):
    """Container-ship state derivative; x (10,), u (2,) [rad, rpm], env (3,)."""
    U = max(np.sqrt(x[0] * x[0] + x[1] * x[1]), U_MIN)
    psi, phi = x[5], x[7]
    delta = x[8]
    n = x[9] / 60.0                                    # shaft speed [rps]

    # prime states
    up = x[0] / U
    vp = x[1] / U
    rp = x[2] * L_PP / U
    pp = x[6] * L_PP / U

    # actuators
    delta_c = sat(u[0], env[ENV_DELTA_MAX])
    delta_dot = sat(delta_c - delta, DDELTA_MAX)
    n_c = sat(u[1] / 60.0, N_MAX / 60.0)
    Tm = 5.65 / n if n > 0.3 else 18.83
    n_dot = (n_c - n) * 60.0 / Tm                      # [rpm/s]

    # propeller and rudder
    vR = GAMMA_R * vp + C_RR * rp + C_RRRR * rp**3 + C_RRRV * rp * rp * vp
    uP = up * ((1.0 - W_P) + TAU_P * ((vp + X_P * rp) ** 2 + C_PV * vp + C_PR * rp))
    J = uP * U / (max(n, N_MIN) * D_PROP)
    if abs(J) < J_MIN:
        J = J_MIN if J >= 0.0 else -J_MIN
    KT = KT_0 + KT_J * J
    uR = uP * EPSILON * np.sqrt(1.0 + 8.0 * KK * KT / (np.pi * J * J))
    if abs(uR) < UR_MIN:
        uR = UR_MIN if uR >= 0.0 else -UR_MIN
    alphaR = delta + np.arctan(vR / uR)
    FN = -FN_COEF * (uR * uR + vR * vR) * np.sin(alphaR)
    T = 2.0 * D_PROP**4 / (U * U * L_PP * L_PP) * KT * n * abs(n)
    FNc = FN * np.cos(delta)

    W = RHO * G * NABLA / (RHO * L_PP * L_PP * U * U / 2.0)

    # prime forces and moments
    X = (X_UU * up * up + (1.0 - T_DED) * T + X_VR * vp * rp + X_VV * vp * vp + X_RR * rp * rp
         + X_PHIPHI * phi * phi + C_RX * FN * np.sin(delta) + (M_P + MY_P) * vp * rp)
    v2, r2, phi2 = vp * vp, rp * rp, phi * phi
    Y = (Y_V * vp + Y_R * rp + Y_P * pp + Y_PHI * phi + Y_VVV * v2 * vp + Y_RRR * r2 * rp
         + Y_VVR * v2 * rp + Y_VRR * vp * r2 + Y_VVPHI * v2 * phi + Y_VPHIPHI * vp * phi2
         + Y_RRPHI * r2 * phi + Y_RPHIPHI * rp * phi2 + (1.0 + A_H) * FNc - (M_P + MX_P) * up * rp)
    K = (K_V * vp + K_R * rp + K_P * pp + K_PHI * phi + K_VVV * v2 * vp + K_RRR * r2 * rp
         + K_VVR * v2 * rp + K_VRR * vp * r2 + K_VVPHI * v2 * phi + K_VPHIPHI * vp * phi2
         + K_RRPHI * r2 * phi + K_RPHIPHI * rp * phi2 - (1.0 + A_H) * Z_R * FNc
         + MX_P * L_X * up * rp - W * GM_P * phi)
    N = (N_V * vp + N_R * rp + N_P * pp + N_PHI * phi + N_VVV * v2 * vp + N_RRR * r2 * rp
         + N_VVR * v2 * rp + N_VRR * vp * r2 + N_VVPHI * v2 * phi + N_VPHIPHI * vp * phi2
         + N_RRPHI * r2 * phi + N_RPHIPHI * rp * phi2 + (X_R + A_H * X_H) * FNc)
    if env[ENV_VW] > 0.0:                              # wind load, dimensional, into the prime system (X, Y, N)
        gamma_r, V_r = relative_wind(x[0], x[1], psi, env[ENV_VW], env[ENV_BETA_W])
        Xw, Yw, Nw = blendermann_load(gamma_r, V_r, WIND_AREA)
        q = 0.5 * RHO * L_PP * L_PP * U * U
        X += Xw / q
        Y += Yw / q
        N += Nw / (q * L_PP)

    s1 = U * U / L_PP
    s2 = s1 / L_PP
    cpsi, spsi, cphi = np.cos(psi), np.sin(psi), np.cos(phi)
    xdot[0] = X * s1 / M11
    xdot[1] = (MV00 * Y + MV01 * K + MV02 * N) * s1
    xdot[2] = (MV20 * Y + MV21 * K + MV22 * N) * s2
    xdot[3] = (cpsi * up - spsi * cphi * vp) * U
    xdot[4] = (spsi * up + cpsi * cphi * vp) * U
    xdot[5] = cphi * rp * (U / L_PP)
    xdot[6] = (MV10 * Y + MV11 * K + MV12 * N) * s2
    xdot[7] = pp * (U / L_PP)
    xdot[8] = delta_dot
    xdot[9] = n_dot


@njit(cache=True)
def outputs(x, u, env, y):
    """Canonical outputs: x y u v r psi p phi, then the applied (state) delta_r [rad] and n [rpm]."""
    y[0] = x[3]; y[1] = x[4]
    y[2] = x[0]; y[3] = x[1]; y[4] = x[2]; y[5] = x[5]
    y[6] = x[6]; y[7] = x[7]
    y[8] = x[8]; y[9] = x[9]


@njit(cache=True)
def actuators(a, u, env, h, applied):
    """One step h [s] of the actuator laws of ``rhs`` on a = [delta_r [rad], n [rpm]]: the rudder
    servo (T = 1 s, rate <= 5 deg/s) and the shaft's first-order lag Tm; applied values to ``applied``.
    The twin's plan mode runs it on its forecast (the simulator integrates the same laws in ``rhs``)."""
    a[0] += h * sat(sat(u[0], env[ENV_DELTA_MAX]) - a[0], DDELTA_MAX)
    n = a[1] / 60.0
    Tm = 5.65 / n if n > 0.3 else 18.83
    a[1] += h * (sat(u[1] / 60.0, N_MAX / 60.0) - n) * 60.0 / Tm
    applied[0] = a[0]
    applied[1] = a[1]


_STATES = ("u", "v", "r", "x", "y", "psi", "p", "phi", "delta_r", "n")


def x0(**canonical: float) -> np.ndarray:
    """Model state from canonical values (missing ones are 0; n in rpm)."""
    return state_from_canonical(_STATES, canonical)


CONTAINER = Vessel(
    name="container",
    length_m=L_PP,
    title="Container ship (Son & Nomoto)",
    dof=4,
    states=_STATES,
    controls=("delta_r", "n"),
    outputs=("x", "y", "u", "v", "r", "psi", "p", "phi", "delta_r", "n"),
    feature_states=("u", "v", "r", "psi", "p", "phi"),
    feature_controls=("delta_r", "n"),
    maneuvers=("zigzag",),
    supports_current=False,
    delta_max=DELTA_MAX,
    limits={"delta_r": DELTA_MAX, "n": N_MAX},
    rates={"delta_r": "first order, T = 1 s, |rate| <= 5 deg/s",
           "n": "first order, Tm = 5.65/n s (n > 0.3 rps) else 18.83 s"},
    rhs_kernel=rhs,
    output_kernel=outputs,
    actuator_kernel=actuators,
    x0=x0,
    default_initial={"u": 7.0, "n": 70.0},
)
