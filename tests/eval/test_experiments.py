"""Experiments end to end into temporary DuckDB files: tasks, cancel/resume, kill/resume, Dask, report, CLI."""
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from oddit.detect.recommend import recommended_twin
from oddit.errors import ConfigError
from oddit.eval.experiments import ExperimentSpec, plan_tasks, run_experiment
from oddit.eval.report import render, report_tables
from oddit.eval.store import Store

ROOT = Path(__file__).resolve().parents[2]
SWEEP = {"vessel": "otter", "maneuver": "waypoint", "disturbance": "current", "parameter": "magnitude",
         "values": [0.6, 0.8, 1.0], "n_paths": 1}


def _spec(**kw):
    return ExperimentSpec("t", "sweep", detectors=("oddit", "reactive"), sweep=SWEEP, **kw)


def test_plan_tasks_are_deterministic_and_complete():
    a = plan_tasks(ExperimentSpec("a", "rq1", vessels=("otter",), n_test=2))
    assert len(a) == 14 and a == plan_tasks(ExperimentSpec("a", "rq1", vessels=("otter",), n_test=2))
    assert sorted({t.magnitude for t in a}) == [2, 3, 4, 5, 6, 7, 8]
    rq4 = plan_tasks(ExperimentSpec("b", "rq4", vessels=("remus100",), n_test=1, zigzag_tests=1))
    assert {t.plan for t in rq4} == {"rq1", "rq2", "rq3"} and len(rq4) == 7 + 12 + 2      # rq3 per current variant
    assert {(t.current, t.twin.split("/")[-1]) for t in rq4 if t.plan == "rq3"} == {   # the best installed twins
        ("observed", recommended_twin("remus100-waypoint").name),
        ("unobserved", recommended_twin("remus100-waypoint-unobserved").name)}
    assert ExperimentSpec("d", "rq1").detectors == ("paper", "recommended")          # the default
    assert [t.magnitude for t in plan_tasks(_spec())] == [0.6, 0.8, 1.0]
    with pytest.raises(ConfigError, match="its base 'lof' is no scorer.*oddit, dtm-r, dtm-e, reactive"):
        plan_tasks(ExperimentSpec("c", "rq1", detectors=("lof",)))
    with pytest.raises(ConfigError, match="rq1, rq2, rq3, rq4, sweep"):
        plan_tasks(ExperimentSpec("c", "rq9"))


def test_an_evaluation_seed_draws_other_test_missions_for_the_same_cells():
    base = plan_tasks(ExperimentSpec("a", "rq1", vessels=("otter",), n_test=2))
    other = plan_tasks(ExperimentSpec("a", "rq1", vessels=("otter",), n_test=2, eval_seed=1))
    assert len(other) == len(base) and [t.twin for t in other] == [t.twin for t in base]
    assert [t.scenario["disturbance"] for t in other] == [t.scenario["disturbance"] for t in base]
    assert not {t.scenario["seed"] for t in other} & {t.scenario["seed"] for t in base}
    with pytest.raises(ConfigError, match="eval_seed"):
        ExperimentSpec("a", "rq1", eval_seed=-2).validate()


def test_a_cancelled_process_pool_stops_without_waiting_for_its_queue(tmp_path):
    """Two worker processes, six missions: a Cancel after the first is stored stops the sweep (the
    missions still queued are never run, the one running is dropped), marks it cancelled at once, and
    a resume stores the rest, each mission once."""
    sweep = {**SWEEP, "values": [0.6, 0.7, 0.8, 0.9, 1.0, 1.1]}
    spec = ExperimentSpec("t", "sweep", detectors=("oddit",), sweep=sweep)
    store = Store(tmp_path / "x.duckdb")
    cancel = threading.Event()
    eid = run_experiment(spec, store, workers=2, cancel=cancel,
                         progress=lambda done, total: cancel.set() if done >= 1 else None)
    done = store.done_missions(eid)
    assert store.experiment(eid)["status"] == "cancelled" and 1 <= len(done) < 6
    run_experiment(store=store, resume=eid, workers=1)
    runs = store.runs(experiment_id=eid)
    assert store.experiment(eid)["status"] == "done" and sorted(runs.mission.unique()) == list(range(6))
    assert len(runs) == 6 * 2                                                          # 1 detector x 2 rules, once


