"""Shared 6-DOF kinematics and kinetics helpers (Fossen 2021, chapters 2-8).

Scalar, allocation-light Numba kernels used by every vessel module: rotation
and Euler-rate matrices, skew matrices, ``m2c``, restoring forces, gravity
and strip-theory cross-flow drag with Hoerner's and the cylinder Cd curves.
All angles are in radians, all quantities SI.
"""
from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "ssa", "sat", "pose_outputs_6dof", "state_from_canonical", "Smtrx", "Hmtrx", "Rzyx", "Tzyx", "m2c", "gravity",
    "gRvect", "gvect", "hoerner", "cylinder_drag", "cross_flow_drag",
]

RHO = 1025.0  # density of sea water [kg/m^3] (MSS models)


@njit(cache=True)
def ssa(angle: float) -> float:
    """Smallest signed angle, mapped to [-pi, pi) [rad]."""
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


@njit(cache=True)
def sat(x: float, limit: float) -> float:
    """Symmetric saturation |x| <= limit."""
    if x > limit:
        return limit
    if x < -limit:
        return -limit
    return x


@njit(cache=True)
def Smtrx(a: np.ndarray) -> np.ndarray:
    """Skew-symmetric cross-product matrix S(a), S(a) b = a x b (Fossen eq. 2.9)."""
    S = np.zeros((3, 3))
    S[0, 1] = -a[2]
    S[0, 2] = a[1]
    S[1, 0] = a[2]
    S[1, 2] = -a[0]
    S[2, 0] = -a[1]
    S[2, 1] = a[0]
    return S


@njit(cache=True)
def Hmtrx(r: np.ndarray) -> np.ndarray:
    """System transformation H(r) = [[I, S(r)^T], [0, I]] (Fossen eq. 3.29)."""
    H = np.eye(6)
    S = Smtrx(r)
    for i in range(3):
        for j in range(3):
            H[i, 3 + j] = S[j, i]
    return H


@njit(cache=True)
def Rzyx(phi: float, theta: float, psi: float) -> np.ndarray:
    """Rotation matrix BODY -> NED, zyx convention (Fossen eq. 2.18)."""
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    cpsi, spsi = np.cos(psi), np.sin(psi)
    R = np.empty((3, 3))
    R[0, 0] = cpsi * cth
    R[0, 1] = -spsi * cphi + cpsi * sth * sphi
    R[0, 2] = spsi * sphi + cpsi * cphi * sth
    R[1, 0] = spsi * cth
    R[1, 1] = cpsi * cphi + sphi * sth * spsi
    R[1, 2] = -cpsi * sphi + sth * spsi * cphi
    R[2, 0] = -sth
    R[2, 1] = cth * sphi
    R[2, 2] = cth * cphi
    return R


@njit(cache=True)
def Tzyx(phi: float, theta: float) -> np.ndarray:
    """Euler-angle rate matrix, Theta_dot = T omega (Fossen eq. 2.41); singular at theta = +-90 deg."""
    cphi, sphi = np.cos(phi), np.sin(phi)
    cth, sth = np.cos(theta), np.sin(theta)
    T = np.empty((3, 3))
    T[0, 0] = 1.0
    T[0, 1] = sphi * sth / cth
    T[0, 2] = cphi * sth / cth
    T[1, 0] = 0.0
    T[1, 1] = cphi
    T[1, 2] = -sphi
    T[2, 0] = 0.0
    T[2, 1] = sphi / cth
    T[2, 2] = cphi / cth
    return T


@njit(cache=True)
def m2c(M: np.ndarray, nu: np.ndarray) -> np.ndarray:
    """Coriolis-centripetal matrix C(nu) from a 6x6 mass matrix (Fossen eq. 3.46)."""
    Ms = 0.5 * (M + M.T)
    a1 = Ms[0:3, 0:3] @ nu[0:3] + Ms[0:3, 3:6] @ nu[3:6]
    a2 = Ms[3:6, 0:3] @ nu[0:3] + Ms[3:6, 3:6] @ nu[3:6]
    C = np.zeros((6, 6))
    S1 = Smtrx(a1)
    S2 = Smtrx(a2)
    for i in range(3):
        for j in range(3):
            C[i, 3 + j] = -S1[i, j]
            C[3 + i, j] = -S1[i, j]
            C[3 + i, 3 + j] = -S2[i, j]
    return C


