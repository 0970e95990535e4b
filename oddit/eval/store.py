"""DuckDB store of experiments, runs, metrics, events and traces.

Every operation opens the file, does its work and closes it again, so the file is locked only
for the moment of a read or a write: a sweep writing from the CLI, the app and ``oddit report``
take turns (DuckDB lets one process at a time hold a file), waiting for each other with a short
back-off, never failing on the lock. Workers hand results back to the one writer of a sweep.
Every run is written in one transaction, so a crash never leaves half a run visible. Readers open
with ``read_only=True``: they never create, migrate or write a file. A file that is not an oddit
store (another program's DuckDB file, SQLite, a truncated file) is refused with a clear error and
left as it was; DuckDB's extension auto-install and auto-load are off. SQL is parameterised
everywhere. The file defaults to ``$ODDIT_DB`` or ``data/oddit.duckdb``.
"""
from __future__ import annotations

import contextlib
import functools
import json
import logging
import os
import threading
import time
from dataclasses import dataclass, field
from datetime import datetime, timezone
from pathlib import Path
from typing import Any, Iterable

import duckdb
import pandas as pd

from .. import __version__
from ..errors import DataError

__all__ = ["Store", "RunRecord", "SCHEMA_VERSION", "MIGRATIONS", "default_path", "DUCKDB_CONFIG", "LOCK_WAIT_S"]

log = logging.getLogger(__name__)
# no extension is ever downloaded or loaded behind the user's back (a SQLite file passed as --db
# made DuckDB try to fetch its sqlite extension)
DUCKDB_CONFIG = {"autoinstall_known_extensions": False, "autoload_known_extensions": False}
LOCK_WAIT_S = 300.0   # how long an operation waits while another process holds the file [s]

# Ordered migrations: (version, statements).  Never edit a released step; append a new one.
MIGRATIONS: list[tuple[int, list[str]]] = [
    (1, [
        "CREATE SEQUENCE IF NOT EXISTS twin_seq START 1",
        "CREATE SEQUENCE IF NOT EXISTS experiment_seq START 1",
        "CREATE SEQUENCE IF NOT EXISTS run_seq START 1",
        """CREATE TABLE twins (twin_id BIGINT PRIMARY KEY DEFAULT nextval('twin_seq'), name TEXT NOT NULL,
               vessel TEXT NOT NULL, maneuver TEXT, profile TEXT, future_controls TEXT, threshold DOUBLE,
               data_hash TEXT, manifest TEXT, created TIMESTAMPTZ)""",
        """CREATE TABLE experiments (experiment_id BIGINT PRIMARY KEY DEFAULT nextval('experiment_seq'),
               name TEXT NOT NULL, plan TEXT, config TEXT, code_version TEXT, created TIMESTAMPTZ,
               status TEXT DEFAULT 'running')""",
        """CREATE TABLE runs (run_id BIGINT PRIMARY KEY DEFAULT nextval('run_seq'), experiment_id BIGINT,
               mission INTEGER, vessel TEXT, maneuver TEXT, disturbance TEXT, magnitude DOUBLE,
               detector TEXT, mode TEXT, twin TEXT, profile TEXT, seed BIGINT, scenario TEXT,
               code_version TEXT, started TIMESTAMPTZ, finished TIMESTAMPTZ)""",
        "CREATE TABLE metrics (run_id BIGINT NOT NULL, name TEXT NOT NULL, value DOUBLE)",
        """CREATE TABLE events (run_id BIGINT NOT NULL, onset DOUBLE, window_end DOUBLE, first_alarm DOUBLE,
               delay DOUBLE, lead DOUBLE, detected BOOLEAN)""",
        """CREATE TABLE traces (run_id BIGINT NOT NULL, t DOUBLE, score DOUBLE, threshold DOUBLE,
               alarm TINYINT, ood TINYINT, x DOUBLE, y DOUBLE, z DOUBLE, psi DOUBLE)""",
    ]),
    (2, [
        "ALTER TABLE runs ADD COLUMN note TEXT DEFAULT NULL",
        "CREATE INDEX IF NOT EXISTS runs_by_experiment ON runs (experiment_id)",
    ]),
    (3, [   # threshold rules side by side, RQ3's current variants, OOD arrival per event
        "ALTER TABLE runs ADD COLUMN rule TEXT DEFAULT 'paper'",
        "ALTER TABLE runs ADD COLUMN current TEXT DEFAULT 'observed'",
        "ALTER TABLE events ADD COLUMN arrival DOUBLE DEFAULT NULL",
        "ALTER TABLE events ADD COLUMN lead_before_arrival DOUBLE DEFAULT NULL",
    ]),
    (4, [   # twins live in their folders (manifest, calibration): the table nothing wrote or read goes
        "DROP TABLE IF EXISTS twins",
        "DROP SEQUENCE IF EXISTS twin_seq",
    ]),
    (5, [   # the world a run's missions were simulated in (oddit.sim.instruments); runs before it: paper
        "ALTER TABLE runs ADD COLUMN world TEXT DEFAULT 'paper'",
    ]),
]
SCHEMA_VERSION = MIGRATIONS[-1][0]
TRACE_COLUMNS = ("t", "score", "threshold", "alarm", "ood", "x", "y", "z", "psi")
RUN_FILTERS = ("experiment_id", "vessel", "maneuver", "disturbance", "magnitude", "detector", "mode", "twin",
               "profile", "rule", "current", "world")


