"""End-to-end: the real Streamlit server driven by headless Debian chromium through Playwright.

Every page renders without an exception and with the sidebar navigation; a live scenario runs
until the twin's alarm banner shows, is paused, saved, and found again on Compare runs.
Full-page screenshots of every page visited go to ``$ODDIT_TEST_ARTIFACTS`` (``reports/e2e``).
"""
from __future__ import annotations

import re
import time

import pytest

from .conftest import ARTIFACTS, click_at_clock, exception_texts, open_page, screenshot, wait_for_app_run

pytestmark = [
    pytest.mark.e2e,
    # pytest-playwright's fallback base_url fixture trips a pytest 9 deprecation; harmless.
    pytest.mark.filterwarnings("ignore:Session-scoped fixtures defined as instance methods:"
                               "pytest.PytestRemovedIn10Warning"),
]

# (url path, title of the page in the sidebar navigation)
PAGES = [("", "Home"), ("live", "Live twin"), ("experiments", "Experiments"),
         ("compare", "Compare runs"), ("twins", "Twins")]
# 60x: the onset (300 s) comes after ~5 s of wall time; under the default (calibrated) rule a 1 m/s
# current spike keeps the Otter twin in alarm for the whole 120 s window. A tick advances at most one
# tick's worth (30 simulated s) however slow the machine, so the banner is drawn at least four times in it
SCENARIO = ("vessel=otter&maneuver=waypoint&disturbance=current&vc=1.0&random_onset=false&onset=300&seed=3"
            "&speed=60x&world=paper")
ALARM_TEXT = "the twin expects abnormal motion within the next"
FIRST_ALARM = re.compile(r"first alarm in the window at t = \d+ s")
CLOCK_RE = re.compile(r"\bt = (\d+) s of (\d+) s")
RUN_TIMEOUT_MS = 120_000          # Run until the alarm (twin load + simulation + scoring on 2 cores)
METRICS_TIMEOUT_MS = 150_000      # first metrics also fit the baseline thresholds (~30 s cold)


def assert_no_exception(page, where: str) -> None:
    exc = exception_texts(page)
    assert not exc, f"{where}: the page shows {len(exc)} exception(s):\n" + "\n---\n".join(e[:2000] for e in exc)


def assert_sidebar_nav(page) -> None:
    nav = page.get_by_test_id("stSidebarNav")
    nav.wait_for(state="visible")
    links = nav.get_by_test_id("stSidebarNavLink")
    texts = [t.strip() for t in links.all_inner_texts()]
    for _, title in PAGES:
        assert any(title in t for t in texts), f"sidebar navigation lacks {title!r}: {texts}"


def clock(page) -> tuple[int, int]:
    """The live page's simulated clock: (present t, mission end) in seconds."""
    main = page.get_by_test_id("stMain")
    m = CLOCK_RE.search(main.inner_text())
    assert m, "no 't = … s of … s' clock on the live page"
    return int(m.group(1)), int(m.group(2))


def button(page, label: str):
    return page.get_by_test_id("stMain").get_by_role("button", name=label, exact=True)


def test_deep_link_on_fresh_server(oddit_page, streamlit_server):
    """The first request after a start is a deep link (a shared URL): it must get the app's own
    st.navigation pages, not Streamlit's automatic pages/ folder listing; an empty store renders."""
    page = oddit_page
    open_page(page, streamlit_server, "compare")
    screenshot(page, "compare_empty")
    assert_no_exception(page, "/compare (empty store, first request)")
    assert_sidebar_nav(page)


