"""A twin's calibration file, ``calibration.json`` beside its manifest: read here, never fitted here.

It holds, for every detector, future-controls mode and threshold rule, the ``Decision`` that turns
the detector's score into an alarm (``paper``: mean + 3 std on the twin's normal training plan;
``calibrated``: threshold and alarm logic on its validation missions, for a false-alarm budget per
hour), the normal statistics of the scorers that need them, the vessel's normal state envelope
(which dates OOD arrival), and the **recommended** detector: the candidate
(``registry.candidates_for(world)``) with the best validation AUROC, then validation event recall, under the
calibrated rule in causal mode, with every candidate's validation figures.  Test missions are never
read.  ``oddit calibrate`` (``oddit.eval.calibrate``) fits and writes it; reading it simulates
nothing, and a twin without one (or a file made for another manifest, or lacking what is asked)
raises ``NotCalibratedError`` saying which command makes it.

The file is tied to the twin's manifest (its SHA-256), the seed of the plans it was fitted on and
``CALIBRATION_VERSION``.
"""
from __future__ import annotations

import hashlib
import json
import logging
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import ConfigError, NotCalibratedError
from .decision import RULES, Decision
from .detector import Detector, make_detector
from .envelope import StateEnvelope

if TYPE_CHECKING:
    from ..twin.twin import DigitalTwin

__all__ = ["TwinCalibration", "read_calibration", "read_file", "write_file", "decision_key", "recommendation",
           "calibrated_modes",
           "RECOMMENDED_PER_HOUR",
           "calibrate_command", "CALIBRATION_FILE", "CALIBRATION_VERSION", "RECOMMENDATION_RULE",
           "CARD_RECOMMENDATION_RULE"]

log = logging.getLogger(__name__)
CALIBRATION_FILE = "calibration.json"
CALIBRATION_VERSION = 6   # bump when a rule changes (5: logic tuned on validation; 6: causal alarm logic)
RECOMMENDATION_RULE = ("the candidate with the best validation AUROC (to 3 decimals), then validation event recall, "
                       "under the calibrated rule in causal mode; the earlier candidate on a tie")
# A card vessel's twin is validated on faults injected into its own logs, each kind once per mission: what
# its user needs is which of them the alarm catches at the budget, so recall comes first there; but only
# among the candidates that rank the faults better than chance (validation AUROC above 50 %): a few
# faults caught by one that does not are luck of its few validation hours, not skill.
CARD_RECOMMENDATION_RULE = ("the candidate with the best validation event recall (the injected faults caught at the "
                            "budget), then validation AUROC (to 3 decimals), among those with a validation AUROC "
                            "above 50 % (none: the paper's oddit), under the calibrated rule in causal mode; the "
                            "earlier candidate on a tie")
# The budget the recommendation is chosen under, whatever budget a run asks for: one choice per twin, so
# that which detector (and which twin) a name means never depends on the runs made before [per hour].
RECOMMENDED_PER_HOUR = 1.0


def calibrate_command(folder: str | Path, extra: str = "") -> str:
    """The command that fits a twin's calibration (for messages)."""
    return f"`oddit calibrate --twin {folder}{extra}` (it simulates the twin's validation missions: minutes)"


def decision_key(rule: str, per_hour: float) -> str:
    """The file's key of a rule's decisions."""
    return "paper" if rule == "paper" else f"calibrated_{per_hour:g}_per_hour"


def _sha(folder: Path) -> str:
    return hashlib.sha256((folder / "manifest.json").read_bytes()).hexdigest()


def read_file(folder: str | Path, seed: int = 0) -> dict:
    """The calibration file of the twin folder as a dict, its header (manifest hash, seed, version)
    first; only the header where there is no file or it belongs to another manifest, seed or version."""
    folder = Path(folder)
    head = {"manifest_sha256": _sha(folder), "seed": seed, "version": CALIBRATION_VERSION}
    try:
        saved = json.loads((folder / CALIBRATION_FILE).read_text())
    except (OSError, ValueError):
        return head
    if not isinstance(saved, dict) or any(saved.get(k) != v for k, v in head.items()):
        return head
    return {**head, **{k: v for k, v in saved.items() if k not in head}}


