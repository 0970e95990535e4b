"""DuckDB store on real files under tmp_path: migrations, transactions, readers, bad ids."""
import threading

import duckdb
import numpy as np
import pandas as pd
import pytest

from oddit.errors import DataError
from oddit.eval.store import DUCKDB_CONFIG, SCHEMA_VERSION, RunRecord, Store


def _run(exp, mission=0, detector="oddit", n=50):
    trace = pd.DataFrame({"t": np.arange(n, dtype=float), "score": np.linspace(0, 1, n), "threshold": 0.5,
                          "alarm": (np.arange(n) > 40).astype(int), "ood": (np.arange(n) > 30).astype(int)})
    return RunRecord(exp, mission, "otter", "waypoint", "current", 0.65, detector, "causal", "otter-waypoint",
                     "quick", 7, {"vessel": "otter"}, metrics={"auroc": 0.9, "tnr_at_tpr95": float("nan")},
                     events=[{"onset": 31.0, "end": 151.0, "first_alarm": 41.0, "delay": 10.0, "lead": 5.0,
                              "detected": True}], trace=trace)


def test_round_trip_and_queries(tmp_path):
    with Store(tmp_path / "a.duckdb") as st:
        assert st.schema_version() == SCHEMA_VERSION
        exp = st.create_experiment("rq3 otter", "rq3", {"seed": 0})
        ids = [st.save_run(_run(exp, m, det)) for m in range(3) for det in ("oddit", "reactive")]
        assert st.experiments().loc[0, "n_runs"] == 6
        assert len(st.runs(experiment_id=exp, detector="reactive")) == 3
        assert len(st.runs(detector=["oddit", "reactive"], vessel="otter")) == 6
        tr = st.trace(ids[0])
        assert len(tr) == 50 and tr["alarm"].sum() == 9
        m = st.metrics(experiment_id=exp)
        assert set(m["name"]) == {"auroc", "tnr_at_tpr95"} and m.loc[m.name == "tnr_at_tpr95", "value"].isna().all()
        agg = st.aggregate(exp, by=["detector"])
        assert agg.loc[(agg.detector == "oddit") & (agg.name == "auroc"), "count"].item() == 3
        assert st.events(ids).shape[0] == 6


def test_migrates_from_empty_and_from_previous_version(tmp_path):
    path = tmp_path / "old.duckdb"
    with Store(path, migrate_to=1) as st:
        assert st.schema_version() == 1
        exp = st.create_experiment("old")
        with st.session() as con:
            con.execute("INSERT INTO runs (experiment_id, vessel) VALUES (?, ?)", [exp, "mariner"])
    with Store(path) as st:                       # reopening upgrades and keeps the data
        assert st.schema_version() == SCHEMA_VERSION
        runs = st.runs()
        assert runs.loc[0, "vessel"] == "mariner" and "note" in runs.columns
        # runs stored before the calibrated rule were decided by the paper's, with the current observed
        assert runs.loc[0, "rule"] == "paper" and runs.loc[0, "current"] == "observed"
        assert runs.loc[0, "world"] == "paper"                    # runs before the worlds: the paper's
        with st.session() as con:
            assert {"arrival", "lead_before_arrival"} <= set(con.execute("SELECT * FROM events").df().columns)


def test_a_run_keeps_its_world(tmp_path):
    with Store(tmp_path / "w.duckdb") as st:
        exp = st.create_experiment("worlds")
        real = _run(exp, 0)
        real.world = "realistic"
        st.save_runs([real, _run(exp, 1)])
        assert list(st.runs(world="realistic")["mission"]) == [0]
        assert list(st.runs(world="paper")["mission"]) == [1]


def test_aborted_run_leaves_nothing(tmp_path):
    with Store(tmp_path / "b.duckdb") as st:
        exp = st.create_experiment("x")
        bad = _run(exp)
        bad.trace = bad.trace.assign(score="not a number")        # fails inside the transaction
        with pytest.raises(Exception):
            st.save_run(bad)
        with st.session() as con:
            for table in ("runs", "metrics", "events", "traces"):
                assert con.execute(f"SELECT count(*) FROM {table}").fetchall()[0][0] == 0, table
        st.save_run(_run(exp))                                    # the store still works
        assert len(st.runs()) == 1


def test_readers_never_see_half_a_run(tmp_path):
    path = tmp_path / "c.duckdb"
    st = Store(path)
    exp = st.create_experiment("concurrent")
    seen = []
    done = threading.Event()

    def reader():
        con = duckdb.connect(str(path), config=DUCKDB_CONFIG)     # the store's own settings: one instance
        while not done.is_set():
            rows = con.execute("SELECT r.run_id, (SELECT count(*) FROM traces t WHERE t.run_id = r.run_id),"
                               " (SELECT count(*) FROM metrics m WHERE m.run_id = r.run_id) FROM runs r").fetchall()
            seen.extend(rows)
        con.close()

    th = threading.Thread(target=reader)
    th.start()
    for m in range(20):
        st.save_run(_run(exp, m))
    done.set()
    th.join()
    assert seen and all(n_tr == 50 and n_m == 2 for _, n_tr, n_m in seen)
    st.close()


def test_bad_ids_and_filters(tmp_path):
    with Store(tmp_path / "d.duckdb") as st:
        with pytest.raises(DataError, match="no run with run_id 42; none stored"):
            st.trace(42)
        exp = st.create_experiment("e")
        with pytest.raises(DataError, match="no experiment with experiment_id 99; stored ids run from 1 to 1"):
            st.metrics(experiment_id=99)
        with pytest.raises(DataError, match="unknown run filter"):
            st.runs(colour="red")
        with pytest.raises(DataError, match="lacks column"):
            r = _run(exp)
            r.trace = r.trace.drop(columns="score")
            st.save_run(r)


def test_one_store_shared_by_threads(tmp_path):
    """App sessions and a background sweep share one Store: each thread gets its own cursor, so
    concurrent writers and readers neither interleave transactions nor see half a run."""
    st = Store(tmp_path / "e.duckdb")
    exp = st.create_experiment("threads")
    errors: list[BaseException] = []
    counts: list[int] = []

    def writer(k):
        try:
            for m in range(5):
                st.save_run(_run(exp, 10 * k + m))
        except BaseException as e:           # noqa: BLE001 - reported below
            errors.append(e)

    def reader():
        try:
            for _ in range(20):
                runs = st.runs(experiment_id=exp)
                if len(runs):
                    counts.append(len(st.trace(int(runs["run_id"].iloc[-1]))))
        except BaseException as e:           # noqa: BLE001
            errors.append(e)

    threads = [threading.Thread(target=writer, args=(k,)) for k in range(3)] + [threading.Thread(target=reader)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert not errors, errors
    assert len(st.runs(experiment_id=exp)) == 15 and st.done_missions(exp) == {10 * k + m for k in range(3)
                                                                             for m in range(5)}
    assert all(n == 50 for n in counts)
    st.close()
