"""Closed-loop and open-loop mission runner: scenarios in, a tidy DataFrame out.

Fixed-step RK4 at h = 0.05 s with the input held over the step (as MSS
``rk4.m``); guidance, autopilot and disturbances run at every step; one row
is recorded every ``record_every`` seconds.  A batch runs in one compiled
call, missions in parallel (``numba.prange``); each mission depends only on
its own scenario, so a batch equals its missions run one by one.
"""
from __future__ import annotations

import functools
import hashlib
import types
from pathlib import Path
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numba import njit, prange

from ..errors import ConfigError, DataError
from ..vessels import get_vessel
from ..vessels.base import ENV_BETA_C, ENV_BETA_W, ENV_DELTA_MAX, ENV_SIZE, ENV_THRUST, ENV_VC, ENV_VW, ENV_WC
from ..vessels.columns import MEASURED
from .instruments import CURRENT_WALK, RUDDER_RATE, SUITES, WAVES, WIND, true_column

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["simulate", "simulate_arrays", "MissionArrays", "simulate_open_loop", "batch_runner", "open_loop_runner",
           "propagate", "H_DEFAULT"]

H_DEFAULT = 0.05  # integration step [s]
INSTRUMENT_STREAM = 3   # the scenario random stream the realistic world's instruments and sea draw from
KIND_CODES = {"none": 0, "sensor": 1, "actuator": 2, "current": 3, "gnss-jump": 4, "gnss-freeze": 5,
              "gnss-drift": 6, "rudder-stuck": 7, "rudder-rate": 8, "rudder-offset": 9, "thruster": 10}


# The kernels below are templates: each (vessel, manoeuvre) gets its own copy with the vessel's and
# pilot's kernels bound as globals (``_bind``).  Numba caches a function on disk only if it calls
# other kernels by global name; a kernel passed as an argument made the runners uncacheable (a
# second specialisation broke the cache), so every process paid their compilation.
_rhs = _outputs = _pilot = _rk4 = _mission = None      # bound per vessel by _bind; never called as None


def _rk4_step(x, u, env, h, work):
    """Advance x in place by one classic RK4 step of ``_rhs``; ``work`` is scratch of shape (5, n)."""
    k1, k2, k3, k4, xt = work[0], work[1], work[2], work[3], work[4]
    n = x.size
    _rhs(x, u, env, k1)
    for i in range(n):
        xt[i] = x[i] + 0.5 * h * k1[i]
    _rhs(xt, u, env, k2)
    for i in range(n):
        xt[i] = x[i] + 0.5 * h * k2[i]
    _rhs(xt, u, env, k3)
    for i in range(n):
        xt[i] = x[i] + h * k3[i]
    _rhs(xt, u, env, k4)
    for i in range(n):
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


def _quantise(value, quantum):
    return np.floor(value / quantum + 0.5) * quantum if quantum > 0.0 else value


def _waves_into(y, xi, wix):
    """Add the first-order wave motion ``xi`` (north, its rate, east, its rate, heading, its rate) to
    the outputs y at indices wix (x, y, psi, u, v, r): positions and heading, and their rates with the
    north/east ones rotated into BODY."""
    c, s = np.cos(y[wix[2]]), np.sin(y[wix[2]])
    y[wix[0]] += xi[0]
    y[wix[1]] += xi[2]
    y[wix[2]] += xi[4]
    y[wix[3]] += c * xi[1] + s * xi[3]
    y[wix[4]] += -s * xi[1] + c * xi[3]
    y[wix[5]] += xi[5]


