"""Bad inputs, table-driven: every case exits 2 with no traceback and a message that names what is wrong
and what would be valid; nothing is written where the request was refused.

CLI cases run ``oddit.cli.main`` in this process (the same code path as the ``oddit`` command, without a
new interpreter per case); a few run as a real subprocess too. Twin folders are copies of a shipped twin
with one thing broken; store cases are real files under tmp_path; link cases open the Live and Compare
pages with the real Streamlit script runner (AppTest).
"""
from __future__ import annotations

import json
import os
import shutil
import sqlite3
import subprocess
import sys
from pathlib import Path

import duckdb
import numpy as np
import pandas as pd
import pytest

from oddit.cli import main
from oddit.eval.store import Store
from oddit.sim.scenario import Scenario
from oddit.sim.simulate import simulate

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "data" / "twins" / "mariner-zigzag-quick"


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> Path:
    """A folder of inputs, good and bad, shared by the cases ({d} in their arguments)."""
    d = tmp_path_factory.mktemp("inputs")
    mission = simulate([Scenario("mariner", "zigzag", duration=200.0, seed=1)])
    mission.to_csv(d / "mission.csv", index=False)
    nan_t = mission.copy()
    nan_t.loc[100, "t"] = np.nan
    nan_t.to_csv(d / "nan_t.csv", index=False)
    pd.concat([mission.iloc[:120], mission.iloc[119:]]).to_csv(d / "dup_t.csv", index=False)
    back = mission.copy()
    back.loc[150, "t"] = 10.0
    back.to_csv(d / "back_t.csv", index=False)
    nan_u = mission.copy()
    nan_u.loc[80, "u"] = np.nan
    nan_u.to_csv(d / "nan_u.csv", index=False)
    mission.drop(columns="delta_r").to_csv(d / "no_rudder.csv", index=False)
    simulate([Scenario("remus100", "zigzag", duration=150.0)]).to_csv(d / "remus.csv", index=False)
    (d / "header_only.csv").write_text("t,delta_r,delta_s,n\n")
    (d / "nan_controls.csv").write_text("t,delta_r,n\n0,0,1300\n10,nan,1300\n")
    (d / "back_controls.csv").write_text("t,delta_r,n\n0,0,1300\n10,0.1,1300\n5,0,1300\n")
    (d / "no_t.csv").write_text("time,delta_r,n\n0,0,1300\n")
    (d / "text_controls.csv").write_text("t,delta_r\n0,zero\n")
    (d / "a_folder").mkdir()
    (d / "folder.csv").mkdir()
    (d / "a_file.txt").write_text("not a dataset folder")
    # twin folders, each a shipped twin with one thing broken
    for name, change in TWIN_BREAKS.items():
        tw = d / "twins" / name
        shutil.copytree(SHIPPED, tw)
        change(tw)
    # databases
    (d / "truncated.duckdb").write_bytes((d / "mission.csv").read_bytes()[:3000])
    con = duckdb.connect(str(d / "foreign.duckdb"))
    con.execute("CREATE TABLE runs (id INTEGER, who TEXT)")
    con.close()
    duckdb.connect(str(d / "empty.duckdb")).close()
    con = sqlite3.connect(d / "sqlite.db")
    con.execute("CREATE TABLE runs (id INTEGER)")
    con.commit()
    con.close()
    con = duckdb.connect(str(d / "text_version.duckdb"))
    con.execute("CREATE TABLE schema_version (version TEXT, applied TIMESTAMPTZ)")
    con.execute("INSERT INTO schema_version VALUES ('three', now())")
    con.close()
    st = Store(d / "oddit.duckdb")
    st.create_experiment("empty one", "rq1", {})
    return d


def _manifest(change):
    def apply(tw: Path) -> None:
        man = json.loads((tw / "manifest.json").read_text())
        out = change(man)
        (tw / "manifest.json").write_text(out if isinstance(out, str) else json.dumps(man if out is None else out))
    return apply


def _pop(key):
    return _manifest(lambda m: m.pop(key) and None)


def _set(key, value):
    return _manifest(lambda m: m.__setitem__(key, value))


def _folder_manifest(tw: Path) -> None:
    (tw / "manifest.json").unlink()
    (tw / "manifest.json").mkdir()