@njit(cache=True)
def gravity(mu: float) -> float:
    """WGS-84 gravity at latitude mu [rad] -> g [m/s^2] (MSS gravity.m)."""
    s2 = np.sin(mu) ** 2
    return 9.7803253359 * (1.0 + 0.001931850400 * s2) / np.sqrt(1.0 - 0.006694384442 * s2)


@njit(cache=True)
def gRvect(W: float, B: float, R: np.ndarray, r_bg: np.ndarray, r_bb: np.ndarray) -> np.ndarray:
    """Restoring forces g(eta) from the 3rd row of R (Fossen eq. 4.6, MSS gRvect.m)."""
    g = np.empty(6)
    g[0] = -(W - B) * R[2, 0]
    g[1] = -(W - B) * R[2, 1]
    g[2] = -(W - B) * R[2, 2]
    g[3] = -(r_bg[1] * W - r_bb[1] * B) * R[2, 2] + (r_bg[2] * W - r_bb[2] * B) * R[2, 1]
    g[4] = -(r_bg[2] * W - r_bb[2] * B) * R[2, 0] + (r_bg[0] * W - r_bb[0] * B) * R[2, 2]
    g[5] = -(r_bg[0] * W - r_bb[0] * B) * R[2, 1] + (r_bg[1] * W - r_bb[1] * B) * R[2, 0]
    return g


@njit(cache=True)
def gvect(W: float, B: float, theta: float, phi: float, r_bg: np.ndarray, r_bb: np.ndarray) -> np.ndarray:
    """Restoring forces g(eta) in Euler angles (Fossen eq. 4.6, MSS gvect.m)."""
    sth, cth = np.sin(theta), np.cos(theta)
    sphi, cphi = np.sin(phi), np.cos(phi)
    g = np.empty(6)
    g[0] = (W - B) * sth
    g[1] = -(W - B) * cth * sphi
    g[2] = -(W - B) * cth * cphi
    g[3] = -(r_bg[1] * W - r_bb[1] * B) * cth * cphi + (r_bg[2] * W - r_bb[2] * B) * cth * sphi
    g[4] = (r_bg[2] * W - r_bb[2] * B) * sth + (r_bg[0] * W - r_bb[0] * B) * cth * cphi
    g[5] = -(r_bg[0] * W - r_bb[0] * B) * cth * sphi - (r_bg[1] * W - r_bb[1] * B) * sth
    return g


# Hoerner's 2-D cross-flow drag coefficient vs B/(2T) (MSS Hoerner.m)
_HOERNER_X = np.array([0.0108623, 0.176606, 0.353025, 0.451863, 0.472838, 0.492877, 0.493252,
                       0.558473, 0.646401, 0.833589, 0.988002, 1.30807, 1.63918, 1.85998,
                       2.31288, 2.59998, 3.00877, 3.45075, 3.7379, 4.00309])
_HOERNER_Y = np.array([1.96608, 1.96573, 1.89756, 1.78718, 1.58374, 1.27862, 1.21082, 1.08356,
                       0.998631, 0.87959, 0.828415, 0.759941, 0.691442, 0.657076, 0.630693,
                       0.596186, 0.586846, 0.585909, 0.559877, 0.559315])