def test_live_run_alarm_save_compare(oddit_page, streamlit_server):
    page = oddit_page
    open_page(page, streamlit_server, f"live?{SCENARIO}")
    assert_no_exception(page, "/live before Run")
    t0, t_end = clock(page)
    assert t0 == 0 and t_end > 0

    button(page, "Run").click()
    alarm = page.get_by_text(ALARM_TEXT)
    alarm.first.wait_for(state="visible", timeout=RUN_TIMEOUT_MS)
    page.get_by_text(FIRST_ALARM).first.wait_for(timeout=RUN_TIMEOUT_MS)   # the marker stays once it fired (a loaded
    # machine may draw it a few ticks later: a generous limit, never a tight one)
    screenshot(page, "live_alarm")
    t1, _ = clock(page)
    assert t1 > t0, "the clock did not move while running"
    assert_no_exception(page, "/live while running")

    # Pause (unless the mission already ended): the metrics of the run so far appear
    pause = button(page, "Pause")
    if pause.is_enabled():
        pause.click()
    page.get_by_text(re.compile(r"This run (\(finished\)|so far \(paused at t = \d+ s\))")).wait_for(
        timeout=METRICS_TIMEOUT_MS)
    page.get_by_test_id("stMetric").first.wait_for(timeout=METRICS_TIMEOUT_MS)
    wait_for_app_run(page, METRICS_TIMEOUT_MS)
    assert_no_exception(page, "/live after Pause")
    assert button(page, "Run").is_enabled(), "Run is still disabled after Pause"
    screenshot(page, "live_paused")

    button(page, "Save run").click()
    saved = page.get_by_text(re.compile(r"runs \d+ to \d+ hold every detector"))
    saved.wait_for(timeout=60_000)
    played, first, last = map(int, re.search(r"run (\d+) is the run you played .* runs (\d+) to (\d+) hold",
                                             saved.inner_text()).groups())
    wait_for_app_run(page)
    assert_no_exception(page, "/live after Save run")
    screenshot(page, "live_saved")

    # the saved run is on Compare runs: follow the page's own link, which carries ?run=ID of the run shown
    page.get_by_text(f"Open run {played} in Compare runs").click()
    page.wait_for_url(re.compile(r"/compare\?.*run=\d+"))
    run_id = int(re.search(r"run=(\d+)", page.url).group(1))
    assert run_id == played and first <= run_id <= last
    wait_for_app_run(page)
    assert_no_exception(page, "/compare with a saved run")
    main = page.get_by_test_id("stMain")
    main.get_by_text("10 of 10 runs").wait_for()                 # the paper's four and the recommended, both rules
    main.get_by_role("tab", name="Traces on the onset").click()
    picked = main.get_by_text(re.compile(rf"run {run_id} · [a-z+-]+ · otter current 1 · causal · calibrated"))
    picked.first.wait_for()
    main.locator(".js-plotly-plot:visible").first.wait_for()
    screenshot(page, "compare_after_save")
    # the threshold studio decides the stored ODDIT trace again at a budget of false alarms per hour
    main.get_by_role("tab", name="Threshold studio").click()
    main.get_by_text(re.compile(r"\d+ runs \(causal\), recomputed in \d+\.\d+ s")).wait_for(timeout=METRICS_TIMEOUT_MS)
    main.get_by_text("Delay against false alarms").first.wait_for(timeout=METRICS_TIMEOUT_MS)
    wait_for_app_run(page, METRICS_TIMEOUT_MS)
    assert_no_exception(page, "/compare threshold studio")
    screenshot(page, "compare_threshold_studio")