def _loop_manifest(tw: Path) -> None:
    (tw / "manifest.json").unlink()
    os.symlink(tw / "loop.json", tw / "manifest.json")
    os.symlink(tw / "manifest.json", tw / "loop.json")


TWIN_BREAKS = {
    "list": _manifest(lambda m: json.dumps([m])),
    "null": _manifest(lambda m: "null"),
    "folder": _folder_manifest,
    "loop": _loop_manifest,
    "deep": _manifest(lambda m: "[" * 200_000 + "]" * 200_000),
    "not_json": _manifest(lambda m: "{ this is not json"),
    "no_threshold": _pop("threshold"),
    "text_threshold": _set("threshold", "0.3"),
    "nan_threshold": _manifest(lambda m: json.dumps({**m, "threshold": float("nan")})),
    "window_0": _set("window", 0),
    "window_negative": _set("window", -60),
    "window_text": _set("window", "60"),
    "no_scaler": _pop("scaler"),
    "short_scaler": _manifest(lambda m: m["scaler"].__setitem__("min", m["scaler"]["min"][:2])),
    "no_data_hash": _pop("data_hash"),
    "sizes": _manifest(lambda m: m["relinet"].__setitem__("n_outputs", 99)),
    "vessel": _set("vessel", "submarine"),
    "mode": _set("future_controls", "psychic"),
    "format": _set("format_version", 99),
    "fidelity": _set("fidelity", "matlab"),
    "no_weights": lambda tw: (tw / "weights.npz").unlink(),
    "bad_weights": lambda tw: (tw / "weights.npz").write_bytes(b"PK\x03\x04 not a weights file"),
}

OUT = ["--out", "{d}/o.csv"]            # a case's own --out comes later and wins
SIM = ["simulate", *OUT, "--vessel", "remus100", "--maneuver", "waypoint"]
ZZ = ["simulate", *OUT, "--vessel", "mariner", "--maneuver", "zigzag"]
SCORE = ["score", "--twin", str(SHIPPED), "--detector", "oddit", "--input", "{d}/mission.csv", "--out", "{d}/scored.csv"]
EXP = ["experiment", "--db", "{d}/exp.duckdb"]
SWEEP = [*EXP, "--plan", "sweep", "--vessel", "otter", "--disturbance", "current", "--sweep-parameter", "magnitude"]