def _run_mission(x, u, env, cs, cp, wps, n_wp, h, n_steps, rec_every,
                 kind, t_on, t_off, magnitude, noise, noise_rate, has_current, has_z, stop_at_last, rec,
                 realistic, seed, dpar, ins, posp, curp, windp, waves, wavp, wix, i_rud, n_out):
    """One closed-loop mission; returns the number of rows written to ``rec``.

    rec row: [t, outputs as logged..., (Vc, beta_c,) ood, leg, measured positions (x, y[, z])...,
    and in the realistic world the true outputs..., (true Vc, beta_c), (true wind speed, direction)].

    realistic : instruments (``ins`` per output: sigma, quantum, bias walk; ``posp``: position fix
        kind 0 GNSS / 1 USBL, fix sigma, steps between fixes, dead-reckoning walk, z sigma) and the
        random-walk current (``curp``: CurrentWalk, then the current sensor's two sigmas), the wind
        (``windp``: WindModel.as_array, its first entry 0 for a vessel out of the wind) and, with
        ``waves``, first-order wave motion on the outputs (``wavp``: WaveMotion.as_array; ``wix``: the
        output indices of x, y, psi, u, v, r); the pilot
        steers on the measurements.  Noise comes from a stream seeded by ``seed`` and drawn in an
        order no disturbance changes.  paper: the true outputs, as before the worlds existed.
    dpar : [direction of a position jump or drift (rad), nominal rudder rate (rad/s)].
    """
    y = np.zeros(n_out)
    ym = np.zeros(n_out)
    nz = np.zeros(n_out)
    bias = np.zeros(n_out)
    pm = np.zeros(3)
    perr = np.zeros(3)
    held = np.zeros(3)
    work = np.zeros((5, x.size))
    env_k = env.copy()
    vc_normal = env[ENV_VC]
    beta_normal = env[ENV_BETA_C]
    wc_normal = env[ENV_WC]
    dmax_normal = env[ENV_DELTA_MAX]
    n_pos = 3 if has_z else 2
    sqrt_h = np.sqrt(h)
    vc_rw, beta_rw, wc_rw = vc_normal, beta_normal, wc_normal
    vc_m, beta_m = 0.0, 0.0
    usbl = posp[0] > 0.5
    fix_steps = max(int(posp[2]), 1)
    has_wind = realistic and windp[0] > 0.0
    vw_mean, beta_w, beta_w_mean, gust = 0.0, 0.0, 0.0, 0.0
    if realistic:
        np.random.seed(seed)
        if has_wind:                                                   # the mission's mean wind, then a gust
            vw_mean = windp[1] * (1.0 - windp[2] + 2.0 * windp[2] * np.random.random_sample())
            beta_w_mean = np.pi * (2.0 * np.random.random_sample() - 1.0)
            beta_w = beta_w_mean
            gust = windp[3] * vw_mean * np.random.standard_normal()
    xi = np.zeros(6)
    with_waves = realistic and waves
    w0, lam = wavp[1], wavp[2]
    if with_waves:                                                     # start in the stationary motion
        for j in range(3):
            sig = wavp[3] if j < 2 else wavp[4]
            xi[2 * j] = sig * np.random.standard_normal()
            xi[2 * j + 1] = w0 * sig * np.random.standard_normal()
    was_active = False
    stuck = 0.0
    n_rec = 0
    stop_at_next_record = False
    for k in range(n_steps + 1):
        t = k * h
        active = (t >= t_on) and (t < t_off)
        first = active and not was_active
        was_active = active
        # ---- the sea
        if realistic and has_current:
            tau = curp[0]
            vc_rw += -(vc_rw - vc_normal) * h / tau + curp[1] * sqrt_h * np.random.standard_normal()
            vc_rw = min(max(vc_rw, max(vc_normal - curp[2], 0.0)), vc_normal + curp[2])
            beta_rw += -(beta_rw - beta_normal) * h / tau + curp[3] * sqrt_h * np.random.standard_normal()
            beta_rw = min(max(beta_rw, beta_normal - curp[4]), beta_normal + curp[4])
            n_w = np.random.standard_normal()
            if has_z:
                wc_rw += -(wc_rw - wc_normal) * h / tau + curp[5] * sqrt_h * n_w
                wc_rw = min(max(wc_rw, wc_normal - curp[6]), wc_normal + curp[6])
            env_k[ENV_VC] = vc_rw + (magnitude - vc_normal) if (active and kind == 3) else vc_rw
            env_k[ENV_BETA_C] = beta_rw
            env_k[ENV_WC] = wc_rw
            vc_m = env_k[ENV_VC] + curp[7] * np.random.standard_normal()
            beta_m = env_k[ENV_BETA_C] + curp[8] * np.random.standard_normal()
        else:
            env_k[ENV_VC] = magnitude if (active and kind == 3) else vc_normal
        if has_wind:
            ag = h / windp[4]
            gust += -gust * ag + windp[3] * vw_mean * np.sqrt(2.0 * ag) * np.random.standard_normal()
            beta_w += windp[5] * sqrt_h * np.random.standard_normal()
            beta_w = min(max(beta_w, beta_w_mean - windp[6]), beta_w_mean + windp[6])
            env_k[ENV_VW] = max(vw_mean + gust, 0.0)
            env_k[ENV_BETA_W] = beta_w
        if with_waves:                                                 # K / (s^2 + 2 lam w0 s + w0^2), semi-implicit Euler
            for j in range(3):
                sig = wavp[3] if j < 2 else wavp[4]
                xi[2 * j + 1] += (h * (-w0 * w0 * xi[2 * j] - 2.0 * lam * w0 * xi[2 * j + 1])
                                  + sig * np.sqrt(4.0 * lam * w0 ** 3) * sqrt_h * np.random.standard_normal())
                xi[2 * j] += h * xi[2 * j + 1]
        env_k[ENV_DELTA_MAX] = dmax_normal
        env_k[ENV_THRUST] = magnitude if (active and kind == 10) else 1.0
        _outputs(x, u, env_k, y)
        if with_waves:
            _waves_into(y, xi, wix)
        # ---- the instruments
        if realistic:
            for i in range(n_pos, n_out):
                nz[i] = ins[i, 0] * np.random.standard_normal()
                if ins[i, 2] > 0.0:
                    bias[i] += ins[i, 2] * sqrt_h * np.random.standard_normal()
                ym[i] = _quantise(y[i] + nz[i] + bias[i], ins[i, 1])
            if usbl:
                perr[0] += posp[3] * sqrt_h * np.random.standard_normal()
                perr[1] += posp[3] * sqrt_h * np.random.standard_normal()
                perr[2] = posp[4] * np.random.standard_normal()          # depth sensor, every step
            if k % fix_steps == 0:
                e0, e1, e2 = np.random.standard_normal(), np.random.standard_normal(), np.random.standard_normal()
                perr[0] = posp[1] * e0
                perr[1] = posp[1] * e1
                if not usbl:
                    perr[2] = posp[4] * e2                                # GNSS height, held like the fix
            s = magnitude if (active and kind == 1) else 1.0               # sensor: k x nominal error
            pm[0] = y[0] + s * perr[0]
            pm[1] = y[1] + s * perr[1]
            pm[2] = y[2] + perr[2] if has_z else 0.0
        else:
            pm[0] = y[0]
            pm[1] = y[1]
            pm[2] = y[2] if has_z else 0.0
            if active and kind == 1:
                j = min(int((t - t_on) * noise_rate + 1e-6), noise.shape[0] - 1)
                pm[0] += noise[j, 0]
                pm[1] += noise[j, 1]
                pm[2] += noise[j, 2]
        if active and kind == 4:                                           # a jump of the fix
            pm[0] += magnitude * np.cos(dpar[0])
            pm[1] += magnitude * np.sin(dpar[0])
        elif active and kind == 5:                                         # a frozen fix
            if first:
                held[0], held[1], held[2] = pm[0], pm[1], pm[2]
            pm[0], pm[1] = held[0], held[1]
        elif active and kind == 6:                                         # a slow drift [m/s]
            pm[0] += magnitude * (t - t_on) * np.cos(dpar[0])
            pm[1] += magnitude * (t - t_on) * np.sin(dpar[0])
        if realistic:
            for i in range(n_pos):
                ym[i] = pm[i]
            _pilot(t, ym, pm, cs, cp, wps, n_wp, h, u)
        else:
            _pilot(t, y, pm, cs, cp, wps, n_wp, h, u)
        # ---- actuator faults, on the commands
        if active and kind == 2:
            # actuator fault: the rudder goes hard over past the normal limit, sign of the command
            s = 1.0 if u[0] >= 0.0 else -1.0
            u[0] = s * magnitude
            env_k[ENV_DELTA_MAX] = magnitude
        elif active and kind == 7:                                         # stuck at its present angle
            if first:
                stuck = y[i_rud]
            u[0] = stuck
        elif active and kind == 8:                                         # slowed to a fraction of its rate
            if first:
                stuck = y[i_rud]
            d_max = magnitude * dpar[1] * h
            stuck += min(max(u[0] - stuck, -d_max), d_max)
            u[0] = stuck
        elif active and kind == 9:                                         # an offset [rad]
            u[0] += magnitude
        if k % rec_every == 0:
            _outputs(x, u, env_k, y)
            if with_waves:
                _waves_into(y, xi, wix)
            row = rec[n_rec]
            row[0] = t
            if realistic:
                for i in range(n_pos):
                    row[1 + i] = pm[i]
                for i in range(n_pos, n_out):
                    row[1 + i] = _quantise(y[i] + nz[i] + bias[i], ins[i, 1])
            else:
                for i in range(n_out):
                    row[1 + i] = y[i]
            c = 1 + n_out
            if has_current:
                row[c] = vc_m if realistic else env_k[ENV_VC]
                row[c + 1] = beta_m if realistic else env_k[ENV_BETA_C]
                c += 2
            row[c] = 1.0 if active else 0.0
            row[c + 1] = cs[0]
            c += 2
            for i in range(n_pos):
                row[c + i] = pm[i]
            c += n_pos
            if realistic:
                for i in range(n_out):
                    row[c + i] = y[i]
                c += n_out
                if has_current:
                    row[c] = env_k[ENV_VC]
                    row[c + 1] = env_k[ENV_BETA_C]
                    c += 2
                if windp[0] > 0.0:
                    row[c] = env_k[ENV_VW]
                    row[c + 1] = env_k[ENV_BETA_W]
            n_rec += 1
            if stop_at_next_record or k == n_steps:
                break
        if stop_at_last and cs[1] > 0.5 and (kind == 0 or t >= t_off):   # the last waypoint, once no disturbance is to come
            stop_at_next_record = True
        _rk4(x, u, env_k, h, work)
    return n_rec


