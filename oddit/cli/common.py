"""Command-line interface: ``oddit simulate | dataset | train | score | twins | experiment | report | reproduce | warmup``.

Degrees appear only here (rudder angles, actuator-fault angles); everything
is converted to SI and radians at this edge.  Bad input exits with code 2
and a one-line message naming the option and what would be valid.
"""
from __future__ import annotations

import argparse
import json
import logging
import math
import os
import sys
from pathlib import Path

from . import __version__
from .errors import ConfigError, DataError, OdditError

log = logging.getLogger("oddit")

MAGNITUDE_HELP = ("disturbance magnitude: sensor noise sigma [m] (paper 2..8), actuator fault rudder angle "
                  "[deg] (paper 40/45/50), current speed in the window [m/s] (paper 0.65)")


def _number(text: str) -> float:
    """argparse type: a finite number (NaN and inf are refused where the option is named)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number; got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number; got {text!r}")
    return v


def _parse_initial(text: str | None) -> dict[str, float]:
    if not text:
        return {}
    out = {}
    for item in text.split(","):
        name, sep, value = item.partition("=")
        try:
            if not sep:
                raise ValueError
            out[name.strip()] = float(value)
            if not math.isfinite(out[name.strip()]):
                raise ValueError
        except ValueError:
            raise ConfigError(f"--initial expects name=value pairs of finite numbers like u=1.5,z=10 (SI, rad); "
                              f"got {item!r}") from None
    return out


def _read_table(path: str):
    import pandas as pd

    p = Path(path)
    if not p.is_file():
        raise DataError(f"file not found: {path}")
    try:
        return pd.read_parquet(p) if p.suffix == ".parquet" else pd.read_csv(p)
    except Exception as e:  # noqa: BLE001 - any reader failure is a data error for the user
        raise DataError(f"cannot read {path}: {e}") from None


def _check_out(path: str, suffixes: tuple[str, ...] = (".csv", ".parquet")) -> Path:
    """An --out file that can be written, checked before any work is done."""
    p = Path(path)
    if suffixes and p.suffix not in suffixes:
        raise ConfigError(f"--out must end in {' or '.join(suffixes)}; got {path!r}")
    if p.is_dir():
        raise ConfigError(f"--out {path} is a folder; give a file name ending in {' or '.join(suffixes)}")
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"--out {path}: cannot create the folder {p.parent} ({e.strerror or e})") from None
    if not os.access(p.parent, os.W_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise ConfigError(f"--out {path} is not writable; give a path in a folder you can write to")
    return p


def _write_atomic(path: str, write) -> None:
    """``write(tmp)`` into a .part file renamed into place: a failed write leaves nothing behind."""
    p = _check_out(path)
    tmp = p.with_name(p.name + ".part")
    try:
        write(tmp)
        tmp.replace(p)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise ConfigError(f"cannot write --out {path}: {e.strerror or e}") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _write_table(df, path: str) -> None:
    """A DataFrame to CSV or Parquet (by the suffix), atomically."""
    parquet = Path(path).suffix == ".parquet"
    _write_atomic(path, lambda tmp: df.to_parquet(tmp, index=False) if parquet else df.to_csv(tmp, index=False))


def _write_missions_csv(missions, path: str) -> None:
    """``simulate_arrays``' missions as the CSV ``simulate(...).to_csv(index=False)`` writes, byte for
    byte (floats as NumPy's shortest repr, as pandas does; ood and wp whole), without importing pandas."""
    import numpy as np

    cols = missions[0].columns
    whole = [cols.index("ood"), cols.index("wp")]

    def write(tmp: Path) -> None:
        with open(tmp, "w", newline="") as fh:
            fh.write(",".join(("mission", *cols, "disturbance")) + "\n")
            for m in missions:
                text = m.values.astype(str)
                text[np.isnan(m.values)] = ""
                for j in whole:
                    text[:, j] = m.values[:, j].astype(np.int64).astype(str)
                head, tail = f"{m.mission},", f",{m.disturbance}\n"
                fh.writelines(head + ",".join(row) + tail for row in text.tolist())

    _write_atomic(path, write)


def cmd_simulate(a: argparse.Namespace) -> int:
    from .sim.scenario import Disturbance, Scenario
    from .sim.simulate import simulate, simulate_arrays, simulate_open_loop
    from .vessels import get_vessel

    from . import validate as V

    v = get_vessel(a.vessel)
    _check_out(a.out)
    initial = _parse_initial(a.initial)
    if a.duration is not None:
        V.duration(a.duration, "--duration")
    V.seed(a.seed, "--seed")
    if a.current is not None:
        V.finite("--current", a.current, 0.0, 5.0, "m/s")
    if a.controls:
        if a.disturbance != "none":
            raise ConfigError("--controls (open loop) cannot be combined with --disturbance; drop one")
        if a.vc_noise is not None or a.noise_rate is not None or a.fidelity != "robust" or a.sail_on:
            raise ConfigError("--vc-noise, --noise-rate, --fidelity and --sail-on are closed-loop settings; an "
                              "open-loop run (--controls) records the current you give exactly and has no autopilot")
        df = simulate_open_loop(v.name, _read_table(a.controls), initial=initial, duration=a.duration,
                                Vc=a.current or 0.0, beta_c=math.radians(a.current_dir),
                                w_c=a.vertical_current or 0.0)
    else:
        if a.maneuver is None:
            raise ConfigError(f"--maneuver is required without --controls; {v.name} supports "
                              f"{', '.join(v.maneuvers)}")
        mag = a.magnitude
        if a.disturbance != "none" and mag is None:
            mag = {"sensor": 5.0, "actuator": 45.0, "current": 0.65}[a.disturbance]
        if a.disturbance == "actuator":          # typed in degrees: checked in degrees, kept in radians
            V.finite("--magnitude of an actuator fault (rudder angle)", mag, 0.0, 90.0, "deg", lo_open=True,
                     hi_open=True)
            mag = math.radians(mag)
        if a.noise_rate is not None and a.disturbance != "sensor":
            raise ConfigError("--noise-rate sets how sensor noise is drawn; use it with --disturbance sensor")
        dist = Disturbance(a.disturbance, mag or 0.0, onset=a.onset,
                           **({"rate_hz": a.noise_rate} if a.noise_rate is not None else {}))
        kw = {}
        if a.rudder is not None:
            kw["zigzag_delta"] = math.radians(V.finite("--rudder", a.rudder, 0.0, 90.0, "deg", lo_open=True,
                                                       hi_open=True))
        if a.switch is not None:
            kw["zigzag_psi_sw"] = math.radians(V.finite("--switch", a.switch, 0.0, 180.0, "deg", lo_open=True))
        if (a.rudder is not None or a.switch is not None) and a.maneuver != "zigzag":
            raise ConfigError("--rudder/--switch set a zigzag; use --maneuver zigzag")
        if a.current is not None:
            kw["Vc"] = a.current
        if a.vc_noise is not None:
            kw["vc_noise"] = a.vc_noise
        if a.sail_on and a.maneuver != "waypoint":
            raise ConfigError("--sail-on is for waypoint missions; a zigzag always runs until --duration")
        sc = Scenario(v.name, a.maneuver, duration=a.duration or 3600.0, initial=initial,
                      beta_c=math.radians(a.current_dir), disturbance=dist, seed=a.seed, fidelity=a.fidelity,
                      w_c=a.vertical_current, stop_at_last_waypoint=not a.sail_on, **kw)
        if Path(a.out).suffix != ".parquet":        # CSV straight from the arrays: no pandas to import
            (m,) = simulate_arrays([sc])
            _write_missions_csv([m], a.out)
            print(f"wrote {len(m.values)} rows ({m.values[-1, 0]:.0f} s) to {a.out}")
            return 0
        df = simulate([sc])
    _write_table(df, a.out)
    print(f"wrote {len(df)} rows ({df['t'].iloc[-1]:.0f} s) to {a.out}")
    return 0


def cmd_dataset(a: argparse.Namespace) -> int:
    from .sim.scenario import make_plan
    from .sim.simulate import simulate

    plan = make_plan(a.plan, a.vessel, seed=a.seed, n_train=a.n_train, n_test=a.n_test, n_val=a.n_val,
                     n_val_normal=a.n_val_normal, fidelity=a.fidelity)
    out = Path(a.out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {a.out} is a file; the dataset is a folder (train/validation/test.parquet, "
                          "manifest.json): give a folder path")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"--out {a.out}: cannot create the folder ({e.strerror or e})") from None
    if not os.access(out, os.W_OK):
        raise ConfigError(f"--out {a.out} is not writable; give a folder you can write to")
    parts = (("train", plan.train), ("validation", plan.validation), ("test", plan.test))
    for part, scs in parts:
        df = simulate(scs)
        _write_table(df, str(out / f"{part}.parquet"))
        print(f"{part}: {len(scs)} missions, {len(df)} rows")
    manifest = {"format": 2, "plan": plan.name, "vessel": plan.vessel, "seed": a.seed, "oddit": __version__,
                "fidelity": a.fidelity,
                **{part: [s.to_dict() for s in scs] for part, scs in parts}}
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1))
    print(f"wrote {out}/train.parquet, validation.parquet, test.parquet, manifest.json")
    return 0