# case id -> (arguments; {d} is the inputs folder, pieces every message must contain)
CLI_CASES: dict[str, tuple[list[str], list[str]]] = {
    # --- simulate: numbers
    "seed negative": ([*SIM, "--seed", "-1"], ["seed must be an integer from 0 to 4294967295; got -1"]),
    "seed not whole": ([*SIM, "--seed", "1.5"], ["--seed", "invalid int value"]),
    "duration 1e9": ([*SIM, "--duration", "1e9"], ["--duration must be in (0, 86400] s"]),
    "duration inf": ([*SIM, "--duration", "inf"], ["--duration", "expected a finite number"]),
    "duration nan": ([*SIM, "--duration", "nan"], ["--duration", "expected a finite number"]),
    "duration 0": ([*SIM, "--duration", "0"], ["(0, 86400] s; got 0 s"]),
    "duration negative": ([*SIM, "--duration", "-5"], ["(0, 86400] s; got -5 s"]),
    "duration text": ([*SIM, "--duration", "long"], ["--duration", "expected a number"]),
    "rudder nan": ([*ZZ, "--rudder", "nan"], ["--rudder", "finite"]),
    "rudder 95": ([*ZZ, "--rudder", "95"], ["--rudder must be in (0, 90) deg; got 95 deg"]),
    "rudder 0": ([*ZZ, "--rudder", "0"], ["--rudder must be in (0, 90) deg"]),
    "switch inf": ([*ZZ, "--switch", "inf"], ["--switch", "finite"]),
    "switch negative": ([*ZZ, "--switch", "-10"], ["--switch must be in (0, 180] deg"]),
    "current nan": ([*SIM, "--current", "nan"], ["--current", "finite"]),
    "current negative": ([*SIM, "--current", "-1"], ["--current must be in [0, 5] m/s"]),
    "current 9": ([*SIM, "--current", "9"], ["--current must be in [0, 5] m/s; got 9 m/s"]),
    "current-dir inf": ([*SIM, "--current-dir", "inf"], ["--current-dir", "finite"]),
    "initial nan": ([*SIM, "--initial", "u=nan"], ["--initial expects name=value pairs of finite numbers"]),
    "initial no value": ([*SIM, "--initial", "u"], ["--initial expects name=value pairs"]),
    "initial unknown": ([*SIM, "--initial", "speed=1"], ["unknown initial value", "'speed'", "u, v, w"]),
    "magnitude 90 deg": ([*ZZ, "--disturbance", "actuator", "--magnitude", "90"],
                         ["rudder angle) must be in (0, 90) deg; got 90 deg"]),
    "magnitude negative multiple": ([*SIM, "--world", "realistic", "--disturbance", "sensor", "--magnitude", "-1"],
                                    ["magnitude must be in (0, 1000] x nominal; got -1 x nominal"]),
    "magnitude negative sigma": ([*SIM, "--disturbance", "sensor", "--magnitude", "-1"],
                                 ["magnitude must be in (0, 1000] m; got -1 m"]),
    "magnitude nan": ([*SIM, "--disturbance", "sensor", "--magnitude", "nan"], ["--magnitude", "finite"]),
    "magnitude zero current": ([*SIM, "--disturbance", "current", "--magnitude", "0"],
                               ["magnitude must be in (0, 5] m/s"]),
    "onset nan": ([*SIM, "--disturbance", "sensor", "--onset", "nan"], ["--onset", "finite"]),
    "onset negative": ([*SIM, "--disturbance", "sensor", "--onset", "-5"], ["onset must be in [0, 86400] s"]),
    "onset past the end": ([*SIM, "--disturbance", "sensor", "--onset", "5000"],
                           ["time limit of 3600 s", "valid onsets are 0 to 3480 s"]),
    "vc-noise negative": ([*SIM, "--vc-noise", "-1"], ["vc_noise", ">= 0"]),
    "vc-noise nan": ([*SIM, "--vc-noise", "nan"], ["--vc-noise", "finite"]),
    "noise-rate 0": ([*SIM, "--disturbance", "sensor", "--noise-rate", "0"], ["rate_hz must be in (0, 1000] Hz"]),
    "noise-rate without sensor": ([*SIM, "--noise-rate", "5"], ["--noise-rate sets how the paper world's sensor noise is drawn"]),
    "vertical current on the surface": (["simulate", *OUT, "--vessel", "otter", "--maneuver", "waypoint",
                                         "--vertical-current", "0.1"], ["sails on the surface", "npsauv, remus100"]),
    "vertical current 5": ([*SIM, "--vertical-current", "5"], ["vertical current in m/s within +-1"]),
    # --- simulate: combinations
    "fidelity unknown": ([*SIM, "--fidelity", "matlab"], ["--fidelity", "invalid choice", "robust", "mss"]),
    "vessel unknown": (["simulate", *OUT, "--vessel", "submarine", "--maneuver", "waypoint"], ["invalid choice", "otter"]),
    "otter zigzag": (["simulate", *OUT, "--vessel", "otter", "--maneuver", "zigzag"], ["does not support maneuver",
                                                                                 "waypoint"]),
    "otter rudder fault": (["simulate", *OUT, "--vessel", "otter", "--maneuver", "waypoint", "--disturbance", "actuator"],
                           ["has no rudder", "container"]),
    "mariner current": (["simulate", *OUT, "--vessel", "mariner", "--maneuver", "waypoint", "--disturbance", "current"],
                        ["has no ocean current", "otter"]),
    "sensor noise in a zigzag": ([*ZZ, "--disturbance", "sensor"], ["sensor disturbance acts on the positions", "waypoint"]),
    "rudder on a waypoint mission": ([*SIM, "--rudder", "20"], ["--rudder/--switch set a zigzag"]),
    "sail on a zigzag": ([*ZZ, "--sail-on"], ["--sail-on is for waypoint missions"]),
    "no maneuver": (["simulate", *OUT, "--vessel", "remus100"], ["--maneuver is required", "waypoint, zigzag"]),
    # --- simulate: files
    "out not csv": ([*SIM, "--out", "{d}/x.txt"], ["--out must end in .csv or .parquet"]),
    "out is a folder": ([*SIM, "--out", "{d}/a_folder"], ["--out must end in .csv or .parquet"]),
    "out is a folder named .csv": ([*SIM, "--out", "{d}/folder.csv"], ["--out", "is a folder"]),
    "out under a file": ([*SIM, "--out", "{d}/a_file.txt/x.csv"], ["cannot create the folder"]),
    "controls missing": (["simulate", *OUT, "--vessel", "remus100", "--controls", "{d}/none.csv"], ["file not found"]),
    "controls header only": (["simulate", *OUT, "--vessel", "remus100", "--controls", "{d}/header_only.csv"],
                             ["header but no rows", "delta_r"]),
    "controls nan": (["simulate", *OUT, "--vessel", "remus100", "--controls", "{d}/nan_controls.csv"], ["NaN"]),
    "controls going back": (["simulate", *OUT, "--vessel", "remus100", "--controls", "{d}/back_controls.csv"],
                            ["'t' must be increasing"]),
    "controls without t": (["simulate", *OUT, "--vessel", "remus100", "--controls", "{d}/no_t.csv"], ["'t'"]),
    "controls text": (["simulate", *OUT, "--vessel", "remus100", "--controls", "{d}/text_controls.csv"], ["numeric"]),
    "controls and disturbance": (["simulate", *OUT, "--vessel", "remus100", "--controls", "{d}/no_t.csv",
                                  "--disturbance", "sensor"], ["cannot be combined"]),
    "controls and fidelity": (["simulate", *OUT, "--vessel", "remus100", "--controls", "{d}/no_t.csv", "--fidelity", "mss"],
                              ["closed-loop settings"]),
    # --- dataset
    "dataset n-train negative": (["dataset", "--plan", "rq1", "--vessel", "otter", "--n-train", "-1", "--out",
                                  "{d}/ds"], ["n_train (normal training paths) must be an integer from 1 to 1000; got -1"]),
    "dataset n-test huge": (["dataset", "--plan", "rq1", "--vessel", "otter", "--n-test", "1000000000", "--out",
                             "{d}/ds"], ["n_test (test paths) must be an integer from 0 to 1000"]),
    "dataset n-val negative": (["dataset", "--plan", "rq1", "--vessel", "otter", "--n-val", "-3", "--out", "{d}/ds"],
                               ["n_val", "from 0 to 1000"]),
    "dataset n-val-normal huge": (["dataset", "--plan", "rq1", "--vessel", "otter", "--n-val-normal", "5000",
                                   "--out", "{d}/ds"], ["n_val_normal", "from 0 to 1000"]),
    "dataset seed negative": (["dataset", "--plan", "rq1", "--vessel", "otter", "--seed", "-1", "--out", "{d}/ds"],
                              ["seed must be an integer from 0"]),
    "dataset rq3 mariner": (["dataset", "--plan", "rq3", "--vessel", "mariner", "--out", "{d}/ds"],
                            ["needs", "otter"]),
    "dataset rq2 otter": (["dataset", "--plan", "rq2", "--vessel", "otter", "--out", "{d}/ds"],
                          ["needs maneuver 'zigzag'"]),
    "dataset out is a file": (["dataset", "--plan", "rq1", "--vessel", "otter", "--n-train", "1", "--n-test", "0",
                               "--n-val", "0", "--n-val-normal", "0", "--out", "{d}/a_file.txt"], ["is a file"]),
    # --- train
    "train otter zigzag": (["train", "--vessel", "otter", "--maneuver", "zigzag", "--out", "{d}/t"],
                           ["does not support maneuver"]),
    "train data missing": (["train", "--vessel", "otter", "--maneuver", "waypoint", "--data", "{d}/none.parquet",
                            "--out", "{d}/t"], ["file not found"]),
    "train plan mismatch": (["train", "--vessel", "mariner", "--maneuver", "waypoint", "--plan", "rq2",
                             "--out", "{d}/t"], ["is a zigzag plan"]),
    "train seed negative": (["train", "--vessel", "mariner", "--maneuver", "zigzag", "--seed", "-1", "--profile",
                             "test", "--out", "{d}/t"], ["seed must be an integer from 0"]),
    "train plan auv": (["train", "--vessel", "remus100", "--maneuver", "waypoint", "--mode", "plan", "--out", "{d}/t"],
                       ["plan mode is not available for the remus100 waypoint pilot", "mariner waypoint"]),
    "train plan from file": (["train", "--vessel", "otter", "--maneuver", "waypoint", "--mode", "plan", "--data",
                              "{d}/mission.csv", "--out", "{d}/t"], ["give --plan instead of a data file"]),
    "train checkpoint zero": (["train", "--vessel", "mariner", "--maneuver", "zigzag", "--checkpoint-every", "0",
                               "--out", "{d}/t"], ["--checkpoint-every needs a whole number of epochs >= 1"]),
    "train resume nothing": (["train", "--vessel", "mariner", "--maneuver", "zigzag", "--resume", "--out", "{d}/t"],
                             ["nothing to resume"]),
    "train standard unsearched": (["train", "--vessel", "npsauv", "--maneuver", "waypoint", "--profile", "standard",
                                   "--out", "{d}/t"], ["no standard profile has been searched for npsauv-waypoint"]),
    "train device cuda": (["train", "--vessel", "mariner", "--maneuver", "zigzag", "--profile", "test", "--device",
                           "tpu", "--out", "{d}/t"], ["unknown device 'tpu'"]),
    "tune trials zero": (["tune", "--vessel", "mariner", "--maneuver", "zigzag", "--trials", "0"],
                         ["--trials must be at least 1"]),
    "tune out csv": (["tune", "--vessel", "mariner", "--maneuver", "zigzag", "--out", "{d}/trials.csv",
                      "--study", "{d}/x.journal"], ["--out is a JSON file of the trials"]),
    "tune plan auv": (["tune", "--vessel", "npsauv", "--maneuver", "waypoint", "--mode", "plan", "--trials", "1",
                       "--study", "{d}/x.journal"], ["plan mode is not available for the npsauv waypoint pilot"]),
    "reproduce bad mode": (["reproduce", "--modes", "causal,ahead"], ["unknown future-controls mode 'ahead'"]),
    "reproduce profile none": (["reproduce", "--profile", "paper", "--db", "{d}/r.duckdb"],
                               ["no paper-profile twin of the paper world is installed", "--profile recommended"]),
    "reproduce report detector": (["reproduce", "--detectors", "oddit-norm+pos", "--report-detector", "oddit",
                                   "--db", "{d}/r.duckdb"],
                                  ["--report-detector oddit is not among the detectors scored (oddit-norm+pos)"]),
    "reproduce bad detector": (["reproduce", "--detectors", "paper,oddit+hold+pos", "--db", "{d}/r.duckdb"],
                               ["+hold comes last, once"]),
    "experiment profile none": (["experiment", "--plan", "rq2", "--profile", "test", "--db", "{d}/r.duckdb"],
                                ["no test-profile twin of the paper world is installed", "--profile recommended"]),
    # --- score
    "score twin unknown": (["score", "--twin", "no-such-twin", "--input", "{d}/mission.csv", "--out",
                            "{d}/s.csv"], ["no twin 'no-such-twin'", "installed: "]),
    "score input missing": ([*SCORE[:5], "--input", "{d}/none.csv", "--out", "{d}/s.csv"], ["file not found"]),
    "score per-hour negative": ([*SCORE, "--per-hour", "-1"], ["--per-hour", ">= 0"]),
    "score per-hour nan": ([*SCORE, "--per-hour", "nan"], ["--per-hour", "finite"]),
    "score on-delay text": ([*SCORE, "--on-delay", "abc"], ["--on-delay expects K/N"]),
    "score on-delay k > n": ([*SCORE, "--on-delay", "5/3"], ["k <= n"]),
    "score off-delay negative": ([*SCORE, "--off-delay", "-1"], ["off_delay must be an integer >= 0"]),
    "score min-gap negative": ([*SCORE, "--min-gap", "-5"], ["min_gap must be an integer >= 0"]),
    "score t nan": ([*SCORE[:5], "--input", "{d}/nan_t.csv", "--out", "{d}/s.csv"],
                    ["column t has a NaN or infinite time at row 100"]),
    "score t twice": ([*SCORE[:5], "--input", "{d}/dup_t.csv", "--out", "{d}/s.csv"],
                      ["t repeats 119 s at row 120", "strictly increasing"]),
    "score t going back": ([*SCORE[:5], "--input", "{d}/back_t.csv", "--out", "{d}/s.csv"],
                           ["t goes back from 149 s at row 150"]),
    "score feature nan": ([*SCORE[:5], "--input", "{d}/nan_u.csv", "--out", "{d}/s.csv"],
                          ["NaN or infinite values in column(s) u (first at row 80)"]),
    "score column missing": ([*SCORE[:5], "--input", "{d}/no_rudder.csv", "--out", "{d}/s.csv"],
                             ["lacks column(s) delta_r"]),
    "score another vessel": ([*SCORE[:5], "--input", "{d}/remus.csv", "--out", "{d}/s.csv"], ["mariner does not have"]),
    "score out is a folder": ([*SCORE[:7], "--out", "{d}/a_folder"], ["--out must end in .csv or .parquet"]),
    "score out not csv": ([*SCORE[:7], "--out", "{d}/s.json"], ["--out must end in .csv or .parquet"]),
    "score steering without a plan": (["score", "--twin", str(SHIPPED), "--detector", "oddit+steer", "--input",
                                       "{d}/mission.csv", "--out", "{d}/s.csv"],
                                      ["oddit+steer replays the vessel's pilot", "give --plan FILE"]),
    # the default is the twin's recommended detector (here oddit-norm+steer): the message says so, and the way out
    "score recommended steering without a plan": (["score", "--twin", str(SHIPPED), "--input", "{d}/mission.csv",
                                                   "--out", "{d}/s.csv"],
                                                  ["oddit-norm+steer, the twin's recommended detector,", "give --plan FILE",
                                                   "--detector (e.g. oddit"]),
    "score steering on a twin without it": (["score", "--twin", "otter-waypoint", "--detector", "oddit+steer", "--input",
                                             "{d}/mission.csv", "--out", "{d}/s.csv"],
                                            ["oddit+steer cannot score a otter waypoint twin", "steering check runs for"]),
    "score plan file missing": ([*SCORE[:7], "--out", "{d}/s.csv", "--plan", "{d}/none.json"],
                                ["cannot read the plan file"]),
    "score plan not json": ([*SCORE[:7], "--out", "{d}/s.csv", "--plan", "{d}/mission.csv"],
                            ["is not JSON", "oddit simulate --plan-out"]),
    "score detector group": ([*SCORE[:3], "--detector", "paper", *SCORE[5:]],
                             ["'paper' is a group of detectors (oddit, dtm-r, dtm-e, reactive)", "one detector is asked"]),
    "score detector grammar": ([*SCORE[:3], "--detector", "oddit+hold+hold", *SCORE[5:]], ["+hold comes last, once"]),
    "simulate plan-out not json": (["simulate", "--vessel", "otter", "--maneuver", "waypoint", "--out", "{d}/m.csv",
                                    "--plan-out", "{d}/p.txt"], ["--plan-out must end in .json"]),
    # --- twin folders
    **{f"twin {name}": (["score", "--twin", f"{{d}}/twins/{name}", "--input", "{d}/mission.csv", "--out",
                         "{d}/s.csv"], [needle])
       for name, needle in {
           "list": "must be a JSON object; got a list", "null": "must be a JSON object; got a NoneType",
           "folder": "manifest.json is a folder", "loop": "cannot read manifest.json",
           "deep": "nested too deeply", "not_json": "corrupted manifest.json",
           "no_threshold": "lacks 'threshold'", "text_threshold": "'threshold' must be a finite number",
           "nan_threshold": "threshold must be a finite number; got nan", "window_0": "window must be from 1 to 3600",
           "window_negative": "window must be from 1 to 3600 samples; got -60",
           "window_text": "'window' must be a whole number", "no_scaler": "lacks 'scaler'",
           "short_scaler": "scaler 'min' must hold 5 finite numbers", "no_data_hash": "lacks 'data_hash'",
           "sizes": "do not match its 4 state and 1 control features", "vessel": "unknown vessel 'submarine'",
           "mode": "future_controls 'psychic'", "format": "twin format version 99",
           "fidelity": "fidelity 'matlab'; expected one of robust, mss", "no_weights": "no weights.npz",
           "bad_weights": "cannot read twin"}.items()},
    # --- experiment
    "experiment n-test negative": ([*EXP, "--plan", "rq1", "--vessel", "otter", "--n-test", "-1"],
                                   ["n_test (test paths per vessel) must be an integer from 1 to 1000; got -1"]),
    "experiment workers 0": ([*EXP, "--plan", "rq1", "--workers", "0"], ["--workers must be an integer from 1 to 256"]),
    "experiment workers negative": ([*EXP, "--plan", "rq1", "--workers", "-2"], ["--workers", "from 1 to 256"]),
    "experiment seed negative": ([*EXP, "--plan", "rq1", "--seed", "-1"], ["seed must be an integer from 0"]),
    "experiment no plan": (EXP, ["give --plan"]),
    "experiment sweep without values": ([*SWEEP], ["a sweep needs one --vessel, --sweep-parameter and --values"]),
    "experiment sweep text values": ([*SWEEP, "--values", "a,b"], ["--values must be numbers"]),
    "experiment sweep nan value": ([*SWEEP, "--values", "0.6,nan"], ["sweep value of magnitude", "finite"]),
    "experiment rule unknown": ([*EXP, "--plan", "rq1", "--rules", "strict"], ["unknown threshold rule 'strict'",
                                                                              "calibrated, paper"]),
    "experiment mode unknown": ([*EXP, "--plan", "rq1", "--modes", "psychic"], ["causal, recorded"]),
    "experiment detector unknown": ([*EXP, "--plan", "rq1", "--detectors", "lof"], ["its base 'lof' is no scorer",
                                                                                   "oddit, dtm-r, dtm-e, reactive"]),
    "experiment per-hour negative": ([*EXP, "--plan", "rq1", "--per-hour", "-2"], ["per_hour", ">= 0"]),
    "experiment fidelity of the twins": ([*SWEEP, "--values", "0.6", "--n-test", "1", "--fidelity", "mss"],
                                         ["trained on 'robust'-fidelity missions", "--fidelity mss"]),
    "experiment resume unknown": ([*EXP, "--resume", "99"], ["no experiment with experiment_id 99"]),
    "experiment db is a folder": (["experiment", "--db", "{d}/a_folder", "--plan", "rq1", "--vessel", "otter",
                                   "--n-test", "1"], ["is a folder"]),
    # --- report and the store
    "report db missing": (["report", "--experiment", "1", "--db", "{d}/none.duckdb"], ["no results database at"]),
    "report db truncated": (["report", "--experiment", "1", "--db", "{d}/truncated.duckdb"],
                            ["is not a readable DuckDB results database"]),
    "report db foreign": (["report", "--experiment", "1", "--db", "{d}/foreign.duckdb"],
                          ["not an oddit results database", "runs"]),
    "report db empty": (["report", "--experiment", "1", "--db", "{d}/empty.duckdb"], ["empty DuckDB file"]),
    "report db sqlite": (["report", "--experiment", "1", "--db", "{d}/sqlite.db"], ["not a readable DuckDB"]),
    "report db text version": (["report", "--experiment", "1", "--db", "{d}/text_version.duckdb"],
                               ["unreadable schema_version"]),
    "report empty experiment": (["report", "--experiment", "1", "--db", "{d}/oddit.duckdb"],
                                ["experiment 1 (empty one, running) has no stored runs yet"]),
    "report experiment unknown": (["report", "--experiment", "7", "--db", "{d}/oddit.duckdb"],
                                  ["no experiment with experiment_id 7; stored ids run from 1 to 1"]),
    "experiment into a foreign db": ([*SWEEP, "--values", "0.6", "--n-test", "1", "--db", "{d}/foreign.duckdb"],
                                     ["not an oddit results database"]),
    "twins dir missing": (["twins", "--dir", "{d}/none"], ["is not a folder of twins"]),
    "calibrate no-crossfit of a simulated twin": (["calibrate", "--twin", str(SHIPPED), "--no-crossfit"],
                                                  ["--no-crossfit is for a card vessel's twin", "drop --no-crossfit"]),
}


