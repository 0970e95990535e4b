"""A vessel ODDIT does not simulate, from its logs alone: card, train, calibrate, inject, score.

The logs are the container ship's realistic-world missions renamed and rescaled as an unknown vessel
(its own column names, knots, degrees, deg/s, rps; rows dropped, a NaN row, a 20 s gap), so what the twin
should see is known; nothing of the container is simulated for the card twin."""
import numpy as np
import pandas as pd
import pytest

from oddit.cards import VesselCard, save_card
from oddit.detect import registry as R
from oddit.errors import ConfigError, DataError
from oddit.eval.calibrate import calibrate
from oddit.eval.missions import log_events
from oddit.inject import inject
from oddit.resample import read_with_card
from oddit.sim.scenario import free_scenario
from oddit.sim.simulate import simulate
from oddit.twin import DigitalTwin
from oddit.twin.card_twin import SPLITS, read_logs, split_missions, train_card_twin

KNOT = 1852 / 3600
CARD = VesselCard(
    name="harbour-ship", length_m=175.0,
    columns={"t": "time_s", "x": "north_m", "y": "east_m", "u": "stw [kn]", "v": "sway [m/s]", "r": "rot [deg/s]",
             "psi": "hdg [deg]", "p": "roll rate [deg/s]", "phi": "roll [deg]", "delta_r": "rudder [deg]",
             "n": "shaft [rps]"},
    units={"u": "kn", "r": "deg/s", "psi": "deg", "p": "deg/s", "phi": "deg", "delta_r": "deg", "n": "rps"},
    states=("u", "v", "r", "psi", "p", "phi"), controls=("delta_r", "n"), positions=("x", "y"))


