"""Dashboard benchmark with the real Streamlit server and headless Debian chromium (Playwright).

    python -m bench.app [--sessions 5] [--minutes 5] [--out bench/results/app.json]
    python -m bench.app --only-actions | --only-studio     (one part, written into the existing JSON)

Measures, on the Live twin page:
  * time from pressing *Run* to the first plotted point (the clock moves past 0 s) and to the first
    twin score on screen, at the default 60x and at the fastest playback;
  * simulated seconds shown per wall second at the fastest playback and at 60x (from the on-screen clock);
  * Pause: how many simulated seconds the clock still moves after the click, in nominal ticks of
    the page's timer (speed x 0.5 s) and in page updates as seen on screen (an update carries at
    most one tick's worth: a machine that draws slower than a tick plays slower), at 60x, 120x and
    max, on an idle machine and with a second process loading one core;
  * Inject (trainer mode): the fault's onset against the clock on screen at the click, at 60x and
    120x, idle and loaded as above;
  * Step: wall seconds from the click until the clock shows the 10 s step;
  * a vessel switch (otter -> remus100 in the sidebar) until the new mission is ready, warm;
  * Compare's threshold studio: a new false-alarm budget typed until its figures are drawn again;
  * server memory (RSS of the streamlit process, started as `make run` starts it) while
    ``--sessions`` browser tabs each replay live scenarios at 60x for ``--minutes``, sampled every
    2 s: peak, the growth from the first to the second half of the run, and the fitted slope.
Targets: first plot <= 2 s; >= 60 simulated s per wall s at max, 60x within 10 %; Pause within one
tick and inject offset <= 1 s (issue 31: both also under load); Step <= 0.3 s; the studio <= 1 s; RSS <= 1.5 GB with 5 sessions, not growing (``--minutes 0`` skips the memory run).
Writes JSON; not a test.
"""
from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import platform
import re
import sys
import tempfile
import threading
import time
from pathlib import Path

import psutil

from bench.common import ROOT
from tests.e2e.conftest import (CHROMIUM_ARGS, click_at_clock, ensure_chromium, start_server, stop_server,
                                wait_for_app_run)

SCENARIO = "vessel=otter&maneuver=waypoint&disturbance=current&vc=1&seed={seed}&speed={speed}"
CLOCK = re.compile(r"^t = (\d+) s$")
SCORE = re.compile(r"score \d+\.\d+ / threshold")
TARGETS = {"first_plot_s": 2.0, "sim_seconds_per_wall_second": 60.0, "rss_mb": 1536.0, "step_s": 0.3,
           "pause_ticks": 1.0, "rate_60x_tolerance": 0.10, "vessel_switch_s": 3.0, "inject_offset_s": 1.0,
           "studio_update_s": 1.0}
TICK_S, MAX_STEPS = 0.5, 600      # livepage/widgets.py: the timer's period and the samples per tick at max
TRAINER = ("vessel=otter&maneuver=waypoint&disturbance=current&vc=1&seed={seed}&speed={speed}&trainer=true"
           "&world=paper")
TRAINER_CLOCK = re.compile(r"^t = (\d+) s of \d+ s")


def clock(page) -> int:
    el = page.locator("strong", has_text=CLOCK).first
    return int(CLOCK.match(el.inner_text(timeout=30_000).strip()).group(1))


def open_live(page, url: str, seed: int, speed: str) -> None:
    page.goto(f"{url}/live?{SCENARIO.format(seed=seed, speed=speed)}", wait_until="domcontentloaded")
    wait_for_app_run(page, 120_000)
    page.locator("strong", has_text=CLOCK).first.wait_for(timeout=120_000)


def run_button(page):
    return page.get_by_test_id("stMain").get_by_role("button", name="Run", exact=True)


def time_to_first_plot(page, url: str, speed: str, seed: int) -> dict:
    """Seconds from the click on Run until the clock moves (the first new point of the track and the
    states) and until the first twin score is printed beside the clock."""
    open_live(page, url, seed, speed)
    run_button(page).click()
    t0 = time.perf_counter()
    moved = scored = None
    while time.perf_counter() - t0 < 60 and (moved is None or scored is None):
        if moved is None and clock(page) > 0:
            moved = time.perf_counter() - t0
        if scored is None and page.get_by_text(SCORE).count():
            scored = time.perf_counter() - t0
        time.sleep(0.02)
    return {"speed": speed, "first_plot_s": round(moved, 3) if moved else None,
            "first_score_s": round(scored, 3) if scored else None}


