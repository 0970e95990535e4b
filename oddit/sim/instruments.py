"""The two worlds and the realistic world's instruments and sea, per vessel.

``paper``: the clean world of the paper (every logged value exact, a constant current, the paper's
three disturbances).  ``realistic``: every logged measurement comes through an instrument model, the
current wanders as a random walk, and the pilot steers on what the instruments say.  The figures
below are the nominal suites; docs/simulator.md gives each one's source.  SI units and radians.

The simulator draws instrument noise inside its compiled kernel from a per-mission stream (the
mission's seed), in a fixed order that no disturbance changes, so a disturbed mission's instruments
read exactly what its clean twin's read up to the onset.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError

__all__ = ["WORLDS", "DEFAULT_WORLD", "APP_WORLD", "check_world", "InstrumentSuite", "CurrentWalk", "SUITES", "CURRENT_WALK",
           "WindModel", "WIND", "WaveMotion", "WAVES", "RUDDER_RATE", "TRUE_SUFFIX", "true_column", "log_world"]

WORLDS = ("paper", "realistic")
DEFAULT_WORLD = "paper"     # the library's and the CLI's: the paper's tables reproduce by default
APP_WORLD = "realistic"    # the app's, its demo presets' and the README headline's: what a real crew would meet
TRUE_SUFFIX = "_true"     # a realistic log's true states, for evaluation only: no twin or detector reads them
_DEG = math.pi / 180.0


def check_world(world: object) -> str:
    """``world`` if it is one of ``WORLDS``, else ConfigError naming the valid ones."""
    if world not in WORLDS:
        raise ConfigError(f"unknown world {world!r}; expected one of {', '.join(WORLDS)} (paper: the paper's clean "
                          "world; realistic: instruments, random-walk currents)")
    return str(world)


def log_world(data) -> str | None:
    """The world a log names in its ``world`` column (None without one: a real vessel's log); a log
    naming both worlds is refused."""
    if "world" not in getattr(data, "columns", ()):
        return None
    worlds = sorted(set(data["world"].astype(str)))
    if len(worlds) != 1:
        raise ConfigError(f"the log's world column names {', '.join(worlds) or 'nothing'}; one file holds missions of "
                          f"one world ({', '.join(WORLDS)})")
    return check_world(worlds[0])


def true_column(column: str) -> str:
    """The name of a column's true value in a realistic log (``"u"`` -> ``"u_true"``)."""
    return column + TRUE_SUFFIX


@dataclass(frozen=True)
class InstrumentSuite:
    """A vessel's nominal instruments (1-sigma values; every channel sampled at the integration step).

    position : "gnss" (fixes every ``fix_period_s`` with ``fix_sigma_m`` per axis, held between fixes)
        or "usbl" (submerged: dead reckoning whose error walks ``dr_walk`` m/sqrt(s), reset by a USBL
        fix of ``fix_sigma_m`` per axis every ``fix_period_s``).
    heading_sigma, attitude_sigma : heading and roll/pitch noise [rad].
    gyro_sigma : rate-gyro white noise [rad/s]; gyro_bias_walk : its bias random walk [rad/s/sqrt(s)].
    speed_sigma : speed log or DVL noise on u, v, w [m/s].
    depth_sigma : pressure depth sensor [m].
    fin_sigma, fin_quantum : rudder / fin angle feedback noise and resolution [rad].
    rpm_sigma, rpm_quantum : propeller speed feedback noise and resolution [rpm].
    current_sigma, current_dir_sigma : current sensor (ADCP-like) on Vc [m/s] and beta_c [rad].
    """

    position: str
    fix_sigma_m: float
    fix_period_s: float
    heading_sigma: float
    attitude_sigma: float
    gyro_sigma: float
    gyro_bias_walk: float
    speed_sigma: float
    depth_sigma: float = 0.0
    fin_sigma: float = 0.1 * _DEG
    fin_quantum: float = 0.1 * _DEG
    rpm_sigma: float = 0.5
    rpm_quantum: float = 1.0
    current_sigma: float = 0.02
    current_dir_sigma: float = 2.0 * _DEG
    dr_walk: float = 0.0

    def channel(self, column: str) -> tuple[float, float, float]:
        """(white-noise sigma, quantum, bias walk) of one canonical output column (positions excluded)."""
        if column == "psi":
            return self.heading_sigma, 0.0, 0.0
        if column in ("phi", "theta"):
            return self.attitude_sigma, 0.0, 0.0
        if column in ("p", "q", "r"):
            return self.gyro_sigma, 0.0, self.gyro_bias_walk
        if column in ("u", "v", "w"):
            return self.speed_sigma, 0.0, 0.0
        if column == "z":
            return self.depth_sigma, 0.0, 0.0
        if column.startswith("delta_"):
            return self.fin_sigma, self.fin_quantum, 0.0
        if column in ("n", "n_left", "n_right"):
            return self.rpm_sigma, self.rpm_quantum, 0.0
        raise ConfigError(f"no instrument measures {column!r}")


_SHIP = dict(position="gnss", fix_sigma_m=1.0, fix_period_s=1.0, heading_sigma=0.2 * _DEG,
             attitude_sigma=0.05 * _DEG, gyro_sigma=0.01 * _DEG, gyro_bias_walk=1e-7, speed_sigma=0.05)
_AUV = dict(position="usbl", fix_sigma_m=1.0, fix_period_s=10.0, dr_walk=0.05, heading_sigma=0.5 * _DEG,
            attitude_sigma=0.2 * _DEG, gyro_sigma=0.1 * _DEG, gyro_bias_walk=1e-6, speed_sigma=0.005,
            depth_sigma=0.05, fin_sigma=0.2 * _DEG)
SUITES: dict[str, InstrumentSuite] = {
    "mariner": InstrumentSuite(**_SHIP),
    "container": InstrumentSuite(**_SHIP),
    "remus100": InstrumentSuite(**_AUV),
    "npsauv": InstrumentSuite(**_AUV),
    "otter": InstrumentSuite(position="gnss", fix_sigma_m=0.5, fix_period_s=1.0, heading_sigma=0.3 * _DEG,
                             attitude_sigma=0.2 * _DEG, gyro_sigma=0.1 * _DEG, gyro_bias_walk=1e-6,
                             speed_sigma=0.05),
}


@dataclass(frozen=True)
class CurrentWalk:
    """The realistic world's current: MSS's random walk (each step x += sigma sqrt(h) N, saturated),
    pulled back toward the plan's nominal value with time constant ``tau_s`` so that an hour's normal
    mission stays near it (MSS's pure walk wanders about 0.5 m/s in an hour and is clipped at 0 and 1).

    speed_sigma [m/s/sqrt(s)], speed_bound [m/s] (|Vc - nominal| at most), dir_sigma [rad/sqrt(s)],
    dir_bound [rad], w_sigma [m/s/sqrt(s)] and w_bound [m/s] (the AUVs' vertical current).
    """

    tau_s: float = 900.0
    speed_sigma: float = 0.0025
    speed_bound: float = 0.15
    dir_sigma: float = 0.003
    dir_bound: float = 20.0 * _DEG
    w_sigma: float = 0.0005
    w_bound: float = 0.05

    def as_array(self) -> np.ndarray:
        return np.array([self.tau_s, self.speed_sigma, self.speed_bound, self.dir_sigma, self.dir_bound,
                         self.w_sigma, self.w_bound])


CURRENT_WALK = CurrentWalk()


@dataclass(frozen=True)
class WindModel:
    """The realistic world's wind on a surface vessel (the loads: oddit.vessels.wind).

    Each mission draws its mean speed uniformly within ``spread`` of ``mean_speed`` [m/s] (relative)
    and its direction uniformly; gusts are a first-order Gauss-Markov process about the mean
    (stationary sigma ``gust_intensity`` x the mean speed, time constant ``gust_tau_s`` [s]), a
    stand-in for a gust spectrum (Harris, NORSOK) that keeps the speed's variance and its minute-long
    correlation; the direction wanders as a random walk of ``dir_sigma`` [rad/sqrt(s)] within
    ``dir_bound`` [rad] of the mission's mean.  The wind is not measured: no twin reads it.
    """

    mean_speed: float
    spread: float = 0.5
    gust_intensity: float = 0.15
    gust_tau_s: float = 20.0
    dir_sigma: float = 0.002
    dir_bound: float = 15.0 * _DEG

    def as_array(self) -> np.ndarray:
        return np.array([1.0, self.mean_speed, self.spread, self.gust_intensity, self.gust_tau_s, self.dir_sigma,
                         self.dir_bound])


# Beaufort 4 (moderate breeze, 5.5-7.9 m/s) about the ships, Beaufort 3 (gentle, 3.4-5.4 m/s) about the Otter,
# the weather a small USV works in; the AUVs run submerged, out of the wind.
WIND: dict[str, WindModel] = {
    "mariner": WindModel(mean_speed=7.0),
    "container": WindModel(mean_speed=7.0),
    "otter": WindModel(mean_speed=4.0),
}

@dataclass(frozen=True)
class WaveMotion:
    """First-order wave-induced motion, the option ``waves`` of a realistic surface mission.

    Fossen's (2021, ch. 10.2.4) linear approximation of a wave spectrum: each of north, east and
    heading gets a motion ``xi`` from white noise through K / (s^2 + 2 lambda w0 s + w0^2), scaled to
    the stationary sigma given (``pos_sigma`` [m] on north and east, ``psi_sigma`` [rad]); its rate
    goes into u, v (rotated into BODY) and r.  By superposition the motion adds to the vessel's true
    outputs (and so to what its instruments read) and does not feed back into its low-frequency
    dynamics.  w0 [rad/s] is the sea's peak frequency, lam the relative damping (0.05-0.2).
    """

    w0: float
    pos_sigma: float
    psi_sigma: float
    lam: float = 0.1

    def as_array(self) -> np.ndarray:
        return np.array([1.0, self.w0, self.lam, self.pos_sigma, self.psi_sigma])


# A moderate sea (significant height about 2 m, peak period 8 s) for the ships; a short chop (0.5 m, 4 s)
# for the 2 m Otter, which follows the waves far more (docs/simulator.md).
WAVES: dict[str, WaveMotion] = {
    "mariner": WaveMotion(w0=2 * math.pi / 8.0, pos_sigma=0.3, psi_sigma=0.2 * _DEG),
    "container": WaveMotion(w0=2 * math.pi / 8.0, pos_sigma=0.3, psi_sigma=0.2 * _DEG),
    "otter": WaveMotion(w0=2 * math.pi / 4.0, pos_sigma=0.15, psi_sigma=2.0 * _DEG),
}

# Nominal rudder rate [rad/s], what a "rudder-rate" fault takes a fraction of: the Mariner's and the
# container ship's servo limit in their MSS models; MSS applies the AUVs' fins at once, so for them
# we take 20 deg/s, a stand-in for a small AUV's fin servo (docs/simulator.md).
RUDDER_RATE = {"mariner": 5.0 * _DEG, "container": 5.0 * _DEG, "remus100": 20.0 * _DEG, "npsauv": 20.0 * _DEG}