def write_file(folder: str | Path, saved: dict) -> None:
    """``saved`` to the folder's calibration file atomically; a folder that cannot be written only loses the saving."""
    folder = Path(folder)
    tmp = folder / f".{CALIBRATION_FILE}.{os.getpid()}.tmp"
    try:
        tmp.write_text(json.dumps(saved, indent=1))
        os.replace(tmp, folder / CALIBRATION_FILE)
    except OSError as e:
        log.info("calibration of %s not saved: %s", folder, e)
        tmp.unlink(missing_ok=True)


def _budget(rule: str, per_hour: float) -> str:
    """The ``--per-hour`` option a calibrate command needs for this rule's decisions (for messages)."""
    return "" if rule == "paper" or per_hour == 1.0 else f" --per-hour {per_hour:g}"


def _missing(folder: Path, what: str, extra: str = "") -> NotCalibratedError:
    stale = (folder / CALIBRATION_FILE).exists()
    why = ("its calibration.json belongs to another manifest, seed or version (the twin was trained again)" if stale
           and len(read_file(folder)) == 3 else f"its calibration holds no {what}" if stale else "it has no calibration yet")
    return NotCalibratedError(f"twin {folder} cannot be read for {what}: {why}; make it with "
                              f"{calibrate_command(folder, extra)}")


@dataclass(frozen=True)
class TwinCalibration:
    """What a twin's runs are decided with: (rule, detector, mode) -> Decision, the scorers' normal
    statistics ((detector, mode) -> state), the state envelope's bands, and the recommended detector
    with the validation figures it was chosen on.  Small and picklable, for worker processes."""

    decisions: dict[tuple[str, str, str], Decision]
    states: dict[tuple[str, str], dict] = field(default_factory=dict)
    envelope_lower: tuple[float, ...] = ()
    envelope_upper: tuple[float, ...] = ()
    recommended: str | None = None
    validation: dict[str, dict] = field(default_factory=dict)
    per_hour: float = 1.0             # the calibrated decisions' false-alarm budget [per hour]
    chosen_by: str | None = None      # the rule the recommended detector was chosen by, in words

    @property
    def rules(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(r for r, _, _ in self.decisions))

    @property
    def detectors(self) -> tuple[str, ...]:
        return tuple(dict.fromkeys(d for _, d, _ in self.decisions))

    def detector(self, name: str, twin: DigitalTwin, mode: str, rule: str | None = None) -> Detector:
        """The detector ``name`` on ``twin`` in ``mode`` with its normal statistics and the decision of
        ``rule`` (default the first rule held: the calibrated one where both are)."""
        rule = rule or self.rules[0]
        add = f"`oddit calibrate --detectors {name} --modes {mode}{_budget(rule, self.per_hour)}`"
        if (rule, name, mode) not in self.decisions:
            held = sorted({d for r, d, m in self.decisions if r == rule and m == mode})
            raise NotCalibratedError(f"the calibration holds no {rule} decision of {name} in {mode} mode "
                                     f"(it holds {', '.join(held) or 'none'}); add it with {add}")
        det = make_detector(name, twin, mode)
        if det.scorer.needs_state:
            if (name, mode) not in self.states:
                raise NotCalibratedError(f"the calibration holds no normal statistics of {name} in {mode} mode; "
                                         f"add them with {add}")
            det.scorer.with_state(self.states[(name, mode)])
        return det.set_decision(self.decisions[(rule, name, mode)])

    def envelope(self, twin) -> StateEnvelope | None:
        """The twin's fitted state envelope (None where none is stored)."""
        if not self.envelope_lower:
            return None
        env = StateEnvelope.of(twin)
        env.lower_, env.upper_ = np.asarray(self.envelope_lower), np.asarray(self.envelope_upper)
        return env

    def why(self) -> str:
        """Why the recommended detector was chosen, in words, beside the paper's ODDIT."""
        from .registry import ODDIT

        if self.recommended is None:
            return "no detector is recommended for this twin yet"
        v = self.validation.get(self.recommended, {})
        text = (f"{self.recommended}: validation AUROC {100 * v.get('auroc', math.nan):.1f} %, event recall "
                f"{100 * v.get('recall', math.nan):.0f} % at the calibrated rule")
        o = self.validation.get(ODDIT)
        if o and self.recommended != ODDIT:
            text += f" (the paper's {ODDIT}: {100 * o['auroc']:.1f} %, {100 * o['recall']:.0f} %)"
        return text + f"; chosen as {self.chosen_by or RECOMMENDATION_RULE}, among {len(self.validation)} candidates"