def fastest_rate(page, url: str) -> dict:
    """Simulated seconds per wall second at 'max', from on-screen clock samples while running."""
    open_live(page, url, seed=11, speed="max")
    run_button(page).click()
    samples = []
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < 120:
        samples.append((time.perf_counter(), clock(page)))
        if page.get_by_text(re.compile(r"This run \(finished\)")).count():
            break
        time.sleep(0.1)
    moving = [(w, s) for w, s in samples if s > 0]
    (w0, s0), (w1, s1) = moving[0], moving[-1]
    return {"sim_seconds": s1 - s0, "wall_seconds": round(w1 - w0, 2),
            "sim_seconds_per_wall_second": round((s1 - s0) / (w1 - w0), 1) if w1 > w0 else None}


def _stable_clock(page, quiet_s: float = 2.0, limit_s: float = 60.0) -> tuple[int, float]:
    """The clock once it has not moved for ``quiet_s``, and the wall seconds until it last moved."""
    t0 = time.perf_counter()
    last, moved_at = clock(page), t0
    while time.perf_counter() - moved_at < quiet_s and time.perf_counter() - t0 < limit_s:
        time.sleep(0.05)
        now = clock(page)
        if now != last:
            last, moved_at = now, time.perf_counter()
    return last, moved_at - t0


