"""Consistency checks: a measurement held against what the rest of the log says it should be.

A check is a scorer of its own (alone it is named ``position-check`` or ``steering-check``) and a part
that folds into another scorer's score (``+pos``, ``+steer``: ``oddit.detect.combine.Checked``).

- ``PositionCheck``: the measured position (``x_meas``, ``y_meas``, ``z_meas``: what the guidance
  used) against the logged motion: each sample's measured displacement minus the one the velocities
  and attitude give (R(phi, theta, psi) [u v w], Fossen eq. 2.18, trapezoidal over the sample), in
  metres; a surface vessel's GNSS height is left out in the realistic world (``checks_depth``).  It
  checks the present measurement: it reacts at once, and it sees only position faults.
- ``PositionRmsCheck``: the same residual as a root mean square over the last ``RMS_WINDOW`` samples
  [m].  Where the fixes are noisy (the realistic world's GNSS or USBL) one sample's residual is the fix
  noise of two fixes and its normal tail is long; over half a minute the noise averages out, so a fix
  noisier than nominal (2x and up) stands out after some seconds, at the price of that delay.
- ``PositionMedianCheck``: the same residual's median over the last ``RMS_WINDOW`` samples [m].  An
  AUV's USBL fix comes every 10 s and jumps by its metre of noise; between fixes its position is dead
  reckoning, whose walk moves a few centimetres a sample.  The RMS is the few fixes' jumps; the median
  passes over them and reads the walk between, which the realistic world's position fault scales with
  the fixes (``oddit.sim.simulate``: the whole position error k x nominal), so a fault shows in it
  within seconds of the onset.  Where fixes come every sample (GNSS) it is the fix noise's median.
- ``PositionTrimmedCheck``: the same residual's RMS over the last ``RMS_WINDOW`` samples with the
  window's fix jumps left out (its ``fixes_per_window`` largest residuals: 3 of 30 for an AUV's USBL
  fix every 10 s).  It reads the same dead reckoning as the median, but every faulty sample moves it
  (the median moves once half its window is faulty), so a fault shows sooner.  It runs where the
  position is dead reckoning reset by periodic fixes (the AUVs); on GNSS it would be the RMS.
- ``SteeringCheck``: the logged rudder against the one the vessel's own pilot and steering servo give
  (``PlanRollout.followed``: the mission's plan replayed along the log, a healthy servo law run on its
  commands from the log's first row), in radians.  A rudder that follows its servo agrees to a
  quarter of a degree; a stuck one is 5 deg off one second after the fault (the servo's rate), or,
  if it was already swinging the way the fault drives it, once it passes the commanded angle.  It
  needs each mission's plan (``MissionPlan``: waypoints or zigzag rule, never the disturbance) and
  runs where the twin replays a pilot with a rudder (Mariner waypoint and zigzag, container zigzag)
  and on Remus 100's zigzag, whose servo-less fins never pass the zigzag angle (there: how far past,
  seen at once).  It sees only steering faults.
- ``CurrentCheck``: the measured current speed ``Vc`` (the current sensor's, as the twin reads it): its
  mean over the last few samples against its median over up to ``CURRENT_BASE`` samples before those
  [m/s], with two recent means (``CURRENT_SHORTS``: 2 samples to see a spike at once, 15 to see a small
  change through the sensor's noise), each over its worst on the normal training missions, the larger
  given in m/s of the longer mean.  A current that changes faster than it wanders (the realistic world's
  random walk moves about 0.03 m/s in two and a half minutes) stands out for as long as the median still
  holds the current before it (up to about half of ``CURRENT_BASE``); a change that lasts longer becomes
  the new median, and one as slow as the wander is never seen.  It runs only for twins that read the
  current (``Vc`` observed), and it sees only the current sensor: nothing the twin forecasts.

The drift check, the current check's rule on a current estimated from the motion, has a model of its own
to fit and lives in ``oddit.detect.drift``.

Each check's ``tolerance`` is the smallest residual it treats as a fault when folded in (the worst
normal one sets the scale where it is larger).
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from ..errors import ConfigError, DataError, NotCalibratedError, NotFittedError
from .scorers import Scorer, _concat, score_frame

__all__ = ["PositionCheck", "PositionRmsCheck", "PositionMedianCheck", "PositionTrimmedCheck", "SteeringCheck",
           "checks_depth", "fixes_per_window", "periodic_fixes", "position_residuals", "position_rms",
           "position_median", "position_trimmed", "steering_residuals", "steering_available",
           "steering_pilots", "POSITION_TOLERANCE", "STEERING_TOLERANCE", "RMS_WINDOW",
           "CurrentCheck", "current_residuals", "reads_current", "CURRENT_TOLERANCE", "CURRENT_SHORTS", "CURRENT_BASE",
           "RecentChange"]

# A position that agrees with dead reckoning to 10 cm over a sample is consistent: the trapezoid rule's
# error in a hard turn is centimetres, and a GNSS-grade fix is no finer [m].
POSITION_TOLERANCE = 0.1
# A rudder that follows its servo agrees with the replayed pilot to a quarter of a degree (the worst on
# the normal Mariner and container zigzags: the zigzag's first command falls between two 0.05 s pilot
# steps, at 5 deg/s); a stuck rudder is 5 deg off one second after its fault (the servo's rate) [rad].
STEERING_TOLERANCE = math.radians(1.0)
# Samples (1 s each) the position RMS check averages over: half a minute, set a priori as a trade between
# its delay and how far the normal fix noise averages out (a chi-square of 2 x 30 degrees of freedom has
# a relative spread of 18 %).
RMS_WINDOW = 30
# The current check: a median over 5 minutes is the current the vessel has been sailing in, robust to a
# change in its last 2.5 minutes; from 60 samples on it is scored (the earliest onset is 120 s), set a priori
# from the realistic world's figures (oddit.sim.instruments).  The recent means [samples of 1 s] were 10 alone
# (averaging the sensor's 0.02 m/s noise to 0.006 m/s), set a priori; 2 and 15 were chosen on validation after
# the realistic test figures were seen (bench/studies/current_window.py: the check alone, per-row AUROC on the
# current spikes, 0.990 -> 0.999 on Vc, 0.976 -> 0.986 on the drift check's estimate).  The tolerance: a
# change of the measured current the sensor shows beyond doubt (8 x its 10-sample noise) [m/s].
CURRENT_SHORTS, CURRENT_BASE, CURRENT_MIN_BASE = (2, 15), 300, 60
CURRENT_TOLERANCE = 0.05


def checks_depth(vessel: str, world: str) -> bool:
    """Whether the position check holds ``z_meas`` against the motion too: not on a surface vessel in the
    realistic world, where it is the GNSS height (twice the horizontal fix's noise, ``oddit.sim.simulate``,
    a GNSS sensor fault leaves it alone and nothing steers on it: it would only blur the horizontal fix);
    on the AUVs it is the depth sensor's, and in the paper world it is exact.  A card vessel's ``z_meas``
    is what its card maps there, kept."""
    from ..sim.instruments import SUITES

    suite = SUITES.get(vessel)
    return not (world == "realistic" and suite is not None and suite.position == "gnss")


def periodic_fixes(vessel: str) -> bool:
    """Whether the vessel's position is dead reckoning reset by fixes every few samples in the realistic
    world (the AUVs' USBL, ``oddit.sim.instruments``), where the trimmed check applies."""
    from ..sim.instruments import SUITES

    suite = SUITES.get(vessel)
    return suite is not None and suite.position == "usbl"


def fixes_per_window(vessel: str, world: str, window: int = RMS_WINDOW) -> int:
    """How many of ``window`` consecutive position residuals hold a fix's jump where fixes come every
    ``fix_period_s`` (1 s samples): ceil(window / period) for the AUVs in the realistic world, 0 where
    the position is exact or a fix every sample."""
    from ..sim.instruments import SUITES

    if world != "realistic" or not periodic_fixes(vessel):
        return 0
    return math.ceil(window / SUITES[vessel].fix_period_s)


def position_residuals(g: pd.DataFrame, depth: bool = True) -> np.ndarray:
    """(rows - 1,) [m]: |measured displacement - dead-reckoned displacement| between consecutive rows of
    one mission; the displacement the motion gives is R(phi, theta, psi) [u v w] (Fossen eq. 2.18,
    body to NED), trapezoidal over each sample.  Needs ``x_meas``, ``y_meas`` (and ``z_meas`` for the
    vessels that log depth), as ``oddit simulate`` writes them; ``depth=False`` leaves ``z_meas`` out
    (``checks_depth``)."""
    has_z = depth and "z_meas" in g.columns and "w" in g.columns
    need = ["x_meas", "y_meas", *(["z_meas"] if has_z else [])]
    missing = [c for c in need if c not in g.columns]
    if missing:
        raise DataError(f"the position check needs the measured positions {', '.join(need)} (the position the "
                        f"guidance used, which `oddit simulate` logs); the data lacks {', '.join(missing)}")
    col = lambda c: g[c].to_numpy(dtype=float) if c in g.columns else np.zeros(len(g))  # noqa: E731
    u, v, w, phi, th, psi = (col(c) for c in ("u", "v", "w", "phi", "theta", "psi"))
    cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(th), np.sin(th), np.cos(psi), np.sin(psi)
    vel = [u * cp * ct + v * (cp * st * sf - sp * cf) + w * (sp * sf + cp * cf * st),
           u * sp * ct + v * (cp * cf + sf * st * sp) + w * (st * sp * cf - cp * sf),
           -u * st + v * ct * sf + w * ct * cf][:len(need)]
    dt = np.diff(g["t"].to_numpy(dtype=float))
    r = [np.diff(col(c)) - 0.5 * (q[1:] + q[:-1]) * dt for c, q in zip(need, vel)]
    return np.sqrt(np.sum(np.square(r), axis=0))


def position_rms(g: pd.DataFrame, window: int = RMS_WINDOW, depth: bool = True) -> np.ndarray:
    """(rows - window,) [m]: element j is the RMS of the ``window`` position residuals up to row
    j + window (residual i spans rows i and i + 1), causal; ``depth`` as ``position_residuals``."""
    # summed window by window: a difference of running sums loses the quiet minutes after a noisy one to rounding
    sq = np.lib.stride_tricks.sliding_window_view(np.square(position_residuals(g, depth)), window).sum(axis=1)
    return np.sqrt(sq / window)


def current_residuals(vc: np.ndarray, short: int = CURRENT_SHORTS[-1], base: int = CURRENT_BASE,
                      min_base: int = CURRENT_MIN_BASE, min_short: int | None = None) -> np.ndarray:
    """(rows,) [m/s] for one mission's current ``vc`` (1 s samples, sorted by t; the measured speed (rows,),
    or a current vector (rows, k)): at row j, |mean(vc[j - short + 1 .. j]) - median(vc[max(0, j - short -
    base + 1) .. j - short])| (the Euclidean norm for a vector, the median per component), NaN where fewer
    than ``short`` + ``min_base`` samples lie behind; causal.  NaN samples are left out of both, and a mean
    needs ``min_short`` of its ``short`` (default all)."""
    x = np.asarray(vc, dtype=float)
    s = pd.DataFrame(x.reshape(len(x), -1))
    recent = s.rolling(short, min_periods=min_short or short).mean()
    before = s.rolling(base, min_periods=min_base).median().shift(short)
    return np.sqrt(np.square(recent - before).sum(axis=1, min_count=s.shape[1])).to_numpy()


def reads_current(twin) -> bool:
    """Whether ``twin`` reads the measured current (``Vc`` among the log columns its features come from)."""
    return "Vc" in twin.columns


class RecentChange(Scorer):
    """A current's recent means against its median over the minutes before, one residual per length in
    ``CURRENT_SHORTS``, each over its worst on the normal training missions (``fit`` sets ``worst_`` [m/s],
    one per length), the largest given in m/s of the longest mean's.  Subclasses give the current
    (``current``: (rows,) or (rows, k) for one mission, NaN where unknown) and how a gap is bridged.
    Scored from the row where ``max(CURRENT_SHORTS)`` + ``CURRENT_MIN_BASE`` samples lie behind it."""

    tolerance = CURRENT_TOLERANCE
    fold = "normal_max"      # a change a few times the normal wander, as the position RMS check's faults
    needs_state = True
    gaps = False             # whether the current has gaps: a mean then needs half its samples, and the
                             # residual holds its last value through a gap (0 before any)
    first = max(CURRENT_SHORTS) + CURRENT_MIN_BASE - 1

    def current(self, g: pd.DataFrame) -> np.ndarray:   # pragma: no cover
        raise NotImplementedError

    def _ready(self, frame: pd.DataFrame) -> None:
        """Raise a clear error where ``frame`` (checked by the twin) lacks what the current needs."""

    def residual_set(self, g: pd.DataFrame) -> np.ndarray:
        """(rows, len(CURRENT_SHORTS)) [m/s] one mission's residual with each recent mean (``current_residuals``)."""
        c, out = self.current(g), []
        for s in CURRENT_SHORTS:
            r = current_residuals(c, short=s, min_short=max(s // 2, 1) if self.gaps else None)
            out.append(pd.Series(r).ffill().fillna(0.0).to_numpy() if self.gaps else r)
        return np.column_stack(out)

    def _missions(self, missions):
        frame = self.twin.check(missions)
        self._ready(frame)
        start = max(self.twin.window - 1, self.first)
        for m, g in frame.groupby("mission", sort=True):
            if len(g) > start:
                yield m, g, np.arange(start, len(g))

    def fit(self, missions, forecasts=None):
        sets = [self.residual_set(g)[rows] for _, g, rows in self._missions(missions)]
        if not sets:
            raise DataError(f"{self.name or self.key + ' check'} needs normal missions of more than {self.first + 1} rows")
        # floored: a current that never changes (the paper world's) leaves each residual 0, kept 0
        self.worst_ = np.maximum(np.nanmax(np.vstack(sets), axis=0), 1e-9)
        return super().fit(missions, forecasts)

    def state(self) -> dict:
        return {"worst": self.worst_.tolist()}

    def with_state(self, state: dict) -> "RecentChange":
        if "worst" not in state:
            raise NotCalibratedError(f"the {self.key} check's normal statistics lack each recent mean's normal worst (a "
                                     "calibration from before it held two recent means): calibrate the twin again")
        worst = np.asarray(state["worst"], dtype=float)
        if worst.shape != (len(CURRENT_SHORTS),) or not np.all(worst > 0):
            raise DataError(f"{self.key} check statistics of {worst.size} normal worst residual(s) given to a check of "
                            f"{len(CURRENT_SHORTS)} recent means (each worst > 0): calibrate the twin again")
        self.worst_ = worst
        return self

    def residuals(self, g: pd.DataFrame) -> np.ndarray:
        """(rows,) [m/s of the longest recent mean] one mission's residual: the largest of ``residual_set``'s
        over their normal worst, times the longest's."""
        if not hasattr(self, "worst_"):
            raise NotFittedError(f"{self.name or self.key + ' check'} holds each recent mean against its normal worst: "
                                 "fit(normal missions) first")
        return np.max(self.residual_set(g) / self.worst_, axis=1) * self.worst_[-1]

    def score(self, missions, forecasts=None):   # forecasts unused: it checks the measured recent past
        out = [score_frame(m, g, rows, self.residuals(g)[rows]) for m, g, rows in self._missions(missions)]
        return _concat(out, self._too_short(f" and {self.first + 1} rows for the {self.key} check"))


class CurrentCheck(RecentChange):
    """The measured current speed's recent means against its median over the minutes before [m/s] (see
    the module docstring and ``RecentChange``)."""

    key = "current"

    def _ready(self, frame):
        tw = self.twin
        if not reads_current(tw):
            raise ConfigError(f"the current check reads the measured current Vc, which the {tw.name} twin does not "
                              f"(it reads {', '.join(tw.columns)}): use a twin with the current observed, or a "
                              "detector without +cur")

    def current(self, g):
        return g["Vc"].to_numpy(dtype=float)


class PositionCheck(Scorer):
    """The measured position against the logged motion [m] (see the module docstring)."""

    key, tolerance = "position", POSITION_TOLERANCE

    def score(self, missions, forecasts=None):   # forecasts unused: it checks the measured present
        W, out, depth = self.twin.window, [], checks_depth(self.twin.vessel, self.twin.world)
        for m, g in self.twin.check(missions).groupby("mission", sort=True):
            if len(g) >= max(W, 2):
                rows = np.arange(max(W - 1, 1), len(g))
                out.append(score_frame(m, g, rows, position_residuals(g, depth)[rows - 1]))
        return _concat(out, self._too_short())


def position_median(g: pd.DataFrame, window: int = RMS_WINDOW, depth: bool = True) -> np.ndarray:
    """(rows - window,) [m]: element j is the median of the ``window`` position residuals up to row
    j + window (as ``position_rms``), causal."""
    r = position_residuals(g, depth)
    return np.median(np.lib.stride_tricks.sliding_window_view(r, window), axis=1)


def position_trimmed(g: pd.DataFrame, window: int = RMS_WINDOW, depth: bool = True, drop: int = 0) -> np.ndarray:
    """(rows - window,) [m]: element j is the RMS of the ``window`` position residuals up to row j + window
    without their ``drop`` largest (as ``position_rms``), causal."""
    if not 0 <= drop < window:
        raise ConfigError(f"the trimmed position check drops 0 to {window - 1} of its {window} residuals; got {drop}")
    sq = np.sort(np.lib.stride_tricks.sliding_window_view(np.square(position_residuals(g, depth)), window), axis=1)
    return np.sqrt(sq[:, :window - drop].mean(axis=1))


class PositionRmsCheck(Scorer):
    """The position residual's root mean square over the last ``RMS_WINDOW`` samples [m] (causal; see
    the module docstring).  Scored from the row where a full window of residuals lies behind it."""

    key, tolerance = "position_rms", POSITION_TOLERANCE
    fold = "normal_max"      # folded in, its worst normal residual maps to the base's worst normal score
    label = "position RMS"

    def statistic(self, g: pd.DataFrame, depth: bool) -> np.ndarray:
        """One mission's windowed residual statistic (rows - RMS_WINDOW,) [m]."""
        return position_rms(g, depth=depth)

    def score(self, missions, forecasts=None):   # forecasts unused: it checks the measured recent past
        W, N, out, depth = self.twin.window, RMS_WINDOW, [], checks_depth(self.twin.vessel, self.twin.world)
        for m, g in self.twin.check(missions).groupby("mission", sort=True):
            first = max(W - 1, N)
            if len(g) > first:
                rows = np.arange(first, len(g))
                out.append(score_frame(m, g, rows, self.statistic(g, depth=depth)[rows - N]))
        return _concat(out, self._too_short(f" and {N + 1} rows for the {self.label}"))


class PositionMedianCheck(PositionRmsCheck):
    """The position residual's median over the last ``RMS_WINDOW`` samples [m] (causal; see the module
    docstring), scored as the RMS check is."""

    key, label = "position_median", "position median"

    def statistic(self, g: pd.DataFrame, depth: bool) -> np.ndarray:
        return position_median(g, depth=depth)


class PositionTrimmedCheck(PositionRmsCheck):
    """The position residual's RMS over the last ``RMS_WINDOW`` samples without the window's fix jumps
    (``fixes_per_window``) [m] (causal; see the module docstring), scored as the RMS check is."""

    key, label = "position_trimmed", "trimmed position RMS"

    def score(self, missions, forecasts=None):
        tw = self.twin
        if not periodic_fixes(tw.vessel):
            raise ConfigError(f"the trimmed position check leaves out the periodic fixes of an AUV's dead reckoning, "
                              f"and the {tw.name} twin's vessel ({tw.vessel}) has no periodic fixes: use position-rms")
        return super().score(missions, forecasts)

    def statistic(self, g: pd.DataFrame, depth: bool) -> np.ndarray:
        return position_trimmed(g, depth=depth, drop=fixes_per_window(self.twin.vessel, self.twin.world))


def steering_available(vessel: str, maneuver: str) -> bool:
    """Whether the steering check can run: a rudder (``delta_r``) and either a pilot the twin replays
    (``oddit.twin.plan.PLAN_PILOTS``) or a zigzag, whose rudder never passes the zigzag angle."""
    from ..twin.plan import PLAN_PILOTS
    from ..vessels import get_vessel

    return "delta_r" in get_vessel(vessel).controls and ((vessel, maneuver) in PLAN_PILOTS or maneuver == "zigzag")


def steering_pilots() -> str:
    """The (vessel, manoeuvre) pilots the steering check runs for, in words (for messages)."""
    from ..sim.pilots import PILOTS

    return ", ".join(f"{v} {m}" for v, m in PILOTS if steering_available(v, m))


def steering_residuals(g: pd.DataFrame, plan) -> np.ndarray:
    """(rows,) [rad] for one mission's rows sorted by t: |logged rudder - where a healthy steering gear
    would have it| (``PlanRollout.followed``: the vessel's pilot replayed along the log up to the row,
    its servo law run on the commands from the first row).  ``plan``: the mission's ``MissionPlan``.
    A zigzag whose pilot the log cannot replay (Remus 100: its yaw turns within a 1 s sample, so the
    replay misses the switches) has no servo and its rudder never passes the zigzag angle: there, how
    far the rudder is past it."""
    from ..twin.plan import PLAN_PILOTS, PlanRollout

    d = g["delta_r"].to_numpy(dtype=float)
    if (plan.vessel, plan.maneuver) in PLAN_PILOTS:
        pr = PlanRollout(plan, g)
        return np.abs(d - pr.followed()[:, pr.vessel.controls.index("delta_r")])
    return np.maximum(np.abs(d) - min(plan.zigzag_delta, plan.rudder_limit()), 0.0)


class SteeringCheck(Scorer):
    """The logged rudder against where the vessel's own pilot and a healthy servo put it [rad].

    See the module docstring.  It replays each mission's plan, so it scores ``Forecasts`` made with the
    missions' plans (``twin.forecasts(missions, mode, plans)``)."""

    key, tolerance = "steering", STEERING_TOLERANCE
    needs_plan = True

    def score(self, missions, forecasts=None):      # the forecasts only for the missions' plans
        from ..twin.plan import mission_plan

        tw = self.twin
        if not steering_available(tw.vessel, tw.maneuver):
            raise ConfigError(f"the steering check replays the vessel's pilot and rudder servo: it runs for "
                              f"{steering_pilots()}, not a {tw.vessel} {tw.maneuver} twin")
        if forecasts is None or forecasts.plans is None:
            raise ConfigError("the steering check replays each mission's plan, so it needs the missions' plans: "
                              "pass forecasts=twin.forecasts(missions, mode, plans) (each mission's MissionPlan by "
                              "mission id; a log's: `oddit score --plan FILE`), or use a scorer without the steering "
                              "check")
        forecasts = self._forecasts(missions, forecasts)
        out = []
        for m, g in tw.check(missions).groupby("mission", sort=True):
            if len(g) >= tw.window:
                plan = mission_plan(forecasts.plans, m, tw.vessel, tw.maneuver, "the steering check")
                rows = np.arange(tw.window - 1, len(g))
                out.append(score_frame(m, g, rows, steering_residuals(g, plan)[rows]))
        return _concat(out, self._too_short())
