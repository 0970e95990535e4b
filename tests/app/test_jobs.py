"""Background jobs of the app (experiments and training in threads) on real files under tmp_path."""
import time

import pytest

from oddit.detect import registry as R
from oddit.detect.calibration import read_file
from oddit.errors import DataError
from oddit.eval.experiments import ExperimentSpec
from oddit.app.jobs import JobManager
from oddit.eval.store import Store
from oddit.twin import DigitalTwin

SWEEP = {"vessel": "otter", "maneuver": "waypoint", "disturbance": "current", "parameter": "magnitude",
         "values": [0.6, 1.0], "n_paths": 1}


def _wait(job, timeout=300.0):
    deadline = time.monotonic() + timeout
    while job.running and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not job.running, f"job {job.label} still running after {timeout} s"


def test_experiment_job_runs_in_background_then_resumes_after_cancel(tmp_path):
    store = Store(tmp_path / "jobs.duckdb")
    jm = JobManager(store, workers=1)
    spec = ExperimentSpec("from the app", "sweep", detectors=("oddit", "reactive"), sweep=SWEEP)
    job = jm.start_experiment(spec)
    assert job.running and isinstance(job.result, int)             # the experiment id is known at once
    assert store.experiment(job.result)["name"] == "from the app"  # readable while the job writes
    job.cancel()
    assert job.state == "cancelling…" or job.status == "cancelled"   # said at once, until the mission in progress ends
    _wait(job)
    assert job.status == "cancelled" and job.error is None and job.state == "cancelled"
    done_first = store.done_missions(job.result)
    assert len(done_first) < 2
    again = jm.start_experiment(resume=job.result)
    _wait(again)
    assert again.status == "done" and again.fraction == 1.0 and again.result == job.result
    assert store.done_missions(job.result) == {0, 1} and len(store.runs(experiment_id=job.result)) == 8   # x 2 rules
    assert [j.id for j in jm.jobs()] == [again.id, job.id]          # newest first
    with pytest.raises(DataError, match="no experiment with experiment_id 99"):
        jm.start_experiment(resume=99)
    store.close()


def test_training_job_saves_a_twin_and_cancel_saves_nothing(tmp_path):
    jm = JobManager(Store(tmp_path / "t.duckdb"))
    job = jm.start_training("otter", "waypoint", tmp_path / "otter-test", profile="test", seed=1)
    _wait(job)
    assert job.status == "done", job.error
    twin = DigitalTwin.load(job.result)
    assert twin.vessel == "otter" and twin.manifest()["profile"]["name"] == "test" and job.done == job.total > 0
    # the job calibrated it: its decisions and its recommended detector, among the otter waypoint candidates
    saved = read_file(job.result)
    assert saved.get("calibrated_1_per_hour", {}).get("causal") and saved["recommended"]["detector"] in \
        R.applicable(R.CANDIDATES, "otter", "waypoint")

    stopped = jm.start_training("otter", "waypoint", tmp_path / "never", profile="test", seed=2)
    stopped.cancel()
    _wait(stopped)
    assert stopped.status == "cancelled" and not (tmp_path / "never" / "manifest.json").exists()

    bad = jm.start_training("otter", "zigzag", tmp_path / "bad", profile="test")
    _wait(bad)
    assert bad.status == "failed" and "does not support maneuver 'zigzag'" in bad.error