def default_path() -> Path:
    return Path(os.environ.get("ODDIT_DB", Path(__file__).resolve().parents[1] / "data" / "oddit.duckdb"))


def _now() -> datetime:
    return datetime.now(timezone.utc)


@dataclass
class RunRecord:
    """One mission scored by one detector, with what came out of it."""

    experiment_id: int | None
    mission: int
    vessel: str
    maneuver: str
    disturbance: str
    magnitude: float
    detector: str
    mode: str
    twin: str
    profile: str
    seed: int
    scenario: dict
    metrics: dict[str, float] = field(default_factory=dict)
    events: list[dict] = field(default_factory=list)
    trace: pd.DataFrame | None = None
    started: datetime | None = None
    finished: datetime | None = None
    rule: str = "paper"            # the threshold rule its alarms were decided under
    current: str = "observed"      # did the twin get the measured current? (vessels that see one)
    world: str = "paper"           # the world its missions were simulated in (oddit.sim.instruments)


def _op(method):
    """Run a Store method inside a session: the file is opened for it (or the thread's open session
    is reused, so methods can call each other) and closed when the outermost call returns."""
    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        with self.session():
            return method(self, *args, **kwargs)
    return wrapper


class Store:
    """The results database.

    ``Store(path)`` opens the file for reading and writing (creating and migrating it);
    ``Store(path, read_only=True)`` only reads: the file must exist and be an oddit store of this
    schema version. ``lock_wait`` [s]: how long an operation waits while another process has the
    file open (a sweep writing) before it gives up with a clear error.
    """

    def __init__(self, path: str | os.PathLike | None = None, *, read_only: bool = False,
                 migrate_to: int | None = None, lock_wait: float = LOCK_WAIT_S):
        self.path = Path(path) if path is not None else default_path()
        self.read_only = read_only
        self.lock_wait = lock_wait
        self._local = threading.local()
        if self.path.is_dir():
            raise DataError(f"the results database {self.path} is a folder; give a .duckdb file")
        if read_only:
            if not self.path.is_file():
                raise DataError(f"no results database at {self.path}: it is created by the first experiment or "
                                "saved run; give --db FILE of an existing one")
            with self.session():
                self._check_oddit_store()
                version = self.schema_version()
                if version != SCHEMA_VERSION:
                    raise DataError(f"{self.path} has schema version {version}; this oddit reads version "
                                    f"{SCHEMA_VERSION}. Open it once with write access (the app, or `oddit experiment`) "
                                    "to migrate it")
        else:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with self.session():
                self._check_oddit_store()
                self.migrate(migrate_to)

    # ------------------------------------------------------------------ connections
    def _connect(self) -> duckdb.DuckDBPyConnection:
        """Open the file, waiting (with back-off) while another process holds its lock."""
        deadline, delay, told = time.monotonic() + self.lock_wait, 0.02, False
        while True:
            try:
                return duckdb.connect(str(self.path), read_only=self.read_only, config=dict(DUCKDB_CONFIG))
            except duckdb.IOException as e:
                msg = str(e)
                if "lock" in msg.lower() and time.monotonic() < deadline:
                    if not told:
                        log.info("the results database %s is in use by another process (a sweep writing?); "
                                 "waiting for it", self.path)
                        told = True
                    time.sleep(delay)
                    delay = min(2 * delay, 0.5)
                    continue
                if "lock" in msg.lower():
                    raise DataError(f"the results database {self.path} stayed locked by another process for "
                                    f"{self.lock_wait:.0f} s: {msg.splitlines()[0]}") from None
                if self.path.is_file():           # there, but not a DuckDB file (SQLite, truncated, text, ...)
                    raise DataError(f"{self.path} is not a readable DuckDB results database "
                                    f"({msg.splitlines()[0][:200]}); give another --db FILE") from None
                raise DataError(f"cannot open the results database {self.path}: {msg.splitlines()[0]}") from None
            except duckdb.Error as e:         # not a DuckDB file, truncated, another format
                raise DataError(f"{self.path} is not a readable DuckDB results database "
                                f"({type(e).__name__}: {str(e).splitlines()[0][:200]}); give another --db FILE") from None

    @contextlib.contextmanager
    def session(self):
        """This thread's connection for the duration of the block (nested blocks share it)."""
        con = getattr(self._local, "con", None)
        if con is not None:
            yield con
            return
        con = self._local.con = self._connect()
        try:
            yield con
        finally:
            self._local.con = None
            con.close()

    @property
    def con(self) -> duckdb.DuckDBPyConnection:
        """The connection of this thread's open session (inside a Store method or ``with store.session()``)."""
        con = getattr(self._local, "con", None)
        if con is None:
            raise RuntimeError("Store.con is only available inside `with store.session():`")
        return con

    # ------------------------------------------------------------------ schema
    def _tables(self) -> set[str]:
        return {r[0] for r in self.con.execute(
            "SELECT table_name FROM information_schema.tables WHERE table_schema = 'main'").fetchall()}

    def _check_oddit_store(self) -> None:
        """Refuse another program's database: tables but no oddit schema_version (nothing is written)."""
        tables = self._tables()
        if tables and "schema_version" not in tables:
            raise DataError(f"{self.path} is not an oddit results database: it holds tables "
                            f"{', '.join(sorted(tables)[:6])} but no oddit schema_version; give another --db FILE "
                            "(oddit leaves this one as it is)")
        if not tables and self.read_only:
            raise DataError(f"{self.path} is an empty DuckDB file, not an oddit results database yet")

    @_op
    def schema_version(self) -> int:
        tables = self._tables()
        if "schema_version" not in tables:
            return 0
        try:
            row = self.con.execute("SELECT max(version) FROM schema_version").fetchall()[0][0]
            return int(row or 0)
        except (duckdb.Error, TypeError, ValueError):
            raise DataError(f"{self.path} has an unreadable schema_version table (expected integer versions); "
                            "it is not a database this oddit wrote") from None

    @_op
    def migrate(self, target: int | None = None) -> int:
        """Apply the migrations after the file's version, each in its own transaction; returns the version."""
        target = SCHEMA_VERSION if target is None else target
        current = self.schema_version()
        if current > SCHEMA_VERSION:
            raise DataError(f"{self.path} has schema version {current}; this oddit knows up to {SCHEMA_VERSION}")
        if current < target:
            self.con.execute("CREATE TABLE IF NOT EXISTS schema_version (version INTEGER, applied TIMESTAMPTZ)")
        for version, steps in MIGRATIONS:
            if current < version <= target:
                self.con.execute("BEGIN TRANSACTION")
                try:
                    for sql in steps:
                        self.con.execute(sql)
                    self.con.execute("INSERT INTO schema_version VALUES (?, ?)", [version, _now()])
                    self.con.execute("COMMIT")
                except Exception:
                    self.con.execute("ROLLBACK")
                    raise
                current = version
        return current

    def _writable(self) -> None:
        if self.read_only:
            raise DataError(f"the results database {self.path} was opened read-only; open it with "
                            "Store(path) to write")

    def close(self) -> None:
        """Nothing stays open between operations; kept for ``with Store(...)`` and old callers."""

    def __enter__(self) -> "Store":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # ------------------------------------------------------------------ writing
    @_op
    def create_experiment(self, name: str, plan: str | None = None, config: dict | None = None) -> int:
        self._writable()
        return self.con.execute(
            "INSERT INTO experiments (name, plan, config, code_version, created) VALUES (?, ?, ?, ?, ?)"
            " RETURNING experiment_id", [name, plan, json.dumps(config or {}), __version__, _now()]).fetchall()[0][0]

    @_op
    def finish_experiment(self, experiment_id: int, status: str = "done") -> None:
        self._writable()
        self._require("experiments", "experiment_id", experiment_id)
        self.con.execute("UPDATE experiments SET status = ? WHERE experiment_id = ?", [status, experiment_id])

    def save_run(self, run: RunRecord) -> int:
        """Write a run with its metrics, events and trace in one transaction; returns run_id."""
        return self.save_runs([run])[0]

    @_op
    def save_runs(self, runs: list[RunRecord]) -> list[int]:
        """Write several runs (e.g. all detectors of one mission) in one transaction; returns their ids."""
        self._writable()
        for run in runs:
            if run.experiment_id is not None:
                self._require("experiments", "experiment_id", run.experiment_id)
            if run.trace is not None:
                missing = [c for c in ("t", "score") if c not in run.trace.columns]
                if missing:
                    raise DataError(f"trace lacks column(s) {', '.join(missing)}")
        self.con.execute("BEGIN TRANSACTION")
        try:
            ids = [self._insert_run(run) for run in runs]
            self.con.execute("COMMIT")
        except BaseException:
            self.con.execute("ROLLBACK")
            raise
        return ids

    def _insert_run(self, run: RunRecord) -> int:
        trace = None if run.trace is None else run.trace.reindex(columns=list(TRACE_COLUMNS))
        run_id = self.con.execute(
            "INSERT INTO runs (experiment_id, mission, vessel, maneuver, disturbance, magnitude, detector, mode,"
            " twin, profile, seed, scenario, code_version, started, finished, rule, current, world)"
            " VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?) RETURNING run_id",
            [run.experiment_id, run.mission, run.vessel, run.maneuver, run.disturbance, run.magnitude,
             run.detector, run.mode, run.twin, run.profile, run.seed, json.dumps(run.scenario), __version__,
             run.started or _now(), run.finished or _now(), run.rule, run.current, run.world]).fetchall()[0][0]
        for name, value in run.metrics.items():
            self.con.execute("INSERT INTO metrics VALUES (?, ?, ?)", [run_id, name, _float(value)])
        for ev in run.events:
            self.con.execute("INSERT INTO events (run_id, onset, window_end, first_alarm, delay, lead, detected,"
                             " arrival, lead_before_arrival) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                             [run_id, ev.get("onset"), ev.get("end"), _float(ev.get("first_alarm")),
                              _float(ev.get("delay")), _float(ev.get("lead")), bool(ev.get("detected")),
                              _float(ev.get("arrival")), _float(ev.get("lead_before_arrival"))])
        if trace is not None and len(trace):
            frame = trace.assign(run_id=run_id)[["run_id", *TRACE_COLUMNS]]
            self.con.register("_trace_in", frame)
            self.con.execute("INSERT INTO traces SELECT * FROM _trace_in")
            self.con.unregister("_trace_in")
        return run_id

    @_op
    def done_missions(self, experiment_id: int) -> set[int]:
        """Missions of an experiment already stored (each mission's runs are written together)."""
        rows = self.con.execute("SELECT DISTINCT mission FROM runs WHERE experiment_id = ?", [experiment_id]).fetchall()
        return {int(r[0]) for r in rows}

    @_op
    def experiment(self, experiment_id: int) -> dict:
        self._require("experiments", "experiment_id", experiment_id)
        name, plan, config, status = self.con.execute(
            "SELECT name, plan, config, status FROM experiments WHERE experiment_id = ?", [experiment_id]).fetchall()[0]
        return {"experiment_id": experiment_id, "name": name, "plan": plan, "config": json.loads(config or "{}"),
                "status": status}

    # ------------------------------------------------------------------ reading
    def _require(self, table: str, key: str, value: Any) -> None:
        n = self.con.execute(f"SELECT count(*) FROM {table} WHERE {key} = ?", [value]).fetchall()[0][0]
        if not n:
            rng = self.con.execute(f"SELECT min({key}), max({key}) FROM {table}").fetchall()[0]
            known = "none stored" if rng[0] is None else f"stored ids run from {rng[0]} to {rng[1]}"
            raise DataError(f"no {table[:-1]} with {key} {value!r}; {known}")

    @_op
    def experiments(self) -> pd.DataFrame:
        """Every experiment with its runs, missions stored so far and when the last one was stored."""
        return self.con.execute(
            "SELECT e.*, (SELECT count(*) FROM runs r WHERE r.experiment_id = e.experiment_id) AS n_runs,"
            " (SELECT count(DISTINCT mission) FROM runs r WHERE r.experiment_id = e.experiment_id) AS n_missions,"
            " (SELECT max(finished) FROM runs r WHERE r.experiment_id = e.experiment_id) AS last_stored"
            " FROM experiments e ORDER BY experiment_id").df()

    @_op
    def runs(self, **filters: Any) -> pd.DataFrame:
        """Runs filtered by any of RUN_FILTERS (experiment_id, vessel, ..., rule, current)."""
        bad = set(filters) - set(RUN_FILTERS)
        if bad:
            raise DataError(f"unknown run filter(s) {sorted(bad)}; expected among {', '.join(RUN_FILTERS)}")
        where, args = [], []
        for k, v in filters.items():
            if v is None:
                continue
            vals = list(v) if isinstance(v, (list, tuple, set)) else [v]
            where.append(f"{k} IN ({', '.join('?' * len(vals))})")   # column names come from RUN_FILTERS
            args += vals
        sql = "SELECT * FROM runs" + (" WHERE " + " AND ".join(where) if where else "") + " ORDER BY run_id"
        return self.con.execute(sql, args).df()

    @_op
    def metrics(self, run_ids: Iterable[int] | None = None, experiment_id: int | None = None) -> pd.DataFrame:
        """Long table run_id, name, value joined with the run's grouping columns."""
        sql = ("SELECT m.run_id, m.name, m.value, r.experiment_id, r.vessel, r.maneuver, r.disturbance, r.magnitude,"
               " r.detector, r.mode, r.rule, r.current, r.mission FROM metrics m JOIN runs r USING (run_id)")
        where, args = [], []
        if experiment_id is not None:
            self._require("experiments", "experiment_id", experiment_id)
            where.append("r.experiment_id = ?")
            args.append(experiment_id)
        if run_ids is not None:
            ids = list(run_ids)
            where.append(f"m.run_id IN ({', '.join('?' * len(ids)) or 'NULL'})")
            args += ids
        if where:
            sql += " WHERE " + " AND ".join(where)
        return self.con.execute(sql + " ORDER BY m.run_id, m.name", args).df()

    @_op
    def events(self, run_ids: Iterable[int]) -> pd.DataFrame:
        ids = list(run_ids)
        return self.con.execute(f"SELECT * FROM events WHERE run_id IN ({', '.join('?' * len(ids)) or 'NULL'})"
                                " ORDER BY run_id", ids).df()

    @_op
    def traces(self, run_ids: Iterable[int]) -> pd.DataFrame:
        """The score traces of several runs at once (run_id, t, score, ood, ...), by run and time."""
        ids = [int(i) for i in run_ids]
        return self.con.execute(f"SELECT * FROM traces WHERE run_id IN ({', '.join('?' * len(ids)) or 'NULL'})"
                                " ORDER BY run_id, t", ids).df()

    @_op
    def runs_with_traces(self, run_ids: Iterable[int]) -> set[int]:
        """The runs among ``run_ids`` that carry a score trace."""
        ids = [int(i) for i in run_ids]
        got = self.con.execute(f"SELECT DISTINCT run_id FROM traces WHERE run_id IN ({', '.join('?' * len(ids)) or 'NULL'})",
                               ids).fetchall()
        return {int(r[0]) for r in got}

    @_op
    def trace(self, run_id: int) -> pd.DataFrame:
        self._require("runs", "run_id", run_id)
        return self.con.execute("SELECT * FROM traces WHERE run_id = ? ORDER BY t", [run_id]).df()

    @_op
    def aggregate(self, experiment_id: int, by: Iterable[str] = ("vessel", "detector", "mode", "rule", "current")
                  ) -> pd.DataFrame:
        """Mean, median, std and count of every metric per group of the experiment."""
        by = list(by)
        bad = set(by) - set(RUN_FILTERS) - {"mission"}
        if bad:
            raise DataError(f"cannot group by {sorted(bad)}; expected among {', '.join(RUN_FILTERS)}")
        m = self.metrics(experiment_id=experiment_id)
        if m.empty:
            return m
        return (m.groupby([*by, "name"], dropna=False)["value"]
                .agg(["mean", "median", "std", "count"]).reset_index())


def _float(v) -> float | None:
    if v is None:
        return None
    v = float(v)
    return None if v != v else v      # NaN stored as NULL
