"""``oddit experiment`` (an RQ plan or a sweep into the results database), ``oddit report`` (its tables)
and ``oddit reproduce`` (RQ1-RQ4 end to end)."""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import ConfigError, DataError
from .common import csv_list, number, progress_bar

__all__ = ["add_parsers", "write_figures"]

PROFILE_CHOICES = ["recommended", "quick", "standard", "test", "paper"]
EVAL_SEED_HELP = ("evaluation seed: 0 (default) = the plan's own test missions; K >= 1 = a fresh draw of them "
                  "(new paths, runs, seeds and onsets), the twins and their calibrations unchanged")


def add_parsers(sub) -> None:
    from ..detect.registry import grammar
    from ..vessels import VESSEL_NAMES

    e = sub.add_parser("experiment", help="run or resume an RQ plan or a sweep into the results database",
                       description="Simulate test missions, score them with the twins and detectors, store runs.")
    e.add_argument("--plan", choices=["rq1", "rq2", "rq3", "rq4", "sweep"])
    e.add_argument("--resume", type=int, metavar="ID", help="resume experiment ID (finished missions are kept)")
    e.add_argument("--vessel", action="append", choices=VESSEL_NAMES, help="repeatable; default all that fit")
    e.add_argument("--detectors", help=f"comma list of detectors and groups (default paper,recommended: the paper's "
                                       f"four and each twin's recommended detector); a detector is {grammar()}; the "
                                       "steering check scores the twins whose pilot it replays only (docs/detectors.md)")
    e.add_argument("--modes", help="comma list of causal,recorded,plan (default causal; plan: the Mariner, "
                   "container and Otter pilots)")
    e.add_argument("--n-test", type=int, default=10, help="test paths per vessel (sweeps: paths per value)")
    e.add_argument("--zigzag-tests", type=int, default=3, help="rq2 fault runs per (delta, extreme angle)")
    e.add_argument("--maneuver", default="waypoint", choices=["waypoint", "zigzag"], help="sweep manoeuvre")
    e.add_argument("--disturbance", default="sensor", metavar="KIND",
                   help="sweep kind (default sensor): any kind with a magnitude that `oddit simulate --help` lists")
    e.add_argument("--sweep-parameter", choices=["magnitude", "onset", "Vc"])
    e.add_argument("--values", help="sweep values, comma separated (sensor sigma m, angle deg, Vc m/s, onset s)")
    e.add_argument("--seed", type=int, default=0)
    e.add_argument("--eval-seed", type=int, default=0, metavar="K", help=EVAL_SEED_HELP)
    e.add_argument("--rules", help="comma list of calibrated,paper: the threshold rules every run is decided under "
                                   "(default both, the calibrated one the headline)")
    e.add_argument("--per-hour", type=number, default=1.0, metavar="N",
                   help="false-alarm episodes per hour the calibrated rule allows (default 1)")
    e.add_argument("--currents", help="rq3 twin variants, comma list of observed,unobserved (default both)")
    e.add_argument("--noise-rate", type=number, metavar="HZ",
                   help="rq1 sensor noise as fixes at HZ, held in between (default: every integration step, the paper's)")
    e.add_argument("--fidelity", default="robust", choices=["robust", "mss"],
                   help="closed-loop setting of the test missions; the twins must have been trained on it "
                        "(default robust, as the shipped twins)")
    e.add_argument("--world", default="paper", choices=["paper", "realistic"],
                   help="world of the test missions (default paper); the twins must be of it (the default ones are "
                        "the installed twins of that world)")
    e.add_argument("--profile", default="recommended", choices=PROFILE_CHOICES,
                   help="whose twins: recommended (default) = for each vessel+manoeuvre the installed twin validation "
                        "ranks best; or the installed twins of one profile where there are any, the best ones for the "
                        "rest")
    e.add_argument("--name")
    e.add_argument("--workers", type=int, help="local worker processes (default: CPU count; 1 = in process)")
    e.add_argument("--cluster", metavar="ADDRESS", help="run on an existing Dask scheduler instead")
    e.add_argument("--db", metavar="FILE", help="DuckDB file (default $ODDIT_DB or data/oddit.duckdb)")
    e.set_defaults(func=cmd_experiment)

    r = sub.add_parser("report", help="paper-style tables of a stored experiment")
    r.add_argument("--experiment", type=int, required=True, metavar="ID")
    r.add_argument("--format", default="md", choices=["md", "csv", "latex"])
    r.add_argument("--detector", default="recommended", metavar="NAME",
                   help="whose per-cell tables: recommended (default: each twin's recommended detector, named in every "
                        "row) or a detector's name; every stored detector is in the side-by-side table")
    r.add_argument("--out", metavar="FILE")
    r.add_argument("--db", metavar="FILE")
    r.set_defaults(func=cmd_report)

    q = sub.add_parser("reproduce", help="RQ1-RQ4 end to end with the installed twins, stored and reported")
    q.add_argument("--profile", default="recommended", choices=PROFILE_CHOICES,
                   help="whose twins: recommended (default) = for each vessel+manoeuvre the installed twin validation "
                        "ranks best; or the installed twins of one profile where there are any, the best ones for the "
                        "rest")
    q.add_argument("--world", default="paper", choices=["paper", "realistic"],
                   help="world of the missions (default paper: the paper's tables, its values beside ours); realistic "
                        "needs twins of that world")
    q.add_argument("--vessel", action="append", choices=VESSEL_NAMES,
                   help="repeatable: only these vessels (default all; e.g. where the world's twins are installed)")
    q.add_argument("--small", action="store_true", help="2 test paths per vessel and 1 fault run per angle pair")
    q.add_argument("--modes", default="causal,recorded",
                   help="comma list of causal,recorded,plan (default causal,recorded; plan: the Mariner, container "
                        "and Otter twins, the others in the other modes)")
    q.add_argument("--detectors", help="comma list of detectors and groups (default paper,recommended: the paper's four "
                                       "and each twin's recommended detector; candidates adds every scorer the "
                                       "recommendation chooses among, for the side-by-side table)")
    q.add_argument("--report-detector", default="recommended", metavar="NAME",
                   help="whose per-cell tables the report shows (default recommended: each twin's; or one of --detectors)")
    q.add_argument("--seed", type=int, default=0)
    q.add_argument("--eval-seed", type=int, default=0, metavar="K", help=EVAL_SEED_HELP)
    q.add_argument("--workers", type=int)
    q.add_argument("--out", metavar="FILE", help="report file (default reports/reproduce-ID.md)")
    q.add_argument("--db", metavar="FILE")
    q.set_defaults(func=cmd_reproduce)