def _wait_clock(page, at_least: int, timeout_s: float = 180.0) -> int:
    """Poll the clock until it shows at least ``at_least`` s (a generous limit, never a tight one)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        now, _ = clock(page)
        if now >= at_least:
            return now
        time.sleep(0.2)
    raise AssertionError(f"the clock did not reach {at_least} s in {timeout_s:.0f} s (it shows {now} s)")


def _settled_clock(page, quiet_s: float = 2.0, timeout_s: float = 120.0) -> int:
    """The clock once it has stopped moving for ``quiet_s``."""
    t0 = time.monotonic()
    last, since = clock(page)[0], time.monotonic()
    while time.monotonic() - since < quiet_s:
        assert time.monotonic() - t0 < timeout_s, "the clock kept moving after Pause"
        time.sleep(0.1)
        now = clock(page)[0]
        if now != last:
            last, since = now, time.monotonic()
    return last


def _human_click(page, label: str, required: bool = True, timeout_s: float = 10.0) -> bool:
    """Click where the button is, as a person does (no waiting for the page to stop redrawing).  A rerun
    may take the button off the page for a moment: its place is looked for again until ``timeout_s``;
    a button that stays away fails the test, or (not ``required``: a click the scene may no longer
    offer) is left unclicked.  Returns whether it was clicked."""
    t0 = time.monotonic()
    while (box := button(page, label).bounding_box()) is None:
        if time.monotonic() - t0 > timeout_s:
            assert not required, f"the {label!r} button was not on the page for {timeout_s:g} s"
            return False
        time.sleep(0.1)
    page.mouse.click(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    return True


def test_pause_at_120x_stops_at_the_instant_on_screen(oddit_page, streamlit_server):
    """Pause at 120x stops the run at the instant on screen: the clock is read and Pause clicked in one
    go in the page, and the run stops there (``livepage.instant_button`` sends the instant the browser
    drew the button with), or at most one tick (60 s at 120x) later where the browser had drawn the
    buttons of the next instant but not yet its clock.  It stays stopped, with the metrics' 'paused
    at' time equal to the clock (seed 16's route lasts 1,461 s: from 240 s it would play to its end in
    12 s)."""
    page = oddit_page
    open_page(page, streamlit_server, "live?vessel=remus100&maneuver=waypoint&disturbance=none&seed=16&speed=120x&world=paper")
    button(page, "Run").click()
    _wait_clock(page, 240)
    before = click_at_clock(page, "strong", r"^t = \d+ s$", "Pause")
    assert before is not None, "no enabled Pause button while playing"
    button(page, "Run").wait_for(state="visible")
    paused = page.get_by_text(re.compile(r"so far \(paused at t = \d+ s\)"))
    paused.wait_for(timeout=METRICS_TIMEOUT_MS)
    stopped = int(re.search(r"paused at t = (\d+) s", paused.inner_text()).group(1))
    assert 0 <= stopped - before <= 60, f"clicked with t = {before} s on screen, stopped at t = {stopped} s"
    deadline = time.monotonic() + 120                          # the clock shows it ...
    while clock(page)[0] != stopped:
        assert time.monotonic() < deadline, f"paused at t = {stopped} s, the clock shows {clock(page)[0]} s"
        time.sleep(0.1)
    assert _settled_clock(page) == stopped                     # ... and stays there
    assert_no_exception(page, "/live paused at 120x")
    screenshot(page, "live_paused_120x")


PRESENTER = ["banner", "fig_track", "fig_instruments", "fig_timeline"]          # keyed elements (st-key-<key>)
PRESENTER_BUTTONS = ["Run", "Pause", "Step", "Reset", "Acknowledge"]


def assert_on_one_screen(page, width: int, height: int, extra_buttons=()) -> None:
    """The presenter screen: the banner, the bridge chart, the instruments, the score timeline and the
    buttons each lie inside the viewport and below Streamlit's header; the sidebar is collapsed;
    the numbers a class reads (clock, score, banner) are at least 24 px."""
    def box_of(selector: str):
        """The box of the first ``selector`` element drawn (non-zero), measured in the page in one go: a
        tick may be replacing the element, and a box asked for through a handle can meet it detached.
        Polled with a generous limit."""
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            box = page.evaluate("""(sel) => { for (const e of document.querySelectorAll(sel)) {
                const r = e.getBoundingClientRect();
                if (r.width > 0 && r.height > 0) return {x: r.x, y: r.y, width: r.width, height: r.height}; }
                return null; }""", selector)
            if box is not None:
                return box
            time.sleep(0.1)
        return None

    header = page.get_by_test_id("stHeader").bounding_box()
    top = header["y"] + header["height"]
    boxes = {k: box_of(f".st-key-{k}") for k in PRESENTER}
    for b in [*PRESENTER_BUTTONS, *extra_buttons]:
        button(page, b).wait_for(timeout=30_000)
        boxes[b] = button(page, b).bounding_box()
    for name, box in boxes.items():
        assert box is not None, f"{name} is not on the page"
        assert box["y"] >= top - 0.5 and box["y"] + box["height"] <= height + 0.5, \
            f"{name} at y {box['y']:.0f}-{box['y'] + box['height']:.0f}: outside {top:.0f}-{height} at {width}x{height}"
        assert box["x"] >= 0 and box["x"] + box["width"] <= width + 0.5, f"{name} runs off the side at {width}x{height}"
    side = page.get_by_test_id("stSidebar").bounding_box()
    assert side is None or side["x"] + side["width"] <= 0.5, f"the sidebar is open: {side}"
    sizes = page.evaluate("""() => [...document.querySelectorAll(
        "[data-testid='stMain'] .oddit-big, .st-key-banner [data-testid='stAlert'] p")]
        .map(e => parseFloat(getComputedStyle(e).fontSize))""")
    assert sizes and min(sizes) >= 24, f"presenter type below 24 px: {sizes}"


def test_trainer_mode_fault_injection_and_debrief(oddit_page, streamlit_server):
    """Trainer mode: one presenter screen at 1280x720 and at 1920x1080 while playing; the brief in knots;
    calm start, paused, the instructor injects the current spike at the instant on screen (it starts
    the next second; bench/app.py measures the click while playing), played on, the twin warns and
    then alarms, the alarm is acknowledged, Pause shows the debrief panel, whose fault window starts
    where the button said."""
    page = oddit_page
    page.set_viewport_size({"width": 1280, "height": 720})
    open_page(page, streamlit_server, "live?vessel=otter&maneuver=waypoint&disturbance=current&vc=1.0&seed=3"
                                      "&speed=30x&trainer=true&world=paper")
    # 30x: the 1,765 s mission outlasts the layout checks below on a loaded machine (a minute of wall time)
    page.get_by_text("Calm so far: the instructor injects the fault").wait_for()
    brief = page.get_by_test_id("stAlert").filter(has_text="Brief.")                      # the brief, in knots
    brief.wait_for()
    assert "current surge to 1.9 kn" in brief.inner_text() and "Press Run" in brief.inner_text()
    button(page, "Run").click()
    _wait_clock(page, 90)
    assert_on_one_screen(page, 1280, 720, ["Inject the fault now"])
    screenshot(page, "trainer_1280x720")
    page.set_viewport_size({"width": 1920, "height": 1080})
    page.wait_for_timeout(1000)                                       # the charts take the new width
    assert_on_one_screen(page, 1920, 1080, ["Inject the fault now"])
    screenshot(page, "trainer_1920x1080")
    page.set_viewport_size({"width": 1280, "height": 720})
    button(page, "Pause").click()                                    # the instructor stops to set the scene
    page.get_by_text(re.compile(r"Debrief \(paused at t = \d+ s\)")).wait_for(timeout=METRICS_TIMEOUT_MS)
    shown = _settled_clock(page)
    _human_click(page, "Inject the fault now")
    injected = page.get_by_role("button", name=re.compile(r"Fault injected at \d+ s"))
    injected.wait_for(timeout=RUN_TIMEOUT_MS)
    onset = int(re.search(r"at (\d+) s", injected.inner_text()).group(1))
    assert onset == shown + 1, f"injected with t = {shown} s on screen, the fault starts at {onset} s"
    button(page, "Run").click()
    page.get_by_text("Warning: " + ALARM_TEXT).first.wait_for(state="visible", timeout=RUN_TIMEOUT_MS)
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    page.screenshot(path=str(ARTIFACTS / "trainer_warning.png"))     # at once: the warning lasts seconds
    page.get_by_text("Alarm: " + ALARM_TEXT).first.wait_for(state="visible", timeout=RUN_TIMEOUT_MS)
    screenshot(page, "trainer_alarm")
    ack = button(page, "Acknowledge")
    if ack.is_enabled():
        _human_click(page, "Acknowledge", required=False, timeout_s=5.0)
    pause = button(page, "Pause")
    if pause.is_enabled():
        _human_click(page, "Pause", required=False, timeout_s=5.0)
    page.get_by_text("Warned before the vessel left its normal motion?").wait_for(timeout=METRICS_TIMEOUT_MS)
    wait_for_app_run(page, METRICS_TIMEOUT_MS)
    assert_no_exception(page, "/live trainer debrief")
    panel = page.locator(".st-key-debrief")
    assert f"from t = {onset} s" in panel.inner_text(), panel.inner_text()
    panel.scroll_into_view_if_needed()
    screenshot(page, "trainer_debrief")


def test_upload_a_log_and_replay_it(oddit_page, streamlit_server, tmp_path):
    """A tester's own log: a file missing a column is refused by name and kept nowhere; the good one is
    kept, replayed with the shipped twin to its end, and its summary shown."""
    from oddit.sim.scenario import Disturbance, Scenario
    from oddit.sim.simulate import simulate

    mission = simulate([Scenario("otter", "waypoint", seed=3, duration=600.0,
                                 disturbance=Disturbance("current", 1.0, onset=300.0))])
    good, bad = tmp_path / "sea_trial.csv", tmp_path / "broken.csv"
    mission.to_csv(good, index=False)
    mission.drop(columns=["u"]).to_csv(bad, index=False)
    page = oddit_page
    open_page(page, streamlit_server, "live?source=Replay+a+log&speed=max")
    page.get_by_text("upload one in the sidebar").wait_for()
    sidebar = page.locator("[data-testid='stSidebar']")
    for path in (bad, good):
        sidebar.locator("input[type='file']").set_input_files(str(path))
        sidebar.get_by_text(path.name).wait_for()
        sidebar.get_by_role("button", name="Check and keep it").click()
        wait_for_app_run(page)
        if path is bad:
            page.get_by_text(re.compile(r"broken\.csv was not kept: the log lacks column\(s\) u")).wait_for()
            assert not list((streamlit_server.db.parent / "uploads").glob("broken*"))
    page.get_by_text(re.compile(r"log sea_trial\.csv \(mission 0, 601 s\)")).wait_for(timeout=RUN_TIMEOUT_MS)
    assert not page.get_by_text("broken.csv was not kept").count()       # a new attempt clears the old message
    button(page, "Run").click()
    page.get_by_text("This run (finished)").wait_for(timeout=RUN_TIMEOUT_MS)
    wait_for_app_run(page)
    page.get_by_text("Alarm episodes").wait_for()
    download = page.get_by_role("button", name="Download the scores (CSV)")
    download.wait_for()
    assert download.count() == 1
    assert_no_exception(page, "/live replaying an uploaded log")
    assert len(list((streamlit_server.db.parent / "uploads").glob("sea_trial-otter-*.parquet"))) == 1
    screenshot(page, "live_replay_upload")


def test_a_fresh_live_page_opens_in_the_realistic_world(oddit_page, streamlit_server):
    """The app's world is the realistic one (issue 29): a link that names none plays it, with a twin of it."""
    page = oddit_page
    open_page(page, streamlit_server, "live")
    sidebar = page.get_by_test_id("stSidebar")
    sidebar.get_by_text(re.compile(r"-realistic \(quick, causal, realistic world\)")).first.wait_for()
    assert sidebar.get_by_role("radio", name="realistic").first.is_checked()
    assert not sidebar.get_by_role("radio", name="paper").first.is_checked()
    assert_no_exception(page, "/live in the realistic world")


@pytest.mark.parametrize("path,title", PAGES, ids=[t for _, t in PAGES])
def test_page_renders(oddit_page, streamlit_server, path, title):
    page = oddit_page
    open_page(page, streamlit_server, path)
    screenshot(page, path or "home")
    assert_no_exception(page, f"/{path}")
    assert_sidebar_nav(page)
    assert page.get_by_test_id("stMain").locator("h1").count() >= 1, f"/{path} has no title"