def pause_overshoot(page, url: str, speed: str, seed: int) -> dict:
    """Run for 8 s (at max: until the first update is on screen), then Pause: simulated seconds the
    clock moves on after the click (the shown clock at the click against where it stops), also in ticks
    of the page's timer."""
    open_live(page, url, seed, speed)
    run_button(page).click()
    if speed == "max":                              # an Otter mission is over in a few ticks
        t0 = time.perf_counter()
        while clock(page) == 0 and time.perf_counter() - t0 < 60:
            time.sleep(0.02)
    else:
        time.sleep(6.0)
    seen, t0 = [clock(page)], time.perf_counter()    # the clock's steps on screen: one page update each
    while time.perf_counter() - t0 < (2.0 if speed != "max" else 0.0):
        now = clock(page)
        if now != seen[-1]:
            seen.append(now)
        time.sleep(0.03)
    steps = sorted(b - a for a, b in zip(seen, seen[1:]) if b > a)
    per_update = steps[len(steps) // 2] if steps else None
    before = click_at_clock(page, "strong", r"^t = \d+ s$", "Pause")
    if before is None:
        return {"speed": speed, "skipped": f"the mission ended before the click (t = {clock(page)} s)"}
    stopped, settle_s = _stable_clock(page)
    per_tick = MAX_STEPS if speed == "max" else float(speed.rstrip("x")) * TICK_S
    return {"speed": speed, "clock_at_click": before, "clock_stopped": stopped, "overshoot_s": stopped - before,
            "overshoot_ticks": round((stopped - before) / per_tick, 2),
            "sim_s_per_update_on_screen": per_update,
            "overshoot_updates": None if not per_update else round((stopped - before) / per_update, 2),
            "stopped_after_wall_s": round(settle_s, 2)}


class CoreLoad:
    """A second process spinning on one core for as long as the ``with`` block lasts."""

    def __enter__(self):
        import subprocess

        self.proc = subprocess.Popen([sys.executable, "-c", "while True: pass"])
        return self

    def __exit__(self, *exc):
        self.proc.kill()
        self.proc.wait(timeout=30)


def trainer_clock(page) -> int:
    el = page.locator(".oddit-big", has_text=TRAINER_CLOCK).first
    return int(TRAINER_CLOCK.match(el.inner_text(timeout=30_000).strip()).group(1))


def inject_offset(page, url: str, speed: str, seed: int) -> dict:
    """Trainer mode: run for 8 s, then read the clock on screen and click 'Inject the fault now' in one
    go in the page; the offset is the fault's onset (the button's "Fault injected at N s") minus that
    clock (the next second: 1 s)."""
    page.goto(f"{url}/live?{TRAINER.format(seed=seed, speed=speed)}", wait_until="domcontentloaded")
    wait_for_app_run(page, 120_000)
    page.locator(".oddit-big", has_text=TRAINER_CLOCK).first.wait_for(timeout=120_000)
    run_button(page).click()
    time.sleep(8.0)
    before = click_at_clock(page, ".oddit-big", r"^t = \d+ s of", "Inject the fault now")
    if before is None:
        return {"speed": speed, "skipped": "no enabled inject button"}
    done = page.get_by_role("button", name=re.compile(r"Fault injected at \d+ s"))
    done.wait_for(timeout=60_000)
    onset = int(re.search(r"at (\d+) s", done.inner_text()).group(1))
    return {"speed": speed, "clock_at_click": before, "onset": onset, "offset_s": onset - before}


def under_load(fn, *args) -> dict:
    with CoreLoad():
        return {**fn(*args), "load": "a second process spinning on one core"}


def step_seconds(page, url: str, presses: int = 5) -> dict:
    """Wall seconds from a click on Step until the clock shows the next 10 s, paused (median of presses)."""
    open_live(page, url, 5, "60x")
    times = []
    for _ in range(presses):
        before = clock(page)
        page.get_by_test_id("stMain").get_by_role("button", name="Step", exact=True).click()
        t0 = time.perf_counter()
        while clock(page) == before and time.perf_counter() - t0 < 60:      # 0 -> 9 s, then +10 s per press
            time.sleep(0.01)
        times.append(round(time.perf_counter() - t0, 3))
        time.sleep(0.5)
    return {"presses": times, "median_s": sorted(times)[len(times) // 2]}


def rate_at(page, url: str, speed: str = "60x", wall_s: float = 15.0) -> dict:
    """Simulated seconds per wall second shown while playing at ``speed`` (after the first 3 s)."""
    open_live(page, url, 6, speed)
    run_button(page).click()
    time.sleep(3.0)
    w0, s0 = time.perf_counter(), clock(page)
    time.sleep(wall_s)
    w1, s1 = time.perf_counter(), clock(page)
    pause = page.get_by_test_id("stMain").get_by_role("button", name="Pause", exact=True)
    finished = not pause.is_enabled()
    if not finished:
        pause.click()
    rate = (s1 - s0) / (w1 - w0)
    return {"speed": speed, "sim_seconds": s1 - s0, "wall_seconds": round(w1 - w0, 2), "rate": round(rate, 1),
            "finished_before_the_end_of_the_window": finished,
            "relative_error": round(rate / float(speed.rstrip("x")) - 1.0, 3)}


def vessel_switch(page, url: str, to: str = "remus100", title: str = "Remus 100") -> dict:
    """Wall seconds from picking another vessel in the sidebar until its mission is ready on the Live
    page (the caption names it and the clock reads t = 0 s), warm server."""
    open_live(page, url, 0, "60x")
    page.get_by_test_id("stSidebar").get_by_test_id("stSelectbox").filter(has_text="Vessel").click()
    option = page.get_by_role("option", name=to, exact=True)
    option.wait_for()
    option.click()
    t0 = time.perf_counter()
    main = page.get_by_test_id("stMain")
    main.get_by_text(re.compile(rf"^{title}.* · seed ")).first.wait_for(timeout=120_000)
    main.get_by_text(re.compile(r"^t = 0 s$")).first.wait_for(timeout=120_000)
    return {"from": "otter", "to": to, "seconds": round(time.perf_counter() - t0, 3)}


def studio_update(page, url: str, budgets=(0.0, 5.0, 0.5, 2.0)) -> dict:
    """Compare's threshold studio: wall seconds from a new false-alarm budget typed in the browser
    until the studio shows the figures recomputed for it (its "recomputed in" caption is drawn
    again), over the runs of one saved live mission (played at max, then saved)."""
    open_live(page, url, 3, "max")
    run_button(page).click()
    page.get_by_text(re.compile(r"This run \(finished\)")).wait_for(timeout=180_000)
    wait_for_app_run(page, 180_000)
    page.get_by_test_id("stMain").get_by_role("button", name="Save run", exact=True).click()
    link = page.get_by_text(re.compile(r"Open run \d+ in Compare runs"))
    link.wait_for(timeout=120_000)
    link.click()
    wait_for_app_run(page, 120_000)
    main = page.get_by_test_id("stMain")
    main.get_by_role("tab", name="Threshold studio").click()
    main.get_by_text(re.compile(r"runs \(causal\), recomputed in \d+\.\d+ s")).wait_for(timeout=120_000)
    box = main.get_by_label("False alarms per hour")
    times = []
    for b in budgets:
        box.fill(f"{b:g}")
        t0 = time.perf_counter()
        box.press("Enter")
        # the caption names the budget its figures were recomputed for
        main.get_by_text(re.compile(rf"recomputed in \d+\.\d+ s for a budget of {re.escape(f'{b:g}')}/h")).wait_for(
            timeout=60_000)
        times.append(round(time.perf_counter() - t0, 3))
    return {"budgets_per_hour": list(budgets), "seconds": times, "median_s": sorted(times)[len(times) // 2]}


def rss_mb(proc: psutil.Process) -> float:
    procs = [proc, *proc.children(recursive=True)]
    return sum(p.memory_info().rss for p in procs if p.is_running()) / 2**20


def memory_under_load(browser, url: str, server_pid: int, sessions: int, minutes: float) -> dict:
    """``sessions`` tabs, each in its own browser context (its own Streamlit session), replaying
    scenarios at 60x: Run, and when the mission ends Reset + Run again with the next seed."""
    from playwright.sync_api import TimeoutError as PlaywrightTimeout

    proc = psutil.Process(server_pid)
    pages = []
    for i in range(sessions):
        page = browser.new_context(viewport={"width": 1400, "height": 1000}).new_page()
        open_live(page, url, seed=100 + i, speed="60x")
        run_button(page).click()
        pages.append(page)
    samples, restarts = [], 0
    t0 = time.perf_counter()
    stop = threading.Event()

    def sample() -> None:                          # a steady 2 s clock, whatever the browser is doing
        while not stop.is_set():
            samples.append((round(time.perf_counter() - t0, 1), round(rss_mb(proc), 1)))
            stop.wait(2.0)

    sampler = threading.Thread(target=sample, daemon=True)
    sampler.start()
    while time.perf_counter() - t0 < 60 * minutes:
        for page in pages:
            if page.get_by_text(re.compile(r"This run \(finished\)")).count() and run_button(page).is_enabled():
                try:                               # Run after the end starts the mission again
                    run_button(page).click(timeout=5_000)
                    restarts += 1
                except PlaywrightTimeout:          # it started meanwhile: the button went off
                    pass
        time.sleep(2)
    stop.set()
    sampler.join()
    for page in pages:
        page.context.close()
    # RSS swings as a sawtooth (allocations, then frees); compare halves of the run, each longer than
    # a swing, and fit a line, rather than reading two single minutes
    t = [s for s, _ in samples]
    m = [v for _, v in samples]
    half = t[-1] / 2
    first = [v for s, v in samples if s < half]
    second = [v for s, v in samples if s >= half]
    tm, mm = sum(t) / len(t), sum(m) / len(m)
    slope = sum((a - tm) * (b - mm) for a, b in zip(t, m)) / sum((a - tm) ** 2 for a in t) * 60
    return {"sessions": sessions, "minutes": minutes, "restarts": restarts, "peak_rss_mb": max(m),
            "min_rss_mb": min(m), "first_half_mean_mb": round(sum(first) / len(first), 1),
            "second_half_mean_mb": round(sum(second) / len(second), 1),
            "growth_mb": round(sum(second) / len(second) - sum(first) / len(first), 1),
            "slope_mb_per_min": round(slope, 1), "samples": samples}


def _actions(page, url: str) -> tuple[list, list]:
    """Pause's overshoot and Inject's offset at 60x, 120x (and Pause at max), idle and under load."""
    pauses = [pause_overshoot(page, url, speed, seed) for speed, seed in (("60x", 7), ("120x", 8), ("max", 9))]
    pauses += [under_load(pause_overshoot, page, url, speed, seed) for speed, seed in (("60x", 17), ("120x", 18))]
    injects = [inject_offset(page, url, speed, seed) for speed, seed in (("60x", 3), ("120x", 4))]
    injects += [under_load(inject_offset, page, url, speed, seed) for speed, seed in (("60x", 13), ("120x", 14))]
    return pauses, injects


def _actions_met(pauses: list, injects: list) -> dict:
    return {"pause": all(p["overshoot_ticks"] <= TARGETS["pause_ticks"] for p in pauses if "skipped" not in p),
            "pause_updates": all((p["overshoot_updates"] or 0) <= TARGETS["pause_ticks"]
                                 for p in pauses if "skipped" not in p),
            "inject": all(i["offset_s"] <= TARGETS["inject_offset_s"] for i in injects if "skipped" not in i)}


def _update(out: str, parts: dict, met: dict) -> None:
    """Write ``parts`` (dated) and their verdicts into the existing results file ``out``."""
    old = json.loads(Path(out).read_text())
    when = dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")
    for k, v in parts.items():
        if isinstance(v, dict):
            old[k] = {**v, "date": when}
        else:
            old[k], old[f"{k}_date"] = v, when
    old["targets"] = TARGETS
    old["met"].update(met)
    Path(out).write_text(json.dumps(old, indent=1))
    print(json.dumps({k: old[k] for k in parts}, indent=1))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sessions", type=int, default=5)
    ap.add_argument("--minutes", type=float, default=5.0)
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "app.json"))
    ap.add_argument("--only-studio", action="store_true",
                    help="measure the threshold studio's update alone and write it into --out's existing JSON")
    ap.add_argument("--only-actions", action="store_true",
                    help="measure Pause's overshoot and Inject's offset alone (60x and 120x, idle and under load) "
                         "and write them into --out's existing JSON")
    a = ap.parse_args()
    reason = ensure_chromium()
    if reason:
        sys.exit(f"bench/app.py needs chromium: {reason}")
    from playwright.sync_api import sync_playwright

    with tempfile.TemporaryDirectory() as tmp:
        server = start_server(Path(tmp))
        try:
            with sync_playwright() as pw:
                browser = pw.chromium.launch(executable_path=str(ensure_chromium() or "/usr/bin/chromium"),
                                             headless=True, chromium_sandbox=False, args=CHROMIUM_ARGS)
                page = browser.new_context(viewport={"width": 1400, "height": 1000}).new_page()
                open_live(page, server.url, 0, "60x")            # warm-up: loads torch and the twin once
                if a.only_studio:
                    studio = studio_update(page, server.url)
                    browser.close()
                    _update(a.out, {"studio_update": studio}, {"studio_update": studio["median_s"] <= TARGETS["studio_update_s"]})
                    return
                if a.only_actions:
                    pauses, injects = _actions(page, server.url)
                    browser.close()
                    _update(a.out, {"pause": pauses, "inject": injects}, _actions_met(pauses, injects))
                    return
                first = [time_to_first_plot(page, server.url, speed, seed)
                         for speed, seed in (("60x", 1), ("max", 2), ("60x", 3), ("max", 4))]
                rate = fastest_rate(page, server.url)
                rate60 = rate_at(page, server.url, "60x")
                pauses, injects = _actions(page, server.url)
                steps = step_seconds(page, server.url)
                switch = [vessel_switch(page, server.url) for _ in range(2)]
                studio = studio_update(page, server.url)
                page.context.close()
                idle_mb = rss_mb(psutil.Process(server.proc.pid))
                mem = (memory_under_load(browser, server.url, server.proc.pid, a.sessions, a.minutes)
                       if a.minutes > 0 else None)
                browser.close()
        finally:
            stop_server(server)
    worst_first = max(f["first_plot_s"] or float("inf") for f in first)
    result = {
        "benchmark": "app", "date": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
        "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version()},
        "scenario": SCENARIO.format(seed="N", speed="S"), "targets": TARGETS,
        "first_plot": first, "worst_first_plot_s": worst_first, "fastest": rate, "rate_60x": rate60,
        "pause": pauses, "inject": injects, "step": steps, "studio_update": studio, "vessel_switch": switch, "server_rss_idle_mb": round(idle_mb, 1),
        "memory": mem,
        "met": {"first_plot": worst_first <= TARGETS["first_plot_s"],
                "rate": (rate["sim_seconds_per_wall_second"] or 0) >= TARGETS["sim_seconds_per_wall_second"],
                "rate_60x": abs(rate60["relative_error"]) <= TARGETS["rate_60x_tolerance"],
                **_actions_met(pauses, injects),
                "step": steps["median_s"] <= TARGETS["step_s"],
                "studio_update": studio["median_s"] <= TARGETS["studio_update_s"],
                "vessel_switch": max(x["seconds"] for x in switch) <= TARGETS["vessel_switch_s"],
                **({"rss": mem["peak_rss_mb"] <= TARGETS["rss_mb"],
                    "not_growing": mem["growth_mb"] <= 0.1 * mem["first_half_mean_mb"]} if mem else {})},
    }
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(result, indent=1))
    print(json.dumps({k: v for k, v in result.items() if k != "memory"} | {"memory": {
        k: v for k, v in (mem or {}).items() if k != "samples"}}, indent=1))


if __name__ == "__main__":
    main()
