"""Closed-loop controllers per vessel and manoeuvre, composed from ``oddit.sim.guidance``.

Each pilot is a Numba kernel with one signature::

    pilot(t, y, pos_meas, cs, cp, wps, n_wp, h, u)

``y`` holds the vessel's canonical outputs (true states), ``pos_meas`` the
positions the guidance sees (x, y, z with sensor noise), ``cs`` the pilot's
own state (mutated; ``cs[0]`` the active leg, ``cs[1]`` 1 once the last
waypoint is reached), ``cp`` its parameters and ``u`` receives the commands
in the vessel's ``controls`` order.  Gains follow the MSS SIM scripts
(reference/vessels.md section 6).  The last entry of a waypoint pilot's ``cp``
is its fidelity, 1 for ``"mss"`` (every closed-loop choice as the SIM script
makes it) and 0 for ``"robust"`` (ours); ``docs/simulator.md`` lists each
difference.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
from numba import njit

from . import guidance as g
from ..errors import ConfigError
from ..vessels import container, mariner, npsauv, otter, remus100
from ..vessels._kinematics import sat, ssa

__all__ = ["Pilot", "PILOTS", "get_pilot"]

INTEGRATE_BELOW = np.deg2rad(10.0)  # robust: heading/course integrators (Mariner, AUVs) run only inside this error [rad]


def _idx(vessel, name: str) -> int:
    return vessel.outputs.index(name)


# ---------------------------------------------------------------- Mariner
# LOS course autopilot (SIMmariner, ControlFlag 2): course and course rate are estimated
# by MSS's 5-state EKF from the (possibly noisy) positions, so sensor noise acts through it.
_M_X, _M_Y, _M_U, _M_V, _M_R, _M_PSI = (_idx(mariner.MARINER, c) for c in ("x", "y", "u", "v", "r", "psi"))
M_T, M_K, M_WN = 107.3, 0.185, 0.05          # Nomoto time constant [s], gain [1/s], bandwidth [rad/s]
M_KP = (M_T / M_K) * M_WN**2                  # [-]
M_TD = M_T / (M_K * M_KP) * (2 * M_WN - 1 / M_T)  # [s]
M_TI = 10 / M_WN                              # [s]
M_DELTA_MAX = np.deg2rad(40.0)                # autopilot command limit [rad]
M_OMEGA_MAX = np.deg2rad(1.0)                 # course-rate limit [rad/s]
M_EKF_Z = 2                                   # EKF measurement update every Z-th step (10 Hz)
M_EKF_Q, M_EKF_R = 10.0, 1000.0               # EKF process [m^2/s^4 ...] and measurement [m^2] variances (MSS)
M_EKF_ALPHA = 1e-5                            # EKF Gauss-Markov rates of U and omega_chi [1/s]
M_CS = 6                                      # pilot state before the EKF: [leg, done, chi_d, omega_d, e_int, delta_c]
M_XC = M_CS + 31                              # after x_hat, P, step counter: the last corrected estimate
M_CS_N = M_XC + 5


@njit(cache=True)
def mariner_waypoint(t, y, pm, cs, cp, wps, n_wp, h, u):
    """cp = [Delta_h, R_switch, K_f, mss];
    cs = [leg, done, chi_d, omega_chi_d, e_int, delta_c, x_prd(5), P(25), k, x_hat(5)].

    robust: the autopilot reads the EKF's prediction for this step, integrates only near the
    set-point and saturates the command only where it is applied.  mss (SIMmariner.m): it reads the
    corrected estimate EKF_5states returned at the previous step, always integrates, and saturates
    delta_c in place before the command filter's update.
    """
    Delta_h, R_switch, K_f, mss = cp[0], cp[1], cp[2], cp[3] > 0.5
    xh = cs[M_CS:M_CS + 5]
    P = cs[M_CS + 5:M_CS + 30].reshape(5, 5)
    xc = cs[M_XC:M_XC + 5]
    est = xc if mss else xh
    chi_hat, omega_hat = est[3], est[4]
    pi_h, y_e, leg = g.path_2d(pm[0], pm[1], wps, n_wp, int(cs[0]), R_switch)
    cs[0] = leg
    cs[1] = 1.0 if leg == n_wp - 1 else 0.0
    chi_d, omega_d = g.los_observer(cs[2], cs[3], g.los_course(pi_h, y_e, Delta_h), h, K_f)
    omega_d = sat(omega_d, M_OMEGA_MAX)
    e = ssa(chi_hat - chi_d)
    delta_pid = omega_d / M_K - M_KP * (e + M_TD * (omega_hat - omega_d) + cs[4] / M_TI)
    if mss:
        cs[5] = sat(cs[5], M_DELTA_MAX)
    u[0] = sat(cs[5], M_DELTA_MAX)
    cs[2], cs[3] = chi_d, omega_d
    if mss or abs(e) < INTEGRATE_BELOW:        # robust: anti-windup, integrate near the set-point
        cs[4] += h * e
    cs[5] += h * (delta_pid - cs[5]) / 1.0        # 1 s command filter
    k = int(cs[M_CS + 30])
    g.course_ekf(xh, P, pm[0], pm[1], k % M_EKF_Z == 0, h, M_EKF_Q, M_EKF_R, M_EKF_ALPHA, M_EKF_ALPHA, xc)
    cs[M_CS + 30] = k + 1


def _mariner_waypoint_state(sc, x0):
    cs = np.zeros(M_CS_N)
    cs[2] = x0.get("psi", 0.0)
    cs[M_CS:M_CS + 5] = [x0.get("x", 0.0), x0.get("y", 0.0), x0.get("u", 0.0), x0.get("psi", 0.0), 0.0]
    cs[M_CS + 5:M_CS + 30] = np.eye(5).ravel()
    cs[M_XC:M_XC + 5] = cs[M_CS:M_CS + 5]       # MSS: x_hat = x_prd_init before the first update
    return cs


# ---------------------------------------------------------------- zigzag (3 ships)
@njit(cache=True)
def _zigzag(t, psi, r, cs, cp):
    """cp[0:4] = [delta, psi_sw, t_exec, psi0]; cs[2] = current command."""
    cs[2] = g.zigzag_command(t, psi - cp[3], r, cs[2], cp[0], cp[1], cp[2])
    return cs[2]


_MZ_R, _MZ_PSI = _idx(mariner.MARINER, "r"), _idx(mariner.MARINER, "psi")


@njit(cache=True)
def mariner_zigzag(t, y, pm, cs, cp, wps, n_wp, h, u):
    """cp = [delta, psi_sw, t_exec, psi0]; cs = [0, 0, command]."""
    u[0] = _zigzag(t, y[_MZ_PSI], y[_MZ_R], cs, cp)


_C_R, _C_PSI = _idx(container.CONTAINER, "r"), _idx(container.CONTAINER, "psi")


@njit(cache=True)
def container_zigzag(t, y, pm, cs, cp, wps, n_wp, h, u):
    """cp = [delta, psi_sw, t_exec, psi0, n_c]; cs = [0, 0, command]."""
    u[0] = _zigzag(t, y[_C_PSI], y[_C_R], cs, cp)
    u[1] = cp[4]


# ---------------------------------------------------------------- Remus 100
_R = {c: _idx(remus100.REMUS100, c) for c in ("z", "u", "w", "q", "r", "theta", "psi")}
_R_Z, _R_W, _R_Q, _R_R, _R_TH, _R_PSI = _R["z"], _R["w"], _R["q"], _R["r"], _R["theta"], _R["psi"]
R_M55 = (remus100.MRB + remus100.MA)[4, 4]   # pitch inertia incl. added mass [kg m^2]
R_W_THETA = 0.8                               # pitch bandwidth [rad/s]
R_KP_TH = R_M55 * R_W_THETA**2                # pitch PID gains (SIMremus100, HEAD)
R_KD_TH = R_M55 * 2 * 0.8 * R_W_THETA
R_KI_TH = R_KP_TH * R_W_THETA / 10
R_K_YAW, R_T_YAW = 5 / 20, 1.0               # Nomoto gain [1/s] and time constant [s]
R_K_SIGMA, R_PHI_B = 0.05, 0.1               # SMC switching gain and boundary layer
R_R_MAX = np.deg2rad(5.0)                    # yaw-rate reference limit [rad/s]
R_DELTA_MAX = remus100.DELTA_MAX
R_KP_Z, R_T_Z = 0.1, 100.0                    # depth-hold PI for zigzag [rad/m, s]
R_THETA_MAX = np.deg2rad(30.0)
R_N_START, R_N_RATE = 1000.0, 0.1             # mss: propeller start [rpm] and ramp [rpm per step] (SIMremus100)


@njit(cache=True)
def _alos3d_references(pm, cs, cp, wps, n_wp, h):
    """ALOS3D path following with LOS observers, shared by the AUV pilots.

    cp[0:7] = [Delta_h, Delta_v, gamma_h, gamma_v, M_theta, R_switch, K_f];
    updates cs[0:8] = [leg, done, alpha_hat, beta_hat, theta_d, q_d, psi_d, r_d].
    """
    pi_h, pi_v, y_e, z_e, leg = g.path_3d(pm[0], pm[1], pm[2], wps, n_wp, int(cs[0]), cp[5])
    cs[0] = leg
    cs[1] = 1.0 if leg == n_wp - 1 else 0.0
    psi_ref, theta_ref, cs[2], cs[3] = g.alos_3d(pi_h, pi_v, y_e, z_e, cs[2], cs[3],
                                                 cp[0], cp[1], cp[2], cp[3], cp[4], h)
    cs[4], cs[5] = g.los_observer(cs[4], cs[5], theta_ref, h, cp[6])
    cs[6], cs[7] = g.los_observer(cs[6], cs[7], psi_ref, h, cp[6])


@njit(cache=True)
def _remus_pitch(theta, q, theta_d, theta_int):
    """Pitch PID in MSS's book sign; returns the stern-plane command in the model sign [rad]."""
    ds_book = sat(-R_KP_TH * ssa(theta - theta_d) - R_KD_TH * q - R_KI_TH * theta_int, R_DELTA_MAX)
    return -ds_book


