"""Users' mission logs (oddit.logs): read, check, resample, keep in the uploads folder, train on them."""
import io
import time

import numpy as np
import pandas as pd
import pytest

from oddit import logs
from oddit.errors import ConfigError, DataError
from oddit.sim.scenario import Disturbance, Scenario, generate_waypoints
from oddit.sim.simulate import simulate
from oddit.vessels import VESSEL_NAMES

DISTURBED = Scenario("otter", "waypoint", seed=3, duration=400.0, waypoints=generate_waypoints("otter", 1, seed=3)[0],
                     disturbance=Disturbance("current", 1.0, onset=200.0, duration=100.0))   # a turn in the first 400 s


@pytest.fixture(scope="module")
def mission() -> pd.DataFrame:
    return simulate([DISTURBED])


@pytest.fixture
def uploads(tmp_path, monkeypatch):
    folder = tmp_path / "data" / "uploads"
    monkeypatch.setenv("ODDIT_UPLOADS", str(folder))
    return folder


def _csv(df: pd.DataFrame) -> bytes:
    return df.to_csv(index=False).encode()


def test_a_simulated_mission_is_already_canonical(mission):
    out, notes = logs.check_log(mission, "otter")
    assert notes == ()
    cols = [c for c in mission.columns if c not in ("disturbance", "world")]
    np.testing.assert_array_equal(out[cols].to_numpy(dtype=float), mission[cols].to_numpy(dtype=float))
    assert out.attrs["vessel"] == "otter"


def test_a_faster_log_is_put_on_the_1s_grid():
    """A 0.1 s log of the same mission equals the 1 s log at every second (the simulator records both)."""
    fine = simulate([DISTURBED], record_every=0.1)
    coarse = simulate([DISTURBED])
    out, notes = logs.check_log(fine, "otter")
    assert any("resampled from 0.1 s" in n for n in notes)
    assert len(out) == len(coarse)
    for c in ("t", "x", "u", "psi", "n_left"):        # (Vc carries measurement noise drawn per record)
        np.testing.assert_allclose(out[c].to_numpy(), coarse[c].to_numpy(), rtol=0, atol=1e-9, err_msg=c)
    np.testing.assert_array_equal(out["ood"].to_numpy(), coarse["ood"].to_numpy())     # labels held, not blended


@pytest.mark.parametrize("wrap", [lambda psi: np.mod(psi, 2 * np.pi), lambda psi: psi + 4 * np.pi])
def test_a_heading_kept_in_0_to_2pi_is_made_continuous(wrap):
    """As a simulated mission: continuous, from a start in [-pi, pi] (the twins were trained so)."""
    mission = simulate([Scenario("otter", "waypoint", seed=0, duration=1500.0)])
    wrapped = mission.assign(psi=wrap(mission["psi"]))
    assert not np.allclose(wrapped["psi"], mission["psi"])
    out, notes = logs.check_log(wrapped, "otter")
    np.testing.assert_allclose(out["psi"].to_numpy(), mission["psi"].to_numpy(), atol=1e-9)
    assert any("continuous" in n for n in notes)


@pytest.mark.parametrize("change, words", [
    (lambda d: d.drop(columns=["u", "x"]), ["lacks column(s) x, u", "an otter log", "required: t, x, y"]),
    (lambda d: d.assign(phi=np.degrees(d["phi"]) + 100), ["column phi", "looks like degrees", "radians"]),
    (lambda d: d.assign(r=np.degrees(d["r"]) * 40), ["column r", "deg/s", "rad/s"]),
    (lambda d: d.assign(psi=np.degrees(d["psi"])), ["psi", "times faster than the yaw rate", "degrees"]),
    (lambda d: d.assign(u="fast"), ["column u must hold finite numbers", "'fast'"]),
    (lambda d: d.assign(v=d["v"].where(d.index > 800)), ["column v must hold finite numbers", "row 0",
                                                         "more than half"]),
    (lambda d: d.iloc[::2], ["sampled every 2 s", "1 s"]),
    (lambda d: pd.concat([d.iloc[:5], d.iloc[4:]]), ["repeats the time t = 4 s"]),
    (lambda d: d.assign(ood=d["ood"] * 2), ["column ood", "0 or 1"]),
    (lambda d: d.assign(delta_r=0.0), ["delta_r", "does not have"]),
])
def test_bad_logs_are_refused_by_name(mission, change, words):
    bad = change(mission.copy())
    before = bad.copy()
    with pytest.raises(DataError) as e:
        logs.check_log(bad, "otter")
    for w in words:
        assert w in str(e.value), (w, str(e.value))
    pd.testing.assert_frame_equal(bad, before)             # nothing of the input is changed