def _run_batch(X, U, ENV, CS, CP, WPS, NWP, h, N_STEPS, rec_every,
               KIND, T_ON, T_OFF, MAG, NOISE, noise_rate, has_current, has_z, STOP, REC,
               REALISTIC, SEED, DPAR, INS, POSP, CURP, WINDP, WAVES_ON, WAVP, WIX, i_rud, n_out):
    """Missions in parallel (one ``_mission`` each); the number of rows each wrote."""
    n_rec = np.zeros(X.shape[0], dtype=np.int64)
    for i in prange(X.shape[0]):
        n_rec[i] = _mission(X[i], U[i], ENV[i], CS[i], CP[i], WPS[i], NWP[i], h,
                            N_STEPS[i], rec_every, KIND[i], T_ON[i], T_OFF[i], MAG[i], NOISE[i],
                            noise_rate, has_current, has_z, STOP[i], REC[i],
                            REALISTIC[i], SEED[i], DPAR[i], INS, POSP, CURP, WINDP, WAVES_ON[i], WAVP, WIX,
                            i_rud, n_out)
    return n_rec


def _bind(template, name: str, **kernels):
    """A copy of the template function under ``name`` whose globals also hold ``kernels``."""
    scope = {**template.__globals__, **kernels}
    fn = types.FunctionType(template.__code__, scope, name, template.__defaults__, template.__closure__)
    fn.__qualname__, fn.__module__, fn.__doc__ = name, template.__module__, template.__doc__
    return fn