@njit(cache=True)
def remus_waypoint(t, y, pm, cs, cp, wps, n_wp, h, u):
    """ALOS3D + LOS observers + integral SMC heading + pitch PID (SIMremus100, mode 4).

    cp = [Delta_h, Delta_v, gamma_h, gamma_v, M_theta, R_switch, K_f, n_d, mss]
    cs = [leg, done, alpha_hat, beta_hat, theta_d, q_d, psi_d, r_d, theta_int, psi_int, n_p]

    robust: the propeller runs at n_d from the start and the heading integrator only near the
    set-point.  mss: the propeller starts at n_p (1000 rpm) and ramps 0.1 rpm per step to n_d, and
    the integrator always runs.
    """
    psi, r, theta, q = y[_R_PSI], y[_R_R], y[_R_TH], y[_R_Q]
    mss = cp[8] > 0.5
    delta_r = sat(g.integral_smc_heading(psi, r, cs[6], cs[7], 0.0, cs[9], 0.0, R_K_SIGMA, 1.0,
                                         R_PHI_B, R_K_YAW, R_T_YAW), R_DELTA_MAX)
    e_psi = ssa(psi - cs[6])
    if mss or abs(e_psi) < INTEGRATE_BELOW:    # robust: anti-windup, integrate near the set-point
        cs[9] += h * e_psi
    u[1] = _remus_pitch(theta, q, cs[4], cs[8])
    _alos3d_references(pm, cs, cp, wps, n_wp, h)
    cs[7] = sat(cs[7], R_R_MAX)
    cs[8] += h * ssa(theta - cs[4])
    u[0] = delta_r
    if mss:
        if cs[10] < cp[7]:
            cs[10] += R_N_RATE
        elif cs[10] > cp[7]:
            cs[10] -= R_N_RATE
        u[2] = sat(cs[10], remus100.N_MAX)
    else:
        u[2] = cp[7]


