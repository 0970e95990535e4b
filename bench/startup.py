"""Start-up benchmark: whole processes as a user meets them, warm and cold Numba cache.

    python -m bench.startup [--repeats 5] [--out bench/results/startup.json]

Times (median of ``--repeats`` runs, each a fresh process):
  * ``oddit --help``;
  * ``oddit simulate`` of a one-hour mission per vessel (zigzag where the vessel has it, so the
    mission really lasts an hour; the waypoint-only vessels end at their last waypoint, reported);
  * ``oddit score`` of a one-hour Remus 100 zigzag with ``--twin remus100-zigzag`` (the installed twin validation
    ranks best): its recommended detector, the default (with the mission's plan), and the paper's ODDIT;
  * a fresh ``streamlit run app.py`` to the Live twin's first plot in headless Debian chromium
    (the browser is started first; the clock runs from launching the server).
"Warm" uses the checkout's Numba cache, filled first by ``oddit warmup``; "cold" gives every run
an empty cache of its own (the first run ever on a machine).  Targets are the issue's; this is a
benchmark, not a test: it never fails on a missed target.
"""
from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.common import ROOT
from oddit.detect.registry import ODDIT as PAPER_ODDIT
from tests.e2e.conftest import CHROMIUM_ARGS, ensure_chromium, start_server, stop_server

ODDIT = [sys.executable, "-m", "oddit"]
MISSIONS = {"mariner": "zigzag", "container": "zigzag", "remus100": "zigzag", "npsauv": "waypoint",
            "otter": "waypoint"}
LIVE = "live?vessel=otter&maneuver=waypoint&disturbance=current&vc=1&seed=0"
TARGETS = {"help_s": 0.3, "simulate_hour_s": 1.5, "score_hour_s": 3.0, "app_first_plot_s": 5.0, "cold_s": 15.0}


def run(cmd: list[str], env: dict | None = None) -> float:
    """Wall seconds of one whole process (it must succeed)."""
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=ROOT, env={**os.environ, **(env or {})}, capture_output=True, text=True, timeout=900)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} failed (rc {r.returncode}): {r.stderr[-800:]}")
    return wall


def fresh_cache() -> dict:
    return {"NUMBA_CACHE_DIR": tempfile.mkdtemp(prefix="oddit-startup-numba-")}


def cli_times(repeats: int, tmp: Path, cold: bool) -> dict:
    env = fresh_cache if cold else (lambda: {})
    n = 1 if cold else repeats
    out = {"help_s": [run([*ODDIT, "--help"], env()) for _ in range(n)], "simulate_hour_s": {}}
    for vessel, maneuver in MISSIONS.items():
        cmd = [*ODDIT, "simulate", "--vessel", vessel, "--maneuver", maneuver, "--duration", "3600",
               "--out", str(tmp / f"{vessel}.csv")]
        out["simulate_hour_s"][vessel] = [run(cmd, env()) for _ in range(n)]
    mission, plan = tmp / "remus100.csv", tmp / "remus100-plan.json"
    run([*ODDIT, "simulate", "--vessel", "remus100", "--maneuver", "zigzag", "--duration", "3600", "--out",
         str(mission), "--plan-out", str(plan)], env())
    out["score_hour_s"] = [run([*ODDIT, "score", "--twin", "remus100-zigzag", "--input", str(mission), "--plan",
                                str(plan), "--out", str(tmp / "scores.csv")], env()) for _ in range(n)]
    out["score_hour_paper_oddit_s"] = [run([*ODDIT, "score", "--twin", "remus100-zigzag", "--input", str(mission),
                                            "--detector", PAPER_ODDIT, "--out", str(tmp / "scores.csv")], env())
                                       for _ in range(n)]
    import pandas as pd

    out["simulated_s"] = {v: float(pd.read_csv(tmp / f"{v}.csv")["t"].max()) for v in MISSIONS}
    return out


def app_first_plot(browser, cold: bool) -> float:
    """Seconds from launching a fresh server until the Live twin shows its first plot."""
    with tempfile.TemporaryDirectory() as work:
        t0 = time.perf_counter()
        server = start_server(Path(work), extra_env=fresh_cache() if cold else None, poll_s=0.05)
        try:
            page = browser.new_context(viewport={"width": 1400, "height": 1000}).new_page()
            page.goto(f"{server.url}/{LIVE}", wait_until="domcontentloaded")
            page.get_by_test_id("stMain").locator(".js-plotly-plot:visible").first.wait_for(timeout=300_000)
            wall = time.perf_counter() - t0
            page.context.close()
        finally:
            stop_server(server)
    return wall


def median(x):
    return round(statistics.median(x), 3) if isinstance(x, list) else {k: median(v) for k, v in x.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", default=str(ROOT / "bench" / "results" / "startup.json"))
    a = ap.parse_args()
    run([*ODDIT, "warmup", "--quiet"])
    result = {"benchmark": "startup", "date": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
              "machine": {"cpus": os.cpu_count(), "platform": platform.platform(), "python": platform.python_version(),
                          "loadavg_at_start": list(os.getloadavg())},
              "repeats": a.repeats, "targets": TARGETS}
    with tempfile.TemporaryDirectory() as tmp:
        for label, cold in (("warm", False), ("cold", True)):
            raw = cli_times(a.repeats, Path(tmp), cold)
            result[label] = {"raw": raw, "median": {k: median(v) for k, v in raw.items() if k != "simulated_s"},
                             "simulated_s": raw["simulated_s"]}
            print(label, json.dumps(result[label]["median"]), flush=True)
    reason = ensure_chromium()
    if reason:
        result["app"] = {"skipped": reason}
    else:
        from playwright.sync_api import sync_playwright

        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path="/usr/bin/chromium", headless=True, chromium_sandbox=False,
                                         args=CHROMIUM_ARGS)
            warm = [app_first_plot(browser, cold=False) for _ in range(max(1, a.repeats // 2))]
            cold = [app_first_plot(browser, cold=True)]
            browser.close()
        result["app"] = {"scenario": LIVE, "warm_first_plot_s": [round(x, 3) for x in warm],
                         "warm_median_s": median(warm), "cold_first_plot_s": round(cold[0], 3)}
        print("app", json.dumps(result["app"]), flush=True)
    w, c = result["warm"]["median"], result["cold"]["median"]
    met = {"help": w["help_s"] <= TARGETS["help_s"],
           "simulate": all(v <= TARGETS["simulate_hour_s"] for v in w["simulate_hour_s"].values()),
           "score": w["score_hour_s"] <= TARGETS["score_hour_s"],
           "cold": max([c["help_s"], c["score_hour_s"], *c["simulate_hour_s"].values()]) <= TARGETS["cold_s"]}
    if "warm_median_s" in result["app"]:
        met["app"] = result["app"]["warm_median_s"] <= TARGETS["app_first_plot_s"]
        met["app_cold"] = result["app"]["cold_first_plot_s"] <= TARGETS["cold_s"]
    result["met"] = met
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(met))


if __name__ == "__main__":
    main()