def test_a_log_with_gaps_and_bad_rows_is_kept_as_a_careful_user_would(mission):
    """As a vessel card's log: a NaN and a text row dropped and counted, a 10 s gap splits the mission
    in two (no window spans it); every kept value is the log's own."""
    log = mission.copy()
    log["u"] = log["u"].astype(object)
    log.loc[7, "v"], log.loc[30, "u"] = np.nan, "fast"
    log = log.drop(index=range(100, 110))
    out, notes = logs.check_log(log, "otter")
    assert list(pd.unique(out["mission"])) == ["0/1", "0/2"]
    grid = mission["t"].drop(index=range(100, 110)).to_numpy()     # a lost second is filled on the 1 s grid
    np.testing.assert_array_equal(out["t"].to_numpy(), grid)
    kept = mission.drop(index=[7, 30, *range(100, 110)])
    at = np.isin(grid, kept["t"])
    np.testing.assert_allclose(out["v"].to_numpy()[at], kept["v"].to_numpy(), rtol=0, atol=1e-12)
    np.testing.assert_allclose(out.loc[out["t"] == 7.0, "v"], 0.5 * (mission["v"][6] + mission["v"][8]), atol=1e-12)
    assert out.loc[out["mission"] == "0/2", "t"].iat[0] == 110.0
    assert any("dropped 2 row(s)" in n and "u: 1" in n and "v: 1" in n for n in notes)
    assert any("1 gap(s) longer than 2.5 s" in n and "t = 99 s" in n and "into 2 missions" in n for n in notes)


def test_an_unknown_vessel_names_the_valid_ones(mission):
    with pytest.raises(ConfigError, match="unknown vessel 'boat'.*container, mariner, npsauv, otter, remus100"):
        logs.check_log(mission, "boat")


def test_another_vessels_log_says_whose_it_looks_like():
    remus = simulate([Scenario("remus100", "waypoint", seed=1, duration=200.0)])
    with pytest.raises(DataError, match="a mariner does not have.*it looks like a remus100 log"):
        logs.check_log(remus, "mariner")


@pytest.mark.parametrize("vessel", sorted(VESSEL_NAMES))
def test_the_vessel_is_told_by_its_columns(vessel):
    from oddit.vessels import get_vessel

    maneuver = get_vessel(vessel).maneuvers[0]
    df = simulate([Scenario(vessel, maneuver, seed=1, duration=150.0)])
    assert logs.guess_vessel(df.columns) == vessel
    assert logs.guess_vessel(["t", "x", "y"]) is None


@pytest.mark.parametrize("data, name, words", [
    (b"", "a.csv", "is empty"),
    (b"t,x\n", "a.csv", "no rows"),
    (b"t,x\n1,2\n", "log.txt", "give a .csv or .parquet file"),
    (b"not parquet at all", "a.parquet", "cannot read 'a.parquet' as PARQUET"),
])
def test_unreadable_files(data, name, words):
    with pytest.raises(DataError, match=words):
        logs.read_log(data, name)


