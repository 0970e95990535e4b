"""The command line, run as a user would: ``python -m oddit ...`` in a subprocess."""
from __future__ import annotations

import argparse
import json
import re
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from oddit.sim.scenario import Scenario, make_plan
from oddit.detect.decision import AlarmLogic
from oddit.detect.recommend import resolve_twin
from oddit.vessels import VESSELS, get_vessel

ROOT = Path(__file__).parents[1]


def oddit(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "oddit", *map(str, args)], cwd=ROOT, capture_output=True,
                          text=True, timeout=timeout)


def canonical_columns(vessel: str) -> list[str]:
    v = get_vessel(vessel)
    return ["mission", "t", *v.outputs, *(("Vc", "beta_c") if v.supports_current else ()), "ood", "wp",
            *(f"{c}_meas" for c in ("x", "y", "z") if c in v.outputs), "disturbance", "world"]


# ---------------------------------------------------------------- simulate
def test_simulate_writes_csv(tmp_path):
    out = tmp_path / "sub" / "mariner.csv"
    r = oddit("simulate", "--vessel", "mariner", "--maneuver", "zigzag", "--rudder", "20", "--duration", "100",
              "--out", out)
    assert r.returncode == 0, r.stderr
    df = pd.read_csv(out)
    assert list(df.columns) == canonical_columns("mariner")
    assert len(df) == 101 and df["t"].iloc[-1] == 100.0
    assert df["delta_r"].abs().max() == pytest.approx(math.radians(20.0), abs=1e-3)
    assert not list(tmp_path.glob("sub/*.part"))


@pytest.mark.parametrize("vessel,maneuver,kind,extra", [
    ("otter", "waypoint", "current", {"vc_noise": 0.02}), ("remus100", "waypoint", "sensor", {}),
    ("mariner", "zigzag", "actuator", {}), ("npsauv", "waypoint", "none", {}),
    ("otter", "waypoint", "thruster", {"world": "realistic"}), ("mariner", "zigzag", "rudder-stuck", {"world": "realistic"})])
def test_simulate_csv_is_what_pandas_writes(vessel, maneuver, kind, extra, tmp_path):
    """The CLI writes a mission's CSV without pandas; the bytes are pandas' to_csv of simulate()."""
    from oddit.cli.simulate import write_missions_csv as _write_missions_csv
    from oddit.sim.scenario import Disturbance
    from oddit.sim.simulate import simulate, simulate_arrays

    mag = {"sensor": 5.0, "actuator": math.radians(45.0), "current": 0.65, "none": 0.0, "thruster": 0.5,
           "rudder-stuck": 0.0}[kind]
    sc = Scenario(vessel, maneuver, duration=400.0, seed=3, disturbance=Disturbance(kind, mag, onset=150.0), **extra)
    _write_missions_csv(simulate_arrays([sc]), str(tmp_path / "m.csv"))
    assert (tmp_path / "m.csv").read_text() == simulate([sc]).to_csv(index=False)


def test_simulate_writes_parquet_with_disturbance(tmp_path):
    out = tmp_path / "otter.parquet"
    r = oddit("simulate", "--vessel", "otter", "--maneuver", "waypoint", "--duration", "300", "--disturbance",
              "current", "--onset", "100", "--seed", "2", "--out", out)
    assert r.returncode == 0, r.stderr
    df = pd.read_parquet(out)
    assert list(df.columns) == canonical_columns("otter")
    assert df["t"].iloc[-1] == 300.0
    win = (df["t"] >= 100) & (df["t"] < 220)
    assert (df.loc[win, "ood"] == 1).all() and (df.loc[~win, "ood"] == 0).all()
    # the measured current: true 0.65 / 0.5 m/s plus 0.004 m/s noise (within 6 sigma)
    assert (abs(df.loc[win, "Vc"] - 0.65) < 0.024).all() and (abs(df.loc[~win, "Vc"] - 0.5) < 0.024).all()