def test_cancel_then_resume_loses_and_repeats_nothing(tmp_path):
    store = Store(tmp_path / "x.duckdb")
    cancel = threading.Event()
    eid = run_experiment(_spec(), store, workers=1, cancel=cancel,
                         progress=lambda done, total: cancel.set() if done >= 1 else None)
    assert store.experiment(eid)["status"] == "cancelled" and store.done_missions(eid) == {0}
    first = store.runs(experiment_id=eid)[["run_id", "started"]]
    run_experiment(store=store, resume=eid, workers=1)
    runs = store.runs(experiment_id=eid)
    assert store.experiment(eid)["status"] == "done"
    assert sorted(runs.mission.unique()) == [0, 1, 2] and len(runs) == 3 * 2 * 2      # 2 detectors x 2 rules
    assert set(runs["rule"]) == {"calibrated", "paper"}
    assert runs.merge(first, on="run_id")["started_x"].equals(runs.merge(first, on="run_id")["started_y"])
    tables = report_tables(store, eid, "oddit")
    rq3 = next(t for name, t in tables.items() if name.startswith("RQ3 ocean current, oddit"))
    # the default, each twin's recommended detector: none was scored here, so the paper's ODDIT, said so
    assert any("oddit (no run here is of a recommended detector)" in name for name in report_tables(store, eid))
    assert {"lead_median", "lead_n", "lead_before_arrival_median", "lead_before_arrival_n",
            "lead_beyond_onset_alarm_median", "warned_before_arrival", "rule", "current", "detector",
            "clean_hours"} <= set(rq3.columns) and set(rq3["detector"]) == {"oddit"}
    assert list(rq3["rule"].astype(str)) == ["calibrated", "paper"]                   # the headline first
    assert "| mode | rule |" in render(tables)
    # the rules differ only in their decisions: the same raw scores, so the same AUROC
    wide = runs.pivot_table(index=["mission", "detector"], columns="rule", values="run_id", aggfunc="first")
    m = store.metrics(experiment_id=eid).pivot_table(index="run_id", columns="name", values="value")
    assert (m.loc[wide["calibrated"], "auroc"].to_numpy() == m.loc[wide["paper"], "auroc"].to_numpy()).all()
    from oddit.cli.experiment import write_figures
    figs = write_figures(store, eid, tmp_path / "figs", "oddit")
    assert any(f.name == "current-auroc-causal.html" for f in figs)


def test_killed_sweep_resumes(tmp_path):
    db = tmp_path / "k.duckdb"
    cmd = [sys.executable, "-m", "oddit", "experiment", "--plan", "sweep", "--vessel", "otter", "--disturbance",
           "current", "--sweep-parameter", "magnitude", "--values", "0.6,0.8,1.0", "--n-test", "1",
           "--detectors", "oddit,reactive", "--workers", "1", "--db", str(db)]
    proc = subprocess.Popen(cmd, cwd=ROOT, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True)
    buf = ""
    deadline = time.time() + 300
    while "1/3" not in buf and time.time() < deadline:
        buf += proc.stderr.read(1) or ""
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert "1/3" in buf
    store = Store(db)
    done = store.done_missions(1)
    assert 1 <= len(done) < 3
    run_experiment(store=store, resume=1, workers=1)
    assert store.done_missions(1) == {0, 1, 2} and len(store.runs(experiment_id=1)) == 12     # x 2 rules


def test_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    spec = ExperimentSpec("d", "sweep", detectors=("oddit",), sweep={**SWEEP, "values": [0.7]})
    with distributed.LocalCluster(n_workers=1, processes=False, dashboard_address=None) as cluster:
        eid = run_experiment(spec, Store(tmp_path / "d.duckdb"), cluster=cluster.scheduler_address)
    assert Store(tmp_path / "d.duckdb").done_missions(eid) == {0}