@functools.cache
def _sources_tag() -> str:
    """A digest of the simulator's and vessels' sources, part of every bound runner's name: Numba
    checks only the file a cached function is written in, so without it an edited vessel or pilot
    would still run the old compiled physics inside a runner cached earlier."""
    root = Path(__file__).resolve().parents[1]
    files = sorted([*(root / "sim").glob("*.py"), *(root / "vessels").glob("*.py")])
    return hashlib.sha256(b"".join(f.read_bytes() for f in files)).hexdigest()[:10]


@functools.cache
def _rk4_for(vessel: str):
    """RK4 of this vessel's physics, compiled once and cached on disk."""
    return njit(cache=True)(_bind(_rk4_step, f"_rk4_{vessel}_{_sources_tag()}", _rhs=get_vessel(vessel).rhs_kernel))


@functools.cache
def batch_runner(vessel: str, maneuver: str):
    """The compiled closed-loop batch runner of one (vessel, manoeuvre), cached on disk by Numba."""
    from .pilots import get_pilot

    v, pilot, tag = get_vessel(vessel), get_pilot(vessel, maneuver), f"{vessel}_{maneuver}_{_sources_tag()}"
    quantise = njit(cache=True)(_bind(_quantise, f"_quantise_{tag}"))
    waves_into = njit(cache=True)(_bind(_waves_into, f"_waves_into_{tag}"))
    mission = njit(cache=True)(_bind(_run_mission, f"_mission_{tag}", _outputs=v.output_kernel, _quantise=quantise,
                                     _waves_into=waves_into, _pilot=pilot.kernel, _rk4=_rk4_for(vessel)))
    return njit(parallel=True, cache=True)(_bind(_run_batch, f"_batch_{tag}", _mission=mission))