def test_simulate_open_loop_from_controls_file(tmp_path):
    controls = tmp_path / "controls.csv"
    pd.DataFrame({"t": [0.0, 20.0, 60.0], "delta_r": [0.0, 0.1, 0.1], "n": [1300.0, 1300.0, 1300.0]}).to_csv(
        controls, index=False)
    out = tmp_path / "remus.csv"
    r = oddit("simulate", "--vessel", "remus100", "--controls", controls, "--initial", "u=1.5,z=10", "--out", out)
    assert r.returncode == 0, r.stderr
    df = pd.read_csv(out)
    assert list(df.columns) == ["t", *get_vessel("remus100").outputs, "Vc", "beta_c"]
    assert len(df) == 61 and df["t"].iloc[-1] == 60.0  # duration = end of the file
    assert df.loc[0, "u"] == 1.5 and df.loc[0, "z"] == 10.0
    assert (df.loc[df["t"] < 20, "delta_r"] == 0).all() and (df.loc[df["t"] >= 20, "delta_r"] == 0.1).all()
    assert (df["delta_s"] == 0).all()  # a control missing from the file holds its initial value
    assert df["r"].iloc[-1] > 0.05  # positive rudder, positive yaw rate


# ---------------------------------------------------------------- bad requests
def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


BAD = {
    "current on the mariner": (
        ["--vessel", "mariner", "--maneuver", "zigzag", "--disturbance", "current"],
        ["'mariner'", "current", "npsauv, otter, remus100"]),
    "zigzag on the otter": (
        ["--vessel", "otter", "--maneuver", "zigzag"],
        ["'otter'", "'zigzag'", "expected one of waypoint"]),
    "unknown vessel": (
        ["--vessel", "oter", "--maneuver", "waypoint"],
        ["--vessel", "'oter'", *[f"'{v}'" for v in sorted(VESSELS)]]),
    "negative duration": (
        ["--vessel", "otter", "--maneuver", "waypoint", "--duration", "-5"],
        ["--duration must be in (0, 86400] s", "-5"]),
    "onset after the end": (
        ["--vessel", "otter", "--maneuver", "waypoint", "--duration", "100", "--disturbance", "sensor",
         "--onset", "500"],
        ["500 s + 120 s", "time limit of 100 s", "valid onsets are 0 to -20 s"]),
    "window past the time limit": (
        ["--vessel", "remus100", "--maneuver", "zigzag", "--duration", "600", "--disturbance", "actuator",
         "--magnitude", "45", "--onset", "500"],
        ["500 s + 120 s", "time limit of 600 s", "valid onsets are 0 to 480 s"]),
    "controls without t": (
        ["--vessel", "remus100", "--controls", "{dir}/no_t.csv"],
        ["'t'", "delta_r, delta_s, n"]),
    "controls not numeric": (
        ["--vessel", "remus100", "--controls", "{dir}/text.csv"],
        ["delta_r", "numeric"]),
    "vertical current on a surface vessel": (
        ["--vessel", "otter", "--maneuver", "waypoint", "--vertical-current", "0.1"],
        ["sails on the surface", "npsauv, remus100"]),
    "vertical current out of range": (
        ["--vessel", "remus100", "--maneuver", "waypoint", "--vertical-current", "3"],
        ["vertical current in m/s within +-1"]),
    "fidelity in open loop": (
        ["--vessel", "remus100", "--controls", "{dir}/no_t.csv", "--fidelity", "mss"],
        ["closed-loop settings", "no autopilot"]),
    "sail on a zigzag": (
        ["--vessel", "remus100", "--maneuver", "zigzag", "--sail-on"],
        ["--sail-on is for waypoint missions"]),
    "noise rate in the realistic world": (
        ["--vessel", "otter", "--maneuver", "waypoint", "--world", "realistic", "--disturbance", "sensor",
         "--noise-rate", "1"],
        ["--noise-rate", "--world paper"]),
    "magnitude of a kind that takes none": (
        ["--vessel", "mariner", "--maneuver", "zigzag", "--disturbance", "rudder-stuck", "--magnitude", "3"],
        ["rudder-stuck takes no --magnitude"]),
    "unknown disturbance": (
        ["--vessel", "mariner", "--maneuver", "zigzag", "--disturbance", "rudder-jam"],
        ["invalid choice: 'rudder-jam'", "rudder-stuck"]),
    "vc noise in the realistic world": (
        ["--vessel", "otter", "--maneuver", "waypoint", "--world", "realistic", "--vc-noise", "0.01"],
        ["--vc-noise is the paper world's"]),
    "waves in the paper world": (
        ["--vessel", "otter", "--maneuver", "waypoint", "--waves"],
        ["waves are an option of the realistic world's surface vessels", "mariner, container, otter"]),
    "waves on an AUV": (
        ["--vessel", "remus100", "--maneuver", "waypoint", "--world", "realistic", "--waves"],
        ["waves are an option of the realistic world's surface vessels", "'remus100'"]),
}