def _progress_bar(desc: str, unit: str = "mission", total: int = 1):
    """progress(done, total) on a tqdm bar on stderr; ``total``: what it shows before the first call."""
    from tqdm import tqdm

    bar = tqdm(total=total, desc=desc, unit=unit, file=sys.stderr)

    def update(done: int, total: int) -> None:
        bar.total = total
        bar.n = done
        bar.refresh()
        if done == total:
            bar.close()
    return update


def _dataset_fidelity(manifest: Path) -> str | None:
    """The fidelity an `oddit dataset` manifest names ("robust" for those written before the setting); None
    where there is no readable dataset manifest."""
    try:
        man = json.loads(manifest.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(man, dict) or "plan" not in man:
        return None
    return man.get("fidelity", "robust")


def cmd_train(a: argparse.Namespace) -> int:
    from .twin.train import train_twin

    data, fidelity = None, a.fidelity
    if a.data:
        path = Path(a.data) / "train.parquet" if Path(a.data).is_dir() else Path(a.data)
        data = _read_table(str(path))
        named = _dataset_fidelity(path.parent / "manifest.json")
        if named is not None and fidelity is not None and named != fidelity:
            raise ConfigError(f"--fidelity {fidelity} but the dataset's manifest.json says its missions were "
                              f"simulated with fidelity {named!r}; drop --fidelity or give {named}")
        fidelity = fidelity or named
    twin = train_twin(a.vessel, a.maneuver, a.out, profile=a.profile, mode=a.mode, seed=a.seed, plan=a.plan,
                      data=data, current=a.current, fidelity=fidelity or "robust",
                      checkpoint_every=a.checkpoint_every, resume=a.resume, device=a.device,
                      train_controls=a.train_controls,
                      progress=_progress_bar(f"train {a.vessel}-{a.maneuver} ({a.profile})", "epoch"))
    print(f"saved twin to {a.out}: threshold {twin.threshold_:.4f}, "
          f"forecast NRMSE {twin.metrics_['forecast_nrmse_mean']:.4f}")
    return 0


def _alarm_logic(a: argparse.Namespace, default):
    """The alarm logic of the chosen rule, with whatever --on-delay, --off-delay, --min-gap override."""
    from dataclasses import replace

    logic = default
    if a.on_delay is not None:
        k, sep, n = a.on_delay.partition("/")
        try:
            k, n = int(k), int(n if sep else k)
        except ValueError:
            raise ConfigError(f"--on-delay expects K/N, K of the last N seconds (e.g. 3/5); got {a.on_delay!r}") from None
        logic = replace(logic, k=k, n=n)
    if a.off_delay is not None:
        logic = replace(logic, off_delay=a.off_delay)
    if a.min_gap is not None:
        logic = replace(logic, min_gap=a.min_gap)
    return logic.validate()


def cmd_score(a: argparse.Namespace) -> int:
    from .twin import DigitalTwin
    from .twin.alarms import AlarmLogic
    from .twin.installed import resolve_twin

    from .eval.calibration import stored_decisions
    from .twin.detectors import STEERED

    _alarm_logic(a, AlarmLogic())             # bad alarm settings fail before any work
    if a.detector in STEERED:
        raise ConfigError(f"{a.detector} replays each mission's pilot, which needs the mission's plan (its "
                          f"scenario); a file of missions does not hold it: score {a.detector} in an experiment "
                          f"(`oddit experiment --detectors oddit,{a.detector}`), or choose a detector without the "
                          "steering check")
    if not (math.isfinite(a.per_hour) and a.per_hour >= 0):
        raise ConfigError(f"--per-hour is a number of false-alarm episodes per hour >= 0; got {a.per_hour!r}")
    _check_out(a.out)
    folder = resolve_twin(a.twin)
    twin = DigitalTwin.load(folder)
    data = _read_table(a.input)
    if a.detector == "oddit" and a.rule == "paper" and a.mode == twin.future_controls:
        thr, logic = twin.threshold_, AlarmLogic()   # the paper rule in the twin's own mode is the twin's threshold
    else:                                     # fitted once for this mode and rule, kept beside the twin
        dec = stored_decisions(twin, folder, modes=(a.mode,), rule=a.rule, per_hour=a.per_hour,
                               detectors=(a.detector,))[(a.detector, a.mode)]
        thr, logic = dec.threshold, dec.logic
    logic = _alarm_logic(a, logic)
    if a.detector == "oddit":
        df = twin.score(data, mode=a.mode, alarm_logic=logic, threshold=thr)
    else:                                     # a baseline or one of our scorers, with its kept normal statistics
        from .eval.calibration import stored_states
        from .twin.detectors import make_detector

        det = make_detector(a.detector, twin, a.mode, alarm_logic=logic)
        if det.needs_fit:
            det.with_state(stored_states(twin, folder, (a.detector,), (a.mode,))[(a.detector, a.mode)])
        det.threshold_ = thr
        df = det.score(data)
    df = df.assign(threshold_rule=a.rule)
    _write_table(df, a.out)
    print(f"scored {len(df)} rows ({a.detector}, {a.mode} mode, {a.rule} threshold {thr:.4g}, alarm: "
          f"{logic.describe()}): {int(df['alarm'].sum())} alarm seconds; wrote {a.out}")
    return 0


def cmd_tune(a: argparse.Namespace) -> int:
    from .eval.tune import quick_baseline, search, trials_table, write_standard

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
                   progress=_progress_bar(f"tune {twin} ({a.mode})", "trial", a.trials), start_from=a.start_from)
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


