"""Remus 100 AUV, 6 DOF (MSS ``remus100.m`` at HEAD 736a3d1; Fossen 2021, ch. 8).

L = 1.6 m, D = 0.19 m, 31.9 kg; 2.5 m/s at 1525 rpm.  States
``[u v w p q r x y z phi theta psi]``; commands ``[delta_r, delta_s, n]``
[rad, rad, rpm].  MSS has no actuator dynamics: the commands are saturated
(rudder at ``env[ENV_DELTA_MAX]``, 20 deg by default; stern plane 20 deg;
1525 rpm) and applied at once.

Signs (as in MSS): +delta_r gives +r; +delta_s gives a nose-down moment.
Current: u_c, v_c from (Vc, beta_c) rotated by psi; the vertical current w_c from
``env[ENV_WC]`` (BODY heave, as MSS; 0 unless a scenario sets it).

Current MSS physics is used (spheroid semi-axes scaled by 1.0096, gravity
at 63.45 deg latitude, surge damping scaled by exp(-3 U_g) with MSS's
``U_g = sqrt(u + v^2)``, cylinder cross-flow drag).  The paper-era model
(early 2025) differs: a = L/2, b = D/2, g = 9.7975, exp(-3 U_r) on X and Y
damping, Hoerner's Cd.  We follow HEAD deliberately, since the validation
trajectories come from it.  ``U_g`` is clamped at 0 where MSS would go
complex (u + v^2 < 0, reversing), the only change.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ._kinematics import Rzyx, Tzyx, cross_flow_drag, cylinder_drag, gRvect, gravity, pose_outputs_6dof, sat, state_from_canonical
from .base import ENV_BETA_C, ENV_DELTA_MAX, ENV_THRUST, ENV_VC, ENV_WC, Vessel

__all__ = ["REMUS100", "rhs", "outputs"]

# --- parameters (MSS remus100.m) ---
RHO = 1026.0                 # water density in the model [kg/m^3]
RHO_BODY = 1025.0            # density used for the rigid-body spheroid [kg/m^3]
L_AUV = 1.6                  # length [m]
D_AUV = 0.19                 # diameter [m]
S_AREA = 0.7 * L_AUV * D_AUV  # planform area [m^2]
A_SPH = 1.0096 * L_AUV / 2   # spheroid semi-axis a [m]
B_SPH = 1.0096 * D_AUV / 2   # spheroid semi-axis b [m]
R44 = 0.3                    # added-mass ratio in roll [-]
R_BG = np.array([0.0, 0.0, 0.02])  # CG w.r.t. CO [m]
R_BB = np.array([0.0, 0.0, 0.0])   # CB w.r.t. CO [m]
CD_0 = 0.42 * np.pi * B_SPH**2 / S_AREA  # parasitic drag coefficient [-]
MU_LAT = np.deg2rad(63.446827)     # latitude for gravity [rad]
G_MU = gravity.py_func(MU_LAT)    # 9.8218 [m/s^2] (plain Python: importing compiles nothing)
DELTA_MAX = np.deg2rad(20.0)  # fin limit [rad]
N_MAX = 1525.0               # propeller limit [rpm]
D_PROP = 0.14                # propeller diameter [m]
T_PROP = 0.1                 # thrust deduction [-]
JA_MAX = 0.6632              # advance ratio at max speed [-]
KT_0, KQ_0 = 0.4566, 0.0700  # thrust/torque coefficients at J = 0 [-]
KT_MAX, KQ_MAX = 0.1798, 0.0312  # at J = Ja_max [-]
S_FIN = 0.00665              # fin area [m^2]
CL_DR, CL_DS = 0.5, 0.7      # rudder / stern-plane lift slopes [-]
A_R = A_S = 2 * S_FIN        # rudder / stern-plane area [m^2]
X_R = X_S = -A_SPH           # fin position [m]
T1 = T2 = 20.0               # surge / sway time constants [s]
T6 = 1.0                     # yaw time constant [s]
ZETA4, ZETA5 = 0.3, 0.8      # roll / pitch relative damping [-]


def _constant_matrices():
    """MRB, MA, M^-1 and the linear damping D (before the exp(-3 U_g) factor)."""
    a, b = A_SPH, B_SPH
    m = 4 / 3 * np.pi * RHO_BODY * a * b**2           # spheroid mass [kg]
    Ix = 2 / 5 * m * b**2
    Iy = 1 / 5 * m * (a**2 + b**2)
    H = np.eye(6)
    H[0:3, 3:6] = np.array([[0, R_BG[2], -R_BG[1]], [-R_BG[2], 0, R_BG[0]], [R_BG[1], -R_BG[0], 0]])
    MRB = H.T @ np.diag([m, m, m, Ix, Iy, Iy]) @ H
    # added mass of a prolate spheroid (Imlay 1961), rho = 1026
    mA = 4 / 3 * np.pi * RHO * a * b**2
    IxA = 2 / 5 * mA * b**2
    IyA = 1 / 5 * mA * (a**2 + b**2)
    e = np.sqrt(1 - (b / a) ** 2)
    alpha0 = 2 * (1 - e**2) / e**3 * (0.5 * np.log((1 + e) / (1 - e)) - e)
    beta0 = 1 / e**2 - (1 - e**2) / (2 * e**3) * np.log((1 + e) / (1 - e))
    k1 = alpha0 / (2 - alpha0)
    k2 = beta0 / (2 - beta0)
    kp = e**4 * (beta0 - alpha0) / ((2 - e**2) * (2 * e**2 - (2 - e**2) * (beta0 - alpha0)))
    MA = np.diag([mA * k1, mA * k2, mA * k2, R44 * IxA, kp * IyA, kp * IyA])
    M = MRB + MA
    W = m * G_MU
    w4 = np.sqrt(W * (R_BG[2] - R_BB[2]) / M[3, 3])
    w5 = np.sqrt(W * (R_BG[2] - R_BB[2]) / M[4, 4])
    D = np.diag([M[0, 0] / T1, M[1, 1] / T2, M[2, 2] / T2,
                 M[3, 3] * 2 * ZETA4 * w4, M[4, 4] * 2 * ZETA5 * w5, M[5, 5] / T6])
    return m, np.array([Ix, Iy, Iy]), MRB, MA, np.linalg.inv(M), D, W


MASS, I_DIAG, MRB, MA, MINV, D_LIN, WEIGHT = _constant_matrices()
AR_HULL = D_AUV**2 / S_AREA                                   # hull aspect ratio [-]
CL_ALPHA = np.pi * AR_HULL / (1 + np.sqrt(1 + (AR_HULL / 2) ** 2))  # hull lift slope [-]


@njit(cache=True)
def _cross(a0, a1, a2, b0, b1, b2):
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True)
def _coriolis(nu, nu_r):
    """(C_RB(nu) + C_A(nu_r)) nu_r for the spheroid (Fossen eqs. 3.57, 6.43), MSS's zeroed C_A entries.

    C_RB = H^T blockdiag(m S(w), -S(I_g w)) H with H = H(r_bG), applied as H^T (C_CG (H nu_r)).
    """
    p, q, r = nu[3], nu[4], nu[5]
    gx, gy, gz = R_BG[0], R_BG[1], R_BG[2]
    # a = H nu_r: linear part nu_r - r_bG x w_r
    cx, cy, cz = _cross(gx, gy, gz, nu_r[3], nu_r[4], nu_r[5])
    ax, ay, az = nu_r[0] - cx, nu_r[1] - cy, nu_r[2] - cz
    bx, by, bz = _cross(p, q, r, ax, ay, az)
    bx, by, bz = MASS * bx, MASS * by, MASS * bz
    Ip, Iq, Ir = I_DIAG[0] * p, I_DIAG[1] * q, I_DIAG[2] * r
    ex, ey, ez = _cross(Ip, Iq, Ir, nu_r[3], nu_r[4], nu_r[5])
    fx, fy, fz = _cross(gx, gy, gz, bx, by, bz)
    out = np.empty(6)
    out[0], out[1], out[2] = bx, by, bz
    out[3], out[4], out[5] = fx - ex, fy - ey, fz - ez
    # added mass, diagonal M_A: C_A = [[0, -S(a1)], [-S(a1), -S(a2)]], a1 = M_A11 nu1, a2 = M_A22 nu2
    a1 = (MA[0, 0] * nu_r[0], MA[1, 1] * nu_r[1], MA[2, 2] * nu_r[2])
    a2 = (MA[3, 3] * nu_r[3], MA[4, 4] * nu_r[4], MA[5, 5] * nu_r[5])
    C = np.zeros((6, 6))
    for blk_r, blk_c, a in ((0, 3, a1), (3, 0, a1), (3, 3, a2)):
        C[blk_r + 0, blk_c + 1] = a[2]
        C[blk_r + 0, blk_c + 2] = -a[1]
        C[blk_r + 1, blk_c + 0] = -a[2]
        C[blk_r + 1, blk_c + 2] = a[0]
        C[blk_r + 2, blk_c + 0] = a[1]
        C[blk_r + 2, blk_c + 1] = -a[0]
    C[4, 2] = 0.0; C[2, 4] = 0.0  # Munk moments removed (MSS)
    C[4, 0] = 0.0; C[0, 4] = 0.0
    C[5, 0] = 0.0; C[0, 5] = 0.0
    C[5, 1] = 0.0; C[1, 5] = 0.0
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += C[i, j] * nu_r[j]
        out[i] += acc
    return out


@njit(cache=True)
def rhs(x, u, env, xdot):
    """Remus 100 state derivative; x (12,), u (3,) [rad, rad, rpm], env (3,)."""
    nu = x[0:6]
    phi, theta, psi = x[9], x[10], x[11]
    delta_r = sat(u[0], env[ENV_DELTA_MAX])
    delta_s = sat(u[1], DELTA_MAX)
    n_p = sat(u[2], N_MAX) / 60.0                      # [rps]

    Vc, beta_c = env[ENV_VC], env[ENV_BETA_C]
    u_c = Vc * np.cos(beta_c - psi)
    v_c = Vc * np.sin(beta_c - psi)
    nu_r = nu.copy()
    nu_r[0] -= u_c
    nu_r[1] -= v_c
    nu_r[2] -= env[ENV_WC]                             # vertical current w_c, BODY heave (MSS)
    alpha = np.arctan2(nu_r[2], nu_r[0])              # angle of attack [rad]
    U_r = np.sqrt(nu_r[0] ** 2 + nu_r[1] ** 2 + nu_r[2] ** 2)
    U = np.sqrt(nu[0] ** 2 + nu[1] ** 2 + nu[2] ** 2)

    # propeller (Fossen 2021, eq. 9.7), advance speed from ground speed as in MSS
    Va = 0.944 * U
    if n_p > 0:
        X_prop = RHO * D_PROP**4 * (KT_0 * abs(n_p) * n_p + (KT_MAX - KT_0) / JA_MAX * (Va / D_PROP) * abs(n_p))
        K_prop = RHO * D_PROP**5 * (KQ_0 * abs(n_p) * n_p + (KQ_MAX - KQ_0) / JA_MAX * (Va / D_PROP) * abs(n_p))
    else:
        X_prop = RHO * D_PROP**4 * KT_0 * abs(n_p) * n_p
        K_prop = RHO * D_PROP**5 * KQ_0 * abs(n_p) * n_p

    # Coriolis forces C(nu) nu_r, written out (small BLAS calls dominate otherwise)
    Cnu = _coriolis(nu, nu_r)

    # damping, surge term faded with speed
    U_g = np.sqrt(max(nu[0] + nu[1] ** 2, 0.0))        # MSS: sqrt(u^1 + v^2)
    Dnu = np.empty(6)
    for i in range(6):
        Dnu[i] = D_LIN[i, i] * nu_r[i]
    Dnu[0] *= np.exp(-3.0 * U_g)

    # hull lift and drag
    CL = CL_ALPHA * alpha
    CD = CD_0 + CL * CL / (np.pi * 0.3 * AR_HULL)
    F_drag = 0.5 * RHO * U_r**2 * S_AREA * CD
    F_lift = 0.5 * RHO * U_r**2 * S_AREA * CL

    tau = np.zeros(6)
    tau[0] = -np.cos(alpha) * F_drag + np.sin(alpha) * F_lift
    tau[2] = -np.sin(alpha) * F_drag - np.cos(alpha) * F_lift
    cross_flow_drag(L_AUV, D_AUV, cylinder_drag(L_AUV, D_AUV, nu_r[1], nu_r[2]), nu_r, tau)

    # control surfaces
    U_rh2 = nu_r[0] ** 2 + nu_r[1] ** 2
    U_rv2 = nu_r[0] ** 2 + nu_r[2] ** 2
    X_r = -0.5 * RHO * U_rh2 * A_R * CL_DR * delta_r**2
    X_s = -0.5 * RHO * U_rv2 * A_S * CL_DS * delta_s**2
    Y_r = -0.5 * RHO * U_rh2 * A_R * CL_DR * delta_r
    Z_s = -0.5 * RHO * U_rv2 * A_S * CL_DS * delta_s
    tau[0] += (1 - T_PROP) * (X_prop * env[ENV_THRUST]) + X_r + X_s
    tau[1] += Y_r
    tau[2] += Z_s
    tau[3] += K_prop / 10.0
    tau[4] += -X_S * Z_s
    tau[5] += X_R * Y_r

    R = Rzyx(phi, theta, psi)
    g = gRvect(WEIGHT, WEIGHT, R, R_BG, R_BB)
    for i in range(6):
        tau[i] -= Cnu[i] + Dnu[i] + g[i]
    for i in range(6):
        acc = 0.0
        for j in range(6):
            acc += MINV[i, j] * tau[j]
        xdot[i] = acc
    xdot[0] += nu[5] * v_c                             # d/dt nu_c in BODY
    xdot[1] -= nu[5] * u_c
    T = Tzyx(phi, theta)
    for i in range(3):
        xdot[6 + i] = R[i, 0] * nu[0] + R[i, 1] * nu[1] + R[i, 2] * nu[2]
        xdot[9 + i] = T[i, 0] * nu[3] + T[i, 1] * nu[4] + T[i, 2] * nu[5]


@njit(cache=True)
def outputs(x, u, env, y):
    """Canonical outputs: x y z u v w p q r phi theta psi, then applied delta_r delta_s n."""
    pose_outputs_6dof(x, y)
    y[12] = sat(u[0], env[ENV_DELTA_MAX])
    y[13] = sat(u[1], DELTA_MAX)
    y[14] = sat(u[2], N_MAX)


@njit(cache=True)
def actuators(a, u, env, h, applied):
    """Applied fins and propeller [rad, rad, rpm]: the saturated commands, as ``outputs`` (MSS has no
    actuator dynamics, so ``a`` and ``h`` are unused).  For the twin's plan mode."""
    applied[0] = sat(u[0], env[ENV_DELTA_MAX])
    applied[1] = sat(u[1], DELTA_MAX)
    applied[2] = sat(u[2], N_MAX)