def test_simulate_realistic_world_and_its_kinds(tmp_path):
    out = tmp_path / "real.csv"
    r = oddit("simulate", "--vessel", "mariner", "--maneuver", "zigzag", "--world", "realistic", "--disturbance",
              "rudder-offset", "--magnitude", "5", "--onset", "100", "--duration", "300", "--out", out)
    assert r.returncode == 0, r.stderr
    df = pd.read_csv(out)
    assert set(df["world"]) == {"realistic"} and set(df["disturbance"]) == {"rudder-offset"}
    assert {"u_true", "psi_true", "delta_r_true"} <= set(df.columns)
    h = oddit("simulate", "--help")
    for kind in ("sensor", "gnss-jump", "gnss-freeze", "gnss-drift", "rudder-stuck", "rudder-rate", "rudder-offset",
                 "thruster", "current", "actuator"):
        assert f"{kind}:" in " ".join(h.stdout.split()), kind


def test_simulate_mss_fidelity_sails_on(tmp_path):
    out, robust = tmp_path / "mss.csv", tmp_path / "robust.csv"
    r = oddit("simulate", "--vessel", "npsauv", "--maneuver", "waypoint", "--fidelity", "mss", "--sail-on",
              "--duration", "80", "--out", out)
    assert r.returncode == 0, r.stderr
    oddit("simulate", "--vessel", "npsauv", "--maneuver", "waypoint", "--duration", "80", "--out", robust)
    mss, rob = pd.read_csv(out), pd.read_csv(robust)
    assert len(mss) == 81
    # MSS's propeller start: the actual shaft speed + 1 rpm reaches 1300 only after about 38 s
    assert mss.loc[mss.t == 20, "n"].item() < 1200 < rob.loc[rob.t == 20, "n"].item()


@pytest.mark.parametrize("case", list(BAD))
def test_bad_request_exits_2_with_message(case, tmp_path):
    _write(tmp_path / "no_t.csv", "time,delta_r,n\n0,0,1300\n10,0.1,1300\n")
    _write(tmp_path / "text.csv", "t,delta_r\n0,zero\n10,ten\n")
    args, needles = BAD[case]
    out = tmp_path / "out.csv"
    r = oddit("simulate", *[a.format(dir=tmp_path) for a in args], "--out", out)
    assert r.returncode == 2, (r.stdout, r.stderr)
    assert "Traceback" not in r.stderr + r.stdout
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("oddit simulate: error:"), r.stderr
    for needle in needles:
        assert needle in last, (needle, last)
    assert not out.exists()


# ---------------------------------------------------------------- dataset
def test_dataset_rq1_otter(tmp_path):
    out = tmp_path / "ds"
    r = oddit("dataset", "--plan", "rq1", "--vessel", "otter", "--n-train", "1", "--n-test", "1", "--n-val", "2",
              "--n-val-normal", "2", "--seed", "3", "--out", out)
    assert r.returncode == 0, r.stderr
    train, test = pd.read_parquet(out / "train.parquet"), pd.read_parquet(out / "test.parquet")
    manifest = json.loads((out / "manifest.json").read_text())
    assert (manifest["plan"], manifest["vessel"], manifest["seed"], manifest["fidelity"]) == ("rq1", "otter", 3, "robust")
    assert manifest["world"] == "paper"
    assert len(manifest["train"]) == 1 and len(manifest["test"]) == 7

    plan = make_plan("rq1", "otter", seed=3, n_train=1, n_test=1, n_val=2, n_val_normal=2)
    assert [Scenario.from_dict(d) for d in manifest["train"]] == plan.train
    assert [Scenario.from_dict(d) for d in manifest["test"]] == plan.test
    assert [Scenario.from_dict(d) for d in manifest["validation"]] == plan.validation
    val = pd.read_parquet(out / "validation.parquet")
    assert sorted(val.groupby("mission")["disturbance"].first()) == ["none", "none", "sensor", "sensor"]

    for df in (train, test):
        assert list(df.columns) == canonical_columns("otter")
    assert set(train["mission"]) == {0} and set(train["disturbance"]) == {"none"} and train["ood"].sum() == 0
    assert set(test["mission"]) == set(range(7)) and set(test["disturbance"]) == {"sensor"}
    for i, sc in enumerate(plan.test):
        m = test[test["mission"] == i]
        t_ood = m.loc[m["ood"] == 1, "t"]
        assert t_ood.min() == sc.onset() and len(t_ood) == 120