def _as_unknown_vessel(m: pd.DataFrame, rng) -> pd.DataFrame:
    """One simulated mission as the unknown vessel logs it: measured positions, its units, 2 % of rows
    lost, one NaN row."""
    raw = pd.DataFrame({"time_s": m["t"], "north_m": m["x_meas"], "east_m": m["y_meas"], "stw [kn]": m["u"] / KNOT,
                        "sway [m/s]": m["v"], "rot [deg/s]": np.degrees(m["r"]),
                        "hdg [deg]": np.degrees(np.angle(np.exp(1j * m["psi"]))),
                        "roll rate [deg/s]": np.degrees(m["p"]), "roll [deg]": np.degrees(m["phi"]),
                        "rudder [deg]": np.degrees(m["delta_r"]), "shaft [rps]": m["n"] / 60.0})
    raw = raw[rng.uniform(size=len(raw)) > 0.02].reset_index(drop=True)
    raw.loc[len(raw) // 2, "rudder [deg]"] = np.nan
    return raw


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    """Six normal trials of 15 min (four logs to train and validate on, two held out) and the folder."""
    folder = tmp_path_factory.mktemp("logs")
    runs = simulate([free_scenario("container", "zigzag", seed=500 + k, duration=900.0, world="realistic")
                     for k in range(6)])
    rng = np.random.default_rng(0)
    raws = [_as_unknown_vessel(g, rng) for _, g in runs.groupby("mission", sort=True)]
    raws[3] = raws[3][~raws[3]["time_s"].between(300, 320)]           # a gap: two segments of one trial
    for k, raw in enumerate(raws[:4]):
        raw.to_csv(folder / f"trial{k}.csv", index=False)
    save_card(CARD, folder / "card.toml")
    return folder, raws[4:]


@pytest.fixture(scope="module")
def card_twin(logs, tmp_path_factory):
    folder, _ = logs
    out = tmp_path_factory.mktemp("twins") / "harbour-ship"
    said = []
    twin = train_card_twin(CARD, [folder], out, profile="test", seed=0, say=said.append)
    return twin, out, said


def test_the_logs_are_read_as_they_come(logs):
    folder, _ = logs
    frame, notes = read_logs([folder], CARD)
    assert sorted(frame["mission"].unique()) == ["trial0", "trial1", "trial2", "trial3/1", "trial3/2"]
    assert any("1 row(s) with missing" in n for n in notes) and any("trial3.csv: 1 gap(s)" in n for n in notes)
    np.testing.assert_allclose(frame.groupby("mission")["t"].diff().dropna(), 1.0, atol=1e-9)
    assert frame["n"].between(0, 200).all() and np.abs(frame["delta_r"]).max() < np.radians(40)   # rpm, rad


def test_the_split_is_by_mission_and_stated(logs):
    frame, _ = read_logs([logs[0]], CARD)
    train, val, words = split_missions(frame, seed=0)
    assert set(train["source"]).isdisjoint(val["source"])              # a trial's two segments stay together
    assert val["source"].nunique() == 1 and train["source"].nunique() == 3
    assert "3 training mission(s)" in words and "1 validation mission(s)" in words
    with pytest.raises(DataError, match="two or more"):
        split_missions(frame[frame["mission"] == "trial0"])


def test_a_card_twin_trains_on_the_logs_and_keeps_its_splits(card_twin):
    twin, out, said = card_twin
    assert twin.vessel == "harbour-ship" and twin.card == CARD and twin.maneuver is None
    assert twin.features == ("u", "v", "r", "psi", "p", "phi", "delta_r", "n")
    assert all((out / n).is_file() for n in SPLITS)
    assert any("warning" in s and "3 h" in s for s in said)          # 15 min of validation is too little
    back = DigitalTwin.load(out)
    assert back.card == CARD and back.name == "harbour-ship"


def test_a_card_twin_is_calibrated_on_its_logs_alone(card_twin, monkeypatch):
    import oddit.sim.simulate as sim

    twin, out, _ = card_twin
    monkeypatch.setattr(sim, "simulate", lambda *a, **k: pytest.fail("a card twin simulated"))
    cal = calibrate(twin, out, modes=("causal",))
    assert cal.recommended in R.applicable(R.candidates_for("realistic", card=True), twin.vessel, None)
    refused = {d for d in R.CARD_CANDIDATES if R.needs_plan(d) or (R.needs_current(d) and "Vc" not in twin.columns)
               or R.needs_fixes(d) or R.needs_drift(d)}   # a card declares no periodic USBL fixes, no ground speeds
    assert set(cal.validation) == set(R.CARD_CANDIDATES) - refused
    assert not any(R.needs_plan(d) or R.needs_model(d) for d in cal.validation)
    events = log_events(pd.read_parquet(out / SPLITS[1]), twin, 0)[2]
    assert [e.split(" on ")[0] for e in events[:4]] == ["gnss-noise", "control-freeze delta_r", "control-freeze n",
                                                        "control-bias delta_r"]


def test_short_validation_is_cross_fitted_every_mission_scored_out_of_fold(card_twin, monkeypatch):
    """15 min of validation is too short for 1 false alarm per hour: each of the five segments (four
    trials) is validation once, scored by a twin that did not train on it, and the budget is fitted on
    all their hours; a second calibration reuses the fold twins; crossfit=False goes back to the split."""
    import json
    import shutil

    from oddit.eval.crossfit import CrossFitted

    twin, out, _ = card_twin
    train, val = (pd.read_parquet(out / n) for n in SPLITS)
    calibrate(twin, out, modes=("causal",))
    saved = json.loads((out / "calibration.json").read_text())
    folds = saved["validation_basis"]["missions"]
    assert len(folds) == 3 and folds[0] == sorted(val["source"].unique())
    assert sorted(m for f in folds for m in f) == sorted(set(train["source"]) | set(val["source"]))   # each once
    hours = (len(train) + len(val)) / 3600.0                                # the samples are 1 s apart
    assert saved["recommended"]["validation_normal_hours"] == pytest.approx(hours, abs=1e-3)
    data = CrossFitted(twin, out, 0, say=lambda _: None)
    for f in data.folds:                                                  # out of fold: never trained on
        assert set(f.train["source"]).isdisjoint(f.normal["source"]) and len(f.train) + len(f.normal) == len(train) + len(val)
        assert (out / "crossfit" / f"fold{f.number}" / "fold.json").is_file()
    assert len(data.windows) == len(data.events) == 4 * 5                  # four faults per segment, pooled
    det = _calibrated_oddit(twin, out)
    assert [data.scored(det, part)["mission"].nunique() for part in ("normal", "disturbed")] == [5, 20]
    monkeypatch.setattr(DigitalTwin, "fit", lambda *a, **k: pytest.fail("a kept fold twin was trained again"))
    calibrate(twin, out, modes=("causal",), detectors=("oddit",))
    copy = out.parent / "harbour-ship-split-only"
    shutil.copytree(out, copy)
    calibrate(twin, copy, modes=("causal",), crossfit=False)
    alone = json.loads((copy / "calibration.json").read_text())
    assert alone["validation_basis"] == {"folds": 1}
    assert alone["recommended"]["validation_normal_hours"] == pytest.approx(len(val) / 3600.0, abs=1e-3)


def _calibrated_oddit(twin, out):
    from oddit.detect.calibration import read_calibration

    return read_calibration(twin, out, ("causal",), ("calibrated",)).detector("oddit", twin, "causal", "calibrated")


def test_simulator_detectors_are_unavailable_and_say_why(card_twin):
    twin, out, _ = card_twin
    assert "card vessel, which ODDIT does not simulate" in R.unavailable_why("ekf", twin.vessel, None)
    assert "whose pilot ODDIT does not have" in R.unavailable_why("oddit+steer", twin.vessel, None)
    with pytest.raises(ConfigError, match="plan mode runs the vessel's own pilot"):
        DigitalTwin("x", card=CARD, future_controls="plan")
    with pytest.raises(ConfigError, match="simulated vessel's name"):
        DigitalTwin("otter", card=VesselCard(**{**CARD.__dict__, "name": "otter"}))


def test_a_held_out_log_is_scored_in_its_own_columns_with_an_injected_fault(card_twin, logs, tmp_path):
    from oddit.cli import main

    twin, out, _ = card_twin
    calibrate(twin, out, modes=("causal",))
    held = logs[1][0]
    faulty = inject(held, CARD, "gnss-noise", onset=400.0, magnitude=0.1 * CARD.length_m, seed=2)
    faulty.to_csv(tmp_path / "faulty.csv", index=False)
    assert main(["score", "--twin", str(out), "--input", str(tmp_path / "faulty.csv"), "--detector",
                 "oddit-norm+pos+rms", "--out", str(tmp_path / "s.csv")]) == 0
    s = pd.read_csv(tmp_path / "s.csv")
    # 17.5 m of fix noise against a fix a few metres good: the RMS check cannot miss it for long
    assert s.loc[s["t"] >= 460, "alarm"].mean() > 0.9


def test_card_detectors_are_causal(card_twin, logs):
    twin, out, _ = card_twin
    cal = calibrate(twin, out, modes=("causal",))
    clean, _ = read_with_card(logs[1][1], CARD)
    later = clean.copy()
    cut = clean["t"].iloc[0] + 500
    later.loc[later["t"] > cut, ["u", "r", "delta_r", "x_meas"]] *= 1.5
    for name in cal.validation:
        det = cal.detector(name, twin, "causal", "calibrated")
        a, b = det.score(clean), det.score(later)
        upto = a["t"] <= cut
        np.testing.assert_array_equal(a.loc[upto, "score"].to_numpy(), b.loc[upto, "score"].to_numpy(),
                                      err_msg=name)


def test_the_cli_trains_a_card_twin_and_refuses_impossible_combinations(logs, tmp_path, capsys):
    from oddit.cli import main

    folder, _ = logs
    card = str(folder / "card.toml")
    assert main(["train", "--card", card, "--data", str(folder / "trial0.csv"), str(folder / "trial1.csv"),
                 "--profile", "test", "--no-calibrate", "--out", str(tmp_path / "tw")]) == 0
    err = capsys.readouterr().err
    assert "1 training mission(s)" in err and "1 validation mission(s)" in err and "warning" in err
    assert DigitalTwin.load(tmp_path / "tw").card == CARD
    for extra, words in ((["--vessel", "otter"], "drop --vessel"), (["--mode", "plan"], "causal or recorded"),
                         (["--profile", "standard"], "quick, paper or test")):
        with pytest.raises(SystemExit) as e:
            main(["train", "--card", card, "--data", str(folder), *extra, "--out", str(tmp_path / "no")])
        assert e.value.code == 2 and words in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["train", "--card", card, "--out", str(tmp_path / "no")])
    assert "--card needs --data" in capsys.readouterr().err
    assert not (tmp_path / "no").exists()


