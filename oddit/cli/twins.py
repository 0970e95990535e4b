"""``oddit twins`` (the installed twins and what each is recommended with), ``oddit calibrate`` (fit a
twin's calibration) and ``oddit detectors`` (the grammar of detector names and its parts)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import ConfigError
from .common import csv_list, number

__all__ = ["add_parsers"]


def add_parsers(sub) -> None:
    from ..detect.registry import grammar

    w = sub.add_parser("twins", help="list installed twins and their recommended detectors",
                       description="The installed twins: vessel, manoeuvre, profile, mode, the recommended detector "
                                   "and its validation figures, and which vessel+manoeuvre name stands for which twin.")
    w.add_argument("--dir", help="folder of twins (default data/twins or $ODDIT_TWINS)")
    w.add_argument("--fit-thresholds", action="store_true",
                   help="first fit what each twin's calibration lacks (as `oddit calibrate` does, causal and recorded)")
    w.set_defaults(func=cmd_twins)

    c = sub.add_parser("calibrate", help="fit a twin's calibration on its validation missions",
                       description="Fit what the twin's calibration.json lacks: every detector's decisions under both "
                                   "threshold rules (paper: mean + 3 std on the training missions; calibrated: threshold "
                                   "and alarm logic on the validation missions for --per-hour false alarms), the normal "
                                   "statistics the scorers need, the state envelope, and the recommended detector (best "
                                   "validation AUROC, then recall). Test missions are never used. It simulates the "
                                   "twin's plan: minutes. A card vessel's twin is calibrated on its own kept logs "
                                   "instead (nothing simulated), every mission scored out of fold where its "
                                   "validation split is too short for the budget (cross-fitted).")
    c.add_argument("--twin", required=True, metavar="DIR|NAME", help="a twin folder, a twin's or a vessel+manoeuvre name")
    c.add_argument("--detectors", help=f"comma list of detectors or groups ({grammar()}); default the paper's four, "
                                       "the candidates and the checks on their own, and for a twin of the realistic "
                                       "world the model-based baseline (model)")
    c.add_argument("--modes", default="causal,recorded", help="comma list of future-controls modes (default both)")
    c.add_argument("--per-hour", type=number, default=1.0, metavar="N",
                   help="false-alarm episodes per hour of the calibrated rule (default 1)")
    c.add_argument("--no-recommend", action="store_true",
                   help="leave the recommended detector out (it needs every candidate's causal decisions)")
    c.add_argument("--no-crossfit", action="store_true",
                   help="a card vessel's twin: fit on its validation split alone, even where it is too short for "
                        "the budget (by default every mission is then scored out of fold by two more twins trained "
                        "on the other missions: cross-fitted)")
    c.set_defaults(func=cmd_calibrate)

    d = sub.add_parser("detectors", help="the detector names: the grammar, its parts and the groups",
                       description=f"A detector is named {grammar()}.")
    d.set_defaults(func=cmd_detectors)


def _say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


def cmd_calibrate(a: argparse.Namespace) -> int:
    from ..detect import registry as R
    from ..detect.calibration import recommendation
    from ..detect.recommend import resolve_twin
    from ..eval.calibrate import calibrate
    from ..twin import DigitalTwin
    from ..twin.windows import FUTURE_CONTROLS

    asked = csv_list(a.detectors) if a.detectors else None
    modes = csv_list(a.modes)
    bad = [m for m in modes if m not in FUTURE_CONTROLS]
    if bad or not modes:
        raise ConfigError(f"--modes takes a comma list of {', '.join(FUTURE_CONTROLS)}; got {a.modes!r}")
    if asked and R.RECOMMENDED in asked and a.no_recommend:
        raise ConfigError(f"--detectors {R.RECOMMENDED} and --no-recommend contradict each other: the recommended "
                          "detector is what --no-recommend leaves out")
    folder = resolve_twin(a.twin)
    twin = DigitalTwin.load(folder)
    names = None
    if asked:                # 'recommended': the stored one, or (none yet) the one this calibration chooses
        rec = recommendation(folder)
        names = R.expand([n for n in asked if n != R.RECOMMENDED or rec], rec and rec["detector"]) or None
    if a.no_crossfit and twin.card is None:
        raise ConfigError(f"--no-crossfit is for a card vessel's twin (calibrated on its own logs); {folder.name} is "
                          "calibrated on its simulated validation missions: drop --no-crossfit")
    cal = calibrate(twin, folder, names, modes, per_hour=a.per_hour, recommend=not a.no_recommend,
                    progress=lambda text: _say(f"{folder.name}: {text}"), crossfit=False if a.no_crossfit else None)
    print(f"{folder}: {len(cal.detectors)} detectors in {', '.join(modes)} mode under {', '.join(cal.rules)}; "
          + (f"recommended {cal.why()}" if cal.recommended else "no recommendation"))
    return 0


def cmd_detectors(a: argparse.Namespace) -> int:
    from ..detect import registry as R

    print(f"A detector is named {R.grammar()}.\n")
    print("Base scorers:")
    for name in R.SCORERS:
        print(f"  {name:<16} {(R.scorer_class(name).__doc__ or '').strip().splitlines()[0]}")
    print("Checks (+CHECK folds one into the base's score):")
    for short, name in R.CHECKS.items():
        print(f"  +{short:<15} the {name} (alone: {name})")
    print(f"  +{R.HOLD:<15} the score held at its largest over the last {R.HOLD_S:g} s (last)")
    print("Groups:")
    for g, names in R.GROUPS.items():
        print(f"  {g:<16} {', '.join(names)}")
    print(f"  {R.RECOMMENDED:<16} each twin's own, chosen among the candidates on its validation missions "
          "(`oddit twins` shows them)")
    return 0


def cmd_twins(a: argparse.Namespace) -> int:
    from ..detect.calibration import recommendation
    from ..detect.recommend import recommended_twin
    from ..twin.installed import installed_twins, twins_dir, variant_name

    root = Path(a.dir) if a.dir else twins_dir()
    if not root.is_dir():
        raise ConfigError(f"--dir {root} is not a folder of twins")
    why: dict[str, str] = {}
    found = installed_twins(root, why)
    if not found:
        print(f"no twins in {root}")
        return 0
    if a.fit_thresholds:
        from ..eval.calibrate import calibrate
        from ..twin import DigitalTwin

        for name, m in found:
            if m is not None:
                calibrate(DigitalTwin.load(root / name), root / name, modes=("causal", "recorded"),
                          progress=lambda text, name=name: _say(f"{name}: {text}"))
    rows = []
    for name, m in found:
        if m is None:
            rows.append((name, "?", "?", "?", "?", "?", "?", "?", "unreadable manifest", ""))
            _say(f"{name}: {why[name]}")
            continue
        rec = recommendation(root / name)
        if rec is None:
            shown = "not calibrated (oddit calibrate)"
        else:
            v = rec["validation"][rec["detector"]]
            shown = f"{rec['detector']} (validation AUROC {v['auroc']:.3f}, recall {v['recall']:.2f})"
        world = m.get("world", "paper")
        best = recommended_twin(variant_name(m), root, world)
        rows.append((name, m["vessel"], m.get("maneuver") or "-", str(m["profile"].get("name", "?")),
                     str(m["profile"].get("heading", "absolute")), m["future_controls"], world, f"{m['threshold']:.4f}", shown,
                     f"{variant_name(m)} ({world})" if best is not None and best.name == name else ""))
    head = ("name", "vessel", "maneuver", "profile", "heading", "mode", "world", "threshold", "recommended detector",
            "best for")
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
    for r in [head, *rows]:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
    return 0
