"""``oddit score``: a twin's detector on a file of missions, one row per mission and present t."""
from __future__ import annotations

import argparse
import math
from dataclasses import replace

from ..detect.registry import HOLD_S, ODDIT, RECOMMENDED  # names only: the help loads no scorer
from ..errors import ConfigError
from .common import alarm_logic, check_out, number, read_table, write_table

__all__ = ["add_parsers"]


def add_parsers(sub) -> None:
    c = sub.add_parser("score", help="score missions with a saved twin",
                       description="Write one row per mission and time step: score, threshold, alarm, of the twin's "
                                   "recommended detector (chosen on validation) unless --detector names another.")
    c.add_argument("--twin", required=True, metavar="DIR|NAME",
                   help="a twin folder, an installed twin's name (e.g. otter-waypoint-quick) or a vessel+manoeuvre "
                        "name (e.g. otter-waypoint: the installed twin of the log's world that validation ranks best; "
                        "see `oddit twins`)")
    c.add_argument("--input", required=True, metavar="FILE", help="missions (.csv/.parquet) as `oddit simulate` writes; "
                                                                  "for a card twin, a log in its card's own columns and units")
    c.add_argument("--mode", default="causal", choices=["causal", "recorded"])
    c.add_argument("--detector", default=RECOMMENDED, metavar="NAME",
                   help=f"whose score and alarm: {RECOMMENDED} (default; the twin's, chosen on its validation missions, "
                        f"`oddit twins` shows it), {ODDIT} (the paper's), or any detector BASE[+CHECK...][+hold] "
                        f"(`oddit detectors` lists the parts; +hold holds the score over the last {HOLD_S:g} s; the "
                        "position check needs the measured positions x_meas, y_meas; the steering check --plan)")
    c.add_argument("--plan", metavar="FILE",
                   help="the missions' plans as `oddit simulate --plan-out` writes them (one plan, or a list in mission "
                        "order): a detector with the steering check replays the vessel's pilot on the log with them")
    c.add_argument("--rule", default="calibrated", choices=["calibrated", "paper"],
                   help="threshold rule: calibrated (default) = threshold and alarm logic fitted on the validation "
                        "missions for --per-hour false alarms; paper = mean + 3 std of the training values, "
                        "every exceedance an alarm (both kept beside the twin)")
    c.add_argument("--per-hour", type=number, default=1.0, metavar="N",
                   help="false-alarm episodes per hour the calibrated rule allows (default 1)")
    c.add_argument("--on-delay", metavar="K/N",
                   help="alarm when K of the last N seconds exceed the threshold (default: the rule's; paper 1/1)")
    c.add_argument("--off-delay", type=int, metavar="S",
                   help="seconds without an exceedance before the alarm clears (default: the rule's; paper 0)")
    c.add_argument("--min-gap", type=int, metavar="S",
                   help="an alarm within S seconds of the last one's end joins it (default: the rule's; paper 0)")
    c.add_argument("--any-world", action="store_true",
                   help="score a log whose world column names another world than the twin's (refused otherwise: a "
                        "paper twin has never seen instrument noise, a realistic one reads exact logs as odd)")
    c.add_argument("--out", required=True, metavar="FILE")
    c.set_defaults(func=cmd_score)


def _plans_by_mission(plans: list, data) -> dict:
    """The plans of a plan file by the data's mission ids (one plan for a one-mission log, else one per
    mission in id order)."""
    ids = sorted(data["mission"].unique()) if "mission" in data.columns else [0]
    if len(plans) != len(ids):
        raise ConfigError(f"--plan holds {len(plans)} plan(s) but the input has {len(ids)} mission(s); give one plan "
                          "per mission, in mission order")
    return dict(zip(ids, plans))


def cmd_score(a: argparse.Namespace) -> int:
    from ..detect import registry as R
    from ..detect.calibration import read_calibration, recommendation
    from ..detect.checks import reads_current
    from ..detect.decision import AlarmLogic
    from ..detect.recommend import resolve_twin
    from ..sim.instruments import log_world
    from ..sim.mission import read_plans
    from ..twin import DigitalTwin

    alarm_logic(a, AlarmLogic())              # bad alarm settings fail before any work
    name = a.detector if a.detector == RECOMMENDED else R.canonical(a.detector)
    if not (math.isfinite(a.per_hour) and a.per_hour >= 0):
        raise ConfigError(f"--per-hour is a number of false-alarm episodes per hour >= 0; got {a.per_hour!r}")
    check_out(a.out)
    plans = read_plans(a.plan) if a.plan else None
    data = read_table(a.input)
    folder = resolve_twin(a.twin, log_world(data))
    twin = DigitalTwin.load(folder)
    twin.any_world = a.any_world
    if twin.card is not None:                 # a card vessel's log, in its own column names and units
        import sys
        from pathlib import Path

        from ..resample import read_with_card

        data, rep = read_with_card(data, twin.card, Path(a.input).stem)
        for note in rep.notes():
            print(f"{Path(a.input).name}: {note}", file=sys.stderr)
    if name == RECOMMENDED:
        rec = recommendation(folder)
        if rec is None:
            from ..detect.calibration import calibrate_command
            raise ConfigError(f"twin {folder} has no recommended detector yet: make its calibration with "
                              f"{calibrate_command(folder)}, or name a detector with --detector (e.g. {ODDIT}, "
                              "the paper's)")
        name = rec["detector"]
    which = f"{name}, the twin's recommended detector," if a.detector == RECOMMENDED else name
    if why := R.unavailable_why(name, twin.vessel, twin.maneuver, reads_current(twin)):
        raise ConfigError(f"{why}; choose a detector without it (e.g. {ODDIT}, the paper's)")
    needs_plan = R.needs_plan(name)
    if needs_plan and plans is None:
        raise ConfigError(f"{which} replays the vessel's pilot on each mission, which needs the mission's plan: give "
                          "--plan FILE (written by `oddit simulate --plan-out`), or choose a detector without the "
                          f"steering check with --detector (e.g. {ODDIT}, the paper's)")
    twin.check(data)                          # another vessel's or world's data fails before any calibration read
    det = read_calibration(twin, folder, (a.mode,), (a.rule,), a.per_hour, detectors=(name,)).detector(
        name, twin, a.mode, a.rule)
    det.set_decision(replace(det.decision_, logic=alarm_logic(a, det.decision_.logic)))
    forecasts = twin.forecasts(data, a.mode, _plans_by_mission(plans, data)) if needs_plan else None
    df = det.score(data, forecasts)           # no forecasts: each scorer streams its own, memory bounded
    write_table(df, a.out)
    dec = det.decision_
    print(f"scored {len(df)} rows ({name}{' (recommended)' if a.detector == RECOMMENDED else ''}, {a.mode} mode, "
          f"{a.rule} threshold {dec.threshold:.4g}, alarm: {dec.logic.describe()}): {int(df['alarm'].sum())} alarm "
          f"seconds; wrote {a.out}")
    return 0