def _group_arrays(scenarios, h: float, record_every: float):
    """Pack scenarios of one (vessel, manoeuvre) into the kernel's arrays."""
    from .pilots import get_pilot

    sc0 = scenarios[0]
    v = get_vessel(sc0.vessel)
    pilot = get_pilot(sc0.vessel, sc0.maneuver)
    n = len(scenarios)
    rec_every = int(round(record_every / h))
    if rec_every < 1 or abs(rec_every * h - record_every) > 1e-9:
        raise ConfigError(f"record_every must be a positive multiple of h = {h} s; got {record_every!r}")
    X = np.zeros((n, v.n_states))
    U = np.zeros((n, len(v.controls)))
    ENV = np.zeros((n, ENV_SIZE))
    CS = np.zeros((n, pilot.n_state))
    params = [pilot.params(sc) for sc in scenarios]
    CP = np.zeros((n, max(len(p) for p in params)))
    n_wp = [len(sc.waypoints) if sc.waypoints else 1 for sc in scenarios]
    WPS = np.zeros((n, max(n_wp), 3))
    N_STEPS = np.zeros(n, dtype=np.int64)
    KIND = np.zeros(n, dtype=np.int64)
    T_ON = np.full(n, np.inf)
    T_OFF = np.full(n, np.inf)
    MAG = np.zeros(n)
    REALISTIC = np.array([sc.world == "realistic" for sc in scenarios], dtype=np.bool_)
    SEED = np.array([int(np.random.SeedSequence(sc.seed, spawn_key=(INSTRUMENT_STREAM,)).generate_state(1)[0])
                     for sc in scenarios], dtype=np.int64)
    DPAR = np.zeros((n, 2))
    # sensor noise (paper world): a fresh sample every step (rate None, the paper's), or fixes held at rate_hz
    rates = {sc.disturbance.rate_hz for sc in scenarios if sc.disturbance.kind == "sensor" and sc.world == "paper"}
    if len(rates) > 1:
        raise ConfigError("all sensor disturbances of one batch must share rate_hz; "
                          f"got {', '.join(sorted('every step' if r is None else f'{r:g} Hz' for r in rates))}")
    rate = rates.pop() if rates else 1.0
    noise_rate = 1.0 / h if rate is None else float(rate)
    n_noise = max(1, int(np.ceil(max((sc.disturbance.duration for sc in scenarios), default=1.0) * noise_rate)) + 1)
    NOISE = np.zeros((n, n_noise, 3))
    for i, sc in enumerate(scenarios):
        init = sc.initial_state()
        X[i] = v.x0(**init)
        for j, c in enumerate(v.controls):
            U[i, j] = init.get(c, 0.0)
        ENV[i] = v.env(sc.current(), sc.beta_c, sc.rudder_limit(), sc.vertical_current())
        CS[i] = pilot.init_state(sc, init)
        CP[i, :len(params[i])] = params[i]
        if sc.waypoints:
            WPS[i, :n_wp[i]] = np.asarray(sc.waypoints)
        N_STEPS[i] = int(round(sc.duration / h))
        d = sc.disturbance
        KIND[i] = KIND_CODES[d.kind]
        DPAR[i, 1] = RUDDER_RATE.get(v.name, 0.0)
        if d.kind != "none":
            T_ON[i] = sc.onset()
            T_OFF[i] = T_ON[i] + d.duration
            MAG[i] = d.magnitude
            if d.kind == "sensor" and sc.world == "paper":
                NOISE[i] = d.magnitude * sc.rng(1).standard_normal((n_noise, 3))
                if "z" not in v.outputs:
                    NOISE[i, :, 2] = 0.0
            if d.kind in ("gnss-jump", "gnss-drift"):
                DPAR[i, 0] = sc.rng(1).uniform(-np.pi, np.pi)
    suite = SUITES[v.name]
    INS = np.zeros((len(v.outputs), 3))
    for j, c in enumerate(v.outputs):
        if c not in ("x", "y", "z"):
            INS[j] = suite.channel(c)
    usbl = suite.position == "usbl"
    POSP = np.array([1.0 if usbl else 0.0, suite.fix_sigma_m, round(suite.fix_period_s / h), suite.dr_walk,
                     suite.depth_sigma if usbl else 2.0 * suite.fix_sigma_m])   # surface: GNSS height ~ 2x horizontal
    CURP = np.r_[CURRENT_WALK.as_array(), suite.current_sigma, suite.current_dir_sigma]
    WINDP = WIND[v.name].as_array() if v.name in WIND else np.zeros(7)
    WAVES_ON = np.array([sc.waves for sc in scenarios], dtype=np.bool_)
    WAVP = WAVES[v.name].as_array() if v.name in WAVES else np.zeros(5)
    WIX = np.array([v.outputs.index(c) if c in v.outputs else 0 for c in ("x", "y", "psi", "u", "v", "r")],
                   dtype=np.int64)
    n_rec = int(N_STEPS.max() // rec_every) + 2
    logged = ["t", *v.outputs, *(("Vc", "beta_c") if v.supports_current else ())]
    pos = [c for c in ("x", "y", "z") if c in v.outputs]
    columns = [*logged, "ood", "wp", *(MEASURED[c] for c in pos)]
    true_cols = [true_column(c) for c in (*logged[1:], *(("Vw", "beta_w") if v.name in WIND else ()))]
    REC = np.zeros((n, n_rec, len(columns) + (len(true_cols) if REALISTIC.any() else 0)))
    i_rud = v.outputs.index("delta_r") if "delta_r" in v.outputs else -1
    args = (X, U, ENV, CS, CP, WPS,
            np.asarray(n_wp, dtype=np.int64), h, N_STEPS, rec_every, KIND, T_ON, T_OFF, MAG, NOISE,
            noise_rate, v.supports_current, "z" in v.outputs,
            np.array([sc.stop_at_last_waypoint for sc in scenarios], dtype=np.bool_), REC,
            REALISTIC, SEED, DPAR, INS, POSP, CURP, WINDP, WAVES_ON, WAVP, WIX, i_rud, len(v.outputs))
    return args, columns, true_cols


class MissionArrays(NamedTuple):
    """One simulated mission as arrays: the rows ``simulate`` puts in its DataFrame, without pandas
    (``oddit simulate`` writes them to CSV directly: importing pandas costs more than an hour's run)."""

    mission: int                 # index in the scenarios
    columns: tuple[str, ...]     # t, the vessel's outputs, [Vc, beta_c], ood, wp, x_meas, y_meas, [z_meas],
                                 # and in the realistic world the true values: u_true, ..., [Vc_true, beta_c_true],
                                 # [Vw_true, beta_w_true] (the surface vessels' wind)
    values: np.ndarray           # (rows, columns) float64; ood and wp hold whole numbers
    disturbance: str             # its kind
    world: str = "paper"         # paper | realistic (oddit.sim.instruments)


def simulate_arrays(scenarios, *, h: float = H_DEFAULT, record_every: float = 1.0) -> list[MissionArrays]:
    """``simulate`` as one ``MissionArrays`` per scenario, in order."""
    from .scenario import Scenario

    if isinstance(scenarios, Scenario):
        scenarios = [scenarios]
    scenarios = list(scenarios)
    if not scenarios:
        raise ConfigError("simulate needs at least one scenario")
    if not all(isinstance(s, Scenario) for s in scenarios):
        raise ConfigError("simulate takes Scenario objects (oddit.sim.scenario.Scenario)")
    groups: dict[tuple[str, str], list[int]] = {}
    for i, sc in enumerate(scenarios):
        groups.setdefault((sc.vessel, sc.maneuver), []).append(i)
    out: list = [None] * len(scenarios)
    for idx in groups.values():
        args, columns, true_cols = _group_arrays([scenarios[i] for i in idx], h, record_every)
        n_rec = batch_runner(scenarios[idx[0]].vessel, scenarios[idx[0]].maneuver)(*args)
        REC = args[19]
        for j, i in enumerate(idx):
            sc = scenarios[i]
            realistic = sc.world == "realistic"
            values = REC[j, :n_rec[j], :len(columns) + (len(true_cols) if realistic else 0)].copy()
            if "Vc" in columns and sc.vc_noise > 0 and not realistic:   # the current as measured: the physics saw the true one
                values[:, columns.index("Vc")] += sc.vc_noise * sc.rng(2).standard_normal(len(values))
            out[i] = MissionArrays(i, (*columns, *(true_cols if realistic else ())), values, sc.disturbance.kind,
                                   sc.world)
    return out


def simulate(scenarios, *, h: float = H_DEFAULT, record_every: float = 1.0) -> pd.DataFrame:
    """Run scenarios in closed loop and return one long DataFrame.

    Parameters
    ----------
    scenarios : Scenario or list of Scenario
        Any mix of vessels and manoeuvres; each (vessel, manoeuvre) group runs as one
        compiled parallel batch.
    h : float
        RK4 step [s].
    record_every : float
        Sampling interval of the output [s], a multiple of h.

    Returns
    -------
    DataFrame with columns ``mission`` (index in ``scenarios``), ``t`` [s], the vessel's
    canonical outputs (SI, rad, rpm; actuators as applied), ``Vc`` (as measured: the true current
    plus the scenario's ``vc_noise``) and ``beta_c`` where the vessel sees a current, ``ood`` (1 while the disturbance is active), ``disturbance`` (its kind),
    ``wp`` (the active leg: steering from waypoint wp to wp + 1) and ``x_meas``, ``y_meas`` (``z_meas``)
    [m]: the position as the vessel measured it, which its guidance used (the true one plus any
    position-sensor noise), as a real vessel's log would hold it.
    """
    import pandas as pd

    from .scenario import Scenario

    scenarios = [scenarios] if isinstance(scenarios, Scenario) else list(scenarios)
    frames = []
    for m in simulate_arrays(scenarios, h=h, record_every=record_every):
        df = pd.DataFrame(m.values, columns=list(m.columns))
        df["ood"] = df["ood"].astype(np.int8)
        df["wp"] = df["wp"].astype(np.int16)
        df.insert(0, "mission", m.mission)
        df["disturbance"] = m.disturbance
        df["world"] = m.world
        frames.append(df)
    out = pd.concat(frames, ignore_index=True)
    vessels = {sc.vessel for sc in scenarios}
    if len(vessels) == 1:
        out.attrs["vessel"] = vessels.pop()
    return out


def _propagate(X, U, E, h, n_steps):
    """Advance every row of X in place by ``n_steps`` RK4 steps of h, its inputs U[i] held."""
    work = np.zeros((5, X.shape[1]))
    for i in range(X.shape[0]):
        for _ in range(n_steps):
            _rk4(X[i], U[i], E[i], h, work)


@functools.cache
def _propagate_for(vessel: str):
    return njit(cache=True)(_bind(_propagate, f"_propagate_{vessel}_{_sources_tag()}", _rk4=_rk4_for(vessel)))


def propagate(vessel: str, X: np.ndarray, U: np.ndarray, env: np.ndarray, seconds: float,
              h: float = H_DEFAULT) -> np.ndarray:
    """Model states X (n, n_states) advanced by ``seconds`` with their commands U (n, n_controls) and
    environments env (n, ENV_SIZE) held, by RK4 steps of at most h [s] (a model-based observer's
    prediction, ``oddit.detect.ekf``); returns a new array."""
    n_steps = max(1, int(np.ceil(seconds / h - 1e-9)))
    X = np.array(X, dtype=float, order="C")
    _propagate_for(vessel)(X, np.ascontiguousarray(U, dtype=float), np.ascontiguousarray(env, dtype=float),
                           seconds / n_steps, n_steps)
    return X


def _open_loop(x, env, T_CMD, CMD, h, n_steps, rec_every, rec):
    """Commands held between their times (zero-order hold); the number of rows written."""
    y = np.zeros(rec.shape[1] - 1)
    work = np.zeros((5, x.size))
    u = CMD[0].copy()
    j = 0
    n_rec = 0
    for k in range(n_steps + 1):
        t = k * h
        while j + 1 < T_CMD.size and T_CMD[j + 1] <= t + 1e-9:
            j += 1
        for i in range(u.size):
            u[i] = CMD[j, i]
        if k % rec_every == 0:
            _outputs(x, u, env, y)
            rec[n_rec, 0] = t
            rec[n_rec, 1:] = y
            n_rec += 1
        _rk4(x, u, env, h, work)
    return n_rec


@functools.cache
def open_loop_runner(vessel: str):
    """The compiled open-loop runner of one vessel, cached on disk by Numba."""
    v = get_vessel(vessel)
    return njit(cache=True)(_bind(_open_loop, f"_open_loop_{vessel}_{_sources_tag()}", _outputs=v.output_kernel,
                                  _rk4=_rk4_for(vessel)))


def simulate_open_loop(vessel: str, controls: pd.DataFrame, *, initial: dict[str, float] | None = None,
                       duration: float | None = None, Vc: float = 0.0, beta_c: float = 0.0,
                       delta_max: float | None = None, w_c: float = 0.0, h: float = H_DEFAULT,
                       record_every: float = 1.0) -> pd.DataFrame:
    """Drive a vessel with a time series of actuator commands (zero-order hold).

    ``controls`` has a ``t`` column [s] and the vessel's control columns (rad, rpm; missing
    controls hold their initial value); ``w_c`` is a vertical current [m/s] (AUVs).  Returns ``t``,
    the canonical outputs and, where the vessel sees a current, ``Vc`` and ``beta_c``.
    """
    import pandas as pd

    from .scenario import check_vertical_current

    v = get_vessel(vessel)
    w_c = check_vertical_current(v.name, w_c)
    if not isinstance(controls, pd.DataFrame) or "t" not in controls.columns:
        raise DataError(f"controls must be a table with a 't' column and some of {', '.join(v.controls)}")
    present = [c for c in v.controls if c in controls.columns]
    if not present:
        raise DataError(f"controls file has none of {vessel}'s controls; expected columns t and "
                        f"some of {', '.join(v.controls)}; got {', '.join(map(str, controls.columns))}")
    try:
        data = controls[["t", *present]].astype(float)
    except (TypeError, ValueError):
        raise DataError(f"controls columns t, {', '.join(present)} must be numeric") from None
    if data.empty:
        raise DataError(f"the controls file has a header but no rows; give at least one row of t and "
                        f"{', '.join(present)}")
    if not np.isfinite(data.to_numpy()).all():
        raise DataError("controls contain NaN or infinite values")
    if not data["t"].is_monotonic_increasing:
        raise DataError("controls column 't' must be increasing")
    init = {**v.default_initial, **(initial or {})}
    unknown = set(init) - set(v.outputs)
    if unknown:
        raise ConfigError(f"unknown initial value(s) {sorted(unknown)}; expected names among {', '.join(v.outputs)}")
    CMD = np.zeros((len(data), len(v.controls)))
    for j, c in enumerate(v.controls):
        CMD[:, j] = data[c].to_numpy() if c in present else init.get(c, 0.0)
    from .. import validate as V

    duration = V.duration(float(data["t"].iloc[-1]) if duration is None else duration,
                          "duration (the controls' last t unless given)")
    rec_every = int(round(record_every / h))
    n_steps = int(round(duration / h))
    rec = np.zeros((n_steps // rec_every + 1, 1 + len(v.outputs)))
    x = v.x0(**init)
    env = v.env(Vc, beta_c, delta_max, w_c)
    n_rec = open_loop_runner(v.name)(x, env, data["t"].to_numpy(), CMD, h, n_steps, rec_every, rec)
    df = pd.DataFrame(rec[:n_rec], columns=["t", *v.outputs])
    if v.supports_current:
        df["Vc"] = Vc
        df["beta_c"] = beta_c
    return df
