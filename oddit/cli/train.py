"""``oddit train`` (a twin on normal missions, then its calibration) and ``oddit tune`` (a standard profile)."""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from ..errors import ConfigError
from .common import number, progress_bar, read_table

__all__ = ["add_parsers"]


def add_parsers(sub) -> None:
    from ..vessels import VESSEL_NAMES

    t = sub.add_parser("train", help="train a digital twin on normal missions",
                       description="Train a twin (ReLiNet + autoencoder) and save it as a folder: of a simulated vessel "
                                   "(--vessel, --maneuver) on its plan's simulated missions or a --data file, or of a "
                                   "vessel of your own (--card) on its normal logs (--data LOG_OR_DIR ...), split by "
                                   "mission into training and validation and calibrated on them (docs/cards.md).")
    t.add_argument("--vessel", choices=VESSEL_NAMES, help="a simulated vessel (or --card)")
    t.add_argument("--maneuver", choices=["waypoint", "zigzag"], help="the simulated vessel's manoeuvre")
    t.add_argument("--card", metavar="CARD", help="a vessel card (TOML, `oddit vessel-card`): a vessel ODDIT does not "
                                                  "simulate, trained on --data logs alone (no plan mode, no steering check)")
    t.add_argument("--plan", choices=["rq1", "rq2", "rq3"], help="simulate this plan's training missions "
                   "(default rq1 for waypoint, rq2 for zigzag)")
    t.add_argument("--data", metavar="DIR", nargs="+",
                   help="train on DIR/train.parquet (from `oddit dataset`) or a file; with --card: one or more CSV or "
                        "Parquet logs or folders of them, each file one or more missions")
    t.add_argument("--profile", default="quick", choices=["paper", "standard", "quick", "test"],
                   help="training hyper-parameters (default quick); standard = this twin's, chosen by `oddit tune`")
    t.add_argument("--mode", default="causal", choices=["causal", "recorded", "plan"],
                   help="future controls of the forecaster (default causal); plan = the vessel's own pilot run on "
                        "the forecast (trained on the logged controls; Mariner, container and Otter pilots; needs --plan "
                        "missions, not --data)"),
    t.add_argument("--train-controls", choices=["held", "logged"],
                   help="the horizon controls a causal twin's forecaster trains on (default: the profile's; quick "
                        "and paper: held, as it is scored; logged: it learns the vessel's response, still scored "
                        "causal; a --card twin: logged, for its response check)")
    t.add_argument("--heading", choices=["absolute", "relative"],
                   help="how the twin sees the heading (default: the profile's; quick, standard and test: relative, "
                        "heading-invariant: psi only through its change within the window; paper: absolute, the "
                        "paper's feature)")
    t.add_argument("--current-axes", choices=["speed", "body"],
                   help="how a twin that observes the current reads it (default: the profile's; quick, standard and "
                        "test: body, the current along and across the heading from the measured Vc, beta_c and psi; "
                        "paper: speed, Vc alone, the paper's input)")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--current", default="observed", choices=["observed", "unobserved"],
                   help="vessels that see a current: observed = the measured Vc is a twin input (the paper); "
                        "unobserved = it is not, the twin must notice the current from the motion")
    t.add_argument("--fidelity", choices=["robust", "mss"],
                   help="closed-loop setting of the training missions (default robust; with --data, the one its "
                        "manifest.json names), recorded in the twin's manifest")
    t.add_argument("--world", choices=["paper", "realistic"],
                   help="world of the training missions (default paper; with --data, the one its manifest.json or "
                        "world column names), recorded in the twin's manifest; the twin refuses data of the other")
    t.add_argument("--checkpoint-every", type=int, metavar="N",
                   help="save the fit's state every N epochs to OUT.checkpoint.pt (removed once the twin is saved)")
    t.add_argument("--resume", action="store_true",
                   help="continue the interrupted fit in OUT.checkpoint.pt (same data and options); it ends with "
                        "the weights an uninterrupted fit would have")
    t.add_argument("--device", default="cpu", help="cpu (default), or cuda / cuda:N where torch sees a GPU")
    t.add_argument("--no-calibrate", action="store_true",
                   help="skip fitting the twin's calibration after training (its decisions on the validation missions "
                        "and its recommended detector; `oddit calibrate` fits it later; scoring needs it)")
    t.add_argument("--out", required=True, metavar="DIR")
    t.set_defaults(func=cmd_train)

    u = sub.add_parser("tune", help="search a twin's standard profile with Optuna (validation split only)",
                       description="Train twins with sampled hyper-parameters and keep the one with the best ODDIT "
                                   "AUROC on the plan's validation missions (never the test missions). The study is "
                                   "a journal file: run the command again to resume it; every trial is recorded.")
    u.add_argument("--vessel", required=True, choices=VESSEL_NAMES)
    u.add_argument("--maneuver", required=True, choices=["waypoint", "zigzag"])
    u.add_argument("--mode", default="causal", choices=["causal", "plan"], help="future controls (default causal)")
    u.add_argument("--current", default="observed", choices=["observed", "unobserved"])
    u.add_argument("--trials", type=int, default=20, help="trials the study should have (finished ones count; default 20)")
    u.add_argument("--timeout", type=number, metavar="MIN", help="stop starting new trials after MIN minutes")
    u.add_argument("--budget", type=number, default=30.0, metavar="MIN",
                   help="prune a trial whose training would take longer (default 30 min, the standard profile's limit)")
    u.add_argument("--study", metavar="FILE", help="the Optuna journal (default out/tune/<twin>-<mode>.journal)")
    u.add_argument("--seed", type=int, default=0)
    u.add_argument("--out", metavar="FILE", help="also write every trial (state, AUROC, training seconds, parameters) as JSON")
    u.add_argument("--start-from", choices=["quick", "best", "standard"],
                   help="first try quick's values (or the study's best trial's, or the twin's recorded standard "
                        "profile's: a new study that lacks the old journal) with each training-controls "
                        "choice (held, logged), unless the study has them; they count among --trials")
    u.add_argument("--write-profile", action="store_true",
                   help="record the best trial as the twin's standard profile (oddit/twin/standard_profiles.json), "
                        "unless the profile recorded there scored higher on the same validation missions")
    u.set_defaults(func=cmd_tune)