def cmd_twins(a: argparse.Namespace) -> int:
    from .twin.installed import installed_twins, twins_dir

    root = Path(a.dir) if a.dir else twins_dir()
    if not root.is_dir():
        raise ConfigError(f"--dir {root} is not a folder of twins")
    rows, why = [], {}
    for name, m in installed_twins(root, why):
        if m is None:
            rows.append((name, "?", "?", "?", "?", "unreadable manifest"))
            print(f"{name}: {why[name]}", file=sys.stderr)
        else:
            rows.append((name, m["vessel"], m.get("maneuver") or "-", str(m["profile"].get("name", "?")),
                         m["future_controls"], f"{m['threshold']:.4f}"))
    if not rows:
        print(f"no twins in {root}")
        return 0
    if a.fit_thresholds:
        from .eval.calibration import CALIBRATION_FILE, stored_decisions, stored_envelope
        from .twin import DigitalTwin
        from .twin.detectors import DETECTORS, SCORERS, detectors_for

        for name, m in installed_twins(root):
            if m is None:
                continue
            twin = DigitalTwin.load(root / name)
            for rule in ("paper", "calibrated"):
                stored_decisions(twin, root / name, ("causal", "recorded"), rule=rule,
                                 detectors=detectors_for(DETECTORS + SCORERS, twin.vessel, twin.maneuver))
            stored_envelope(twin, root / name)
            print(f"{name}: every detector's and scorer's decisions (causal, recorded; paper, and calibrated at 1 false alarm "
                  f"per hour) and the state envelope in {root / name}/{CALIBRATION_FILE}", file=sys.stderr)
    head = ("name", "vessel", "maneuver", "profile", "mode", "threshold")
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
    for r in [head, *rows]:
        print("  ".join(c.ljust(w) for c, w in zip(r, widths)))
    return 0


