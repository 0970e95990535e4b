"""NPS AUV, 6 DOF with 5 actuator states (MSS ``npsauv.m`` at HEAD 736a3d1; Healey & Lienard 1993).

L = 5.3 m, W = B = 53 400 N (m = 5443 kg).  States
``[u v w p q r x y z phi theta psi delta_r delta_s delta_bp delta_bs n]``
[m/s, rad/s, m, rad, rad, rpm]; commands ``[delta_r, delta_s, delta_bp,
delta_bs, n]`` [rad, rad, rad, rad, rpm].  The five actuators are
first-order lags (T = 0.1 s) on the command; the actuator *states* are
clipped before use (rudder at ``env[ENV_DELTA_MAX]``, 20 deg by default;
stern and bow planes 20 deg; 1500 rpm), the lag sees the raw command.

Signs: MSS has Ndr < 0, so its internal rudder gives -r for +delta_r.  Here
the rudder state and command are stored in the canonical sign (positive
gives +r): ``delta_r = -x13(MSS)`` and the internal command is ``-u[0]``.
delta_s, delta_bp, delta_bs keep the MSS sign.  ``B_DELTA`` is MSS's 2x4
fin matrix ``[[tau5], [tau6]] = u^2 B_delta [dr ds dbp dbs]`` (at u = n = 0)
with the rudder column negated for the canonical sign; ``M_DIAG`` is diag(M).

The propeller model keeps MSS's form ``prop = 0.012 n_p / (u + 1e-10)``
(n_p in rad/s): it divides by the *ground* surge u, so the model is only
meaningful for u > 0 (steady ground surge ~ 0.012 n_p).  The HEAD
cross-flow drag is used: the heave term enters as -Cz (2025-06-05 fix) and
the pitch integral keeps MSS's ``(w_r + xL q)`` local velocity as shipped.
Current: u_c, v_c from (Vc, beta_c) rotated by psi; the vertical current w_c from
``env[ENV_WC]`` (BODY heave, as MSS; 0 unless a scenario sets it).

Deviations: the rudder clip uses ``env[ENV_DELTA_MAX]`` instead of MSS's
fixed 20 deg; ``Ct + 1`` is clamped at 0 inside the square root where MSS
would go complex (reversed flow, prop < -2.98), the only other change.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ._kinematics import Rzyx, Tzyx, gvect, pose_outputs_6dof, sat, state_from_canonical
from .base import ENV_BETA_C, ENV_DELTA_MAX, ENV_THRUST, ENV_VC, ENV_WC, Vessel

__all__ = ["NPSAUV", "rhs", "outputs", "B_DELTA", "M_DIAG"]

# --- parameters (MSS npsauv.m) ---
L_AUV = 5.3                  # length [m]
G_ACC = 9.81                 # gravity [m/s^2]
W_AUV = 53400.0              # weight [N]
B_AUV = 53400.0              # buoyancy [N]
RHO = 1025.0                 # water density [kg/m^3]
MASS = W_AUV / G_ACC         # mass [kg]
ZG = 0.061                   # CG below CO [m] (xG = yG = 0)
R_BG = np.array([0.0, 0.0, ZG])   # CG w.r.t. CO [m]
R_BB = np.array([0.0, 0.0, 0.0])  # CB w.r.t. CO [m]
IX = 2038.0                  # roll inertia [kg m^2]
IY = 13587.0                 # pitch inertia [kg m^2]
IZ = 13587.0                 # yaw inertia [kg m^2]
IXY = -13.58                 # product of inertia [kg m^2]
IYZ = -13.58                 # product of inertia [kg m^2]
IXZ = -13.58                 # product of inertia [kg m^2]
CDY = 0.5                    # cross-flow drag coefficient, sway [-]
CDZ = 0.6                    # cross-flow drag coefficient, heave [-]
HX = 0.53                    # mean height of a strip [m]
BX = 0.53                    # mean width of a strip [m]
N_STRIPS = 11                # cross-flow stations over the length [-]
DX_STRIP = L_AUV / 10        # strip length [m]
EPS_DRAG = 1e-6              # cross-flow speed guard [m/s]
T_ACT = 0.1                  # actuator time constant, all five [s]
DELTA_MAX = np.deg2rad(20.0)  # fin limit (MSS rudder limit) [rad]
N_MAX = 1500.0               # propeller limit [rpm]
CD0_PROP = 0.00385           # propeller/drag coefficient [-]
K_PROP = 0.012               # surge per propeller speed [m/rad]
EPS_PROP = 1e-10             # division guard in prop [m/s]
CT_K = 0.008 * L_AUV**2 / 2  # thrust coefficient scale [m^2]

# prime-system scalings (Fossen 2021, App. D.2)
R2 = 0.5 * RHO * L_AUV**2    # [kg/m]
R3 = 0.5 * RHO * L_AUV**3    # [kg]
R4 = 0.5 * RHO * L_AUV**4    # [kg m]
R5 = 0.5 * RHO * L_AUV**5    # [kg m^2]
M_P = MASS / R3              # non-dimensional mass [-]

# --- non-dimensional hydrodynamic derivatives [-] ---
XPP = 7.0e-3
XQQ = -1.5e-2
XRR = 4.0e-3
XPR = 7.5e-4
XUDOT = -7.6e-3
XWQ = -2.0e-1
XVP = -3.0e-3
XVR = 2.0e-2
XQDS = 2.5e-2
XQDB2 = -1.3e-3
XRDR = -1.0e-3
XVV = 5.3e-2
XWW = 1.7e-1
XVDR = 1.7e-3
XWDS = 4.6e-2
XWDB2 = 0.5e-2
XDSDS = -1.0e-2
XDRDR = -1.0e-2
XQDSN = 2.0e-3
XWDSN = 3.5e-3
XDSDSN = -1.6e-3

YPDOT = 1.2e-4
YRDOT = 1.2e-3
YPQ = 4.0e-3
YQR = -6.5e-3
YVDOT = -5.5e-2
YP = 3.0e-3
YR = 3.0e-2
YVQ = 2.4e-2
YWP = 2.3e-1
YWR = -1.9e-2
YV = -1.0e-1
YVW = 6.8e-2
YDR = 2.7e-2

ZQDOT = -6.8e-3
ZPP = 1.3e-4
ZPR = 6.7e-3
ZRR = -7.4e-3
ZWDOT = -2.4e-1
ZQ = -1.4e-1
ZVP = -4.8e-2
ZVR = 4.5e-2
ZW = -3.0e-1
ZVV = -6.8e-2
ZDS = -7.3e-2
ZDB2 = -1.3e-2
ZQN = -2.9e-3
ZWN = -5.1e-3
ZDSN = -1.0e-2

KPDOT = -1.0e-3
KRDOT = -3.4e-5
KPQ = -6.9e-5
KQR = 1.7e-2
KVDOT = 1.2e-4
KP = -1.1e-2
KR = -8.4e-4
KVQ = -5.1e-3
KWP = -1.3e-4
KWR = 1.4e-2
KV = 3.1e-3
KVW = -1.9e-1
KDB2 = 0.0
KPN = -5.7e-4
KPROP = 0.0

MQDOT = -1.7e-2
MPP = 5.3e-5
MPR = 5.0e-3
MRR = 2.9e-3
MWDOT = -6.8e-3
MUQ = -6.8e-2
MVP = 1.2e-3
MVR = 1.7e-2
MUW = 1.0e-1
MVV = -2.6e-2
MDS = -4.1e-2
MDB2 = 3.5e-3
MQN = -1.6e-3
MWN = -2.9e-3
MDSN = -5.2e-3

NPDOT = -3.4e-5
NRDOT = -3.4e-3
NPQ = -2.1e-2
NQR = 2.7e-3
NVDOT = 1.2e-3
NP = -8.4e-4
NR = -1.6e-2
NVQ = -1.0e-2
NWP = -1.7e-2
NWR = 7.4e-3
NV = -7.4e-3
NVW = -2.7e-2
NDR = -1.3e-2
NPROP = 0.0


def _mass_matrix():
    """MRB, MA (prime derivatives scaled to SI) and M = MRB + MA."""
    Ig = np.array([[IX, -IXY, -IXZ], [-IXY, IY, -IYZ], [-IXZ, -IYZ, IZ]])
    S = np.array([[0.0, -R_BG[2], R_BG[1]], [R_BG[2], 0.0, -R_BG[0]], [-R_BG[1], R_BG[0], 0.0]])
    MRB = np.zeros((6, 6))
    MRB[0:3, 0:3] = MASS * np.eye(3)
    MRB[0:3, 3:6] = -MASS * S
    MRB[3:6, 0:3] = MASS * S
    MRB[3:6, 3:6] = Ig
    A = np.array([
        [XUDOT, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, YVDOT, 0.0, YPDOT, 0.0, YRDOT],
        [0.0, 0.0, ZWDOT, 0.0, ZQDOT, 0.0],
        [0.0, KVDOT, 0.0, KPDOT, 0.0, KRDOT],
        [0.0, 0.0, MWDOT, 0.0, MQDOT, 0.0],
        [0.0, NVDOT, 0.0, NPDOT, 0.0, NRDOT],
    ])
    Tinv = np.diag([1.0, 1.0, 1.0, L_AUV, L_AUV, L_AUV])
    MA = -R3 * Tinv @ A @ Tinv
    return MRB, MA, MRB + MA


MRB, MA, M_MAT = _mass_matrix()
MINV = np.linalg.inv(M_MAT)
M_DIAG = np.diag(M_MAT).copy()   # [kg, kg, kg, kg m^2, kg m^2, kg m^2]
# [tau5, tau6] = u^2 B_DELTA [delta_r, delta_s, delta_bp, delta_bs] at u = n = 0 (epsilon = -1),
# rudder column in the canonical sign (MSS's column negated)
B_DELTA = np.array([
    [0.0, R3 * (MDS - MDSN), R3 * MDB2, R3 * MDB2],
    [-R3 * NDR, 0.0, 0.0, 0.0],
])


@njit(cache=True)
def rhs(x, u, env, xdot):
    """NPS AUV state derivative; x (17,), u (5,) [rad x4, rpm], env (3,)."""
    uu, v, w = x[0], x[1], x[2]
    p, q, r = x[3], x[4], x[5]
    phi, theta, psi = x[9], x[10], x[11]

    # applied actuators (clipped states); the model's rudder sign is the opposite
    dr_can = sat(x[12], env[ENV_DELTA_MAX])
    d_r = -dr_can
    d_s = sat(x[13], DELTA_MAX)
    d_bp = sat(x[14], DELTA_MAX)
    d_bs = sat(x[15], DELTA_MAX)
    n_rpm = sat(x[16], N_MAX)
    n_p = n_rpm / 60.0 * 2.0 * np.pi                  # [rad/s]

    Vc, beta_c = env[ENV_VC], env[ENV_BETA_C]
    u_c = Vc * np.cos(beta_c - psi)
    v_c = Vc * np.sin(beta_c - psi)
    u_r = uu - u_c
    v_r = v - v_c
    w_r = w - env[ENV_WC]

    # propulsion (ground surge in the advance ratio, as in MSS: needs u > 0)
    prop = K_PROP * n_p / (uu + EPS_PROP)
    X_prop = CD0_PROP * (abs(prop) * prop * env[ENV_THRUST] - 1.0)   # thrust fraction (a "thruster" fault)
    Ct = CT_K * abs(prop) * prop
    eps = -1.0 + np.sign(n_p) / np.sign(uu + EPS_PROP) * \
        (np.sqrt(max(Ct + 1.0, 0.0)) - 1.0) / (np.sqrt(CT_K + 1.0) - 1.0 + EPS_PROP)

    d_b2 = d_bp + d_bs
    ur2 = u_r * u_r
    tau1 = (R3 * (XRDR * u_r * r * d_r + (XQDS * d_s + XQDB2 * d_b2) * u_r * q)
            + R2 * (XVDR * u_r * v_r * d_r + (XWDS * d_s + XWDB2 * d_b2) * u_r * w_r
                    + (XDSDS * d_s * d_s + XDRDR * d_r * d_r) * ur2)
            + R3 * XQDSN * u_r * q * d_s * eps
            + R2 * (XWDSN * u_r * w_r * d_s + XDSDSN * ur2 * d_s * d_s) * eps
            + R2 * ur2 * X_prop)
    tau2 = R2 * YDR * ur2 * d_r
    tau3 = (R2 * ur2 * (ZDS * d_s + ZDB2 * d_b2)
            + R3 * ZQN * u_r * q * eps + R2 * (ZWN * u_r * w_r + ZDSN * ur2 * d_s) * eps)
    tau4 = R4 * KPN * u_r * p * eps + R3 * ur2 * u_r * KPROP + R3 * ur2 * KDB2 * d_b2
    tau5 = (R4 * MQN * u_r * q * eps + R3 * (MWN * w_r * u_r + MDSN * ur2 * d_s) * eps
            + R3 * ur2 * (MDS * d_s + MDB2 * d_b2))
    tau6 = R3 * ur2 * NPROP + R3 * ur2 * NDR * d_r

    # hydrodynamics and rigid-body terms (xG = yG = 0)
    tau1 += (R2 * (XVV * v_r * v_r + XWW * w_r * w_r)
             + R3 * ((M_P + XVR) * v_r * r + (XWQ - M_P) * w_r * q + XVP * v_r * p)
             + R4 * (XQQ * q * q + XRR * r * r + (XPR - M_P * ZG / L_AUV) * p * r + XPP * p * p))
    tau2 += (R2 * (YV * u_r * v_r + YVW * v_r * w_r)
             + R3 * (YP * u_r * p + YR * u_r * r + YVQ * v_r * q + YWP * w_r * p + YWR * w_r * r)
             + R4 * (YPQ * p * q + YQR * q * r)
             - MASS * (u_r * r - w_r * p + ZG * q * r))
    tau3 += (R2 * (ZW * w_r * u_r + ZVV * v_r * v_r)
             + R3 * (ZQ * u_r * q + ZVP * v_r * p + ZVR * v_r * r)
             + R4 * (ZPP * p * p + ZPR * p * r + ZRR * r * r)
             + MASS * (v_r * p - u_r * q - ZG * (p * p + q * q)))
    tau4 += (R3 * (KV * u_r * v_r + KVW * v_r * w_r)
             + R4 * (KP * u_r * p + KR * u_r * r + KVQ * v_r * q + KWP * w_r * p + KWR * w_r * r)
             + R5 * (KPQ * p * q + KQR * q * r)
             + (IY - IZ) * q * r - IXY * p * r - (r * r - q * q) * IYZ + IXZ * p * q
             + MASS * ZG * (u_r * r - w_r * p))
    tau5 += (R3 * (MUW * u_r * w_r + MVV * v_r * v_r)
             + R4 * (MUQ * u_r * q + MVP * v_r * p + MVR * v_r * r)
             + R5 * (MPP * p * p + MPR * p * r + MRR * r * r)
             - (IZ - IX) * p * r + IXY * q * r - IYZ * p * q - (p * p - r * r) * IXZ
             - MASS * ZG * (w_r * q - v_r * r))
    tau6 += (R3 * (NV * u_r * v_r + NVW * v_r * w_r)
             + R4 * (NP * u_r * p + NR * u_r * r + NVQ * v_r * q + NWP * w_r * p + NWR * w_r * r)
             + R5 * (NPQ * p * q + NQR * q * r)
             + (IX - IY) * p * q + (p * p - q * q) * IXY + IYZ * p * r - IXZ * q * r)

    # cross-flow drag, 11 strips (HEAD signs; the pitch sum uses w_r + xL q as MSS)
    Cy = 0.0
    Cz = 0.0
    Cm = 0.0
    Cn = 0.0
    for i in range(N_STRIPS):
        xL = -L_AUV / 2 + i * DX_STRIP
        a = v_r + xL * r
        c = w_r - xL * q
        Ucf = np.sqrt(a * a + c * c) + EPS_DRAG
        d = (CDY * HX * a * a + CDZ * BX * c * c) * DX_STRIP / Ucf
        Cy += d * a
        Cz += d * c
        Cm += d * (w_r + xL * q) * xL
        Cn += d * a * xL
    k = 0.5 * RHO
    tau2 -= k * Cy
    tau3 -= k * Cz
    tau5 -= k * Cm
    tau6 -= k * Cn

    # restoring forces
    g = gvect(W_AUV, B_AUV, theta, phi, R_BG, R_BB)
    tau1 -= g[0]
    tau2 -= g[1]
    tau3 -= g[2]
    tau4 -= g[3]
    tau5 -= g[4]
    tau6 -= g[5]

    for i in range(6):
        xdot[i] = (MINV[i, 0] * tau1 + MINV[i, 1] * tau2 + MINV[i, 2] * tau3
                   + MINV[i, 3] * tau4 + MINV[i, 4] * tau5 + MINV[i, 5] * tau6)
    xdot[0] += v_c * r                                 # d/dt nu_c in BODY
    xdot[1] -= u_c * r

    R = Rzyx(phi, theta, psi)
    T = Tzyx(phi, theta)
    for i in range(3):
        xdot[6 + i] = R[i, 0] * uu + R[i, 1] * v + R[i, 2] * w
        xdot[9 + i] = T[i, 0] * p + T[i, 1] * q + T[i, 2] * r

    # first-order actuators on the raw command (canonical rudder sign on both sides)
    xdot[12] = (u[0] - dr_can) / T_ACT
    xdot[13] = (u[1] - d_s) / T_ACT
    xdot[14] = (u[2] - d_bp) / T_ACT
    xdot[15] = (u[3] - d_bs) / T_ACT
    xdot[16] = (u[4] - n_rpm) / T_ACT


@njit(cache=True)
def outputs(x, u, env, y):
    """Canonical outputs: x y z u v w p q r phi theta psi, then the clipped actuator states."""
    pose_outputs_6dof(x, y)
    y[12] = sat(x[12], env[ENV_DELTA_MAX])
    y[13] = sat(x[13], DELTA_MAX)
    y[14] = sat(x[14], DELTA_MAX)
    y[15] = sat(x[15], DELTA_MAX)
    y[16] = sat(x[16], N_MAX)


@njit(cache=True)
def actuators(a, u, env, h, applied):
    """One step h [s] of the first-order actuators of ``rhs`` (T_ACT = 0.1 s on the raw command) on
    a = [delta_r, delta_s, delta_bp, delta_bs, n]; the clipped values of ``outputs`` go to
    ``applied``.  For the twin's plan mode (the simulator integrates the same law in ``rhs``)."""
    for i in range(5):
        a[i] += h * (u[i] - a[i]) / T_ACT
    applied[0] = sat(a[0], env[ENV_DELTA_MAX])
    for i in range(1, 4):
        applied[i] = sat(a[i], DELTA_MAX)
    applied[4] = sat(a[4], N_MAX)


