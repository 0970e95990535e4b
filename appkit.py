"""Streamlit glue shared by the pages: cached resources (store, twins, thresholds, jobs) and the look.

Everything here is thin: the work happens in the ``oddit`` library, which never imports Streamlit.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable

import streamlit as st

from oddit.eval.experiments import stored_thresholds
from oddit.app.jobs import Job, JobManager
from oddit.eval.store import Store, default_path
from oddit.twin import DigitalTwin
from oddit.twin.installed import installed_twins, twins_dir

ROOT = Path(__file__).resolve().parent
LOGO = ROOT / "assets" / "logo.svg"
ICON = ROOT / "assets" / "icon.svg"


@st.cache_resource(show_spinner=False)
def store(path: str | None = None) -> Store:
    """The app's one read-write connection to the results database (created on first use)."""
    return Store(path or default_path())


def get_store() -> Store:
    return store(str(default_path()))


@st.cache_resource(show_spinner=False)
def jobs(path: str) -> JobManager:
    return JobManager(store(path))


def get_jobs() -> JobManager:
    return jobs(str(default_path()))


@st.cache_resource(show_spinner="Loading the twin…", max_entries=16)
def load_twin(path: str, mtime: float) -> DigitalTwin:
    """A twin in eval mode, shared read-only by all sessions (reloaded when its manifest changes)."""
    return DigitalTwin.load(path)


def twin(path: str | Path) -> DigitalTwin:
    p = Path(path)
    return load_twin(str(p), (p / "manifest.json").stat().st_mtime if (p / "manifest.json").exists() else 0.0)


@st.cache_resource(show_spinner="Fitting the baseline detectors' thresholds on the training missions…",
                   max_entries=32)
def thresholds(path: str, mode: str, mtime: float) -> dict:
    """Every detector's threshold for this twin and mode (fitted once, kept in the twin's folder)."""
    return stored_thresholds(twin(path), path, modes=(mode,))


def twin_thresholds(path: str | Path, mode: str) -> dict:
    p = Path(path)
    return thresholds(str(p), mode, (p / "manifest.json").stat().st_mtime)


def twins_for(vessel: str, maneuver: str) -> list[tuple[str, str]]:
    """(label, folder) of the installed twins for a vessel and manoeuvre, the shipped default first."""
    out = []
    for name, man in installed_twins():
        if man and man.get("vessel") == vessel and man.get("maneuver") == maneuver:
            prof = man.get("profile", {}).get("name", "?")
            out.append((f"{name} ({prof}, {man.get('future_controls', '?')})", str(twins_dir() / name)))
    default = f"{vessel}-{maneuver}"
    out.sort(key=lambda x: (not x[0].startswith(default + " "), x[0]))
    return out


def job_card(job: Job, progress_text: str, finished: Callable[[Job, st.delta_generator.DeltaGenerator], None]) -> None:
    """One background job in a bordered card: its label and status; while it runs, a progress bar
    (``progress_text`` formatted with ``done`` and ``total``) and Cancel; its error if it failed;
    otherwise ``finished(job, column)`` draws what it produced."""
    with st.container(border=True):
        c = st.columns([5, 1])
        c[0].markdown(f"**{job.label}** · {job.status}")
        if job.running:
            c[0].progress(job.fraction, text=progress_text.format(done=job.done, total=job.total or "?"))
            c[1].button("Cancel", key=f"cancel-{job.kind}-{job.id}", on_click=job.cancel)
        elif job.error:
            c[0].error(job.error)
        else:
            finished(job, c)
