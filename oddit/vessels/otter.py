"""Maritime Robotics Otter USV, 6 DOF (MSS ``otter.m`` at HEAD 736a3d1; Fossen 2021).

L = 2.0 m, B = 1.08 m, twin-pontoon catamaran, 55 kg hull plus a payload of
25 kg at r_p = [0.05, 0, -0.35] m (the MSS scripts' values, module
constants here).  States ``[u v w p q r x y z phi theta psi]``; commands
``[n_left, n_right]`` in rpm, converted to rad/s and clipped to MSS's
asymmetric limits [-101.7367, 103.9309] rad/s.  ``otter.m`` has no propeller
dynamics: SIMotter's 0.1 s propeller lag belongs to the controller.

HEAD physics is followed throughout: the inertia dyadic about the total CG
with the hull and payload lever arms measured from that CG (2026-04-20
form), Xu_dot from ``addedMassSurge``, the Munk terms kept in C_A (so the
straight course is directionally unstable), Hoerner cross-flow drag in
sway, heave, pitch and yaw, quadratic yaw damping, and the payload trim
G (eta - eta0) with the Euler-rate matrix J evaluated at eta - eta0.

Sign: n_left > n_right gives a positive yaw moment and so a positive r;
there is no rudder (``delta_max = 0``, ``env[ENV_DELTA_MAX]`` is unused).
The current enters as in MSS through nu_r = nu - nu_c and d/dt nu_c.
Nothing deviates from MSS except the numerical route (M^-1 is inverted
once at import, C nu_r is evaluated in closed form).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ._kinematics import Hmtrx as _Hmtrx, Rzyx, Smtrx as _Smtrx, Tzyx, cross_flow_drag, hoerner, pose_outputs_6dof, state_from_canonical
from .base import ENV_BETA_C, ENV_BETA_W, ENV_THRUST, ENV_VC, ENV_VW, Vessel
from .wind import blendermann_load, relative_wind, wind_area

__all__ = ["OTTER", "rhs", "outputs"]

# --- parameters (MSS otter.m) ---
G_ACC = 9.81                 # acceleration of gravity [m/s^2]
RHO = 1025.0                 # water density [kg/m^3]
L_OTTER = 2.0                # length [m]
B_OTTER = 1.08               # beam [m]
# Wind (the realistic world): MSS's Otter has no wind model; a stand-in, Blendermann's "speed boat" with the
# hull and payload above water estimated at 0.35 m high (1.08 m x 0.35 m frontal, 2 m x 0.35 m lateral), docs/simulator.md.
WIND_AREA = wind_area("speed boat", AFw=0.38, ALw=0.70, s_L=0.0, L_oa=2.0)
M_HULL = 55.0                # hull mass [kg]
R_G_HULL = np.array([0.2, 0.0, -0.2])  # hull CG w.r.t. CO [m]
R44 = 0.4 * B_OTTER          # roll radius of gyration [m]
R55 = 0.25 * L_OTTER         # pitch radius of gyration [m]
R66 = 0.25 * L_OTTER         # yaw radius of gyration [m]
T_SWAY = 1.0                 # sway time constant [s]
T_YAW = 1.0                  # yaw time constant [s]
U_MAX = 6 * 0.5144           # maximum forward speed, 6 knots [m/s]
B_PONT = 0.25                # beam of one pontoon [m]
Y_PONT = 0.395               # centerline to pontoon waterline-area centre [m]
CW_PONT = 0.75               # pontoon waterline-area coefficient [-]
CB_PONT = 0.4                # pontoon block coefficient [-]
LCF = -0.2                   # longitudinal centre of flotation w.r.t. CO [m]
M_PAYLOAD = 25.0             # payload mass [kg]
R_PAYLOAD = np.array([0.05, 0.0, -0.35])  # payload position w.r.t. CO [m]
K_POS = 0.02216 / 2          # thrust coefficient, one propeller, n > 0 [N s^2/rad^2]
K_NEG = 0.01289 / 2          # thrust coefficient, one propeller, n <= 0 [N s^2/rad^2]
N_MAX = np.sqrt(0.5 * 24.4 * G_ACC / K_POS)   # max propeller speed, 103.9309 [rad/s]
N_MIN = -np.sqrt(0.5 * 13.6 * G_ACC / K_NEG)  # min propeller speed, -101.7367 [rad/s]
RPM2RAD = 2.0 * np.pi / 60.0  # [rad/s per rpm]
RAD2RPM = 60.0 / (2.0 * np.pi)  # [rpm per rad/s]
N_MAX_RPM = N_MAX * RAD2RPM   # max propeller speed [rpm]
N_MIN_RPM = N_MIN * RAD2RPM   # min propeller speed [rpm]


def _constant_matrices(r_payload: np.ndarray = R_PAYLOAD):
    """Mass, inertia, hydrostatics and damping of the Otter loaded with M_PAYLOAD at ``r_payload`` [m].
    Plain Python (the kernels' ``py_func``): importing the module compiles nothing."""
    Smtrx, Hmtrx = _Smtrx.py_func, _Hmtrx.py_func
    m, mp = M_HULL, M_PAYLOAD
    m_tot = m + mp
    nabla = m_tot / RHO                                    # displaced volume [m^3]
    draft = nabla / (2 * CB_PONT * B_PONT * L_OTTER)       # [m]
    r_g = (m * R_G_HULL + mp * r_payload) / m_tot          # total CG w.r.t. CO [m]
    S_hull = Smtrx(R_G_HULL - r_g)
    S_pay = Smtrx(r_payload - r_g)
    Ig = m * np.diag([R44**2, R55**2, R66**2]) - m * S_hull @ S_hull - mp * S_pay @ S_pay

    H = Hmtrx(r_g)
    MRB_CG = np.zeros((6, 6))
    MRB_CG[0:3, 0:3] = m_tot * np.eye(3)
    MRB_CG[3:6, 3:6] = Ig
    MRB = H.T @ MRB_CG @ H

    X_udot = 2.7 * RHO * (m / RHO) ** (5 / 3) / L_OTTER**2  # addedMassSurge, hull mass only
    MA_diag = np.array([X_udot, 1.5 * m, 1.0 * m, 0.2 * Ig[0, 0], 0.8 * Ig[1, 1], 1.7 * Ig[2, 2]])
    M = MRB + np.diag(MA_diag)

    # hydrostatics of the two pontoons, in the CF, moved to the CO
    Aw = CW_PONT * L_OTTER * B_PONT
    I_T = (2 * (1 / 12) * L_OTTER * B_PONT**3 * (6 * CW_PONT**3 / ((1 + CW_PONT) * (1 + 2 * CW_PONT)))
           + 2 * Aw * Y_PONT**2)
    I_L = 0.8 * 2 * (1 / 12) * B_PONT * L_OTTER**3
    KB = (1 / 3) * (5 * draft / 2 - 0.5 * nabla / (L_OTTER * B_PONT))
    KG = draft - r_g[2]
    GM_T = KB + I_T / nabla - KG
    GM_L = KB + I_L / nabla - KG
    G33 = RHO * G_ACC * 2 * Aw
    G44 = RHO * G_ACC * nabla * GM_T
    G55 = RHO * G_ACC * nabla * GM_L
    H_cf = Hmtrx(np.array([LCF, 0.0, 0.0]))
    G = H_cf.T @ np.diag([0.0, 0.0, G33, G44, G55, 0.0]) @ H_cf

    w3 = np.sqrt(G33 / M[2, 2])
    w4 = np.sqrt(G44 / M[3, 3])
    w5 = np.sqrt(G55 / M[4, 4])
    # linear damping coefficients (positive numbers, the force is -D nu_r)
    D_diag = np.array([24.4 * G_ACC / U_MAX, M[1, 1] / T_SWAY, 2 * 0.3 * w3 * M[2, 2],
                       2 * 0.2 * w4 * M[3, 3], 2 * 0.4 * w5 * M[4, 4], M[5, 5] / T_YAW])

    Minv = np.linalg.inv(M)
    Ginv_trim = np.linalg.inv(G[2:5, 2:5])                 # (z, phi, theta) block for the trim
    return m_tot, r_g, Ig, M, Minv, MA_diag, G, Ginv_trim, D_diag, draft


M_TOTAL, R_G, I_G, M_MAT, MINV, MA_DIAG, G_MAT, GINV_TRIM, D_DIAG, DRAFT = _constant_matrices()
# The mass matrix MSS's otter() returns when called without arguments (the payload at the CO, rp = 0);
# SIMotter.m designs its heading autopilot on it (oddit.sim.pilots, fidelity "mss")
M_MAT_PAYLOAD_AT_CO = _constant_matrices(np.zeros(3))[3]
CD_2D = hoerner.py_func(B_PONT, DRAFT)                           # Hoerner cross-flow Cd, 1.004 [-]
W_PAYLOAD = M_PAYLOAD * G_ACC                              # payload weight [N]


@njit(cache=True)
def _thrust(n):
    """Propeller thrust [N] of one saturated shaft speed n [rad/s]."""
    if n > 0.0:
        return K_POS * n * abs(n)
    return K_NEG * n * abs(n)


@njit(cache=True)
def rhs(x, u, env, xdot):
    """Otter state derivative; x (12,), u (2,) = [n_left, n_right] [rpm], env (ENV_SIZE,)."""
    uu, vv, ww, p, q, r = x[0], x[1], x[2], x[3], x[4], x[5]
    phi, theta, psi = x[9], x[10], x[11]
    n1 = min(max(u[0] * RPM2RAD, N_MIN), N_MAX)             # [rad/s]
    n2 = min(max(u[1] * RPM2RAD, N_MIN), N_MAX)
    T1 = _thrust(n1) * env[ENV_THRUST]                   # the left propeller's thrust fraction (a "thruster" fault)
    T2 = _thrust(n2)

    Vc, beta_c = env[ENV_VC], env[ENV_BETA_C]
    u_c = Vc * np.cos(beta_c - psi)
    v_c = Vc * np.sin(beta_c - psi)
    nu_r = np.empty(6)
    nu_r[0] = uu - u_c
    nu_r[1] = vv - v_c
    nu_r[2] = ww
    nu_r[3] = p
    nu_r[4] = q
    nu_r[5] = r
    ur, vr, wr = nu_r[0], nu_r[1], nu_r[2]

    # forces that are not -C nu_r - G (eta - eta0): propellers, damping, cross-flow
    f = np.zeros(6)
    f[0] = T1 + T2 - D_DIAG[0] * ur
    f[1] = -D_DIAG[1] * vr
    f[2] = -D_DIAG[2] * wr
    f[3] = -D_DIAG[3] * p
    f[4] = -D_DIAG[4] * q
    f[5] = Y_PONT * (T1 - T2) - D_DIAG[5] * (1.0 + 10.0 * abs(r)) * r
    cross_flow_drag(L_OTTER, DRAFT, CD_2D, nu_r, f)         # sway, heave, pitch, yaw strips
    if env[ENV_VW] > 0.0:                                  # wind load on the surge, sway and yaw (3 DOF, as MSS)
        gamma_r, V_r = relative_wind(uu, vv, psi, env[ENV_VW], env[ENV_BETA_W])
        Xw, Yw, Nw = blendermann_load(gamma_r, V_r, WIND_AREA)
        f[0] += Xw
        f[1] += Yw
        f[5] += Nw

    # rigid-body Coriolis about the CG moved to the CO, applied to nu_r
    gx, gy, gz = R_G[0], R_G[1], R_G[2]
    vgx = ur + (q * gz - r * gy)                           # nu_r linear part + w x r_g
    vgy = vr + (r * gx - p * gz)
    vgz = wr + (p * gy - q * gx)
    fx = M_TOTAL * (q * vgz - r * vgy)                     # m w x v_g
    fy = M_TOTAL * (r * vgx - p * vgz)
    fz = M_TOTAL * (p * vgy - q * vgx)
    hx = I_G[0, 0] * p + I_G[0, 1] * q + I_G[0, 2] * r     # Ig w
    hy = I_G[1, 0] * p + I_G[1, 1] * q + I_G[1, 2] * r
    hz = I_G[2, 0] * p + I_G[2, 1] * q + I_G[2, 2] * r
    f[0] -= fx
    f[1] -= fy
    f[2] -= fz
    f[3] -= (gy * fz - gz * fy) + (q * hz - r * hy)        # r_g x f + w x (Ig w)
    f[4] -= (gz * fx - gx * fz) + (r * hx - p * hz)
    f[5] -= (gx * fy - gy * fx) + (p * hy - q * hx)

    # added-mass Coriolis, m2c of a diagonal MA (Munk terms kept)
    ax, ay, az = MA_DIAG[0] * ur, MA_DIAG[1] * vr, MA_DIAG[2] * wr
    bx, by, bz = MA_DIAG[3] * p, MA_DIAG[4] * q, MA_DIAG[5] * r
    f[0] -= q * az - r * ay                                # w x a1
    f[1] -= r * ax - p * az
    f[2] -= p * ay - q * ax
    f[3] -= (vr * az - wr * ay) + (q * bz - r * by)        # v x a1 + w x a2
    f[4] -= (wr * ax - ur * az) + (r * bx - p * bz)
    f[5] -= (ur * ay - vr * ax) + (p * by - q * bx)

    # payload trim eta0 = [0 0 z0 phi0 theta0 0] from G eta0 = g0, then -G (eta - eta0)
    sth, cth = np.sin(theta), np.cos(theta)
    sphi, cphi = np.sin(phi), np.cos(phi)
    Fx = -W_PAYLOAD * sth                                  # payload weight in BODY
    Fy = W_PAYLOAD * cth * sphi
    Fz = W_PAYLOAD * cth * cphi
    g0_3 = Fz
    g0_4 = R_PAYLOAD[1] * Fz - R_PAYLOAD[2] * Fy
    g0_5 = R_PAYLOAD[2] * Fx - R_PAYLOAD[0] * Fz
    z0 = GINV_TRIM[0, 0] * g0_3 + GINV_TRIM[0, 1] * g0_4 + GINV_TRIM[0, 2] * g0_5
    phi0 = GINV_TRIM[1, 0] * g0_3 + GINV_TRIM[1, 1] * g0_4 + GINV_TRIM[1, 2] * g0_5
    theta0 = GINV_TRIM[2, 0] * g0_3 + GINV_TRIM[2, 1] * g0_4 + GINV_TRIM[2, 2] * g0_5
    e = np.empty(6)
    e[0] = x[6]
    e[1] = x[7]
    e[2] = x[8] - z0
    e[3] = phi - phi0
    e[4] = theta - theta0
    e[5] = psi
    for i in range(6):
        s = 0.0
        for j in range(6):
            s += G_MAT[i, j] * e[j]
        f[i] -= s

    for i in range(6):
        s = 0.0
        for j in range(6):
            s += MINV[i, j] * f[j]
        xdot[i] = s
    xdot[0] += r * v_c                                     # d/dt nu_c = -w x [u_c v_c 0]
    xdot[1] -= r * u_c
    xdot[2] += q * u_c - p * v_c

    R = Rzyx(e[3], e[4], psi)                              # J at the shifted attitude (MSS)
    T = Tzyx(e[3], e[4])
    for i in range(3):
        xdot[6 + i] = R[i, 0] * uu + R[i, 1] * vv + R[i, 2] * ww
        xdot[9 + i] = T[i, 0] * p + T[i, 1] * q + T[i, 2] * r


@njit(cache=True)
def outputs(x, u, env, y):
    """Canonical outputs: x y z u v w p q r phi theta psi, then applied n_left n_right [rpm]."""
    pose_outputs_6dof(x, y)
    y[12] = min(max(u[0] * RPM2RAD, N_MIN), N_MAX) * RAD2RPM
    y[13] = min(max(u[1] * RPM2RAD, N_MIN), N_MAX) * RAD2RPM


@njit(cache=True)
def actuators(a, u, env, h, applied):
    """Applied propeller speeds [rpm]: the commands within the propeller limits, as ``outputs``
    (the pilot models the propeller lag itself, so ``a`` and ``h`` are unused).  For the twin's plan mode."""
    for i in range(2):
        applied[i] = min(max(u[i] * RPM2RAD, N_MIN), N_MAX) * RAD2RPM


_STATES = ("u", "v", "w", "p", "q", "r", "x", "y", "z", "phi", "theta", "psi")


def x0(**canonical: float) -> np.ndarray:
    """Model state from canonical values (missing ones are 0)."""
    return state_from_canonical(_STATES, canonical)


OTTER = Vessel(
    name="otter",
    length_m=L_OTTER,
    title="Maritime Robotics Otter USV",
    dof=6,
    states=_STATES,
    controls=("n_left", "n_right"),
    outputs=("x", "y", "z", "u", "v", "w", "p", "q", "r", "phi", "theta", "psi", "n_left", "n_right"),
    feature_states=("u", "v", "w", "p", "q", "r", "phi", "theta", "psi"),
    feature_controls=("n_left", "n_right"),
    maneuvers=("waypoint",),
    supports_current=True,
    delta_max=0.0,
    limits={"n_left": float(N_MAX_RPM), "n_right": float(N_MAX_RPM)},
    rates={"n_left": f"none in the model; reverse limit {N_MIN_RPM:.2f} rpm (SIMotter's 0.1 s lag is the controller's)",
           "n_right": f"none in the model; reverse limit {N_MIN_RPM:.2f} rpm"},
    rhs_kernel=rhs,
    output_kernel=outputs,
    actuator_kernel=actuators,
    x0=x0,
    default_initial={},
)
