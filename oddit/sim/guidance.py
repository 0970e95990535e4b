"""Guidance and control building blocks after the MSS examples (Fossen 2021, ch. 12-16).

Pure Numba kernels with their state passed in and returned (MSS keeps it in
``persistent`` variables; here every mission owns its state vector, so runs
never leak into each other).  ``oddit.sim.pilots`` composes them per vessel.
Angles in rad, rates in rad/s, positions in m (NED).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..vessels._kinematics import sat, ssa

__all__ = ["los_observer", "ref_model", "path_2d", "path_3d", "alos_heading", "alos_3d",
           "los_course", "integral_smc_heading", "zigzag_command"]


@njit(cache=True)
def los_observer(angle: float, rate: float, command: float, h: float, K_f: float):
    """LOS observer (MSS LOSobserver.m): smooth a switching LOS angle; returns (angle, rate)."""
    T_f = 1.0 / (K_f + 2.0 * np.sqrt(K_f) + 1.0)
    xi = angle - rate
    angle_new = angle + h * (rate + K_f * ssa(command - angle))
    phi = np.exp(-h / T_f)
    xi = phi * xi + (1.0 - phi) * angle
    return angle_new, angle_new - xi


@njit(cache=True)
def ref_model(x_d: float, v_d: float, a_d: float, x_ref: float, v_max: float,
              zeta: float, w_d: float, h: float, is_angle: bool):
    """Third-order reference model with velocity saturation (MSS refModel.m); returns (x_d, v_d, a_d)."""
    e = ssa(x_d - x_ref) if is_angle else x_d - x_ref
    jerk = -w_d**3 * e - (2 * zeta + 1) * w_d**2 * v_d - (2 * zeta + 1) * w_d * a_d
    x_d = x_d + h * v_d
    v_d = v_d + h * a_d
    a_d = a_d + h * jerk
    return x_d, sat(v_d, v_max), a_d


@njit(cache=True)
def _next_waypoint(wps, n_wp: int, k: int):
    """Target of leg k; past the last waypoint the last bearing is extended (MSS)."""
    if k < n_wp - 1:
        return wps[k + 1, 0], wps[k + 1, 1], wps[k + 1, 2]
    bearing = np.arctan2(wps[n_wp - 1, 1] - wps[n_wp - 2, 1], wps[n_wp - 1, 0] - wps[n_wp - 2, 0])
    return (wps[n_wp - 1, 0] + 1e10 * np.cos(bearing), wps[n_wp - 1, 1] + 1e10 * np.sin(bearing),
            wps[n_wp - 1, 2])


@njit(cache=True)
def path_2d(x: float, y: float, wps, n_wp: int, k: int, R_switch: float):
    """Straight-line path errors on leg k with along-track switching (MSS LOSchi/ALOSpsi).

    Returns (pi_h, y_e, k_next): path angle [rad] and cross-track error [m] of
    the leg in force *before* the switch (as MSS), and the active leg after it.
    """
    xk, yk = wps[k, 0], wps[k, 1]
    xn, yn, _ = _next_waypoint(wps, n_wp, k)
    pi_h = np.arctan2(yn - yk, xn - xk)
    x_e = (x - xk) * np.cos(pi_h) + (y - yk) * np.sin(pi_h)
    y_e = -(x - xk) * np.sin(pi_h) + (y - yk) * np.cos(pi_h)
    d = np.sqrt((xn - xk) ** 2 + (yn - yk) ** 2)
    if d - x_e < R_switch and k < n_wp - 1:
        k += 1
    return pi_h, y_e, k


@njit(cache=True)
def path_3d(x: float, y: float, z: float, wps, n_wp: int, k: int, R_switch: float):
    """3-D path errors on leg k, switching inside a sphere of radius R_switch (MSS ALOS3D).

    Returns (pi_h, pi_v, y_e, z_e, k_next); pi_v > 0 climbs.
    """
    xk, yk, zk = wps[k, 0], wps[k, 1], wps[k, 2]
    xn, yn, zn = _next_waypoint(wps, n_wp, k)
    pi_h = np.arctan2(yn - yk, xn - xk)
    pi_v = np.arctan2(-(zn - zk), np.sqrt((xn - xk) ** 2 + (yn - yk) ** 2))
    ch, sh, cv, sv = np.cos(pi_h), np.sin(pi_h), np.cos(pi_v), np.sin(pi_v)
    dx, dy, dz = x - xk, y - yk, z - zk
    # e = Ry(pi_v)^T Rz(pi_h)^T (p - p_k)
    a = ch * dx + sh * dy
    y_e = -sh * dx + ch * dy
    z_e = sv * a + cv * dz
    d = np.sqrt((xn - x) ** 2 + (yn - y) ** 2 + (zn - z) ** 2)
    if d < R_switch and k < n_wp - 1:
        k += 1
    return pi_h, pi_v, y_e, z_e, k


@njit(cache=True)
def los_course(pi_h: float, y_e: float, Delta_h: float) -> float:
    """Proportional LOS course command chi_ref [rad] (MSS LOSchi)."""
    return pi_h - np.arctan(y_e / Delta_h)


@njit(cache=True)
def alos_heading(pi_h: float, y_e: float, beta_hat: float, Delta_h: float, gamma_h: float, h: float):
    """Adaptive LOS heading command (MSS ALOSpsi); returns (psi_ref, beta_hat_next)."""
    psi_ref = pi_h - beta_hat - np.arctan(y_e / Delta_h)
    beta_hat = beta_hat + h * gamma_h * Delta_h * y_e / np.sqrt(Delta_h**2 + y_e**2)
    return psi_ref, beta_hat


@njit(cache=True)
def _proj(theta_hat: float, tau: float, M_theta: float) -> float:
    """Parameter projection of MSS ALOS3D (c evaluates to 1, so it stops the update at the bound)."""
    if abs(theta_hat) > M_theta and theta_hat * tau > 0:
        return 0.0
    return tau


@njit(cache=True)
def alos_3d(pi_h: float, pi_v: float, y_e: float, z_e: float, alpha_hat: float, beta_hat: float,
            Delta_h: float, Delta_v: float, gamma_h: float, gamma_v: float, M_theta: float, h: float):
    """3-D adaptive LOS (MSS ALOS3D); returns (psi_ref, theta_ref, alpha_hat, beta_hat)."""
    psi_ref = pi_h - beta_hat - np.arctan(y_e / Delta_h)
    theta_ref = pi_v + alpha_hat + np.arctan(z_e / Delta_v)
    alpha_hat = alpha_hat + h * gamma_v * Delta_v / np.sqrt(Delta_v**2 + z_e**2) * _proj(alpha_hat, z_e, M_theta)
    beta_hat = beta_hat + h * gamma_h * Delta_h / np.sqrt(Delta_h**2 + y_e**2) * _proj(beta_hat, y_e, M_theta)
    return psi_ref, theta_ref, alpha_hat, beta_hat


@njit(cache=True)
def integral_smc_heading(psi: float, r: float, psi_d: float, r_d: float, a_d: float, psi_int: float,
                         K_d: float, K_sigma: float, lam: float, phi_b: float, K: float, T: float) -> float:
    """Integral sliding-mode heading autopilot on a Nomoto model K/(Ts+1) (MSS integralSMCheading).

    Returns the rudder command [rad]; the caller integrates psi_int += h ssa(psi - psi_d).
    """
    e_psi = ssa(psi - psi_d)
    e_r = r - r_d
    r_r_dot = a_d - 2 * lam * e_r - lam**2 * e_psi
    r_r = r_d - 2 * lam * e_psi - lam**2 * psi_int
    sigma = r - r_r
    s = sigma / phi_b
    if abs(s) > 1:
        s = np.sign(sigma)
    return (T * r_r_dot + r_r - K_d * sigma - K_sigma * s) / K


@njit(cache=True)
def zigzag_command(t: float, psi_rel: float, r: float, command: float,
                   delta: float, psi_sw: float, t_exec: float) -> float:
    """Zigzag delta/psi rule (MSS zigzag.m): +delta at t_exec, then switch at +-psi_sw.

    ``psi_rel`` is the heading relative to the initial course [rad]; returns the rudder command [rad].
    """
    if t < t_exec:
        return 0.0
    if command == 0.0:
        command = delta
    if psi_rel >= psi_sw and r > 0:
        command = -delta
    elif psi_rel <= -psi_sw and r < 0:
        command = delta
    return command


@njit(cache=True)
def course_ekf(xh, P, x_meas: float, y_meas: float, update: bool, h: float,
               q: float, r: float, alpha_1: float, alpha_2: float, x_hat) -> None:
    """5-state EKF for course estimation from positions (MSS EKF_5states, NED frame), in place.

    xh = [x, y, U, chi, omega_chi] (m, m, m/s, rad, rad/s), the prediction for this step on entry
    and for the next step on return; P (5, 5) likewise; ``update`` applies the position measurement
    (MSS updates every Z-th step); q, r: process/measurement variances (Qd = q I2, Rd = r I2);
    alpha_1, alpha_2: Gauss-Markov rates of U and omega_chi [1/s]. ``x_hat`` (5,) receives the
    corrected estimate of this step, what MSS's EKF_5states returns.
    """
    if update:
        # K = P C^T (C P C^T + R)^-1 with C = [I2 0]
        s00, s01, s11 = P[0, 0] + r, P[0, 1], P[1, 1] + r
        det = s00 * s11 - s01 * s01
        i00, i01, i11 = s11 / det, -s01 / det, s00 / det
        K = np.empty((5, 2))
        for i in range(5):
            K[i, 0] = P[i, 0] * i00 + P[i, 1] * i01
            K[i, 1] = P[i, 0] * i01 + P[i, 1] * i11
        e0, e1 = x_meas - xh[0], y_meas - xh[1]
        for i in range(5):
            xh[i] += K[i, 0] * e0 + K[i, 1] * e1
        IKC = np.eye(5)
        for i in range(5):
            IKC[i, 0] -= K[i, 0]
            IKC[i, 1] -= K[i, 1]
        P_new = IKC @ P @ IKC.T + r * (K @ K.T)
        P[:, :] = P_new
    x_hat[:] = xh
    U, chi, w = xh[2], xh[3], xh[4]
    Ad = np.eye(5)
    Ad[0, 2] = h * np.cos(chi)
    Ad[0, 3] = -h * U * np.sin(chi)
    Ad[1, 2] = h * np.sin(chi)
    Ad[1, 3] = h * U * np.cos(chi)
    Ad[2, 2] = 1 - h * alpha_1
    Ad[3, 4] = h
    Ad[4, 4] = 1 - h * alpha_2
    xh[0] += h * U * np.cos(chi)
    xh[1] += h * U * np.sin(chi)
    xh[2] += -h * alpha_1 * U
    xh[3] += h * w
    xh[4] += -h * alpha_2 * w
    P_new = Ad @ P @ Ad.T
    P_new[2, 2] += h * h * q      # Ed Qd Ed^T, Ed = h [0 0; 0 0; 1 0; 0 0; 0 1]
    P_new[4, 4] += h * h * q
    P[:, :] = P_new
