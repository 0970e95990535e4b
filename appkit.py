"""Streamlit glue shared by the pages: cached resources (store, twins, calibrations, jobs) and the look.

Everything here is thin: the work happens in the ``oddit`` library, which never imports Streamlit.
The library's heavy parts (the simulator's kernels, DuckDB; torch only to train) are imported where a resource
is first needed, so that the app's first view does not wait for them; ``warmup()`` loads them in
the background meanwhile.
"""
from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Callable

import streamlit as st

from oddit.app.warmup import WarmUp
from oddit.app.warmup import shared as shared_warmup
from oddit.twin.installed import installed_twins, twins_dir

if TYPE_CHECKING:
    from oddit.app.jobs import Job, JobManager
    from oddit.eval.store import Store
    from oddit.twin import DigitalTwin

ROOT = Path(__file__).resolve().parent
LOGO = ROOT / "assets" / "logo.svg"
ICON = ROOT / "assets" / "icon.svg"


@st.cache_resource(show_spinner=False)
def store(path: str | None = None) -> Store:
    """The app's results database (created on first use; each operation opens and closes the file, so a
    sweep writing from a terminal and this app take turns)."""
    from oddit.eval.store import Store, default_path

    return Store(path or default_path())


def _db_path() -> str:
    from oddit.eval.store import default_path

    return str(default_path())


def get_store() -> Store:
    return store(_db_path())


@st.cache_resource(show_spinner=False)
def jobs(path: str) -> JobManager:
    from oddit.app.jobs import JobManager

    return JobManager(store(path))


def get_jobs() -> JobManager:
    return jobs(_db_path())


@st.cache_resource(show_spinner="Loading the twin…", max_entries=16)
def load_twin(path: str, mtime: float) -> DigitalTwin:
    """A twin in eval mode, shared read-only by all sessions (reloaded when its manifest changes)."""
    from oddit.twin import DigitalTwin

    return DigitalTwin.load(path)


def twin(path: str | Path) -> DigitalTwin:
    p = Path(path)
    return load_twin(str(p), (p / "manifest.json").stat().st_mtime if (p / "manifest.json").exists() else 0.0)


@st.cache_resource(show_spinner="Reading this twin's calibration…", max_entries=32)
def calibration(path: str, mode: str, mtime: tuple[float, float]):
    """Every stored detector's decisions under both rules for this twin and mode, its state envelope and
    its recommended detector (read from the twin's folder; nothing is fitted here)."""
    from oddit.detect.calibration import read_calibration

    return read_calibration(twin(path), path, modes=(mode,))


def twin_calibration(path: str | Path, mode: str):
    """``oddit.detect.calibration.TwinCalibration`` of the twin folder ``path`` in ``mode``."""
    from oddit.detect.calibration import CALIBRATION_FILE

    p = Path(path)
    stamp = tuple((p / f).stat().st_mtime if (p / f).exists() else 0.0 for f in ("manifest.json", CALIBRATION_FILE))
    return calibration(str(p), mode, stamp)


def warmup() -> WarmUp:
    """The server's one background warm-up (libraries, the twin's code, every simulator kernel): started
    with the server by ``make run`` (``serve.py``); under a plain ``streamlit run app.py``, 3 s
    after the first view began, so that it does not slow that view."""
    return shared_warmup(delay_s=3.0)


def warmup_status() -> None:
    """A progress bar while the background warm-up runs (nothing once it is done)."""
    w = warmup()
    if not w.done:
        st.progress(w.fraction, text=f"Getting ready in the background: loading {w.current} "
                                     f"({w.done_steps} of {w.total}); the first start on a machine compiles it")
    elif w.error:
        st.caption(f"Warm-up failed ({w.error}); pages will load what they need when they need it.")


def twins_for(vessel: str, maneuver: str | None, columns=None, world: str | None = None) -> list[tuple[str, str]]:
    """(label, folder) of the installed twins for a vessel and manoeuvre, the one validation ranks best
    for it first (``oddit.detect.recommend``).  ``maneuver`` None: any; ``columns``: only the twins whose
    features are all among them (a log's); ``world``: only the twins of that world (None: any)."""
    from oddit.detect.recommend import twin_rank

    out = []
    for name, man in installed_twins():
        if not man or man.get("vessel") != vessel or maneuver not in (None, man.get("maneuver")):
            continue
        if columns is not None and not set(man["state_features"]) | set(man["control_features"]) <= set(columns):
            continue
        if world not in (None, man.get("world", "paper")):
            continue
        prof = man.get("profile", {}).get("name", "?")
        current = ", current unobserved" if man.get("current") == "unobserved" else ""
        rank = (man.get("future_controls") != "causal", man.get("current") == "unobserved", *twin_rank(twins_dir() / name),
                prof != "quick", name)
        label = f"{name} ({prof}, {man.get('future_controls', '?')}{current}, {man.get('world', 'paper')} world)"
        out.append((rank, label, str(twins_dir() / name)))
    return [(label, folder) for _, label, folder in sorted(out, key=lambda x: x[0])]