@njit(cache=True)
def remus_zigzag(t, y, pm, cs, cp, wps, n_wp, h, u):
    """Zigzag in yaw, depth held by a PI depth law feeding the pitch PID.

    cp = [delta, psi_sw, t_exec, psi0, n_d, z_d]; cs = [0, 0, command, theta_int, z_int]
    """
    u[0] = _zigzag(t, y[_R_PSI], y[_R_R], cs, cp)
    z, theta = y[_R_Z], y[_R_TH]
    theta_d = sat(R_KP_Z * ((z - cp[5]) + cs[4] / R_T_Z), R_THETA_MAX)
    u[1] = _remus_pitch(theta, y[_R_Q], theta_d, cs[3])
    u[2] = cp[4]
    cs[3] += h * ssa(theta - theta_d)
    cs[4] += h * (z - cp[5])


# ---------------------------------------------------------------- Otter
# ALOS heading guidance + LOS observer + PID yaw moment, thrust allocation
# and first-order propeller lag (SIMotter, ControlFlag 2).
_O = {c: _idx(otter.OTTER, c) for c in ("r", "psi")}
_O_R, _O_PSI = _O["r"], _O["psi"]
O_T = 1.0                                    # Nomoto time constant [s]
O_WN, O_ZETA = 1.5, 1.0                      # yaw bandwidth [rad/s], damping [-]
O_TI = 10 / O_WN                             # [s]
# yaw inertia incl. added mass [kg m^2] that the gains are designed on: robust the loaded Otter's own
# (payload where it sits), mss the M(6,6) SIMotter.m gets from otter() without arguments (payload at
# the CO), about 1.1 % larger
O_M66 = np.array([otter.M_MAT[5, 5], otter.M_MAT_PAYLOAD_AT_CO[5, 5]])
O_KP = O_M66 * O_WN**2
O_TD = O_M66 * (2 * O_ZETA * O_WN - 1 / O_T) / O_KP  # [s]
O_T_N = 0.1                                  # propeller time constant [s]
O_BINV = np.linalg.inv(otter.K_POS * np.array([[1.0, 1.0], [otter.Y_PONT, -otter.Y_PONT]]))
O_N_MIN, O_N_MAX = otter.N_MIN, otter.N_MAX  # propeller limits [rad/s]