def test_an_installed_card_twin_is_listed_and_found_by_its_vessels_name(card_twin, tmp_path, monkeypatch, capsys):
    import shutil

    from oddit.cli import main
    from oddit.detect.recommend import resolve_twin
    from oddit.twin.installed import installed_twins, variant_name

    twin, out, _ = card_twin
    calibrate(twin, out, modes=("causal",))
    monkeypatch.setenv("ODDIT_TWINS", str(tmp_path))
    shutil.copytree(out, tmp_path / "harbour-ship-quick")
    (name, man), = installed_twins()
    assert name == "harbour-ship-quick" and variant_name(man) == "harbour-ship"
    assert resolve_twin("harbour-ship") == tmp_path / "harbour-ship-quick"       # a log of no stated world
    assert main(["twins"]) == 0
    assert "harbour-ship-quick" in capsys.readouterr().out


def test_logs_with_a_labelled_fault_are_refused_for_training(logs, tmp_path):
    folder, held = logs
    labelled = VesselCard(**{**CARD.__dict__, "columns": {**CARD.columns, "ood": "fault"}})
    held[0].assign(fault=(held[0]["time_s"] > 300).astype(int)).to_csv(tmp_path / "faulty.csv", index=False)
    with pytest.raises(DataError, match="faulty.csv has .* seconds labelled ood = 1; a twin trains on normal logs only"):
        read_logs([tmp_path / "faulty.csv"], labelled)
    (tmp_path / "empty").mkdir()
    with pytest.raises(DataError, match="holds no .csv or .parquet log"):
        read_logs([tmp_path / "empty"], CARD)
    with pytest.raises(DataError, match="no log at"):
        read_logs([tmp_path / "missing.csv"], CARD)
