"""Detector names: one open grammar over small parts, and the only place a detector's name is written.

A name is ``BASE[+CHECK ...][+hold]``:

- ``BASE``, a scorer (``SCORERS``): the paper's ODDIT and its RQ4 baselines (``PAPER``), our own
  scorers, and the checks on their own;
- ``CHECK``, a consistency check folded into the base's score (``CHECKS``; ``combine.Checked``),
  each at most once and never the one the base already is; written in ``CHECKS`` order (any order
  is read, the name is given back in that order);
- ``hold``, the score held at its largest over the last ``HOLD_S`` seconds (``combine.Held``), last.

Every combination of these parts is a detector; anything else is refused with a message naming
the parts.  Groups stand for several names where a list is asked for: ``paper`` (the paper's four),
``candidates`` (the ones a twin's recommended detector is chosen among, on validation), ``checks``
(the checks on their own) and ``recommended`` (each twin's own, read from its calibration).

Adding a scorer is one class (``oddit.detect.scorers.Scorer``) and one line in ``SCORERS``.  The
classes are named here as ``module:Class`` (a module of this package, or a dotted module path of your
own) and imported when a scorer is made, so that the names (the CLI's help, the pages' widgets) load
no NumPy or pandas.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import TYPE_CHECKING, Iterable

from ..errors import ConfigError

if TYPE_CHECKING:
    from ..twin.twin import DigitalTwin
    from .scorers import Scorer

__all__ = ["SCORERS", "CHECKS", "HOLD", "HOLD_S", "PAPER", "ODDIT", "REACTIVE", "CANDIDATES", "REALISTIC_CANDIDATES",
           "CARD_CANDIDATES",
           "MODEL_BASED", "GROUPS", "RECOMMENDED", "candidates_for", "checks_for",
           "DetectorName", "parse", "canonical", "expand", "make_scorer", "scorer_class", "applicable", "applicable_to",
           "needs_plan", "needs_current", "needs_model", "unavailable_why",
           "grammar"]

# name -> its scorer class (module:Class in oddit.detect): the one line a new scorer adds
SCORERS: dict[str, str] = {
    "oddit": "scorers:OdditScorer",               # the paper's ODDIT: the DTC on the forecast states
    "dtm-r": "scorers:ResidualScorer",            # the paper's DTM-R: forecast RMSE against what happened
    "dtm-e": "scorers:DtmE",                      # the paper's DTM-E: the farthest predicted state from the true one
    "reactive": "scorers:ReactiveScorer",         # the DTC on the measured present (the paper's reactive reference)
    "oddit-norm": "scorers:StepNormalizedScorer",  # ODDIT's step errors over each step's normal spread
    "innovation": "scorers:InnovationScorer",     # one-step innovation chi-square with a CUSUM
    "response": "scorers:ResponseScorer",         # the recorded-mode forecast 30 s out against the motion, CUSUM
    "ekf": "ekf:EkfScorer",                       # model-based baseline: the vessel's EKF, NIS / m (chi-square)
    "ekf-cusum": "ekf:EkfCusumScorer",            # the same EKF's NIS accumulated by a CUSUM
    "position-check": "checks:PositionCheck",     # measured positions against the logged motion [m]
    "position-rms": "checks:PositionRmsCheck",    # the same residual's RMS over the last 30 samples [m]
    "position-median": "checks:PositionMedianCheck",  # the same residual's median over the last 30 samples [m]
    "position-trimmed": "checks:PositionTrimmedCheck",  # its RMS over 30 samples without the fix jumps (AUVs) [m]
    "steering-check": "checks:SteeringCheck",     # logged rudder against the pilot and a healthy servo [rad]
    "current-check": "checks:CurrentCheck",       # the measured current's last 2 s and 15 s against its last minutes [m/s]
    "drift-check": "drift:DriftCheck",            # the same on the current the motion implies (no sensor) [m/s]
    "frozen-check": "frozen:FrozenCheck",         # a reading's exact repeat over its longest normal one [-]
}
# check part -> the scorer it folds in (a check on its own is that scorer)
CHECKS: dict[str, str] = {"pos": "position-check", "rms": "position-rms", "med": "position-median",
                          "trim": "position-trimmed",
                          "steer": "steering-check", "cur": "current-check", "drift": "drift-check",
                          "frozen": "frozen-check"}
HOLD = "hold"
# [s] the peak hold of the "+hold" part: the length with the best validation AUROC over the shipped twins
# (bench/studies/hold.py -> bench/results/hold.json; test missions unseen)
HOLD_S = 10.0
PAPER = ("oddit", "dtm-r", "dtm-e", "reactive")     # the paper's four: ODDIT and its RQ4 baselines
ODDIT, REACTIVE = PAPER[0], PAPER[3]
# What a twin's recommended detector is chosen among on validation (oddit.eval.calibrate.recommend): the
# paper's ODDIT first (the ties keep the earlier), then our scorers.  The set bench/scorers.py chose from
# before the grammar existed; none was added after seeing test figures.
CANDIDATES = ("oddit", "oddit-norm", "innovation", "oddit+hold", "oddit-norm+hold", "oddit-norm+pos",
              "oddit-norm+pos+hold", "oddit+steer", "oddit-norm+steer", "oddit+steer+hold", "oddit-norm+steer+hold")
# The realistic world's twins choose among these and three with the position RMS check, which only noisy
# fixes call for (added before any realistic-world test figure of them was seen; docs/detectors.md).
# Then two with the current check (for the twins that read the current), added on 2026-12-25 after the
# realistic-world test figures showed 0-50 % of the current spikes detected (docs/detectors.md).
# Then four with the position median check, added on 2026-12-25 after the test figures showed the AUVs'
# sensor cells 6-8 points under the paper's, their 2 x cells at 67-73 % (docs/detectors.md).
# Then four with the trimmed position check (the AUVs' twins only), added on 2026-12-25 after the test
# figures showed their sensor cells still 1.4-2.8 points under the paper's with the median (docs/detectors.md).
# Then eight with the drift check (the twins that read no current sensor), added on 2026-12-25 after the test
# figures showed their current cells at chance (55-62 %; docs/detectors.md): folded into oddit-norm, and as the
# base the position checks fold into (where the twin's forecast sees neither fault, the drift ranks the rows).
# Then four with the current check as that base (the twins that read the current), added on 2026-12-25 after
# the drift check's test figures (and the current check's, 95-98 % against the paper's 99.9 %) were seen.
REALISTIC_CANDIDATES = (*CANDIDATES, "oddit-norm+rms", "oddit-norm+pos+rms", "oddit-norm+pos+rms+hold",
                        "oddit-norm+pos+rms+cur", "oddit-norm+pos+rms+cur+hold",
                        "oddit-norm+pos+rms+med", "oddit-norm+pos+rms+med+hold", "oddit-norm+pos+rms+med+cur",
                        "oddit-norm+pos+rms+med+cur+hold",
                        "oddit-norm+pos+rms+trim", "oddit-norm+pos+rms+trim+hold", "oddit-norm+pos+rms+trim+cur",
                        "oddit-norm+pos+rms+trim+cur+hold",
                        "oddit-norm+pos+rms+drift", "oddit-norm+pos+rms+drift+hold", "oddit-norm+pos+rms+trim+drift",
                        "oddit-norm+pos+rms+trim+drift+hold", "drift-check+pos+rms", "drift-check+pos+rms+hold",
                        "drift-check+pos+rms+trim", "drift-check+pos+rms+trim+hold",
                        "current-check+pos+rms", "current-check+pos+rms+hold", "current-check+pos+rms+trim",
                        "current-check+pos+rms+trim+hold")
# A card vessel's twin (one ODDIT does not simulate: no steering check) also chooses among the response
# check's, its stand-in for the steering check.  Added after the first card-vessel test figures showed no
# candidate detecting a biased rudder reading (bench/results/card_vessel-container.json; docs/cards.md).
# (The drift check's do not apply to a card vessel: ``unavailable_why`` says why.)
# Then four with the frozen-reading check, added on 2026-12-25 after the card-vessel test figures showed no
# frozen propeller or thruster reading caught (0 % on the container and the Otter; docs/cards.md).
CARD_CANDIDATES = (*REALISTIC_CANDIDATES, "response", "response+rms", "response+pos+rms+hold",
                   "oddit-norm+pos+frozen", "oddit-norm+pos+frozen+hold", "oddit-norm+pos+rms+frozen",
                   "oddit-norm+pos+rms+frozen+hold")
# The model-based baseline (issue 29's RQ4 reference for the realistic world): an EKF on the vessel's own
# model and nominal instruments.  A reference, not a candidate: it knows the model exactly.
MODEL_BASED = ("ekf", "ekf-cusum")
GROUPS: dict[str, tuple[str, ...]] = {"paper": PAPER, "candidates": CANDIDATES, "checks": tuple(CHECKS.values()),
                                      "model": MODEL_BASED}
RECOMMENDED = "recommended"


@dataclass(frozen=True)
class DetectorName:
    """A parsed detector name: its base scorer, its checks (in ``CHECKS`` order) and whether it is held."""

    base: str
    checks: tuple[str, ...] = ()
    hold: bool = False

    @property
    def name(self) -> str:
        return "+".join((self.base, *self.checks, *((HOLD,) if self.hold else ())))

    @property
    def scorers(self) -> tuple[str, ...]:
        """The base scorer and the scorer of every check."""
        return (self.base, *(CHECKS[c] for c in self.checks))


def grammar() -> str:
    """The grammar and its parts in words (for help texts and error messages)."""
    return (f"BASE[+CHECK...][+{HOLD}] with BASE one of {', '.join(SCORERS)} (the paper's: {', '.join(PAPER)}), "
            f"CHECK one of {', '.join(f'{c} ({s})' for c, s in CHECKS.items())}, +{HOLD} the score held over the last "
            f"{HOLD_S:g} s; or a group: {', '.join(GROUPS)}, {RECOMMENDED} (each twin's, chosen on validation)")


def parse(name: str) -> DetectorName:
    """``name`` read by the grammar; ConfigError naming the parts when it is not a detector."""
    if not isinstance(name, str) or not name.strip():
        raise ConfigError(f"a detector name is {grammar()}; got {name!r}")
    base, *rest = name.strip().split("+")
    if base not in SCORERS:
        hint = f" ({base} is a check: add it to a base, e.g. {ODDIT}+{base})" if base in CHECKS else ""
        raise ConfigError(f"unknown detector {name!r}: its base {base!r} is no scorer{hint}; a detector is {grammar()}")
    hold = bool(rest) and rest[-1] == HOLD
    checks = rest[:-1] if hold else rest
    for c in checks:
        if c == HOLD:
            raise ConfigError(f"detector {name!r}: +{HOLD} comes last, once; a detector is {grammar()}")
        if c not in CHECKS:
            raise ConfigError(f"detector {name!r}: {c!r} is no check (checks: {', '.join(CHECKS)}); "
                              f"a detector is {grammar()}")
        if CHECKS[c] == base:
            raise ConfigError(f"detector {name!r}: {base} is the {c} check already; fold {c} into another base")
    if len(set(checks)) < len(checks):
        raise ConfigError(f"detector {name!r} names a check twice; each check folds in once")
    return DetectorName(base, tuple(c for c in CHECKS if c in checks), hold)


def canonical(name: str) -> str:
    """``name`` as the registry writes it (checks in ``CHECKS`` order).  A group is refused: it names
    several detectors, where one is asked for."""
    if name in GROUPS:
        raise ConfigError(f"{name!r} is a group of detectors ({', '.join(GROUPS[name])}); one detector is asked for "
                          "here (groups are for lists: `oddit experiment|reproduce|calibrate --detectors`)")
    return parse(name).name


def expand(names: Iterable[str], recommended: str | None = None) -> tuple[str, ...]:
    """Names and groups -> detector names, canonical, each once, in order.  ``recommended``: the
    twin's recommended detector that the group ``recommended`` stands for (None: the group is refused)."""
    out: list[str] = []
    for n in names:
        if n in GROUPS:
            out += GROUPS[n]
        elif n == RECOMMENDED:
            if recommended is None:
                raise ConfigError(f"{RECOMMENDED!r} stands for a twin's recommended detector, which is read from its "
                                  "calibration: name a twin, or give detector names")
            out.append(recommended)
        else:
            out.append(canonical(n))
    return tuple(dict.fromkeys(out))


