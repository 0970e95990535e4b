"""Vessel cards and logs as they come: a card's file, its drafting from a header, and a log of an unknown
vessel (10 Hz, irregular steps, gaps, NaN rows, degrees, rps, knots) read onto the 1 s grid.

Expected values come from the analytic signals the logs are made of, not from the code under test."""
import math
import re
import textwrap

import numpy as np
import pandas as pd
import pytest

from oddit.cards import VesselCard, builtin_card, card_toml, draft_card, load_card, save_card
from oddit.errors import ConfigError, DataError
from oddit.resample import read_with_card
from oddit.vessels import UNITS, VESSEL_NAMES, get_vessel

ISSUE_CARD = textwrap.dedent("""\
    name = "my-vessel"
    length_m = 3.0
    [columns]
    t = "time [s]"
    x = "north [m]"
    y = "east [m]"
    u = "surge [m/s]"
    v = "sway [m/s]"
    r = "yaw rate [rad/s]"
    psi = "heading [rad]"
    delta_r = "rudder [deg]"
    n = "propeller [rps]"
    [units]
    delta_r = "deg"
    n = "rps"
    [features]
    states = ["u", "v", "r", "psi"]
    controls = ["delta_r", "n"]
    positions = ["x", "y"]
    """)
KNOT = 1852 / 3600            # [m/s]


def _signals(t):
    """The unknown vessel's true motion in SI units and radians, as functions of time [s]."""
    return {"u": 1.5 + 0.2 * np.sin(0.01 * t), "v": 0.05 * np.cos(0.02 * t), "r": 0.02 * np.sin(0.005 * t),
            "psi": 3.0 + 4.0 * (1 - np.cos(0.005 * t)), "delta_r": 0.1 * np.sin(0.03 * t), "n": 600 + 60 * np.sin(0.004 * t),
            "x": 1.5 * t, "y": 0.2 * t}


def _raw_log(t):
    """A log of that motion as an unknown vessel writes it: its own names, knots, degrees, deg/s, rps."""
    s = _signals(t)
    return pd.DataFrame({"Time (s)": t, "North [m]": s["x"], "East [m]": s["y"], "Surge (kn)": s["u"] / KNOT,
                         "sway [m/s]": s["v"], "ROT [deg/s]": np.degrees(s["r"]),
                         "Heading [deg]": np.degrees(np.angle(np.exp(1j * s["psi"]))),   # wrapped to +-180
                         "Rudder [deg]": np.degrees(s["delta_r"]), "Prop [rps]": s["n"] / 60, "notes": "x"})


CARD = VesselCard(name="unknown", length_m=12.0,
                  columns={"t": "Time (s)", "x": "North [m]", "y": "East [m]", "u": "Surge (kn)", "v": "sway [m/s]",
                           "r": "ROT [deg/s]", "psi": "Heading [deg]", "delta_r": "Rudder [deg]", "n": "Prop [rps]"},
                  units={"u": "kn", "r": "deg/s", "psi": "deg", "delta_r": "deg", "n": "rps"},
                  states=("u", "v", "r", "psi"), controls=("delta_r", "n"), positions=("x", "y"))


def test_the_issues_card_reads_and_survives_a_round_trip(tmp_path):
    p = tmp_path / "my.toml"
    p.write_text(ISSUE_CARD)
    card = load_card(p)
    assert card.name == "my-vessel" and card.length_m == 3.0
    assert card.columns["psi"] == "heading [rad]" and card.unit("n") == "rps" and card.unit("u") == "m/s"
    assert card.states == ("u", "v", "r", "psi") and card.controls == ("delta_r", "n")
    save_card(card, tmp_path / "again.toml")
    assert load_card(tmp_path / "again.toml") == card


def test_a_card_edited_as_a_table_is_the_card_the_edit_says():
    """The Twins page's form: card_rows -> edited rows -> card_from_rows."""
    from oddit.cards import card_from_rows, card_rows

    rows = card_rows(CARD)
    assert card_from_rows(CARD, rows) == CARD                          # unchanged: the same card
    assert {r["quantity"]: r["role"] for r in rows}["t"] == "time" and rows[3]["unit"] == "kn"
    edited = [dict(r) for r in rows if r["quantity"] != "v"]            # sway not logged after all
    next(r for r in edited if r["quantity"] == "psi")["unit"] = "rad"   # the heading was in radians
    edited.append({"quantity": "Vc", "log column": "notes", "unit": "", "role": "current"})
    card = card_from_rows(CARD, edited, length_m=14.5)
    assert card.length_m == 14.5 and "v" not in card.columns and card.states == ("u", "r", "psi")
    assert "psi" not in card.units and card.unit("psi") == "rad" and card.current == "Vc"
    with pytest.raises(ConfigError, match="row 2: quantity 'x' is mapped twice"):
        card_from_rows(CARD, [rows[1], rows[1]])
    with pytest.raises(ConfigError, match="row 1: give both the quantity and its log column"):
        card_from_rows(CARD, [{"quantity": "u", "log column": "", "role": "state"}])
    with pytest.raises(ConfigError, match="\\[features\\] states is empty"):
        card_from_rows(CARD, [r for r in rows if r["role"] != "state"])


