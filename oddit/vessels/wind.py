"""Wind loads on a surface vessel: Blendermann's (1994) coefficients, as MSS's ``blendermann94.m``.

The realistic world's surface vessels feel the wind (``env[ENV_VW]``, ``env[ENV_BETA_W]``); the paper
world has none (speed 0, and the vessels skip the load).  A vessel's above-water geometry lives with
the vessel (``WIND_AREA`` in its module); the coefficients of its type are Blendermann's, from MSS.

Conventions as Fossen (2021, ch. 10.1): ``beta_w`` is the NED direction the wind blows *toward*
(as the current's ``beta_c``), the wind's BODY velocity is ``V_w (cos, sin)(beta_w - psi)``, the
relative wind is the vessel's velocity less it, and the angle of attack ``gamma_r = -atan2(v_r, u_r)``
is 0 for a head wind and negative for a wind from starboard.  Blendermann's formulas are written for
0 <= gamma_r <= pi; the other side mirrors them (|gamma_r| in the coefficients, the sway force and yaw
moment take the sign of gamma_r), so a wind from starboard pushes the vessel to port (Y < 0).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = ["RHO_AIR", "BLENDERMANN", "wind_area", "relative_wind", "blendermann_load"]

RHO_AIR = 1.224   # air density at 20 C [kg/m^3] (MSS)

# Blendermann (1994) via MSS blendermann94.m: CD_t, CD_l_AF bow, CD_l_AF stern, delta, kappa
BLENDERMANN = {
    "cargo vessel, loaded": (0.85, 0.65, 0.55, 0.40, 1.7),
    "container ship, loaded": (0.90, 0.55, 0.55, 0.40, 1.4),
    "speed boat": (0.90, 0.55, 0.60, 0.60, 1.1),
}


def wind_area(kind: str, AFw: float, ALw: float, s_L: float, L_oa: float) -> np.ndarray:
    """A vessel's wind parameters for ``blendermann_load``: its Blendermann type, frontal and lateral
    projected areas above water [m^2], the lateral area's centroid ahead of midships [m] and the
    length overall [m]."""
    cdt, cdl_bow, cdl_stern, delta, _kappa = BLENDERMANN[kind]
    return np.array([cdt, cdl_bow, cdl_stern, delta, AFw, ALw, s_L, L_oa])


@njit(cache=True)
def relative_wind(u: float, v: float, psi: float, Vw: float, beta_w: float):
    """(gamma_r [rad], V_r [m/s]): the wind as the vessel feels it, from its surge and sway [m/s],
    heading [rad] and the true wind's speed [m/s] and direction toward [rad]."""
    u_r = u - Vw * math.cos(beta_w - psi)
    v_r = v - Vw * math.sin(beta_w - psi)
    return -math.atan2(v_r, u_r), math.sqrt(u_r * u_r + v_r * v_r)


@njit(cache=True)
def blendermann_load(gamma_r: float, V_r: float, p: np.ndarray):
    """(X [N], Y [N], N [N m]): the wind's surge and sway forces and yaw moment (p from ``wind_area``)."""
    g = abs(gamma_r)
    side = 1.0 if gamma_r >= 0.0 else -1.0
    cdl_af = p[1] if g <= 0.5 * math.pi else p[2]
    AFw, ALw, s_L, L_oa = p[4], p[5], p[6], p[7]
    cdl = cdl_af * AFw / ALw
    s2 = math.sin(2.0 * g)
    den = 1.0 - 0.5 * p[3] * (1.0 - cdl / p[0]) * s2 * s2
    CX = -cdl_af * math.cos(g) / den
    CY = p[0] * math.sin(g) / den
    CN = (s_L / L_oa - 0.18 * (g - 0.5 * math.pi)) * CY
    q = 0.5 * RHO_AIR * V_r * V_r
    return q * CX * AFw, side * q * CY * ALw, side * q * CN * ALw * L_oa