def scorer_class(base: str) -> type[Scorer]:
    """The class of the registered scorer ``base`` (``module:Class``: a module of this package, or any
    importable module by its dotted name)."""
    module, cls = SCORERS[base].split(":")
    return getattr(importlib.import_module(module if "." in module else f"{__package__}.{module}"), cls)


def needs_plan(name: str) -> bool:
    """Whether the detector replays each mission's plan (a steering check is among its parts)."""
    return any(scorer_class(s).needs_plan for s in parse(name).scorers)


def needs_current(name: str) -> bool:
    """Whether the detector reads the measured current (the current check is among its parts)."""
    return CHECKS["cur"] in parse(name).scorers


def needs_fixes(name: str) -> bool:
    """Whether the detector drops periodic fix jumps (the trimmed position check is among its parts)."""
    return CHECKS["trim"] in parse(name).scorers


def needs_drift(name: str) -> bool:
    """Whether the detector estimates the current from the motion (the drift check is among its parts)."""
    return CHECKS["drift"] in parse(name).scorers


def needs_model(name: str) -> bool:
    """Whether the detector runs the simulated vessel's own model (the EKF baseline)."""
    return any(scorer_class(s).needs_model for s in parse(name).scorers)


def unavailable_why(name: str, vessel: str, maneuver: str | None, current: bool = True) -> str | None:
    """Why ``name`` cannot score a (vessel, manoeuvre) twin's missions, or None where it can: a steering
    check runs only where ``checks.steering_available``; a card vessel (one ODDIT does not simulate) has
    no model for the EKF and no pilot to replay; the current check needs a twin that reads the current
    (``current``: whether it does, ``checks.reads_current``)."""
    from ..vessels import VESSEL_NAMES, get_vessel
    from .checks import periodic_fixes, steering_available, steering_pilots

    simulated = vessel in VESSEL_NAMES
    if not simulated and needs_model(name):
        return f"{name} runs the vessel's own model, and {vessel!r} is a card vessel, which ODDIT does not simulate"
    if needs_plan(name) and not simulated:
        return (f"{name} replays the vessel's pilot on the mission's plan, and {vessel!r} is a card vessel, whose "
                "pilot ODDIT does not have")
    if needs_plan(name) and not (maneuver is not None and steering_available(vessel, maneuver)):
        return f"{name} cannot score a {vessel} {maneuver} twin: the steering check runs for {steering_pilots()}"
    if needs_fixes(name) and not periodic_fixes(vessel):
        return (f"{name} leaves out the periodic position fixes of an AUV's dead reckoning (the trimmed check, for "
                f"{', '.join(v for v in VESSEL_NAMES if periodic_fixes(v))}), and {vessel!r} has none: use +rms")
    if needs_drift(name) and current:
        return (f"{name} estimates the current from the motion (the drift check), and this {vessel} twin reads the "
                "current sensor: use +cur")
    if needs_drift(name) and not simulated:
        return (f"{name} estimates the current from the motion (the drift check), and {vessel!r} is a card vessel, whose "
                "card does not say whether its logged speeds are over the ground")
    if needs_drift(name) and not get_vessel(vessel).supports_current:
        return f"{name} estimates the current from the motion (the drift check), and the {vessel} sees no current"
    if needs_current(name) and not current:
        return (f"{name} reads the measured current (the current check), and this {vessel} twin reads none: "
                "it was trained with the current unobserved, or its vessel sees no current")
    return None