@pytest.mark.parametrize("vessel", VESSEL_NAMES)
def test_each_simulated_vessel_has_a_card_of_its_own(vessel, tmp_path):
    card = builtin_card(vessel)
    v = get_vessel(vessel)
    assert card.states == v.feature_states and card.length_m == v.length_m > 0
    assert (*card.controls, *((card.current,) if card.current else ())) == v.twin_controls("observed")
    save_card(card, tmp_path / "c.toml")
    assert load_card(tmp_path / "c.toml") == card


@pytest.mark.parametrize("edit, words", [
    (('delta_r = "deg"\n', 'delta_r = "deg"\npsi = "m/s"\n'), "not a unit of heading (rad); valid: deg"),
    (('n = "rps"', 'n = "furlongs"'), "unknown unit; propeller speed may be in 1/s, hz, rpm, rps"),
    (('t = "time [s]"\n', ''), "lacks t"),
    (('controls = ["delta_r", "n"]', 'controls = ["delta_r", "n", "n_left"]'), "n_left"),
    (('length_m = 3.0', 'length_m = -1'), "length_m"),
    (('name = "my-vessel"', 'name = "my-vessel"\nwidth = 2'), "unknown key(s) width"),
])
def test_a_bad_card_names_the_problem_and_what_would_be_valid(tmp_path, edit, words):
    assert edit[0] in ISSUE_CARD
    p = tmp_path / "bad.toml"
    p.write_text(ISSUE_CARD.replace(*edit))
    with pytest.raises(ConfigError, match=re.escape(words)):
        load_card(p)


def test_a_missing_card_file_says_how_to_draft_one(tmp_path):
    with pytest.raises(ConfigError, match="vessel-card --from"):
        load_card(tmp_path / "none.toml")


def test_a_card_is_drafted_from_a_logs_header_and_values():
    t = np.arange(0.0, 60.0, 0.1)
    raw = _raw_log(t).rename(columns={"ROT [deg/s]": "yaw_rate"})         # no unit stated, values in deg/s
    card, notes = draft_card(raw, name="unknown", length_m=12.0)
    assert card.columns == {"t": "Time (s)", "x": "North [m]", "y": "East [m]", "u": "Surge (kn)", "v": "sway [m/s]",
                            "r": "yaw_rate", "psi": "Heading [deg]", "delta_r": "Rudder [deg]", "n": "Prop [rps]"}
    assert card.unit("psi") == "deg" and card.unit("delta_r") == "deg" and card.unit("n") == "rps"
    assert card.unit("u") == "kn" and card.unit("v") == "m/s"
    assert card.unit("r") == "deg/s" and "against the heading" in notes["r"]     # judged from the turn
    assert card.states == ("u", "v", "r", "psi") and card.controls == ("delta_r", "n") and card.current is None
    assert "notes" in notes["(unmapped)"] and "length" in notes["length_m"]


@pytest.mark.parametrize("vessel, maneuver", [("otter", "waypoint"), ("mariner", "zigzag"), ("remus100", "waypoint")])
def test_a_card_drafted_from_a_simulated_log_is_the_vessels_own(vessel, maneuver):
    from oddit.sim.scenario import Scenario
    from oddit.sim.simulate import simulate

    log = simulate([Scenario(vessel, maneuver, seed=1, duration=200.0, world="realistic")])
    card, notes = draft_card(log, name="x", length_m=2.0)
    own = builtin_card(vessel)
    assert (card.states, card.controls, card.current) == (own.states, own.controls, own.current)
    assert card.columns["x"] == "x_meas" and card.columns["y"] == "y_meas"      # what its instruments said
    assert card.units == {c: UNITS[c] for c in card.columns if c not in ("mission", "ood")}
    assert "x_true" in notes["(unmapped)"]


def test_drafting_without_a_time_column_says_what_to_name_it():
    with pytest.raises(DataError, match="which column is time"):
        draft_card(pd.DataFrame({"a": [1.0, 2.0], "heading": [0.0, 0.1]}))