@njit(cache=True)
def otter_waypoint(t, y, pm, cs, cp, wps, n_wp, h, u):
    """cp = [Delta_h, gamma_h, R_switch, K_f, tau_X, mss]; cs = [leg, done, beta_hat, psi_d, r_d, z_psi, n1, n2]
    (n in rad/s).  robust and mss differ only in the yaw inertia the gains are designed on (O_M66)."""
    psi, r = y[_O_PSI], y[_O_R]
    f = 1 if cp[5] > 0.5 else 0
    pi_h, y_e, leg = g.path_2d(pm[0], pm[1], wps, n_wp, int(cs[0]), cp[2])
    cs[0] = leg
    cs[1] = 1.0 if leg == n_wp - 1 else 0.0
    psi_ref, cs[2] = g.alos_heading(pi_h, y_e, cs[2], cp[0], cp[1], h)
    cs[3], cs[4] = g.los_observer(cs[3], cs[4], psi_ref, h, cp[3])
    tau_N = O_M66[f] * cs[4] - O_KP[f] * (ssa(psi - cs[3]) + O_TD[f] * (r - cs[4]) + cs[5] / O_TI)
    for i in range(2):
        ui = O_BINV[i, 0] * cp[4] + O_BINV[i, 1] * tau_N
        n_c = min(max(np.sign(ui) * np.sqrt(abs(ui)), O_N_MIN), O_N_MAX)
        u[i] = cs[6 + i] * 60.0 / (2.0 * np.pi)          # applied speed [rpm]
        cs[6 + i] = min(max(cs[6 + i] + h / O_T_N * (n_c - cs[6 + i]), O_N_MIN), O_N_MAX)
    cs[5] += h * ssa(psi - cs[3])


