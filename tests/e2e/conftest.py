"""Browser (end-to-end) test infrastructure: Debian chromium, a real Streamlit server, helpers.

The server recipe (``start_server``/``stop_server``) is plain Python so that ``bench/app.py`` can
reuse it without pytest fixtures.  Playwright drives the system chromium (``/usr/bin/chromium``);
its own browser download is never used.
"""
from __future__ import annotations

import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM = Path(os.environ.get("ODDIT_CHROMIUM", "/usr/bin/chromium"))
ARTIFACTS = Path(os.environ.get("ODDIT_TEST_ARTIFACTS", ROOT / "reports" / "e2e"))
SERVER_START_TIMEOUT_S = 90.0
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                 "--disable-background-networking", "--disable-component-update",
                 "--disable-sync", "--no-first-run"]


def in_ci() -> bool:
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def pytest_configure(config):
    # also declared in pyproject; repeated here so the folder works on its own (--strict-markers)
    config.addinivalue_line("markers", "e2e: browser tests against a real Streamlit server (chromium)")


# ----------------------------------------------------------------------------------- chromium
def ensure_chromium(timeout_s: float = 600.0) -> str | None:
    """Return the chromium path, installing Debian's package when missing and root; else a reason."""
    if CHROMIUM.is_file() and os.access(CHROMIUM, os.X_OK):
        return None
    if os.name != "posix" or os.geteuid() != 0 or shutil.which("apt-get") is None:
        return f"{CHROMIUM} is missing and cannot be installed here (needs root and apt-get)"
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    try:
        for cmd in (["apt-get", "update"],
                    ["apt-get", "install", "-y", "--no-install-recommends", "chromium"]):
            r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout_s)
            if r.returncode != 0:
                return f"`{' '.join(cmd)}` failed (rc {r.returncode}): {r.stderr.strip()[-500:]}"
    except (OSError, subprocess.TimeoutExpired) as e:
        return f"installing chromium failed: {e}"
    if not CHROMIUM.is_file():
        return f"apt-get installed chromium but {CHROMIUM} still does not exist"
    return None


@pytest.fixture(scope="session")
def chromium_executable() -> str:
    reason = ensure_chromium()
    if reason is not None:
        if in_ci():
            pytest.fail(f"CI is set, so the browser tests must run: {reason}", pytrace=False)
        pytest.skip(reason)
    return str(CHROMIUM)


@pytest.fixture(scope="session")
def browser_type_launch_args(browser_type_launch_args, chromium_executable):
    return {**browser_type_launch_args, "executable_path": chromium_executable,
            "headless": True, "chromium_sandbox": False, "args": CHROMIUM_ARGS}


@pytest.fixture(scope="session")
def browser_context_args(browser_context_args):
    return {**browser_context_args, "viewport": {"width": 1400, "height": 2000}}


# ------------------------------------------------------------------------------------- server
def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class Server:
    proc: subprocess.Popen
    port: int
    db: Path
    log: Path
    url: str = field(init=False)

    def __post_init__(self):
        self.url = f"http://127.0.0.1:{self.port}"

    def log_tail(self, n: int = 80) -> str:
        try:
            return "\n".join(self.log.read_text(errors="replace").splitlines()[-n:])
        except OSError as e:
            return f"(no server log: {e})"


def start_server(workdir: Path, *, app: str = "app.py", extra_env: dict | None = None,
                 timeout_s: float = SERVER_START_TIMEOUT_S, poll_s: float = 0.5) -> Server:
    """Start the dashboard as `make run` does (``serve.py``: ``streamlit run app.py`` with the warm-up
    started with the server) from the repo root on a free loopback port with its own DB.

    ``workdir`` receives the DuckDB file (``oddit.duckdb``), uploaded logs (``uploads/``) and the server's log.  Returns once
    ``/_stcore/health`` answers ``ok``; raises RuntimeError (server stopped) otherwise.
    """
    workdir = Path(workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    port = free_port()
    db = workdir / "oddit.duckdb"
    log = workdir / "streamlit.log"
    env = {"MALLOC_ARENA_MAX": "2",            # as `make run` does
           **os.environ, "ODDIT_DB": str(db), "ODDIT_JOBS_WORKERS": "1", "PYTHONUNBUFFERED": "1",
           "ODDIT_UPLOADS": str(workdir / "uploads"), **(extra_env or {})}
    launcher = ["serve.py"] if app == "app.py" else ["-m", "streamlit", "run", app]    # as `make run` starts it
    cmd = [sys.executable, *launcher, "--server.headless", "true",
           "--global.developmentMode", "false", "--server.port", str(port),
           "--server.address", "127.0.0.1", "--browser.gatherUsageStats", "false",
           "--server.fileWatcherType", "none"]
    with open(log, "wb") as fh:
        proc = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=fh, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, start_new_session=True)
    server = Server(proc, port, db, log)
    deadline = time.monotonic() + timeout_s
    last = None
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"streamlit exited with rc {proc.returncode} before it was healthy:\n"
                               f"{server.log_tail()}")
        try:
            with urllib.request.urlopen(f"{server.url}/_stcore/health", timeout=3) as r:
                if r.read().decode().strip() == "ok":
                    return server
        except OSError as e:
            last = e
        time.sleep(poll_s)
    stop_server(server)
    raise RuntimeError(f"streamlit not healthy after {timeout_s:.0f} s ({last}):\n{server.log_tail()}")