def test_the_size_limit_is_stated_and_enforced(monkeypatch):
    monkeypatch.setattr(logs, "MAX_BYTES", 1000)
    with pytest.raises(DataError, match="the limit is 0 MB per file|limit is"):
        logs.read_log(b"x" * 1001, "big.csv")
    assert "50 MB" in logs.LIMITS and "24 h" in logs.LIMITS


def test_parquet_logs_read_as_csv_ones(mission):
    buf = io.BytesIO()
    mission.to_parquet(buf, index=False)
    a = logs.read_log(buf.getvalue(), "m.parquet")
    b = logs.read_log(_csv(mission), "m.csv")
    cols = ["t", "x", "psi", "ood"]
    np.testing.assert_allclose(a[cols].to_numpy(dtype=float), b[cols].to_numpy(dtype=float), rtol=1e-12)


def test_kept_logs_stay_in_the_uploads_folder_once(mission, uploads, tmp_path):
    data = _csv(mission)
    info = logs.save_log(data, "../../etc/My Log!.csv")
    time.sleep(1.1)                 # a second upload in a later second keeps the first one's description
    again = logs.save_log(data, "../../etc/My Log!.csv")
    assert again == info and info.vessel == "otter"
    assert info.missions == 1 and info.rows == len(mission) and info.labelled and not info.normal
    files = sorted(p.relative_to(tmp_path).as_posix() for p in tmp_path.rglob("*") if p.is_file())
    assert files == [f"data/uploads/{info.name}.json", f"data/uploads/{info.name}.parquet"]
    assert "/" not in info.name and ".." not in info.name
    [listed] = logs.stored_logs()
    assert listed == info
    got_info, frame = logs.load_log(info.name)
    assert got_info == info and frame.attrs["vessel"] == "otter"
    np.testing.assert_allclose(frame["u"].to_numpy(), mission["u"].to_numpy())
    with pytest.raises(ConfigError, match="no kept log 'nope'"):
        logs.load_log("nope")


def test_a_refused_upload_keeps_nothing(mission, uploads):
    with pytest.raises(DataError, match="lacks column"):
        logs.save_log(_csv(mission.drop(columns=["r"])), "m.csv", vessel="otter")
    assert not uploads.exists() or not any(uploads.iterdir())
    with pytest.raises(DataError, match="cannot tell which vessel"):
        logs.save_log(b"t,x,y\n0,0,0\n1,0,0\n", "m.csv")


def test_training_data_takes_normal_logs_of_one_vessel(uploads):
    calm = simulate([Scenario("otter", "waypoint", seed=s, duration=300.0) for s in (1, 2)])
    a = logs.save_log(_csv(calm), "calm.csv")
    data, what = logs.training_data([a.name], "otter")
    assert data["mission"].nunique() == 2 and data["mission"].iat[0] == f"{a.name}:0"
    assert "2 missions" in what and a.name in what
    disturbed = logs.save_log(_csv(simulate([DISTURBED])), "storm.csv")
    with pytest.raises(DataError, match="storm.csv.*labelled ood = 1.*normal missions only"):
        logs.training_data([a.name, disturbed.name], "otter")
    no_vc = logs.save_log(_csv(calm.drop(columns=["Vc", "beta_c"])), "novc.csv")
    with pytest.raises(DataError, match="lacks Vc.*current unobserved"):
        logs.training_data([no_vc.name], "otter")
    assert len(logs.training_data([no_vc.name], "otter", current="unobserved")[0]) == len(calm)
    short = logs.save_log(_csv(calm[calm["t"] < 50]), "short.csv")
    with pytest.raises(DataError, match="50 samples.*at least 120"):
        logs.training_data([short.name], "otter")
    mariner = logs.save_log(_csv(simulate([Scenario("mariner", "zigzag", seed=1, duration=200.0)])), "m.csv")
    with pytest.raises(DataError, match="is from a mariner"):
        logs.training_data([mariner.name], "otter")
    with pytest.raises(ConfigError, match="at least one"):
        logs.training_data([], "otter")