# ---------------------------------------------------------------- NPS AUV
# ALOS3D + LOS observers + MIMO PID on pitch/yaw moments, least-squares fin
# allocation (SIMnpsauv, ALOS mode, HEAD gains).
_N = {c: _idx(npsauv.NPSAUV, c) for c in ("u", "q", "r", "theta", "psi", "n")}
_N_U, _N_Q, _N_R, _N_TH, _N_PSI, _N_N = _N["u"], _N["q"], _N["r"], _N["theta"], _N["psi"], _N["n"]
N_WN = np.array([0.6, 1.0])                  # pitch, yaw bandwidths [rad/s]
N_ZETA = np.array([0.8, 0.8])                # pitch, yaw damping [-]
N_M = np.array([npsauv.M_DIAG[4], npsauv.M_DIAG[5]])
N_KP = N_M * N_WN**2
N_KD = N_M * 2 * N_ZETA * N_WN
N_KI = N_KP * N_WN / 10
_W_INV = np.linalg.inv(np.diag([5.0, 5.0, 1.0, 1.0]))
N_B_PSEUDO = _W_INV @ npsauv.B_DELTA.T @ np.linalg.inv(npsauv.B_DELTA @ _W_INV @ npsauv.B_DELTA.T)
N_FIN_MAX = npsauv.DELTA_MAX
N_U_MIN = 0.1                                # robust: floor on u in the 1/u^2 allocation [m/s]


@njit(cache=True)
def nps_waypoint(t, y, pm, cs, cp, wps, n_wp, h, u):
    """cp = [Delta_h, Delta_v, gamma_h, gamma_v, M_theta, R_switch, K_f, n_d, mss]
    cs = [leg, done, alpha_hat, beta_hat, theta_d, q_d, psi_d, r_d, theta_int, psi_int, n_cmd]

    robust: the shaft command counts up 1 rpm per step from the initial speed (n_d after 15 s from
    1000 rpm), u is floored at 0.1 m/s in the allocation, the heading integrator runs only near the
    set-point.  mss (SIMnpsauv.m): the command is the *actual* shaft speed + 1 rpm while below n_d
    (about 38 s through the shaft lag), 1/u^2 as is, the integrator always runs.
    """
    theta, psi = y[_N_TH], y[_N_PSI]
    mss = cp[8] > 0.5
    _alos3d_references(pm, cs, cp, wps, n_wp, h)
    tau5 = -N_KP[0] * ssa(theta - cs[4]) - N_KD[0] * y[_N_Q] - N_KI[0] * cs[8]
    tau6 = -N_KP[1] * ssa(psi - cs[6]) - N_KD[1] * y[_N_R] - N_KI[1] * cs[9]
    if mss:
        cs[10] = y[_N_N] + 1.0 if y[_N_N] < cp[7] else y[_N_N]
        uu = y[_N_U] ** 2
    else:
        if cs[10] < cp[7]:
            cs[10] += 1.0                       # our counter, 1 rpm per step
        uu = max(abs(y[_N_U]), N_U_MIN) ** 2
    for i in range(4):
        u[i] = sat((N_B_PSEUDO[i, 0] * tau5 + N_B_PSEUDO[i, 1] * tau6) / uu, N_FIN_MAX)
    u[4] = sat(cs[10], npsauv.N_MAX)
    cs[8] += h * ssa(theta - cs[4])
    e_psi = ssa(psi - cs[6])
    if mss or abs(e_psi) < INTEGRATE_BELOW:    # robust: anti-windup, integrate near the set-point
        cs[9] += h * e_psi


# ---------------------------------------------------------------- registry
@dataclass(frozen=True)
class Pilot:
    """A compiled controller for one (vessel, manoeuvre) pair.

    ``params(scenario)`` packs ``cp``; ``init_state(scenario, x0)`` builds ``cs``.
    """

    vessel: str
    maneuver: str
    kernel: Any
    n_state: int
    params: Callable[[Any], np.ndarray]
    init_state: Callable[[Any, dict], np.ndarray]


def _zigzag_params(sc, *extra):
    return np.array([sc.zigzag_delta, sc.psi_sw, sc.zigzag_t_exec, sc.initial_state().get("psi", 0.0), *extra])


def _mss(sc) -> float:
    """The fidelity flag a waypoint pilot's cp ends with: 1.0 for "mss", 0.0 for "robust"."""
    return 1.0 if sc.fidelity == "mss" else 0.0


def _track_state(n: int, at: dict[int, float]) -> np.ndarray:
    """Pilot state of size n, zero but for the entries ``at`` (index -> value)."""
    cs = np.zeros(n)
    for i, v in at.items():
        cs[i] = v
    return cs