@pytest.mark.parametrize("case", list(CLI_CASES))
def test_bad_cli_input_exits_2_naming_what_is_valid(case, files, capsys, monkeypatch):
    from oddit.twin import profiles

    # no twin has a searched standard profile here, so "train standard unsearched" stays so whatever is searched
    monkeypatch.setattr(profiles, "STANDARD_FILE", files / "no-standard-profiles.json")
    args, needles = CLI_CASES[case]
    argv = [a.format(d=files) for a in args]
    before = {p: p.stat().st_mtime_ns for p in files.rglob("*") if p.is_file() and not p.is_symlink()}
    with pytest.raises(SystemExit) as exit_:
        main(argv)
    err = capsys.readouterr().err
    assert exit_.value.code == 2, err
    assert "Traceback" not in err
    last = err.strip().splitlines()[-1]
    assert last.startswith(f"oddit {argv[0]}: error:") or last.startswith("usage:") or " error: " in last, err
    for needle in needles:
        assert needle in last, (needle, last)
    after = {p: p.stat().st_mtime_ns for p in files.rglob("*") if p.is_file() and not p.is_symlink()}
    assert {p: t for p, t in after.items() if p in before} == before, "a refused request changed an input file"
    assert not [p for p in after if p.suffix == ".part"], "a .part file was left behind"
    assert not any((files / f).exists() for f in ("scored.csv", "s.csv", "o.csv", "x.txt", "ds", "t"))