def cmd_experiment(a: argparse.Namespace) -> int:
    from .. import validate as V
    from ..eval.experiments import DEFAULT_DETECTORS, ExperimentSpec, run_experiment
    from ..eval.store import Store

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
                values = [float(v) for v in csv_list(a.values)]
            except ValueError:
                raise ConfigError(f"--values must be numbers separated by commas; got {a.values!r}") from None
            sweep = {"vessel": a.vessel[0], "maneuver": a.maneuver, "disturbance": a.disturbance,
                     "parameter": a.sweep_parameter, "values": values, "n_paths": a.n_test}
        spec = ExperimentSpec(a.name or f"{a.plan} {' '.join(a.vessel or ['all'])}", a.plan, tuple(a.vessel or ()),
                              csv_list(a.detectors) or DEFAULT_DETECTORS, csv_list(a.modes) or ("causal",), a.seed,
                              a.n_test, a.zigzag_tests, sweep=sweep, rules=csv_list(a.rules) or ("calibrated", "paper"),
                              per_hour=a.per_hour, currents=csv_list(a.currents) or ("observed", "unobserved"),
                              noise_rate_hz=a.noise_rate, fidelity=a.fidelity, world=a.world,
                              eval_seed=a.eval_seed, twins=_profile_twins(a.profile, a.world))
        spec.validate()
    store = Store(a.db) if a.db else Store()
    bar = progress_bar("missions")
    if spec is None:
        eid = run_experiment(store=store, resume=a.resume, workers=a.workers, cluster=a.cluster, progress=bar)
    else:
        eid = run_experiment(spec, store, workers=a.workers, cluster=a.cluster, progress=bar)
    exp = store.experiment(eid)
    print(f"experiment {eid} ({exp['status']}): {len(store.done_missions(eid))} missions stored in {store.path}")
    return 0