def _csv(text: str | None) -> tuple[str, ...]:
    return tuple(x.strip() for x in text.split(",") if x.strip()) if text else ()


def cmd_experiment(a: argparse.Namespace) -> int:
    from . import validate as V
    from .eval.experiments import ExperimentSpec, run_experiment
    from .eval.store import Store
    from .twin.detectors import DETECTORS

    if a.workers is not None:
        V.integer("--workers", a.workers, 1, 256)
    spec = None
    if a.resume is None:                 # the whole request is checked before the database is opened
        if not a.plan:
            raise ConfigError("give --plan (rq1, rq2, rq3, rq4, sweep) or --resume EXPERIMENT_ID")
        sweep = None
        if a.plan == "sweep":
            if not (a.vessel and len(a.vessel) == 1 and a.sweep_parameter and a.values):
                raise ConfigError("a sweep needs one --vessel, --sweep-parameter and --values")
            try:
                values = [float(v) for v in _csv(a.values)]
            except ValueError:
                raise ConfigError(f"--values must be numbers separated by commas; got {a.values!r}") from None
            sweep = {"vessel": a.vessel[0], "maneuver": a.maneuver, "disturbance": a.disturbance,
                     "parameter": a.sweep_parameter, "values": values, "n_paths": a.n_test}
        spec = ExperimentSpec(a.name or f"{a.plan} {' '.join(a.vessel or ['all'])}", a.plan, tuple(a.vessel or ()),
                              _csv(a.detectors) or DETECTORS, _csv(a.modes) or ("causal",), a.seed,
                              a.n_test, a.zigzag_tests, sweep=sweep, rules=_csv(a.rules) or ("calibrated", "paper"),
                              per_hour=a.per_hour, currents=_csv(a.currents) or ("observed", "unobserved"),
                              noise_rate_hz=a.noise_rate, fidelity=a.fidelity, twins=_profile_twins(a.profile))
        spec.validate()
    store = Store(a.db) if a.db else Store()
    bar = _progress_bar("missions")
    if spec is None:
        eid = run_experiment(store=store, resume=a.resume, workers=a.workers, cluster=a.cluster, progress=bar)
    else:
        eid = run_experiment(spec, store, workers=a.workers, cluster=a.cluster, progress=bar)
    exp = store.experiment(eid)
    print(f"experiment {eid} ({exp['status']}): {len(store.done_missions(eid))} missions stored in {store.path}")
    return 0


def cmd_report(a: argparse.Namespace) -> int:
    from .eval.report import render, report_tables
    from .eval.store import Store

    store = Store(a.db, read_only=True) if a.db else Store(read_only=True)
    exp = store.experiment(a.experiment)
    if not store.done_missions(a.experiment):
        raise DataError(f"experiment {a.experiment} ({exp['name']}, {exp['status']}) has no stored runs yet; "
                        "nothing to report (a sweep that is writing shows its first mission within seconds)")
    text = render(report_tables(store, a.experiment, a.detector), a.format)
    if a.out:
        Path(a.out).parent.mkdir(parents=True, exist_ok=True)
        Path(a.out).write_text(text)
        write_figures(store, a.experiment, Path(a.out).parent / f"{Path(a.out).stem}-figures")
    print(text)
    return 0


def _profile_twins(profile: str) -> dict[str, str]:
    """An experiment's twins for ``--profile``: none for quick (the shipped ones); else that profile's
    installed twins where there are any, the shipped quick twins for the rest (said on stderr)."""
    from .twin.installed import profile_twins

    if profile == "quick":
        return {}
    twins = {k: str(p) for k, p in profile_twins(profile).items()}
    if not twins:
        raise ConfigError(f"no {profile}-profile twin is installed; train one with `oddit train --profile "
                          f"{profile} --out data/twins/<vessel>-<manoeuvre>-{profile}` (standard: after "
                          "`oddit tune`), or use --profile quick")
    print(f"{profile} twins: {', '.join(sorted(twins))}; the shipped quick twins for the rest", file=sys.stderr)
    return twins