UPLOAD_MB = int(st.get_option("server.maxUploadSize"))      # what reaches the server (.streamlit/config.toml)


def log_upload(key: str) -> None:
    """The upload form for a mission log (``oddit.logs``): checked and kept in the uploads folder, or
    a clear error; ``st.session_state[key]`` then names the kept log."""
    from oddit.errors import OdditError
    from oddit.logs import LIMITS, save_log
    from oddit.vessels import VESSEL_NAMES

    ss, auto = st.session_state, "(from its columns)"
    with st.form(f"upload_{key}", clear_on_submit=True, border=False):
        file = st.file_uploader("Upload a log", type=["csv", "parquet"], key=f"{key}_file",
                                help=LIMITS + ". Columns: t [s], x, y [m], the vessel's states and controls as "
                                     "`oddit simulate` writes them (SI, rad, rpm); optional: mission, ood (1 = a "
                                     "disturbance is active: dates the onset)")
        vessel = st.selectbox("Vessel of the log", [auto, *sorted(VESSEL_NAMES)], key=f"{key}_vessel")
        if st.form_submit_button("Check and keep it"):          # a new attempt: the last one's message goes
            ss[f"{key}_error"], ss[f"{key}_notes"] = None, ()
            if file is None:
                ss[f"{key}_error"] = ("No file was received: choose one first. A file over the browser's "
                                      f"{UPLOAD_MB} MB upload limit is refused before it is sent ({LIMITS}).")
            else:
                try:
                    info = save_log(file.getvalue(), file.name, None if vessel == auto else vessel)
                    ss[key], ss[f"{key}_notes"] = info.name, info.notes
                except OdditError as e:
                    ss[f"{key}_error"] = f"{file.name} was not kept: {e}"
    if ss.get(f"{key}_error"):
        st.error(ss[f"{key}_error"])
    for note in ss.get(f"{key}_notes") or ():
        st.caption(f"Kept; {note}.")


@st.cache_data(show_spinner="Reading the log…", max_entries=8)
def _mission_log(name: str, mtime: float):
    from oddit.logs import load_log

    return load_log(name)


def mission_log(name: str):
    """A kept log (``oddit.logs.load_log``), cached until its file changes."""
    from oddit.logs import uploads_dir

    p = uploads_dir() / f"{name}.parquet"
    return _mission_log(name, p.stat().st_mtime if p.exists() else 0.0)


@st.cache_data(show_spinner="Reading the log through its vessel card…", max_entries=8)
def _card_log(name: str, mtime: float):
    from oddit.logs import load_card_log

    return load_card_log(name)


def card_log(name: str):
    """A card vessel's kept log read through its card (``oddit.logs.load_card_log``), cached until it
    or its card changes."""
    from oddit.logs import CARD_LOG, card_vessels_dir

    vessel, file = name[len(CARD_LOG):].split("/", 1)
    folder = card_vessels_dir() / vessel
    stamp = sum(p.stat().st_mtime for p in (folder / "card.toml", folder / "logs" / file) if p.exists())
    return _card_log(name, stamp)


def job_card(job: Job, progress_text: str, finished: Callable[[Job, st.delta_generator.DeltaGenerator], None]) -> None:
    """One background job in a bordered card: its label and status; while it runs, a progress bar
    (``progress_text`` formatted with ``done`` and ``total``) and Cancel; its error if it failed;
    otherwise ``finished(job, column)`` draws what it produced."""
    with st.container(border=True):
        c = st.columns([5, 1])
        c[0].markdown(f"**{job.label}** · {job.state}")
        if job.running:
            c[0].progress(job.fraction, text=progress_text.format(done=job.done, total=job.total or "?"))
            c[1].button("Cancel", key=f"cancel-{job.kind}-{job.id}", on_click=job.cancel,
                        disabled=job.cancel_event.is_set())
        elif job.error:
            c[0].error(job.error)
        else:
            finished(job, c)


def measured_seconds_per_mission() -> float | None:
    """Seconds per mission of the last full reproduction on this checkout's machine (bench/results/reproduce.json),
    the basis of the Experiments page's cost estimate; None when it was never measured."""
    import json

    try:
        return float(json.loads((ROOT / "bench" / "results" / "reproduce.json").read_text())["seconds_per_mission"])
    except (OSError, ValueError, KeyError, TypeError):
        return None