@pytest.mark.parametrize("args", [
    ["simulate", "--vessel", "remus100", "--maneuver", "waypoint", "--seed", "-1", "--out", "x.csv"],
    ["score", "--twin", "data/twins/list-manifest", "--input", "m.csv", "--out", "s.csv"],
    ["report", "--experiment", "1", "--db", "/nonexistent/dir/x.duckdb"],
])
def test_bad_input_in_a_real_process(args, tmp_path):
    r = subprocess.run([sys.executable, "-m", "oddit", *args], cwd=tmp_path, capture_output=True, text=True,
                       timeout=300, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert r.stderr.strip().splitlines()[-1].startswith(f"oddit {args[0]}: error:")
    assert not list(tmp_path.iterdir()), "a refused request wrote a file"


def test_twins_lists_broken_folders_and_says_why(files, capsys):
    assert main(["twins", "--dir", str(files / "twins")]) == 0
    out = capsys.readouterr()
    assert out.out.count("unreadable manifest") >= 19 and "Traceback" not in out.err
    assert "list: manifest.json in" in out.err and "nested too deeply" in out.err


def test_report_reads_without_writing(files, tmp_path):
    """A reader opens read-only: a read-only file is readable, nothing is created or changed."""
    db = tmp_path / "ro.duckdb"
    shutil.copy(files / "oddit.duckdb", db)
    db.chmod(0o444)
    mtime = db.stat().st_mtime_ns
    st = Store(db, read_only=True)
    assert st.experiment(1)["name"] == "empty one" and st.done_missions(1) == set()
    with pytest.raises(Exception, match="opened read-only"):
        st.create_experiment("x")
    assert db.stat().st_mtime_ns == mtime and sorted(p.name for p in tmp_path.iterdir()) == ["ro.duckdb"]


LINKS = [
    ("views/live.py", {"vessel": "otter", "disturbance": "sensor", "random_onset": "false", "onset": "1e309"}),
    ("views/live.py", {"vessel": "otter", "seed": "1e400"}),
    ("views/live.py", {"seed": "nan"}),
    ("views/live.py", {"seed": "-7"}),
    ("views/live.py", {"vessel": "otter", "disturbance": "sensor", "sigma": "inf"}),
    ("views/live.py", {"vessel": "otter", "disturbance": "current", "vc": "-inf"}),
    ("views/live.py", {"maneuver": "zigzag", "zigzag": "1e999"}),
    ("views/live.py", {"vessel": "submarine", "twin": "../../../etc/passwd", "rule": "none", "mode": "psychic"}),
    ("views/live.py", {"fidelity": "matlab", "speed": "1e9x"}),
    ("views/compare.py", {"experiment": "99999999999999999999999999"}),
    ("views/compare.py", {"experiment": "-1", "run": "123456789012345678901234567890"}),
    ("views/twins.py", {"twin": "../../etc"}),
]


@pytest.mark.parametrize("page,params", LINKS, ids=[f"{p.split('/')[-1]}?{'&'.join(q)}" for p, q in LINKS])
def test_hostile_links_never_raise(page, params, tmp_path, monkeypatch):
    from streamlit.testing.v1 import AppTest

    monkeypatch.setenv("ODDIT_DB", str(tmp_path / "links.duckdb"))
    at = AppTest.from_file(str(ROOT / "app.py"), default_timeout=240)
    for k, v in params.items():
        at.query_params[k] = v
    at.switch_page(page)
    at.run()
    assert not at.exception, [e.message for e in at.exception]