def test_a_realistic_dataset_records_its_world_and_training_keeps_to_it(tmp_path):
    out = tmp_path / "real"
    r = oddit("dataset", "--plan", "rq1", "--vessel", "otter", "--world", "realistic", "--n-train", "1", "--n-test",
              "1", "--n-val", "1", "--n-val-normal", "1", "--out", out)
    assert r.returncode == 0, r.stderr
    assert json.loads((out / "manifest.json").read_text())["world"] == "realistic"
    train = pd.read_parquet(out / "train.parquet")
    assert set(train["world"]) == {"realistic"} and "u_true" in train.columns
    r = oddit("train", "--vessel", "otter", "--maneuver", "waypoint", "--data", out, "--world", "paper", "--out",
              tmp_path / "tw")
    assert r.returncode == 2 and "--world paper but the dataset's manifest.json says its missions are of world " \
        "'realistic'" in r.stderr, r.stderr
    assert not (tmp_path / "tw").exists()


def test_train_score_and_twins(tmp_path):
    out = tmp_path / "twins" / "mz"
    r = subprocess.run([sys.executable, "-m", "oddit", "train", "--vessel", "mariner", "--maneuver", "zigzag",
                        "--profile", "test", "--no-calibrate", "--out", str(out)], cwd=ROOT, capture_output=True,
                       text=True)
    assert r.returncode == 0, r.stderr
    assert f"run `oddit calibrate --twin {out}`" in r.stdout
    assert (out / "manifest.json").is_file() and (out / "weights.npz").is_file()
    assert json.loads((out / "manifest.json").read_text())["fidelity"] == "robust"
    r = subprocess.run([sys.executable, "-m", "oddit", "twins", "--dir", str(out.parent)], cwd=ROOT,
                       capture_output=True, text=True)
    assert "mariner" in r.stdout and "test" in r.stdout and "not calibrated (oddit calibrate)" in r.stdout
    assert re.search(r"^mz +mariner +zigzag +test +relative +causal", r.stdout, re.M), r.stdout
    mission = tmp_path / "m.csv"
    subprocess.run([sys.executable, "-m", "oddit", "simulate", "--vessel", "mariner", "--maneuver", "zigzag",
                    "--duration", "300", "--out", str(mission)], cwd=ROOT, check=True, capture_output=True)
    scored = tmp_path / "s.csv"
    r = oddit("score", "--twin", out, "--input", mission, "--out", scored)          # reading never calibrates
    assert r.returncode == 2 and f"no recommended detector yet: make its calibration with `oddit calibrate --twin " \
        f"{out}`" in r.stderr and not scored.exists()
    r = oddit("calibrate", "--twin", out, "--detectors", "oddit", "--modes", "causal", "--no-recommend")
    assert r.returncode == 0 and "1 detectors in causal mode under calibrated, paper; no recommendation" in r.stdout
    r = subprocess.run([sys.executable, "-m", "oddit", "score", "--twin", str(out), "--input", str(mission),
                        "--detector", "oddit", "--out", str(scored)], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    df = pd.read_csv(scored)
    assert len(df) == 301 - 59 and set(df["mode"]) == {"causal"}
    # a twin that does not fit the data: exit 2 with the mismatch named
    remus = tmp_path / "r.csv"
    subprocess.run([sys.executable, "-m", "oddit", "simulate", "--vessel", "remus100", "--maneuver", "zigzag",
                    "--duration", "150", "--out", str(remus)], cwd=ROOT, check=True, capture_output=True)
    r = subprocess.run([sys.executable, "-m", "oddit", "score", "--twin", str(out), "--input", str(remus),
                        "--detector", "oddit", "--out", str(scored)], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr and "mariner does not have" in r.stderr
    r = subprocess.run([sys.executable, "-m", "oddit", "score", "--twin", str(tmp_path / "none"), "--input",
                        str(mission), "--out", str(scored)], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 2 and "manifest.json is missing" in r.stderr


def test_train_controls_option(tmp_path):
    out = tmp_path / "mz"
    r = subprocess.run([sys.executable, "-m", "oddit", "train", "--vessel", "mariner", "--maneuver", "zigzag",
                        "--profile", "test", "--train-controls", "logged", "--heading", "absolute", "--no-calibrate",
                        "--out", str(out)], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    man = json.loads((out / "manifest.json").read_text())
    assert man["profile"]["train_controls"] == "logged" and man["future_controls"] == "causal"
    assert man["profile"]["heading"] == "absolute"                   # the paper's feature, kept selectable
    r = subprocess.run([sys.executable, "-m", "oddit", "train", "--vessel", "mariner", "--maneuver", "zigzag",
                        "--profile", "test", "--mode", "plan", "--train-controls", "held", "--out",
                        str(tmp_path / "p")], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "a plan twin always trains on the logged controls" in r.stderr and not (tmp_path / "p").exists()


def test_current_axes_option(tmp_path):
    """--current-axes speed keeps the paper's Vc input on a profile whose default is the body axes."""
    out, logged = tmp_path / "ow", tmp_path / "otter.csv"
    subprocess.run([sys.executable, "-m", "oddit", "simulate", "--vessel", "otter", "--maneuver", "waypoint",
                    "--duration", "300", "--out", str(logged)], cwd=ROOT, check=True, capture_output=True)
    r = subprocess.run([sys.executable, "-m", "oddit", "train", "--vessel", "otter", "--maneuver", "waypoint",
                        "--data", str(logged), "--profile", "test", "--current-axes", "speed", "--no-calibrate",
                        "--out", str(out)], cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    man = json.loads((out / "manifest.json").read_text())
    assert man["profile"]["current_axes"] == "speed" and man["control_features"][-1] == "Vc"


def test_interrupted_training_leaves_no_twin(tmp_path):
    """Ctrl-C during the epochs: nothing is saved.  The interrupt is sent once the progress bar shows
    a rate, i.e. epochs are running (an event, not a fixed sleep: on a loaded machine the imports
    alone can outlast any sleep, and an interrupt there tests nothing)."""
    import re
    import signal
    import threading

    out = tmp_path / "half"
    # A terminal's Ctrl-C reaches a process whose SIGINT is at its default; a shell's background job
    # (`make test &`, CI runners) inherits SIGINT ignored, and Python then never raises KeyboardInterrupt.
    proc = subprocess.Popen([sys.executable, "-m", "oddit", "train", "--vessel", "otter", "--maneuver", "waypoint",
                             "--profile", "quick", "--out", str(out)], cwd=ROOT,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    training = threading.Event()

    def read_progress():                # keeps draining stderr so the child never blocks on a full pipe
        for chunk in iter(lambda: proc.stderr.read1(4096), b""):
            if re.search(rb"[0-9](epoch/s|s/epoch)", chunk):
                training.set()

    reader = threading.Thread(target=read_progress, daemon=True)
    reader.start()
    try:
        assert training.wait(timeout=600), "training never started"
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=600)          # generous: a loaded machine answers the interrupt later, not differently
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        reader.join(timeout=60)
    assert proc.returncode != 0
    assert not out.exists() and not list(tmp_path.glob(".half.*"))


def test_onset_after_the_last_waypoint_keeps_the_mission_going(tmp_path):
    """The issue's example: the onset comes 37 s after the clean mission reaches its last waypoint. The
    mission keeps sailing its last leg until the window has passed; before, it ended at the last
    waypoint without any disturbance (exit 0)."""
    clean = tmp_path / "clean.csv"
    assert oddit("simulate", "--vessel", "remus100", "--maneuver", "waypoint", "--duration", "2400", "--seed",
                 "90417", "--out", str(clean)).returncode == 0
    end = pd.read_csv(clean)["t"].max()                              # a clean mission ends at its last waypoint
    assert end < 2400.0 - 200.0
    onset = end + 37.0
    out = tmp_path / "late.csv"
    r = oddit("simulate", "--vessel", "remus100", "--maneuver", "waypoint", "--disturbance", "current",
              "--magnitude", "0.65", "--onset", f"{onset:g}", "--duration", "2400", "--seed", "90417", "--out", str(out))
    assert r.returncode == 0, r.stderr
    df = pd.read_csv(out)
    ood_t = df.loc[df["ood"] == 1, "t"]
    assert len(ood_t) == 120 and ood_t.min() == onset and ood_t.max() == onset + 119.0
    assert df["t"].max() >= onset + 120.0 and df["t"].max() < 2400.0          # stops once the window is over
    assert (abs(df.loc[df["ood"] == 1, "Vc"] - 0.65) < 0.03).all()          # as measured: 0.004 m/s noise


def test_score_writes_the_alarm_after_its_logic(tmp_path):
    mission = tmp_path / "fault.csv"
    assert oddit("simulate", "--vessel", "mariner", "--maneuver", "zigzag", "--rudder", "20", "--duration", "700",
                 "--disturbance", "actuator", "--magnitude", "45", "--onset", "300", "--seed", "5",
                 "--out", mission).returncode == 0
    plain, held = tmp_path / "plain.csv", tmp_path / "held.csv"
    paper = ("--twin", "mariner-zigzag-quick", "--detector", "oddit", "--input", mission, "--rule", "paper")
    assert oddit("score", *paper, "--out", plain).returncode == 0
    r = oddit("score", *paper, "--on-delay", "3/3", "--out", held)
    assert r.returncode == 0, r.stderr
    a, b = pd.read_csv(plain), pd.read_csv(held)
    assert (a["score"] == b["score"]).all()                            # raw scores are untouched
    exceed = (b["score"] > b["threshold"]).to_numpy()
    assert (a["alarm"].to_numpy() == exceed).all() and exceed.sum() > 10
    # 3 of 3: an alarm second ends a run of at least 3 exceeding seconds (run lengths counted here)
    run = np.zeros(len(exceed), dtype=int)
    for i, e in enumerate(exceed):
        run[i] = (run[i - 1] + 1 if i else 1) if e else 0
    assert (b["alarm"].to_numpy() == (run >= 3)).all() and b["alarm"].sum() < a["alarm"].sum()
    bad = oddit("score", "--twin", "mariner-zigzag", "--input", mission, "--on-delay", "4/3", "--out", held)
    assert bad.returncode == 2 and "k <= n" in bad.stderr and "Traceback" not in bad.stderr
    steered = tmp_path / "steered.csv"
    steer = oddit("score", "--twin", "mariner-zigzag", "--input", mission, "--detector", "oddit-norm+steer",
                  "--out", steered)
    assert steer.returncode == 2 and "Traceback" not in steer.stderr and not steered.exists()
    assert "needs the mission's plan: give --plan FILE (written by `oddit simulate --plan-out`)" in steer.stderr


def test_score_replays_the_pilot_on_a_log_with_its_plan(tmp_path):
    """A log scored with its plan file (``oddit simulate --plan-out``): the recommended steering detector
    of the Mariner zigzag twin alarms one second after the stuck rudder's onset, as in an experiment; the
    plan holds no disturbance and no seed."""
    mission, plan = tmp_path / "fault.csv", tmp_path / "plan.json"
    assert oddit("simulate", "--vessel", "mariner", "--maneuver", "zigzag", "--rudder", "20", "--duration", "700",
                 "--disturbance", "actuator", "--magnitude", "45", "--onset", "300", "--seed", "5",
                 "--out", mission, "--plan-out", plan).returncode == 0
    kept = json.loads(plan.read_text())
    assert kept["vessel"] == "mariner" and "disturbance" not in kept and "seed" not in kept
    out = tmp_path / "s.csv"
    r = oddit("score", "--twin", "mariner-zigzag", "--input", mission, "--plan", plan, "--out", out)
    assert r.returncode == 0, r.stderr
    s = pd.read_csv(out)
    folder = resolve_twin("mariner-zigzag")
    rec = json.loads((folder / "calibration.json").read_text())["recommended"]["detector"]
    assert "steer" in rec and (s["detector"] == rec).all() and "(recommended)" in r.stdout
    first = s.loc[(s["t"] >= 300) & (s["alarm"] == 1), "t"].min()
    assert first == 301.0 and not s.loc[s["t"] < 300, "alarm"].any()
    two = tmp_path / "two.json"
    two.write_text(json.dumps([kept, kept]))
    r = oddit("score", "--twin", "mariner-zigzag", "--input", mission, "--plan", two, "--out", out)
    assert r.returncode == 2 and "--plan holds 2 plan(s) but the input has 1 mission(s)" in r.stderr
    (tmp_path / "bad.json").write_text('{"vessel": "mariner", "maneuver": "zigzag", "rudder": 3}')
    r = oddit("score", "--twin", "mariner-zigzag", "--input", mission, "--plan", tmp_path / "bad.json", "--out", out)
    assert r.returncode == 2 and "unknown mission plan field(s) rudder" in r.stderr


def test_score_names_its_rule_and_uses_the_modes_threshold(tmp_path):
    """Recorded mode gets recorded mode's threshold (not the causal twin's), and a calibrated threshold
    comes from validation missions; the rule is named in the output."""
    mission = tmp_path / "m.csv"
    assert oddit("simulate", "--vessel", "mariner", "--maneuver", "zigzag", "--duration", "400", "--seed", "2",
                 "--out", mission).returncode == 0
    stored = json.loads((ROOT / "data" / "twins" / "mariner-zigzag-quick" / "calibration.json").read_text())
    manifest = json.loads((ROOT / "data" / "twins" / "mariner-zigzag-quick" / "manifest.json").read_text())
    out = {}
    for mode, rule in (("causal", "paper"), ("recorded", "paper"), ("causal", "calibrated")):
        f = tmp_path / f"{mode}-{rule}.csv"
        r = oddit("score", "--twin", "mariner-zigzag-quick", "--detector", "oddit", "--input", mission, "--mode", mode,
                  "--rule", rule, "--out", f)
        assert r.returncode == 0, r.stderr
        out[(mode, rule)] = pd.read_csv(f)
        assert (out[(mode, rule)]["rule"] == rule).all() and (out[(mode, rule)]["mode"] == mode).all()
    assert out[("causal", "paper")]["threshold"].iat[0] == pytest.approx(manifest["threshold"])
    assert out[("recorded", "paper")]["threshold"].iat[0] == pytest.approx(
        stored["paper"]["recorded"]["oddit"]["threshold"])
    assert out[("recorded", "paper")]["threshold"].iat[0] != pytest.approx(manifest["threshold"])
    cal = stored["calibrated_1_per_hour"]["causal"]["oddit"]
    got = out[("causal", "calibrated")]
    assert got["threshold"].iat[0] == pytest.approx(cal["threshold"])
    # the calibrated alarm follows its stored logic: no alarm second without k of the last n above
    # the alarm is the stored logic applied to the exceedances of the stored threshold (the logic itself is
    # checked by hand in tests/twin/test_alarms.py); the paper rule's alarm is the bare exceedance
    above = (got["score"] > cal["threshold"]).to_numpy()
    assert np.array_equal(got["alarm"].to_numpy(), AlarmLogic(**cal["logic"]).apply(above))
    paper = out[("causal", "paper")]
    assert np.array_equal(paper["alarm"].to_numpy(), (paper["score"] > paper["threshold"]).to_numpy())


def test_detector_options_read_the_registry(tmp_path):
    """``--detector`` takes any name of the grammar (the registry's, no list of names in the CLI), the
    hold its help states is the registry's, and a bad name exits 2 naming the parts."""
    from oddit.cli import build_parser
    from oddit.detect.registry import HOLD_S, RECOMMENDED

    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    (det,) = [a for a in sub.choices["score"]._actions if a.dest == "detector"]
    assert det.choices is None and det.default == RECOMMENDED and f"over the last {HOLD_S:g} s" in det.help
    (rep,) = [a for a in sub.choices["report"]._actions if a.dest == "detector"]
    assert rep.default == RECOMMENDED
    r = oddit("score", "--twin", "otter-waypoint", "--input", tmp_path / "x.csv", "--detector", "oddit+lof",
              "--out", tmp_path / "s.csv")
    assert r.returncode == 2 and "'lof' is no check (checks: pos, rms, med, trim, steer, cur, drift, frozen)" in r.stderr
    listing = oddit("detectors")
    assert listing.returncode == 0 and "BASE[+CHECK...][+hold]" in listing.stdout and "+steer" in listing.stdout


def test_score_with_our_scorer_alarms_on_a_bad_position_sensor(tmp_path):
    """``--detector oddit-norm+pos``: the stored calibrated decision, the position check inside the noise
    window; a file without the measured positions is refused by name."""
    mission = tmp_path / "noisy.csv"
    assert oddit("simulate", "--vessel", "otter", "--maneuver", "waypoint", "--duration", "600", "--seed", "3",
                 "--disturbance", "sensor", "--magnitude", "3", "--onset", "200", "--out", mission).returncode == 0
    out = tmp_path / "s.csv"
    r = oddit("score", "--twin", "otter-waypoint", "--input", mission, "--detector", "oddit-norm+pos", "--out", out)
    assert r.returncode == 0, r.stderr
    stored = json.loads((resolve_twin("otter-waypoint") / "calibration.json").read_text())
    want = stored["calibrated_1_per_hour"]["causal"]["oddit-norm+pos"]["threshold"]
    s = pd.read_csv(out)
    assert (s["detector"] == "oddit-norm+pos").all() and np.allclose(s["threshold"], want)
    window = s["t"].between(205, 319)                   # 120 s of noise from 200 s; the alarm logic's on-delay
    assert s.loc[window, "alarm"].all() and not s.loc[s["t"] < 200, "alarm"].any()
    pd.read_csv(mission).drop(columns=["x_meas"]).to_csv(tmp_path / "no_meas.csv", index=False)
    bad = oddit("score", "--twin", "otter-waypoint", "--input", tmp_path / "no_meas.csv", "--detector",
                "oddit-norm+pos", "--out", out)
    assert bad.returncode == 2 and "needs the measured positions" in bad.stderr and "Traceback" not in bad.stderr


def test_score_refuses_a_log_of_the_other_world_unless_asked(tmp_path):
    import os
    import shutil

    twins = tmp_path / "twins"
    shutil.copytree(ROOT / "data" / "twins" / "otter-waypoint-quick", twins / "otter-waypoint-quick")
    log = tmp_path / "real.csv"
    assert oddit("simulate", "--vessel", "otter", "--maneuver", "waypoint", "--world", "realistic", "--duration", "300",
                 "--out", log).returncode == 0
    env = {**os.environ, "ODDIT_TWINS": str(twins)}

    def score(*args):
        return subprocess.run([sys.executable, "-m", "oddit", "score", "--input", log, "--out", tmp_path / "s.csv",
                               *map(str, args)], cwd=ROOT, capture_output=True, text=True, timeout=300, env=env)

    r = score("--twin", "otter-waypoint")
    assert r.returncode == 2 and "no installed twin of the realistic world for 'otter-waypoint'" in r.stderr, r.stderr
    assert "otter-waypoint-quick" in r.stderr and "--world realistic" in r.stderr
    r = score("--twin", "otter-waypoint-quick")
    assert r.returncode == 2 and "realistic world given to a twin of the paper world" in r.stderr, r.stderr
    assert "--any-world" in r.stderr and not (tmp_path / "s.csv").exists()
    r = score("--twin", "otter-waypoint-quick", "--any-world", "--detector", "oddit")
    assert r.returncode == 0, r.stderr
    assert len(pd.read_csv(tmp_path / "s.csv")) > 0