_STATES = ("u", "v", "w", "p", "q", "r", "x", "y", "z", "phi", "theta", "psi")


def x0(**canonical: float) -> np.ndarray:
    """Model state from canonical values (missing ones are 0)."""
    return state_from_canonical(_STATES, canonical)


REMUS100 = Vessel(
    name="remus100",
    length_m=L_AUV,
    title="Remus 100 AUV",
    dof=6,
    states=_STATES,
    controls=("delta_r", "delta_s", "n"),
    outputs=("x", "y", "z", "u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "delta_r", "delta_s", "n"),
    feature_states=("u", "v", "w", "p", "q", "r", "phi", "theta", "psi"),
    feature_controls=("delta_r", "delta_s", "n"),
    maneuvers=("waypoint", "zigzag"),
    supports_current=True,
    delta_max=DELTA_MAX,
    limits={"delta_r": DELTA_MAX, "delta_s": DELTA_MAX, "n": N_MAX},
    rates={"delta_r": "none (MSS applies the command at once)", "delta_s": "none", "n": "none"},
    rhs_kernel=rhs,
    output_kernel=outputs,
    actuator_kernel=actuators,
    x0=x0,
    default_initial={"u": 1.0, "z": 20.0},
    underwater=True,
    plot_states=("u", "theta", "psi"),
)