def _dataset_setting(manifest: Path, key: str, before: str) -> str | None:
    """The setting ``key`` an `oddit dataset` manifest names (``before`` for those written before the
    setting); None where there is no readable dataset manifest."""
    try:
        man = json.loads(manifest.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(man, dict) or "plan" not in man:
        return None
    return man.get(key, before)


def _agree(option: str, given: str | None, named: str | None, where: str) -> str | None:
    """The setting a --data file implies: ``given`` unless ``named`` (by its manifest or column) differs."""
    if named is not None and given is not None and named != given:
        raise ConfigError(f"--{option} {given} but {where} says its missions are of {option} {named!r}; drop "
                          f"--{option} or give {named}")
    return given or named


def _train_card(a: argparse.Namespace) -> int:
    from ..cards import load_card
    from ..twin.card_twin import train_card_twin

    given = [o for o in ("vessel", "maneuver", "plan", "fidelity", "world", "current_axes") if getattr(a, o)]
    if given:
        raise ConfigError(f"--card trains a vessel of your own on its logs; drop --{', --'.join(given)}"
                          .replace("_", "-"))
    if a.mode == "plan":
        raise ConfigError("--mode plan runs a simulated vessel's pilot; a card vessel trains causal or recorded")
    if not a.data:
        raise ConfigError("--card needs --data: the vessel's normal logs (CSV or Parquet files, or folders of them)")
    card = load_card(a.card)
    twin = train_card_twin(card, a.data, a.out, profile=a.profile, mode=a.mode, seed=a.seed, current=a.current,
                           progress=progress_bar(f"train {card.name} ({a.profile})", "epoch"),
                           say=lambda text: print(text, file=sys.stderr), train_controls=a.train_controls,
                           heading=a.heading)
    print(f"saved twin to {a.out}: threshold {twin.threshold_:.4f}, "
          f"forecast NRMSE {twin.metrics_['forecast_nrmse_mean']:.4f}")
    return _calibrate_after(a, twin)


def _calibrate_after(a: argparse.Namespace, twin) -> int:
    if a.no_calibrate:
        print(f"not calibrated (--no-calibrate): before scoring with it, run `oddit calibrate --twin {a.out}`")
        return 0
    from ..eval.calibrate import calibrate

    cal = calibrate(twin, a.out, modes=(twin.future_controls,), progress=lambda text: print(f"calibrating: {text}",
                                                                                            file=sys.stderr))
    print(f"calibrated on the validation missions; recommended detector {cal.why()}")
    return 0


def cmd_train(a: argparse.Namespace) -> int:
    from ..twin.train import train_twin

    from ..sim.instruments import log_world

    if a.card:
        return _train_card(a)
    if not (a.vessel and a.maneuver):
        raise ConfigError("give --vessel and --maneuver (a simulated vessel), or --card with --data (a vessel of "
                          "your own)")
    if a.data and len(a.data) > 1:
        raise ConfigError("--data takes one dataset folder or file for a simulated vessel; several logs go with --card")
    data, fidelity, world = None, a.fidelity, a.world
    if a.data:
        a.data = a.data[0]
        path = Path(a.data) / "train.parquet" if Path(a.data).is_dir() else Path(a.data)
        data = read_table(str(path))
        manifest = path.parent / "manifest.json"
        fidelity = _agree("fidelity", fidelity, _dataset_setting(manifest, "fidelity", "robust"),
                          "the dataset's manifest.json")
        world = _agree("world", world, _dataset_setting(manifest, "world", "paper"), "the dataset's manifest.json")
        world = _agree("world", world, log_world(data), "the data's world column")
    twin = train_twin(a.vessel, a.maneuver, a.out, profile=a.profile, mode=a.mode, seed=a.seed, plan=a.plan,
                      data=data, current=a.current, fidelity=fidelity or "robust", world=world or "paper",
                      checkpoint_every=a.checkpoint_every, resume=a.resume, device=a.device,
                      train_controls=a.train_controls, heading=a.heading, current_axes=a.current_axes,
                      progress=progress_bar(f"train {a.vessel}-{a.maneuver} ({a.profile})", "epoch"))
    print(f"saved twin to {a.out}: threshold {twin.threshold_:.4f}, "
          f"forecast NRMSE {twin.metrics_['forecast_nrmse_mean']:.4f}")
    return _calibrate_after(a, twin)


def cmd_tune(a: argparse.Namespace) -> int:
    from ..eval.tune import quick_baseline, search, trials_table, write_standard

    if a.trials < 1:
        raise ConfigError(f"--trials must be at least 1; got {a.trials}")
    if a.budget <= 0 or (a.timeout is not None and a.timeout <= 0):
        raise ConfigError("--budget and --timeout are minutes > 0")
    if a.out and Path(a.out).suffix != ".json":
        raise ConfigError(f"--out is a JSON file of the trials (ending in .json); got {a.out!r}")
    twin = f"{a.vessel}-{a.maneuver}" + ("" if a.current == "observed" else f"-{a.current}")
    study_path = Path(a.study or Path("out") / "tune" / f"{twin}-{a.mode}.journal")
    study = search(a.vessel, a.maneuver, study_path, mode=a.mode, current=a.current, trials=a.trials,
                   timeout_s=None if a.timeout is None else a.timeout * 60, seed=a.seed, budget_s=a.budget * 60,
                   progress=progress_bar(f"tune {twin} ({a.mode})", "trial", a.trials), start_from=a.start_from)
    rows = trials_table(study)
    for r in rows:
        value = "" if r["value"] is None else f"{r['value']:.4f}"
        params = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in r.items()
                           if k not in ("number", "state", "value", "fit_seconds"))
        print(f"trial {r['number']:3d} {r['state']:<8} AUROC {value:<7} fit {r['fit_seconds'] or 0:6.0f} s  {params}")
    if a.out:
        out = Path(a.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps({"twin": twin, "mode": a.mode, "study": str(study_path), "budget_min": a.budget,
                                   "objective": "ODDIT AUROC on the validation missions", "trials": rows},
                                  indent=1, default=str) + "\n")
    done = [r for r in rows if r["value"] is not None]
    if not done:
        print(f"no finished trial yet in {study_path}; run again to continue")
        return 0
    best = study.best_trial
    print(f"best: trial {best.number}, validation AUROC {best.value:.4f} ({len(rows)} trials in {study_path})")
    if a.write_profile:
        base = quick_baseline(a.vessel, a.maneuver, a.mode, a.current, a.seed)
        entry, ours = write_standard(twin, study, baseline=base, seed=a.seed)
        if not ours:
            print(f"kept the standard profile recorded for {twin}: validation AUROC {entry['validation_auroc']:.4f} "
                  f"(study {entry['study']}, {entry['searched']}) beats this study's best")
            return 0
        against = "" if base is None else f" (the installed quick twin: {base:.4f} on the same missions)"
        print(f"recorded as the standard profile of {twin}{against}; train it with `oddit train --profile standard`")
    return 0