# Cylinder drag vs Reynolds number and finite-length factor kappa(L/B) (DNV-RP-C205, MSS cylinderDrag.m)
_CYL_RE = np.array([10211.0405297256, 15543.5423211490, 24434.8681540938, 35719.8807222993,
                    60880.7508493947, 86174.7436190610, 118086.431856986, 149262.255516420,
                    214708.876786124, 230940.445891927, 271581.385758833, 297098.185911873,
                    325252.018159382, 361942.848517458, 409798.156149477, 475302.392082697,
                    524734.960427919, 578921.928291835, 638292.879987135, 744046.366191920,
                    853237.628592033, 1068685.70450627, 1393381.37138896, 1831850.38455424,
                    2258395.50114555, 2899011.91287642, 3663279.03082383, 4937305.49552761])
_CYL_CD = np.array([1.20769, 1.20369, 1.20823, 1.21060, 1.21093, 1.20901, 1.21134, 1.21148,
                    1.21171, 1.20109, 1.16918, 1.11163, 1.00926, 0.89411, 0.70855, 0.53155,
                    0.40785, 0.32683, 0.28422, 0.29711, 0.32280, 0.38909, 0.47033, 0.53878,
                    0.58372, 0.62868, 0.64803, 0.67808])
_KAPPA_LB = np.array([2.0, 5.0, 10.0, 20.0, 40.0, 50.0, 100.0])
_KAPPA_SUB = np.array([0.58, 0.62, 0.68, 0.74, 0.82, 0.87, 0.98])
_KAPPA_SUPER = np.array([0.80, 0.80, 0.82, 0.90, 0.98, 0.99, 1.00])


@njit(cache=True)
def hoerner(B: float, T: float) -> float:
    """2-D cross-flow drag coefficient of a hull section of beam B and draft T [m]."""
    x = B / (2.0 * T)
    if x > _HOERNER_X[-1]:
        return _HOERNER_Y[-1]
    return np.interp(x, _HOERNER_X, _HOERNER_Y)


@njit(cache=True)
def cylinder_drag(L: float, B: float, v_r: float, w_r: float) -> float:
    """2-D drag coefficient of a circular cylinder of length L and diameter B [m] in cross-flow."""
    Re = np.sqrt(v_r * v_r + w_r * w_r) * L * 1e6  # kinematic viscosity 1e-6 m^2/s
    Cd = np.interp(Re, _CYL_RE, _CYL_CD)           # np.interp clamps at the table ends
    kappa = np.interp(L / B, _KAPPA_LB, _KAPPA_SUB if Re < 2e5 else _KAPPA_SUPER)
    return Cd * kappa


@njit(cache=True)
def cross_flow_drag(L: float, T: float, Cd_2D: float, nu_r: np.ndarray, out: np.ndarray) -> None:
    """Strip-theory cross-flow drag over 21 strips (Fossen eq. 6.99, MSS crossFlowDrag.m).

    Adds [0, Y, Z, 0, M, N] to ``out`` (shape (6,)); T is the draft/height [m].
    """
    dx = L / 20.0
    v_r, w_r, q, r = nu_r[1], nu_r[2], nu_r[4], nu_r[5]
    k = 0.5 * RHO * T * Cd_2D * dx
    for i in range(21):
        xL = -L / 2.0 + i * dx
        a = v_r + xL * r
        c = w_r + xL * q
        Uh = abs(a) * a
        Uv = abs(c) * c
        out[1] -= k * Uh
        out[2] -= k * Uv
        out[4] -= k * xL * Uv
        out[5] -= k * xL * Uh


@njit(cache=True)
def pose_outputs_6dof(x, y) -> None:
    """Write x y z u v w p q r phi theta psi of a 6-DOF state [u v w p q r x y z phi theta psi] into y[0:12]."""
    y[0] = x[6]
    y[1] = x[7]
    y[2] = x[8]
    for i in range(6):
        y[3 + i] = x[i]
    y[9] = x[9]
    y[10] = x[10]
    y[11] = x[11]


def state_from_canonical(states: tuple[str, ...], canonical: dict[str, float]) -> np.ndarray:
    """Model state vector in ``states`` order from canonical values (missing ones are 0)."""
    return np.array([float(canonical.get(s, 0.0)) for s in states])
