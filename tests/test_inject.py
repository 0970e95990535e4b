"""Faults injected into a log in its own columns and units (oddit.inject), and `oddit inject`.

The log is an unknown vessel's (tests/test_cards.py): positions in metres and in feet, rudder in degrees."""
import numpy as np
import pandas as pd
import pytest

from oddit.cards import VesselCard, builtin_card
from oddit.errors import ConfigError
from oddit.inject import inject, parse_magnitude
from tests.test_cards import CARD, _raw_log

T = np.round(np.arange(0.0, 1200.0, 0.5), 6)      # 2 Hz, 20 min


def _two_missions():
    a, b = _raw_log(T), _raw_log(T[:1000] + 5000.0)            # the second starts at 5000 s
    return pd.concat([a.assign(trip="a"), b.assign(trip="b")], ignore_index=True)


MCARD = VesselCard(**{**CARD.__dict__, "columns": {**CARD.columns, "mission": "trip"}})


def test_gnss_noise_in_ship_lengths_from_each_missions_onset():
    log = _two_missions()
    sigma = parse_magnitude("0.1L", "gnss-noise", MCARD)
    assert sigma == pytest.approx(1.2)                            # 0.1 x 12 m
    out = inject(log, MCARD, "gnss-noise", onset=300, magnitude=sigma, seed=4)
    since = log["Time (s)"] - log.groupby("trip")["Time (s)"].transform("min")
    np.testing.assert_array_equal(out["ood"], (since >= 300).astype(int))
    on = out["ood"] == 1
    for col in ("North [m]", "East [m]"):
        err = out[col] - log[col]
        assert (err[~on] == 0).all()
        assert err[on].std() == pytest.approx(1.2, rel=0.05)      # 3,400 draws: the std within 5 %
    kept = [c for c in log.columns if c not in ("North [m]", "East [m]")]
    pd.testing.assert_frame_equal(out[kept], log[kept])            # every other column as it was
    assert list(out.columns) == [*log.columns, "ood"]


def test_a_jump_in_a_log_in_feet_is_the_metres_asked_for():
    log = _raw_log(T).assign(**{"North [m]": lambda d: d["North [m]"] / 0.3048, "East [m]": lambda d: d["East [m]"] / 0.3048})
    card = VesselCard(**{**CARD.__dict__, "units": {**CARD.units, "x": "ft", "y": "ft"}})
    out = inject(log, card, "gnss-jump", onset=600, magnitude=10.0, seed=1)
    on = out["ood"] == 1
    dx = (out["North [m]"] - log["North [m]"]) * 0.3048
    dy = (out["East [m]"] - log["East [m]"]) * 0.3048
    np.testing.assert_allclose(np.hypot(dx[on], dy[on]), 10.0, rtol=1e-9)
    assert (dx[~on] == 0).all() and np.ptp(dx[on]) < 1e-9


def test_freezes_hold_the_value_at_the_onset_for_the_duration():
    log = _raw_log(T)
    out = inject(log, CARD, "gnss-freeze", onset=100, duration=60)
    on = out["ood"] == 1
    assert on.sum() == 120                                         # 60 s at 2 Hz
    at = log.loc[log["Time (s)"] == 100.0, "North [m]"].item()
    assert (out.loc[on, "North [m]"] == at).all()
    assert (out.loc[~on, "North [m]"] == log.loc[~on, "North [m]"]).all()
    out = inject(log, CARD, "control-freeze", onset=100, control="Rudder [deg]")      # the log's own name
    at = log.loc[log["Time (s)"] == 100.0, "Rudder [deg]"].item()
    assert (out.loc[out["ood"] == 1, "Rudder [deg]"] == at).all()


def test_control_bias_and_drift_are_in_the_columns_own_unit():
    log = _raw_log(T)
    out = inject(log, CARD, "control-bias", onset=200, magnitude=10.0, control="delta_r")
    on = out["ood"] == 1
    np.testing.assert_allclose((out["Rudder [deg]"] - log["Rudder [deg]"])[on], 10.0)       # 10 deg, as the log
    out = inject(log, CARD, "control-drift", onset=200, magnitude=3.0, control="delta_r")
    d = out["Rudder [deg]"] - log["Rudder [deg]"]
    t = log["Time (s)"]
    np.testing.assert_allclose(d[t >= 200], 3.0 * (t[t >= 200] - 200) / 60, atol=1e-9)   # 3 deg per minute
    assert (d[t < 200] == 0).all()


def test_a_simulated_vessel_takes_its_own_card():
    log = pd.DataFrame({"t": np.arange(600.0), "x": np.zeros(600), "y": np.zeros(600), "u": 1.0, "v": 0.0,
                        "r": 0.0, "psi": 0.0, "delta_r": 0.0})
    out = inject(log, builtin_card("mariner"), "gnss-jump", onset=100, magnitude=parse_magnitude("1L", "gnss-jump",
                                                                                                  builtin_card("mariner")))
    np.testing.assert_allclose(np.hypot(out["x"], out["y"])[100:], 160.93, rtol=1e-9)


@pytest.mark.parametrize("kind, kwargs, words", [
    ("gnss-warp", {}, "unknown fault kind 'gnss-warp'; expected one of gnss-noise"),
    ("control-bias", {"magnitude": 1.0}, "--control: one of delta_r, n"),
    ("control-bias", {"magnitude": 1.0, "control": "thruster"}, "not a control of card 'unknown'"),
    ("gnss-noise", {"magnitude": 1.0, "onset": 5000.0}, "after the end of every mission"),
    ("gnss-noise", {"magnitude": 1.0, "onset": -1.0}, "--onset"),
])
def test_bad_injections_name_the_problem(kind, kwargs, words):
    kwargs = {"onset": 100.0, **kwargs}
    with pytest.raises(ConfigError, match=words.replace("(", r"\(")):
        inject(_raw_log(T), CARD, kind, **kwargs)


@pytest.mark.parametrize("text, kind, words", [
    ("0.1L", "control-bias", "ship lengths (L) measure GNSS faults only"),
    ("abc", "gnss-noise", "not a number"),
    ("-2", "gnss-noise", "positive"),
    ("3", "gnss-freeze", "takes no magnitude"),
    (None, "control-bias", "needs --magnitude"),
])
def test_bad_magnitudes_name_the_problem(text, kind, words):
    with pytest.raises(ConfigError, match=words.replace("(", r"\(").replace(")", r"\)")):
        parse_magnitude(text, kind, CARD)


def test_the_cli_injects_into_a_copy_and_refuses_a_bad_call(tmp_path, capsys):
    from oddit.cards import save_card
    from oddit.cli import main

    _raw_log(T).to_csv(tmp_path / "log.csv", index=False)
    save_card(CARD, tmp_path / "card.toml")
    assert main(["inject", "--card", str(tmp_path / "card.toml"), "--input", str(tmp_path / "log.csv"), "--kind",
                 "control-bias", "--control", "delta_r", "--onset", "300", "--magnitude", "10",
                 "--out", str(tmp_path / "bias.csv")]) == 0
    out = pd.read_csv(tmp_path / "bias.csv")
    assert out["ood"].sum() == (T >= 300).sum()
    with pytest.raises(SystemExit) as e:
        main(["inject", "--card", "no-such-card", "--input", str(tmp_path / "log.csv"), "--kind", "gnss-freeze",
              "--onset", "3", "--out", str(tmp_path / "x.csv")])
    assert e.value.code == 2 and "neither a card file nor a simulated vessel" in capsys.readouterr().err
    assert not (tmp_path / "x.csv").exists()