_STATES = ("u", "v", "w", "p", "q", "r", "x", "y", "z", "phi", "theta", "psi",
           "delta_r", "delta_s", "delta_bp", "delta_bs", "n")


def x0(**canonical: float) -> np.ndarray:
    """Model state from canonical values (missing ones are 0; delta_r in the canonical sign, n in rpm)."""
    return state_from_canonical(_STATES, canonical)


NPSAUV = Vessel(
    name="npsauv",
    length_m=L_AUV,
    title="NPS AUV",
    dof=6,
    states=_STATES,
    controls=("delta_r", "delta_s", "delta_bp", "delta_bs", "n"),
    outputs=("x", "y", "z", "u", "v", "w", "p", "q", "r", "phi", "theta", "psi",
             "delta_r", "delta_s", "delta_bp", "delta_bs", "n"),
    feature_states=("u", "v", "w", "p", "q", "r", "phi", "theta", "psi"),
    feature_controls=("delta_r", "delta_s", "delta_bp", "delta_bs", "n"),
    maneuvers=("waypoint",),
    supports_current=True,
    delta_max=DELTA_MAX,
    limits={"delta_r": DELTA_MAX, "delta_s": DELTA_MAX, "delta_bp": DELTA_MAX, "delta_bs": DELTA_MAX,
            "n": N_MAX},
    rates={"delta_r": "first-order lag, T = 0.1 s", "delta_s": "first-order lag, T = 0.1 s",
           "delta_bp": "first-order lag, T = 0.1 s", "delta_bs": "first-order lag, T = 0.1 s",
           "n": "first-order lag, T = 0.1 s"},
    rhs_kernel=rhs,
    output_kernel=outputs,
    actuator_kernel=actuators,
    x0=x0,
    default_initial={"u": 1.0, "z": 20.0, "n": 1000.0},
    underwater=True,
    plot_states=("u", "theta", "psi"),
)