def cmd_report(a: argparse.Namespace) -> int:
    from ..eval.report import render, report_tables
    from ..eval.store import Store

    store = Store(a.db, read_only=True) if a.db else Store(read_only=True)
    exp = store.experiment(a.experiment)
    if not store.done_missions(a.experiment):
        raise DataError(f"experiment {a.experiment} ({exp['name']}, {exp['status']}) has no stored runs yet; "
                        "nothing to report (a sweep that is writing shows its first mission within seconds)")
    text = render(report_tables(store, a.experiment, a.detector), a.format)
    if a.out:
        Path(a.out).parent.mkdir(parents=True, exist_ok=True)
        Path(a.out).write_text(text)
        write_figures(store, a.experiment, Path(a.out).parent / f"{Path(a.out).stem}-figures", a.detector)
    print(text)
    return 0


def _profile_twins(profile: str, world: str = "paper") -> dict[str, str]:
    """An experiment's twins for ``--profile``: none for recommended (each vessel+manoeuvre's best installed
    twin); else that profile's installed twins where there are any, the best installed ones for the rest
    (said on stderr)."""
    from ..twin.installed import profile_twins

    if profile == "recommended":
        return {}
    twins = {k: str(p) for k, p in profile_twins(profile, world=world).items()}
    if not twins:
        raise ConfigError(f"no {profile}-profile twin of the {world} world is installed; train one with `oddit train --profile "
                          f"{profile} --out data/twins/<vessel>-<manoeuvre>-{profile}` (standard: after "
                          "`oddit tune`), or use --profile recommended")
    print(f"{profile} twins: {', '.join(sorted(twins))}; the best installed twins for the rest", file=sys.stderr)
    return twins


def cmd_reproduce(a: argparse.Namespace) -> int:
    """RQ1-RQ4 end to end with the installed twins: one rq4 experiment over every vessel, then the report."""
    from ..detect.registry import RECOMMENDED, canonical, expand
    from ..eval.experiments import DEFAULT_DETECTORS, ExperimentSpec, run_experiment
    from ..eval.report import render, report_tables
    from ..eval.store import Store

    twins = _profile_twins(a.profile, a.world)
    small = {"n_test": 2, "zigzag_tests": 1} if a.small else {}
    spec = ExperimentSpec("reproduce" + (f" ({a.profile})" if a.profile != "recommended" else "")
                          + (f" ({a.world} world)" if a.world != "paper" else "")
                          + (f" (evaluation seed {a.eval_seed})" if a.eval_seed else "")
                          + (" (small)" if a.small else ""), "rq4", modes=csv_list(a.modes),
                          detectors=csv_list(a.detectors) or DEFAULT_DETECTORS, seed=a.seed, twins=twins,
                          world=a.world, eval_seed=a.eval_seed, vessels=tuple(a.vessel or ()), **small)
    spec.validate()                           # a bad --modes fails before the database is opened
    if a.report_detector != RECOMMENDED and canonical(a.report_detector) not in expand(spec.detectors, RECOMMENDED):
        raise ConfigError(f"--report-detector {a.report_detector} is not among the detectors scored "
                          f"({', '.join(spec.detectors)}); add it to --detectors")
    store = Store(a.db) if a.db else Store()
    eid = run_experiment(spec, store, workers=a.workers, progress=progress_bar("missions"))
    out = Path(a.out or f"reports/reproduce-{eid}.md")
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(render(report_tables(store, eid, a.report_detector)))
    figures = write_figures(store, eid, out.parent / f"{out.stem}-figures", a.report_detector)
    print(f"experiment {eid}: report written to {out}; {len(figures)} figures in {out.parent / (out.stem + '-figures')}")
    return 0


def write_figures(store, experiment_id: int, folder: Path, detector: str = "recommended") -> list[Path]:
    """The paper-style boxplots of an experiment's ``detector`` (``recommended``: each twin's) as HTML (and
    PNG where kaleido is installed); every title names the detector."""
    from ..eval.plots import metric_boxplot
    from ..eval.report import run_table, runs_of

    runs, who = runs_of(run_table(store, experiment_id), detector)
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
                fig = metric_boxplot(gm, metric, title=f"{dist}: {metric} of {who} per test mission ({mode} future "
                                                       "controls" + (f", {rules[0]} rule)" if rules else ")"))
                path = folder / f"{dist}-{metric}-{mode}.html"
                fig.write_html(path, include_plotlyjs="cdn")
                written.append(path)
                try:
                    fig.write_image(path.with_suffix(".png"))
                    written.append(path.with_suffix(".png"))
                except (ImportError, ValueError, RuntimeError):
                    pass           # kaleido not installed: HTML only
    return written