PILOTS: dict[tuple[str, str], Pilot] = {
    ("mariner", "waypoint"): Pilot(
        "mariner", "waypoint", mariner_waypoint, M_CS_N,
        lambda sc: np.array([sc.guidance_settings["Delta_h"], sc.R_switch, sc.guidance_settings["K_f"], _mss(sc)]),
        _mariner_waypoint_state),
    ("mariner", "zigzag"): Pilot(
        "mariner", "zigzag", mariner_zigzag, 3, lambda sc: _zigzag_params(sc), lambda sc, x0: np.zeros(3)),
    ("container", "zigzag"): Pilot(
        "container", "zigzag", container_zigzag, 3,
        lambda sc: _zigzag_params(sc, sc.guidance_settings["n_c"]), lambda sc, x0: np.zeros(3)),
    ("remus100", "waypoint"): Pilot(
        "remus100", "waypoint", remus_waypoint, 11,
        lambda sc: np.array([sc.guidance_settings[k] for k in ("Delta_h", "Delta_v", "gamma_h", "gamma_v", "M_theta")]
                            + [sc.R_switch, sc.guidance_settings["K_f"], sc.guidance_settings["n_d"], _mss(sc)]),
        lambda sc, x0: _track_state(11, {6: x0.get("psi", 0.0), 10: sc.initial.get("n", R_N_START)})),
    ("remus100", "zigzag"): Pilot(
        "remus100", "zigzag", remus_zigzag, 5,
        lambda sc: _zigzag_params(sc, sc.guidance_settings["n_d"], sc.initial_state()["z"]), lambda sc, x0: np.zeros(5)),
    ("npsauv", "waypoint"): Pilot(
        "npsauv", "waypoint", nps_waypoint, 11,
        lambda sc: np.array([sc.guidance_settings[k] for k in ("Delta_h", "Delta_v", "gamma_h", "gamma_v", "M_theta")]
                            + [sc.R_switch, sc.guidance_settings["K_f"], sc.guidance_settings["n_d"], _mss(sc)]),
        lambda sc, x0: _track_state(11, {6: x0.get("psi", 0.0), 10: x0.get("n", 0.0)})),
    ("otter", "waypoint"): Pilot(
        "otter", "waypoint", otter_waypoint, 8,
        lambda sc: np.array([sc.guidance_settings["Delta_h"], sc.guidance_settings["gamma_h"], sc.R_switch,
                             sc.guidance_settings["K_f"], sc.guidance_settings["tau_X"], _mss(sc)]),
        lambda sc, x0: _track_state(8, {3: x0.get("psi", 0.0)})),
}

# Guidance settings per (vessel, manoeuvre), after the MSS SIM scripts [SI, rad, rpm, N]
GUIDANCE_DEFAULTS: dict[tuple[str, str], dict[str, float]] = {
    ("mariner", "waypoint"): {"Delta_h": 500.0, "K_f": 0.2},
    ("mariner", "zigzag"): {},
    ("container", "zigzag"): {"n_c": 80.0},
    ("remus100", "waypoint"): {"Delta_h": 20.0, "Delta_v": 20.0, "gamma_h": 0.001, "gamma_v": 0.001,
                               "M_theta": float(np.deg2rad(20.0)), "K_f": 0.5, "n_d": 1300.0},
    ("remus100", "zigzag"): {"n_d": 1300.0},
    ("npsauv", "waypoint"): {"Delta_h": 20.0, "Delta_v": 20.0, "gamma_h": 0.001, "gamma_v": 0.001,
                             "M_theta": float(np.deg2rad(20.0)), "K_f": 0.4, "n_d": 1300.0},
    ("otter", "waypoint"): {"Delta_h": 10.0, "gamma_h": 0.001, "K_f": 0.3, "tau_X": 100.0},
}


def get_pilot(vessel: str, maneuver: str) -> Pilot:
    """The pilot for a (vessel, manoeuvre) pair; ConfigError listing what the vessel supports."""
    try:
        return PILOTS[(vessel, maneuver)]
    except KeyError:
        valid = sorted(m for v, m in PILOTS if v == vessel)
        raise ConfigError(f"vessel {vessel!r} does not support maneuver {maneuver!r}; "
                          f"expected one of {', '.join(valid) or '(none)'}") from None