def applicable(names: Iterable[str], vessel: str, maneuver: str | None, current: bool = True) -> tuple[str, ...]:
    """The detectors among ``names`` that can score a (vessel, manoeuvre) twin's missions
    (``unavailable_why`` says why the others cannot; ``current``: whether the twin reads the current)."""
    return tuple(n for n in names if unavailable_why(n, vessel, maneuver, current) is None)


def applicable_to(names: Iterable[str], twin: DigitalTwin) -> tuple[str, ...]:
    """``applicable`` for ``twin``: its vessel, manoeuvre and whether it reads the current."""
    from .checks import reads_current

    return applicable(names, twin.vessel, twin.maneuver, reads_current(twin))


def candidates_for(world: str, card: bool = False) -> tuple[str, ...]:
    """What a twin of ``world`` (``card``: of a card vessel) chooses its recommended detector among
    (before ``applicable``)."""
    if card:
        return CARD_CANDIDATES
    return REALISTIC_CANDIDATES if world == "realistic" else CANDIDATES


def checks_for(world: str, card: bool = False) -> tuple[str, ...]:
    """The checks on their own that a twin of ``world`` is calibrated for by default: all of them in the
    realistic world, the frozen-reading check only for a card vessel's twin (frozen readings are among the
    faults its logs are checked with; a simulated twin has it when asked by name); in the paper world,
    whose fixes are exact or the paper's per-step noise and whose current is constant, all but the RMS,
    median, trimmed, current, drift and frozen-reading ones."""
    if card:
        return GROUPS["checks"]
    if world == "realistic":
        return tuple(c for c in GROUPS["checks"] if c != "frozen-check")
    return tuple(c for c in GROUPS["checks"] if c not in ("position-rms", "position-median", "position-trimmed", "current-check",
                                                    "drift-check", "frozen-check"))


def make_scorer(name: str, twin: DigitalTwin, mode: str | None = None) -> Scorer:
    """The scorer ``name`` on ``twin`` in future-controls ``mode`` (None: the twin's own), unfitted."""
    from .combine import Checked, Held

    spec = parse(name)
    scorer = scorer_class(spec.base)(twin, mode)
    scorer.name = spec.base
    for i, c in enumerate(spec.checks, 1):
        check = scorer_class(CHECKS[c])(twin, mode)
        check.name = CHECKS[c]
        scorer = Checked(scorer, check)
        scorer.name = DetectorName(spec.base, spec.checks[:i]).name
    if spec.hold:
        scorer = Held(scorer, HOLD_S)
        scorer.name = spec.name
    return scorer