def cmd_reproduce(a: argparse.Namespace) -> int:
    """RQ1-RQ4 end to end with the shipped (quick) twins: one rq4 experiment over every vessel, then the report."""
    from .eval.experiments import ExperimentSpec, run_experiment
    from .eval.report import render, report_tables
    from .eval.store import Store

    twins = _profile_twins(a.profile)
    small = {"n_test": 2, "zigzag_tests": 1} if a.small else {}
    from .twin.detectors import DETECTORS

    spec = ExperimentSpec("reproduce" + (f" ({a.profile})" if a.profile != "quick" else "")
                          + (" (small)" if a.small else ""), "rq4", modes=_csv(a.modes),
                          detectors=_csv(a.detectors) or DETECTORS, seed=a.seed, twins=twins, **small)
    spec.validate()                           # a bad --modes fails before the database is opened
    if a.report_detector not in spec.detectors:
        raise ConfigError(f"--report-detector {a.report_detector} is not among the detectors scored "
                          f"({', '.join(spec.detectors)}); add it to --detectors")
    store = Store(a.db) if a.db else Store()
    eid = run_experiment(spec, store, workers=a.workers, progress=_progress_bar("missions"))
    out = Path(a.out or f"reports/reproduce-{eid}.md")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(render(report_tables(store, eid, a.report_detector)))
    figures = write_figures(store, eid, out.parent / f"{out.stem}-figures")
    print(f"experiment {eid}: report written to {out}; {len(figures)} figures in {out.parent / (out.stem + '-figures')}")
    return 0


def write_figures(store, experiment_id: int, folder: Path) -> list[Path]:
    """The paper-style boxplots of an experiment as HTML (and PNG where kaleido is installed)."""
    from .eval.plots import metric_boxplot
    from .eval.report import run_table

    runs = run_table(store, experiment_id)
    runs = runs[runs.detector == "oddit"]
    rules = list(dict.fromkeys(r for r in ("calibrated", "paper", *runs["rule"]) if r in set(runs["rule"])))
    runs = runs[runs["rule"] == rules[0]] if rules else runs     # the headline rule (AUROC is the same under both)
    if "current" in runs and runs["current"].nunique() > 1:       # RQ3's variants apart
        runs = runs.assign(disturbance=runs["disturbance"].where(runs["current"] == "observed",
                                                                 runs["disturbance"] + "-" + runs["current"]))
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for dist, g in runs.groupby("disturbance"):
        for metric in ("auroc", "tnr_at_tpr95", "lead"):
            if metric not in g or g[metric].isna().all():
                continue
            for mode, gm in g.groupby("mode"):
                fig = metric_boxplot(gm, metric, title=f"{dist}: {metric} per test mission ({mode} future controls"
                                                       + (f", {rules[0]} rule)" if rules else ")"))
                path = folder / f"{dist}-{metric}-{mode}.html"
                fig.write_html(path, include_plotlyjs="cdn")
                written.append(path)
                try:
                    fig.write_image(path.with_suffix(".png"))
                    written.append(path.with_suffix(".png"))
                except (ImportError, ValueError, RuntimeError):
                    pass           # kaleido not installed: HTML only
    return written


def cmd_warmup(a: argparse.Namespace) -> int:
    from .app.warmup import warm_up

    def show(done: int, total: int, what: str) -> None:
        if not a.quiet:
            print(f"[{done}/{total}] {'loading ' + what if done < total else 'ready'}", flush=True)

    seconds = warm_up(show)
    if not a.quiet:
        print(f"warm in {seconds:.1f} s: later processes load every kernel from Numba's cache")
    return 0


FIDELITY_HELP = ("closed-loop choices: robust (default: heading anti-windup, R_switch 10 m for the AUVs, propellers "
                 "at speed from the start) or mss (every choice as the MSS SIM scripts; docs/simulator.md)")


# the detectors by name, literally: importing oddit.twin.detectors at start would load torch (a test checks
# that this list is DETECTORS + SCORERS)
DETECTOR_NAMES = ["oddit", "dtm-r", "dtm-e", "reactive", "oddit-norm", "innovation", "position-check", "steering-check",
                  "oddit-norm+pos", "oddit+steer", "oddit-norm+steer", "oddit+hold", "oddit-norm+hold",
                  "oddit-norm+pos+hold", "oddit+steer+hold", "oddit-norm+steer+hold"]