def test_cli_errors(tmp_path):
    r = subprocess.run([sys.executable, "-m", "oddit", "experiment", "--db", str(tmp_path / "e.duckdb")], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 2 and "--plan" in r.stderr and "Traceback" not in r.stderr
    r = subprocess.run([sys.executable, "-m", "oddit", "report", "--experiment", "7", "--db",
                        str(tmp_path / "e.duckdb")], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 2 and "no results database at" in r.stderr and not (tmp_path / "e.duckdb").exists()
    Store(tmp_path / "e.duckdb").create_experiment("one")
    r = subprocess.run([sys.executable, "-m", "oddit", "report", "--experiment", "7", "--db",
                        str(tmp_path / "e.duckdb")], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 2 and "no experiment with experiment_id 7" in r.stderr


def test_a_twin_of_the_other_fidelity_is_refused_before_anything_is_stored(tmp_path):
    store = Store(tmp_path / "f.duckdb")
    spec = _spec(fidelity="mss")             # the shipped otter twin was trained on robust missions
    assert {Path(t.twin).name for t in plan_tasks(spec)} == {recommended_twin("otter-waypoint").name}
    assert all(t.scenario["fidelity"] == "mss" for t in plan_tasks(spec))
    with pytest.raises(ConfigError, match="trained on 'robust'-fidelity missions.*--fidelity mss"):
        run_experiment(spec, store, workers=1)
    assert store.experiments().empty
    with pytest.raises(ConfigError, match="expected one of robust, mss"):
        plan_tasks(_spec(fidelity="octave"))


def test_a_twin_of_the_other_world_is_refused_before_anything_is_stored(tmp_path):
    store = Store(tmp_path / "w.duckdb")
    paper_twin = str(recommended_twin("otter-waypoint"))              # a twin of the paper world
    spec = _spec(world="realistic", twins={"otter-waypoint": paper_twin})
    assert all(t.scenario["world"] == "realistic" for t in plan_tasks(spec))
    with pytest.raises(ConfigError, match="is of the paper world but the experiment runs realistic missions"):
        run_experiment(spec, store, workers=1)
    assert store.experiments().empty
    with pytest.raises(ConfigError, match="unknown world 'moon'"):
        plan_tasks(_spec(world="moon"))
    stuck = {"vessel": "mariner", "maneuver": "zigzag", "disturbance": "rudder-stuck", "values": [300, 500],
             "n_paths": 1}
    with pytest.raises(ConfigError, match="rudder-stuck has no magnitude to sweep: sweep its onset.*rudder-offset"):
        plan_tasks(ExperimentSpec("s", "sweep", world="realistic", sweep={**stuck, "parameter": "magnitude"}))
    tasks = plan_tasks(ExperimentSpec("s", "sweep", world="realistic", sweep={**stuck, "parameter": "onset"}))
    assert [t.scenario["disturbance"]["onset"] for t in tasks] == [300, 500]
    assert {t.scenario["disturbance"]["kind"] for t in tasks} == {"rudder-stuck"}


def test_readers_take_turns_with_a_sweep_writing_in_another_process(tmp_path):
    """While `oddit experiment` writes, a read-only Store (what `oddit report` opens) still opens and
    reads the experiment's progress: the writer holds the file only per operation, readers wait."""
    from oddit.errors import DataError

    db = tmp_path / "w.duckdb"
    cmd = [sys.executable, "-m", "oddit", "experiment", "--plan", "sweep", "--vessel", "otter", "--disturbance",
           "current", "--sweep-parameter", "magnitude", "--values", "0.6,0.8,1.0", "--n-test", "1",
           "--detectors", "oddit,reactive", "--workers", "1", "--db", str(db)]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    seen, deadline = [], time.time() + 600
    try:
        while proc.poll() is None and time.time() < deadline:
            if db.exists():
                try:
                    exps = Store(db, read_only=True).experiments()
                except DataError as e:                  # only before the writer's first commit
                    assert "empty DuckDB file" in str(e) or "schema version 0" in str(e), e
                    continue
                if len(exps):
                    seen.append((int(exps["n_missions"].iloc[0]), exps["status"].iloc[0]))
            time.sleep(0.2)
        assert proc.wait(timeout=600) == 0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert seen, "no read succeeded while the sweep was writing"
    assert [n for n, _ in seen] == sorted(n for n, _ in seen) and {s for _, s in seen} <= {"running", "done"}
    r = subprocess.run([sys.executable, "-m", "oddit", "report", "--experiment", "1", "--db", str(db)], cwd=ROOT,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and "| auroc" in r.stdout, r.stderr


def test_an_experiment_that_fails_is_marked_failed(tmp_path):
    broken = tmp_path / "twin"
    broken.mkdir()
    (broken / "manifest.json").write_text("{ not json")
    store = Store(tmp_path / "f.duckdb")
    with pytest.raises(Exception, match="corrupted manifest.json"):
        run_experiment(_spec(twins={"otter-waypoint": str(broken)}), store, workers=1)
    assert store.experiments()["status"].tolist() == ["failed"]


def test_a_dead_cluster_address_is_a_clear_error_and_a_failed_experiment(tmp_path, monkeypatch):
    pytest.importorskip("distributed")
    import oddit.eval.experiments as E

    monkeypatch.setattr(E, "DASK_TIMEOUT_S", 2)
    store = Store(tmp_path / "c.duckdb")
    with pytest.raises(ConfigError, match="cannot reach the Dask scheduler at 'tcp://127.0.0.1:9'.*drop --cluster"):
        run_experiment(_spec(), store, cluster="tcp://127.0.0.1:9")
    assert store.experiments()["status"].tolist() == ["failed"]


def test_plan_mode_applies_to_the_pilots_that_run_it(caplog):
    from oddit.errors import ConfigError
    from oddit.eval.experiments import ExperimentSpec, modes_for, plan_tasks

    assert modes_for(("causal", "plan"), "otter", "waypoint") == ("causal", "plan")
    assert modes_for(("causal", "plan"), "remus100", "waypoint") == ("causal",)
    with pytest.raises(ConfigError, match="plan mode is not available for the remus100 waypoint pilot"):
        plan_tasks(ExperimentSpec("x", "rq1", ("remus100",), modes=("plan",), n_test=1))
    with caplog.at_level("WARNING"):
        tasks = plan_tasks(ExperimentSpec("x", "rq1", ("otter", "remus100"), modes=("causal", "plan"), n_test=1))
    assert {t.scenario["vessel"] for t in tasks} == {"otter", "remus100"}
    assert "remus100 waypoint runs are scored in the other modes only" in caplog.text


def test_our_scorer_runs_beside_oddit_with_its_kept_statistics(tmp_path, monkeypatch):
    """oddit-norm in an experiment: its normal statistics are fitted once on the twin's training plan,
    kept beside the twin, and its stored AUROC is that of the detector fitted directly on that plan."""
    import json
    import shutil

    from oddit.detect.calibration import CALIBRATION_FILE
    from oddit.detect.detector import make_detector
    from oddit.eval import metrics as M
    from oddit.sim.scenario import Scenario, make_plan
    from oddit.sim.simulate import simulate
    from oddit.twin import DigitalTwin
    from oddit.twin.installed import twins_dir

    folder = tmp_path / "otter-waypoint"
    shutil.copytree(twins_dir() / "otter-waypoint-quick", folder)
    (folder / CALIBRATION_FILE).unlink()                    # fitted here, on a small plan
    small = make_plan("rq1", "otter", seed=0, n_train=3, n_val=1, n_val_normal=3, duration=900.0)
    monkeypatch.setattr("oddit.eval.missions._plan", lambda twin, seed: small)
    sweep = {**SWEEP, "values": [1.0]}
    spec = ExperimentSpec("norm", "sweep", detectors=("oddit", "oddit-norm", "oddit-norm+pos"), sweep=sweep,
                          twins={"otter-waypoint": str(folder)})
    store = Store(tmp_path / "x.duckdb")
    eid = run_experiment(spec, store, workers=1)
    runs = store.runs(experiment_id=eid)
    assert sorted(set(zip(runs.detector, runs.rule))) == [
        ("oddit", "calibrated"), ("oddit", "paper"), ("oddit-norm", "calibrated"), ("oddit-norm", "paper"),
        ("oddit-norm+pos", "calibrated"), ("oddit-norm+pos", "paper")]
    kept = json.loads((folder / CALIBRATION_FILE).read_text())["scorers"]["causal"]
    assert {"oddit-norm", "oddit-norm+pos"} <= set(kept) and kept["oddit-norm+pos"]["position_scale"] >= 0.1
    twin = DigitalTwin.load(folder)
    mission = simulate([Scenario.from_dict(json.loads(runs.scenario.iat[0]))])
    got = store.metrics(experiment_id=eid)
    for name in ("oddit-norm", "oddit-norm+pos"):
        direct = make_detector(name, twin, "causal").fit(simulate(small.train))
        s = direct.scorer.score(mission)
        want = M.auroc(s["ood"].to_numpy(), s["score"].to_numpy())
        stored = got[(got.detector == name) & (got.name == "auroc")]["value"]
        assert len(stored) == 2 and np.allclose(stored, want, rtol=1e-6), name
        assert name in render(report_tables(store, eid, name))


def test_an_experiment_gives_the_steering_check_each_missions_plan(tmp_path, monkeypatch, caplog):
    """oddit-norm+steer in an experiment: scored with the mission's own scenario (the pilot it
    replays), it warns of a rudder fault one second after it; a twin whose pilot it cannot replay
    scores the experiment's other detectors only."""
    import shutil

    from oddit.detect.calibration import CALIBRATION_FILE
    from oddit.detect.registry import applicable
    from oddit.sim.scenario import make_plan
    from oddit.twin.installed import twins_dir

    folder = tmp_path / "mariner-zigzag"
    shutil.copytree(twins_dir() / "mariner-zigzag-quick", folder)
    (folder / CALIBRATION_FILE).unlink()                    # fitted here, on a small plan
    import oddit.eval.missions as missions

    small = make_plan("rq2", "mariner", seed=0, duration=700.0, zigzag_runs=1, zigzag_val=1, zigzag_tests=1)
    own = missions._plan                                     # the small plan is the Mariner twin's alone
    monkeypatch.setattr("oddit.eval.missions._plan", lambda twin, seed: small if twin.vessel == "mariner" else own(twin, seed))
    sweep = {"vessel": "mariner", "maneuver": "zigzag", "disturbance": "actuator", "parameter": "magnitude",
             "values": [45.0], "n_paths": 1}
    spec = ExperimentSpec("steer", "sweep", detectors=("oddit", "oddit-norm+steer"), sweep=sweep, rules=("paper",),
                          twins={"mariner-zigzag": str(folder)})
    store = Store(tmp_path / "x.duckdb")
    eid = run_experiment(spec, store, workers=1)
    got = store.metrics(experiment_id=eid)
    delay = got[(got.detector == "oddit-norm+steer") & (got.name == "delay")]["value"]
    assert len(delay) == 1 and delay.iat[0] <= 1.0                        # seconds after the onset
    assert applicable(spec.detectors, "remus100", "waypoint") == ("oddit",)
    auv_sweep = {**sweep, "vessel": "remus100", "maneuver": "waypoint"}
    with pytest.raises(ConfigError, match="oddit-norm\\+steer replay the vessel's pilot.*runs for mariner waypoint, "
                                          "mariner zigzag, container zigzag, remus100 zigzag; the remus100 waypoint "
                                          "runs would have no detector: add one without the steering check"):
        plan_tasks(ExperimentSpec("x", "sweep", detectors=("oddit-norm+steer",), sweep=auv_sweep))
    auv = tmp_path / "remus100-waypoint"
    shutil.copytree(twins_dir() / "remus100-waypoint-quick", auv)
    with caplog.at_level("WARNING"):
        eid = run_experiment(ExperimentSpec("auv", "sweep", detectors=spec.detectors, rules=("paper",),
                                            sweep=auv_sweep, twins={"remus100-waypoint": str(auv)}), store, workers=1)
    assert set(store.runs(experiment_id=eid).detector) == {"oddit"}
    assert "the remus100 waypoint runs are scored by the other detectors only" in caplog.text


def test_a_worker_process_keeps_blas_to_one_thread():
    """The pool already fills the cores: a worker's BLAS threads beside it made experiments 4x slower."""
    code = ("from threadpoolctl import threadpool_info; from oddit.eval.experiments import _init_worker; "
            "from oddit.twin import inference; _init_worker(); "
            "print(inference._threads, sorted({i['num_threads'] for i in threadpool_info() if i['user_api'] == 'blas'}))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["1", "[1]"], out.stdout