def test_a_10_hz_log_in_knots_degrees_and_rps_reads_onto_the_1_s_grid():
    t = np.round(np.arange(0.0, 600.0 + 1e-9, 0.1), 6)
    got, rep = read_with_card(_raw_log(t), CARD, source="trial")
    assert list(got["mission"].unique()) == ["trial"]
    np.testing.assert_allclose(np.diff(got["t"]), 1.0, atol=1e-9)
    assert len(got) == 601 and rep.segments == 1 and math.isclose(rep.step_s, 0.1, rel_tol=1e-6)
    want = _signals(got["t"].to_numpy())
    np.testing.assert_allclose(got["u"], want["u"], atol=1e-4)              # knots -> m/s
    np.testing.assert_allclose(got["r"], want["r"], atol=1e-6)              # deg/s -> rad/s
    np.testing.assert_allclose(got["delta_r"], want["delta_r"], atol=1e-4)  # deg -> rad
    np.testing.assert_allclose(got["n"], want["n"], atol=1e-3)              # rps -> rpm
    psi = got["psi"].to_numpy()                  # wrapped at +-180 deg in the log, continuous here
    assert np.abs(np.diff(psi)).max() < 0.05
    # a mean over 1 s of a curved signal is off by about f'' * var = 1e-4 rad/s^2 * (1 s^2 / 12) / 2
    np.testing.assert_allclose(np.angle(np.exp(1j * (psi - want["psi"]))), 0.0, atol=2e-5)
    assert "notes" not in got.columns


def test_irregular_steps_gaps_nan_rows_and_repeated_times_are_counted_not_refused():
    rng = np.random.default_rng(3)
    t = np.cumsum(rng.uniform(0.05, 0.25, size=6000))                     # irregular, ~0.15 s
    t = t[(t < 300) | (t > 340)]                                           # a 40 s gap
    raw = _raw_log(t)
    raw.loc[100:104, "Rudder [deg]"] = np.nan                              # 5 NaN rows: dropped, joined again
    raw["Surge (kn)"] = raw["Surge (kn)"].astype(object)
    raw.loc[200, "Surge (kn)"] = "n/a"                                     # text: a missing value
    raw = pd.concat([raw, raw.iloc[[50]]]).reset_index(drop=True)          # one repeated time
    got, rep = read_with_card(raw, CARD, source="trial")
    assert rep.missing_rows == 6 and rep.missing_by_column == {"Surge (kn)": 1, "Rudder [deg]": 5}
    assert rep.repeated_times == 1 and rep.gaps == 1 and rep.longest_gap_s > 40
    assert sorted(got["mission"].unique()) == ["trial/1", "trial/2"]
    for _, g in got.groupby("mission"):
        np.testing.assert_allclose(np.diff(g["t"]), 1.0, atol=1e-9)         # no instant made up in the gap
        assert g["t"].iloc[-1] < 300 or g["t"].iloc[0] > 340
        want = _signals(g["t"].to_numpy())
        np.testing.assert_allclose(g["u"], want["u"], atol=2e-3)
        np.testing.assert_allclose(g["delta_r"], want["delta_r"], atol=2e-3)
    assert any("gap" in n for n in rep.notes()) and any("6 row(s)" in n for n in rep.notes())


def test_interpolation_is_the_other_resampling_and_labels_keep_any_ood_second():
    t = np.round(np.arange(0.0, 100.0 + 1e-9, 0.1), 6)
    raw = _raw_log(t).assign(label=(t >= 50.3).astype(int))
    card = VesselCard(**{**CARD.__dict__, "columns": {**CARD.columns, "ood": "label"}, "resample": "interpolate"})
    got, _ = read_with_card(raw, card)
    want = _signals(got["t"].to_numpy())
    np.testing.assert_allclose(got["u"], want["u"], atol=1e-9)                # exact at the samples
    np.testing.assert_array_equal(got["ood"].to_numpy(), (got["t"].to_numpy() >= 50).astype(int))


def test_a_log_without_a_mapped_column_or_in_the_wrong_unit_is_refused_by_name():
    t = np.arange(0.0, 60.0, 0.5)
    with pytest.raises(DataError, match="'Prop \\[rps\\]' \\(n\\)"):
        read_with_card(_raw_log(t).drop(columns="Prop [rps]"), CARD)
    wrong = VesselCard(**{**CARD.__dict__, "units": {**CARD.units, "delta_r": "rad"}})     # degrees read as rad
    with pytest.raises(DataError, match='delta_r = "deg"'):
        read_with_card(_raw_log(t), wrong)
    with pytest.raises(DataError, match="holds no number"):
        read_with_card(_raw_log(t).assign(**{"Prop [rps]": "fast"}), CARD)


def test_the_cli_drafts_a_card_that_reads_its_log(tmp_path):
    from oddit.cli import main

    t = np.round(np.arange(0.0, 120.0, 0.1), 6)
    _raw_log(t).to_csv(tmp_path / "log.csv", index=False)
    assert main(["vessel-card", "--from", str(tmp_path / "log.csv"), "--name", "unknown", "--length", "12",
                 "--out", str(tmp_path / "card.toml")]) == 0
    card = load_card(tmp_path / "card.toml")
    assert card.length_m == 12.0 and card.unit("psi") == "deg"
    got, rep = read_with_card(pd.read_csv(tmp_path / "log.csv"), card)
    assert rep.segments == 1 and len(got) == 120
    assert "#" in (tmp_path / "card.toml").read_text()        # what was guessed, beside each mapping
    assert card_toml(card).startswith('name = "unknown"')