def stop_server(server: Server, grace_s: float = 10.0) -> None:
    """Terminate the server's process group, then kill it if it has not gone within grace_s."""
    if server.proc.poll() is not None:
        return
    try:
        pgid = os.getpgid(server.proc.pid)
    except ProcessLookupError:
        return
    for sig, wait in ((signal.SIGTERM, grace_s), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(pgid, sig)
        except ProcessLookupError:
            return
        try:
            server.proc.wait(timeout=wait)
            return
        except subprocess.TimeoutExpired:
            continue


_failed_nodeids: list[str] = []


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item, call):
    rep = yield
    if rep.failed:
        _failed_nodeids.append(item.nodeid)
    return rep


@pytest.fixture(scope="session")
def streamlit_server(tmp_path_factory, chromium_executable) -> Server:
    """One real Streamlit server for the whole session, on its own fresh DuckDB file."""
    workdir = tmp_path_factory.mktemp("streamlit")
    try:
        server = start_server(workdir)
    except RuntimeError as e:
        pytest.fail(str(e), pytrace=False)
    n_failed = len(_failed_nodeids)
    yield server
    stop_server(server)
    if len(_failed_nodeids) > n_failed:
        sys.stderr.write(f"\n----- streamlit server log tail ({server.log}) -----\n"
                         f"{server.log_tail()}\n----- end of server log -----\n")


# ------------------------------------------------------------------------------------ helpers
def wait_for_app_run(page, timeout_ms: float = 60_000) -> None:
    """Wait until the app is connected and its script (not counting fragments) has finished a run."""
    page.wait_for_selector("[data-testid='stApp'][data-test-connection-state='CONNECTED']",
                           timeout=timeout_ms, state="attached")
    page.wait_for_selector("[data-testid='stApp'][data-test-script-state='notRunning']",
                           timeout=timeout_ms, state="attached")


def open_page(page, server: Server, path: str = "", timeout_ms: float = 90_000) -> None:
    page.goto(f"{server.url}/{path.lstrip('/')}", wait_until="domcontentloaded")
    wait_for_app_run(page, timeout_ms)


def click_at_clock(page, where: str, pattern: str, label: str) -> int | None:
    """Read the clock on screen (the first ``where`` element whose text matches ``pattern``) and click
    the button ``label`` in one go, in the page (no round trip between the two): the clock [s] at the
    click, None where the button is missing or off."""
    return page.evaluate("""([where, pattern, label]) => {
        const clock = [...document.querySelectorAll(where)].find(s => new RegExp(pattern).test(s.innerText.trim()));
        const button = [...document.querySelectorAll('button')].find(b => b.innerText.trim() === label);
        if (!clock || !button || button.disabled) return null;
        button.click();
        return parseInt(clock.innerText.trim().slice(4));
    }""", [where, pattern, label])


def screenshot(page, name: str) -> Path:
    """Full-page screenshot into ARTIFACTS/<name>.png (name sanitised)."""
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    out = ARTIFACTS / (re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_") or "home")
    out = out.with_suffix(".png")
    # widgets and charts are drawn lazily after the script run: let them settle first
    page.locator("[data-testid='stMain'] h1").first.wait_for(state="visible", timeout=30_000)
    page.wait_for_timeout(1500)
    page.screenshot(path=str(out), full_page=True)
    return out


def exception_texts(page) -> list[str]:
    return [t.strip() for t in page.locator("[data-testid='stException']").all_inner_texts()]


@pytest.fixture
def oddit_page(page, streamlit_server):
    """A fresh page whose console errors are collected in ``page.oddit_console_errors``."""
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(f"pageerror: {e}"))
    page.oddit_console_errors = errors
    page.set_default_timeout(30_000)
    return page


def tmp_dir(prefix: str) -> Path:
    return Path(tempfile.mkdtemp(prefix=prefix))