def recommendation(folder: str | Path, seed: int = 0) -> dict | None:
    """The file's ``recommended`` entry (detector, validation figures per candidate), or None where
    the twin has no calibration with a recommendation."""
    got = read_file(folder, seed).get("recommended")
    return got if isinstance(got, dict) and isinstance(got.get("detector"), str) else None


def calibrated_modes(folder: str | Path, per_hour: float = 1.0, seed: int = 0) -> tuple[str, ...]:
    """The future-controls modes whose calibrated decisions the twin folder holds (in the twin's order:
    causal, recorded, plan)."""
    from ..twin.windows import FUTURE_CONTROLS

    held = read_file(folder, seed).get(decision_key("calibrated", per_hour), {})
    return tuple(m for m in FUTURE_CONTROLS if held.get(m))


def read_calibration(twin: DigitalTwin, folder: str | Path, modes: tuple[str, ...] = ("causal",),
                     rules: tuple[str, ...] = RULES, per_hour: float = 1.0, seed: int = 0,
                     detectors: tuple[str, ...] | None = None) -> TwinCalibration:
    """The twin folder's stored decisions for ``rules`` and ``modes`` (of ``detectors``; None: every
    detector stored), the normal statistics of those that need them, the envelope and the
    recommendation.  Simulates nothing: ``NotCalibratedError`` names what is missing and the command."""
    from .registry import make_scorer

    folder = Path(folder)
    for r in rules:
        if r not in RULES:
            raise ConfigError(f"unknown threshold rule {r!r}; expected one of {', '.join(RULES)}")
    saved = read_file(folder, seed)
    decisions: dict[tuple[str, str, str], Decision] = {}
    for rule in rules:
        for m in modes:
            stored = saved.get(decision_key(rule, per_hour), {}).get(m, {})
            names = detectors if detectors is not None else tuple(stored)
            budget = _budget(rule, per_hour)
            if not names:
                raise _missing(folder, f"{rule} decisions in {m} mode",
                               (f" --modes {m}" if m != "causal" else "") + budget)
            for d in names:
                if d not in stored:
                    raise _missing(folder, f"{rule} decision of {d} in {m} mode", f" --detectors {d} --modes {m}{budget}")
                decisions[(rule, d, m)] = Decision.from_dict(rule, stored[d])
    states = {}
    for (_, d, m) in decisions:
        if make_scorer(d, twin).needs_state:
            st = saved.get("scorers", {}).get(m, {}).get(d)
            if st is None:
                raise _missing(folder, f"normal statistics of {d} in {m} mode", f" --detectors {d} --modes {m}")
            states[(d, m)] = st
    env = saved.get("envelope")
    if not (isinstance(env, dict) and env.get("features") == list(StateEnvelope.of(twin).features)):
        raise _missing(folder, "state envelope")
    rec = saved.get("recommended") if isinstance(saved.get("recommended"), dict) else {}
    return TwinCalibration(decisions, states, tuple(env["lower"]), tuple(env["upper"]), rec.get("detector"),
                           dict(rec.get("validation", {})), per_hour, rec.get("chosen_by"))