def build_parser() -> argparse.ArgumentParser:
    from .vessels import VESSEL_NAMES      # names only: no kernels are loaded for --help

    p = argparse.ArgumentParser(prog="oddit", description="Digital-twin OOD detection for autonomous vessels.")
    p.add_argument("--version", action="version", version=f"oddit {__version__}")
    sub = p.add_subparsers(dest="command", required=True)

    s = sub.add_parser("simulate", help="simulate one mission (closed loop, or open loop with --controls)",
                       description="Simulate one mission and write it as CSV or Parquet (SI units, rad, rpm).")
    s.add_argument("--vessel", required=True, choices=VESSEL_NAMES)
    s.add_argument("--maneuver", choices=["waypoint", "zigzag"], help="required unless --controls is given")
    s.add_argument("--rudder", type=_number, metavar="DEG", help="zigzag rudder angle delta [deg] (default 20)")
    s.add_argument("--switch", type=_number, metavar="DEG", help="zigzag switching heading psi [deg] (default = rudder)")
    s.add_argument("--disturbance", default="none", choices=["none", "sensor", "actuator", "current"])
    s.add_argument("--magnitude", type=_number, help=MAGNITUDE_HELP)
    s.add_argument("--onset", type=_number, metavar="S", help="disturbance onset [s] (default: drawn from --seed)")
    s.add_argument("--current", type=_number, metavar="M_S", help="normal current speed [m/s] (default 0.5 where supported)")
    s.add_argument("--current-dir", type=_number, default=30.0, metavar="DEG", help="current direction [deg] (default 30)")
    s.add_argument("--vc-noise", type=_number, metavar="M_S",
                   help="std of the measured current in the Vc column [m/s] (default 0.004; 0 = exact)")
    s.add_argument("--noise-rate", type=_number, metavar="HZ",
                   help="sensor noise as GNSS-like fixes at HZ, held in between (default: a fresh sample at every "
                        "integration step, the paper's)")
    s.add_argument("--fidelity", default="robust", choices=["robust", "mss"], help=FIDELITY_HELP)
    s.add_argument("--vertical-current", type=_number, metavar="M_S",
                   help="AUVs: vertical current w_c in BODY heave [m/s] (default 0, or MSS's 0.1 with --fidelity mss)")
    s.add_argument("--sail-on", action="store_true",
                   help="waypoint: sail on along the last bearing until --duration instead of stopping at the last "
                        "waypoint (as the MSS SIM scripts do)")
    s.add_argument("--controls", metavar="FILE", help="open loop: CSV/Parquet with t [s] and the vessel's control "
                   "columns (rad, rpm), held between rows")
    s.add_argument("--initial", metavar="K=V,...", help="initial values, e.g. u=1.5,z=10 (SI, rad)")
    s.add_argument("--duration", type=_number, metavar="S", help="time limit [s] (default 3600; open loop: end of file)")
    s.add_argument("--seed", type=int, default=0)
    s.add_argument("--out", required=True, metavar="FILE", help="output .csv or .parquet")
    s.set_defaults(func=cmd_simulate)

    d = sub.add_parser("dataset", help="simulate a paper data plan (train and test missions)",
                       description="Write DIR/train.parquet, DIR/validation.parquet, DIR/test.parquet and "
                                   "DIR/manifest.json (validation: normal and disturbed missions of their own).")
    d.add_argument("--plan", required=True, choices=["rq1", "rq2", "rq3"])
    d.add_argument("--vessel", required=True, choices=VESSEL_NAMES)
    d.add_argument("--seed", type=int, default=0)
    d.add_argument("--n-train", type=int, default=20, help="normal training paths (rq1/rq3, default 20)")
    d.add_argument("--n-test", type=int, default=10, help="test paths (rq1/rq3, default 10)")
    d.add_argument("--n-val", type=int, default=7, help="disturbed validation missions, one per path "
                   "(rq1/rq3, default 7)")
    d.add_argument("--n-val-normal", type=int, default=30, help="normal validation paths, the first --n-val of "
                   "them the disturbed missions' paths (rq1/rq3, default 30: about 10 normal hours)")
    d.add_argument("--fidelity", default="robust", choices=["robust", "mss"], help=FIDELITY_HELP)
    d.add_argument("--out", required=True, metavar="DIR")
    d.set_defaults(func=cmd_dataset)

    t = sub.add_parser("train", help="train a digital twin on normal missions",
                       description="Train a twin (ReLiNet + autoencoder) and save it as a folder.")
    t.add_argument("--vessel", required=True, choices=VESSEL_NAMES)
    t.add_argument("--maneuver", required=True, choices=["waypoint", "zigzag"])
    t.add_argument("--plan", choices=["rq1", "rq2", "rq3"], help="simulate this plan's training missions "
                   "(default rq1 for waypoint, rq2 for zigzag)")
    t.add_argument("--data", metavar="DIR", help="train on DIR/train.parquet (from `oddit dataset`) or a file")
    t.add_argument("--profile", default="quick", choices=["paper", "standard", "quick", "test"],
                   help="training hyper-parameters (default quick); standard = this twin's, chosen by `oddit tune`")
    t.add_argument("--mode", default="causal", choices=["causal", "recorded", "plan"],
                   help="future controls of the forecaster (default causal); plan = the vessel's own pilot run on "
                        "the forecast (trained on the logged controls; Mariner, container and Otter pilots; needs --plan "
                        "missions, not --data)"),
    t.add_argument("--train-controls", choices=["held", "logged"],
                   help="the horizon controls a causal twin's forecaster trains on (default: the profile's; quick "
                        "and paper: held, as it is scored; logged: it learns the vessel's response, still scored "
                        "causal)")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--current", default="observed", choices=["observed", "unobserved"],
                   help="vessels that see a current: observed = the measured Vc is a twin input (the paper); "
                        "unobserved = it is not, the twin must notice the current from the motion")
    t.add_argument("--fidelity", choices=["robust", "mss"],
                   help="closed-loop setting of the training missions (default robust; with --data, the one its "
                        "manifest.json names), recorded in the twin's manifest")
    t.add_argument("--checkpoint-every", type=int, metavar="N",
                   help="save the fit's state every N epochs to OUT.checkpoint.pt (removed once the twin is saved)")
    t.add_argument("--resume", action="store_true",
                   help="continue the interrupted fit in OUT.checkpoint.pt (same data and options); it ends with "
                        "the weights an uninterrupted fit would have")
    t.add_argument("--device", default="cpu", help="cpu (default), or cuda / cuda:N where torch sees a GPU")
    t.add_argument("--out", required=True, metavar="DIR")
    t.set_defaults(func=cmd_train)

    c = sub.add_parser("score", help="score missions with a saved twin",
                       description="Write one row per mission and time step: score, threshold, alarm.")
    c.add_argument("--twin", required=True, metavar="DIR|NAME",
                   help="a twin folder or an installed twin's name, e.g. remus100-waypoint (see `oddit twins`)")
    c.add_argument("--input", required=True, metavar="FILE", help="missions (.csv/.parquet) as `oddit simulate` writes")
    c.add_argument("--mode", default="causal", choices=["causal", "recorded"])
    c.add_argument("--detector", default="oddit", choices=DETECTOR_NAMES,
                   help="whose score and alarm (default oddit, the paper's; oddit-norm+pos: the forecast and the "
                        "position check in one alarm, which needs the measured positions x_meas, y_meas; NAME+hold: that score "
                        "held at its largest over the last 10 s; the steering check and NAME+steer replay the mission's "
                        "pilot, which a file does not hold: score them in an experiment)")
    c.add_argument("--rule", default="calibrated", choices=["calibrated", "paper"],
                   help="threshold rule: calibrated (default) = threshold and alarm logic fitted on the validation "
                        "missions for --per-hour false alarms; paper = mean + 3 std of the training step errors, "
                        "every exceedance an alarm (both kept beside the twin)")
    c.add_argument("--per-hour", type=_number, default=1.0, metavar="N",
                   help="false-alarm episodes per hour the calibrated rule allows (default 1)")
    c.add_argument("--on-delay", metavar="K/N",
                   help="alarm when K of the last N seconds exceed the threshold (default: the rule's; paper 1/1)")
    c.add_argument("--off-delay", type=int, metavar="S",
                   help="seconds without an exceedance before the alarm clears (default: the rule's; paper 0)")
    c.add_argument("--min-gap", type=int, metavar="S",
                   help="an alarm within S seconds of the last one's end joins it (default: the rule's; paper 0)")
    c.add_argument("--out", required=True, metavar="FILE")
    c.set_defaults(func=cmd_score)

    e = sub.add_parser("experiment", help="run or resume an RQ plan or a sweep into the results database",
                       description="Simulate test missions, score them with the twins and detectors, store runs.")
    e.add_argument("--plan", choices=["rq1", "rq2", "rq3", "rq4", "sweep"])
    e.add_argument("--resume", type=int, metavar="ID", help="resume experiment ID (finished missions are kept)")
    e.add_argument("--vessel", action="append", choices=VESSEL_NAMES, help="repeatable; default all that fit")
    e.add_argument("--detectors", help="comma list of oddit,dtm-r,dtm-e,reactive (the paper's; the default) and our "
                                       "scorers oddit-norm,innovation,position-check,steering-check,oddit-norm+pos,"
                                       "oddit+steer,oddit-norm+steer and their +hold variants (docs/twin.md; the "
                                       "steering ones on the Mariner, container and Remus 100 zigzag twins only)")
    e.add_argument("--modes", help="comma list of causal,recorded,plan (default causal; plan: the Mariner, "
                   "container and Otter pilots)")
    e.add_argument("--n-test", type=int, default=10, help="test paths per vessel (sweeps: paths per value)")
    e.add_argument("--zigzag-tests", type=int, default=3, help="rq2 fault runs per (delta, extreme angle)")
    e.add_argument("--maneuver", default="waypoint", choices=["waypoint", "zigzag"], help="sweep manoeuvre")
    e.add_argument("--disturbance", default="sensor", choices=["sensor", "actuator", "current"], help="sweep kind")
    e.add_argument("--sweep-parameter", choices=["magnitude", "onset", "Vc"])
    e.add_argument("--values", help="sweep values, comma separated (sensor sigma m, angle deg, Vc m/s, onset s)")
    e.add_argument("--seed", type=int, default=0)
    e.add_argument("--rules", help="comma list of calibrated,paper: the threshold rules every run is decided under "
                                   "(default both, the calibrated one the headline)")
    e.add_argument("--per-hour", type=_number, default=1.0, metavar="N",
                   help="false-alarm episodes per hour the calibrated rule allows (default 1)")
    e.add_argument("--currents", help="rq3 twin variants, comma list of observed,unobserved (default both)")
    e.add_argument("--noise-rate", type=_number, metavar="HZ",
                   help="rq1 sensor noise as fixes at HZ, held in between (default: every integration step, the paper's)")
    e.add_argument("--fidelity", default="robust", choices=["robust", "mss"],
                   help="closed-loop setting of the test missions; the twins must have been trained on it "
                        "(default robust, as the shipped twins)")
    e.add_argument("--profile", default="quick", choices=["quick", "standard", "test", "paper"],
                   help="whose twins: the shipped quick ones (default), or the installed twins of another profile "
                        "where there are any (e.g. data/twins/<twin>-standard) and quick ones for the rest")
    e.add_argument("--name")
    e.add_argument("--workers", type=int, help="local worker processes (default: CPU count; 1 = in process)")
    e.add_argument("--cluster", metavar="ADDRESS", help="run on an existing Dask scheduler instead")
    e.add_argument("--db", metavar="FILE", help="DuckDB file (default $ODDIT_DB or data/oddit.duckdb)")
    e.set_defaults(func=cmd_experiment)

    r = sub.add_parser("report", help="paper-style tables of a stored experiment")
    r.add_argument("--experiment", type=int, required=True, metavar="ID")
    r.add_argument("--format", default="md", choices=["md", "csv", "latex"])
    r.add_argument("--detector", default="oddit", choices=DETECTOR_NAMES,
                   help="whose tables (default oddit; every stored detector is in the side-by-side table)")
    r.add_argument("--out", metavar="FILE")
    r.add_argument("--db", metavar="FILE")
    r.set_defaults(func=cmd_report)

    q = sub.add_parser("reproduce", help="RQ1-RQ4 end to end with the shipped twins, stored and reported")
    q.add_argument("--profile", default="quick", choices=["quick", "standard", "test", "paper"],
                   help="whose twins: the shipped quick ones (default), or the installed twins of another profile "
                        "where there are any (data/twins/*, e.g. <twin>-standard) and quick ones for the rest")
    q.add_argument("--small", action="store_true", help="2 test paths per vessel and 1 fault run per angle pair")
    q.add_argument("--modes", default="causal,recorded",
                   help="comma list of causal,recorded,plan (default causal,recorded; plan: the Mariner, container "
                        "and Otter twins, the others in the other modes)")
    q.add_argument("--detectors", help="comma list (default the paper's oddit,dtm-r,dtm-e,reactive); add our scorers "
                                       "oddit-norm,innovation,position-check,steering-check,oddit-norm+pos,oddit+steer,"
                                       "oddit-norm+steer and their +hold variants to compare them in the side-by-side "
                                       "table (the steering ones score the Mariner, container and Remus 100 zigzag "
                                       "twins only)")
    q.add_argument("--report-detector", default="oddit", metavar="NAME",
                   help="whose per-cell tables the report shows (default oddit; one of --detectors)")
    q.add_argument("--seed", type=int, default=0)
    q.add_argument("--workers", type=int)
    q.add_argument("--out", metavar="FILE", help="report file (default reports/reproduce-ID.md)")
    q.add_argument("--db", metavar="FILE")
    q.set_defaults(func=cmd_reproduce)

    u = sub.add_parser("tune", help="search a twin's standard profile with Optuna (validation split only)",
                       description="Train twins with sampled hyper-parameters and keep the one with the best ODDIT "
                                   "AUROC on the plan's validation missions (never the test missions). The study is "
                                   "a journal file: run the command again to resume it; every trial is recorded.")
    u.add_argument("--vessel", required=True, choices=VESSEL_NAMES)
    u.add_argument("--maneuver", required=True, choices=["waypoint", "zigzag"])
    u.add_argument("--mode", default="causal", choices=["causal", "plan"], help="future controls (default causal)")
    u.add_argument("--current", default="observed", choices=["observed", "unobserved"])
    u.add_argument("--trials", type=int, default=20, help="trials the study should have (finished ones count; default 20)")
    u.add_argument("--timeout", type=_number, metavar="MIN", help="stop starting new trials after MIN minutes")
    u.add_argument("--budget", type=_number, default=30.0, metavar="MIN",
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

    w = sub.add_parser("twins", help="list installed twins")
    w.add_argument("--dir", help="folder of twins (default data/twins or $ODDIT_TWINS)")
    w.add_argument("--fit-thresholds", action="store_true",
                   help="fit every detector's decisions (causal and recorded; the paper rule on each twin's "
                        "training plan, the calibrated one on its validation missions) and its state envelope, "
                        "and keep them beside it (calibration.json), so the app need not")
    w.set_defaults(func=cmd_twins)

    u = sub.add_parser("warmup", help="compile (first time) or load every simulator kernel and torch once",
                       description="Compile every simulator kernel into Numba's on-disk cache (the first run on "
                                   "a machine: about a minute) so that later commands start in about a second.")
    u.add_argument("--quiet", action="store_true", help="print nothing")
    u.set_defaults(func=cmd_warmup)
    return p


def main(argv: list[str] | None = None) -> int:
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except OdditError as e:
        parser.exit(2, f"oddit {args.command}: error: {e}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
