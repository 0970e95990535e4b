"""Simulator benchmark: speed of one-hour missions, single and batched, in both worlds, against the targets.

    python -m bench.simulate [--out bench/results/simulate.json] [--batch 100] [--quick]

Writes a JSON report (machine info, compile time, per-vessel figures, targets with pass/fail)
and prints a short table.  This is a benchmark, not a test: it never fails on a missed target.

Notes
-----
* Numba compilation is warmed up first (each vessel/manoeuvre runs once for 60 s) and timed
  separately.  Unless NUMBA_CACHE_DIR is already set, the script points Numba at a fresh
  temporary cache so that the figure is a cold compile and does not depend on (or touch) the
  on-disk cache of the checkout; ``--use-cache`` keeps Numba's default cache location.
* Every figure is measured in both worlds (``paper``; ``realistic``: instruments and the random-walk
  current on), in the same process, so ``realistic_over_paper`` is the instruments' cost.
* Wall times are end to end through ``oddit.sim.simulate.simulate`` (packing, kernel, DataFrame).
* Waypoint missions stop at the last waypoint, so they use a generated path with many more
  waypoints than the default (``PathSpec`` with ``n_waypoints`` raised); the simulated seconds
  actually run are measured from the output, never assumed, and every rate uses them.
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import os
import platform
import resource
import statistics
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

MISSION_S = 3600.0
WARMUP_S = 60.0
# (vessel, manoeuvre) pairs benchmarked one mission at a time
PAIRS = [("mariner", "waypoint"), ("mariner", "zigzag"), ("container", "zigzag"),
         ("remus100", "waypoint"), ("remus100", "zigzag"), ("npsauv", "waypoint"), ("otter", "waypoint")]
# manoeuvre of each vessel's batch (waypoint where possible: it admits the sensor disturbance)
BATCH_MANEUVER = {"mariner": "waypoint", "container": "zigzag", "remus100": "waypoint",
                  "npsauv": "waypoint", "otter": "waypoint"}
# waypoints per generated path: enough that the path is not finished within an hour
LONG_PATH_WAYPOINTS = {"mariner": 30, "remus100": 40, "npsauv": 40, "otter": 50}
BASELINE_VESSEL = "remus100"

TARGETS = {
    "one_mission_wall_per_sim_hour_s_max": 5.0,
    "batch_wall_s_max": 60.0,
    "peak_rss_mb_max": 2048.0,
    "one_mission_x_realtime_min": 700.0,
    "batch_x_realtime_min": 6000.0,
    "realistic_one_mission_x_realtime_min": 1e4,     # issue 29: at least 10^4 x real time with the instruments on
}
WORLDS = ("paper", "realistic")


def _parse(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default=str(ROOT / "bench" / "results" / "simulate.json"))
    p.add_argument("--batch", type=int, default=100, help="missions per vessel batch (default 100)")
    p.add_argument("--repeats", type=int, default=3, help="repeats of each single mission (median)")
    p.add_argument("--quick", action="store_true", help="smoke check: batch 4, one repeat")
    p.add_argument("--use-cache", action="store_true",
                   help="keep Numba's default on-disk cache instead of a fresh temporary one")
    p.add_argument("--seed", type=int, default=0)
    a = p.parse_args(argv)
    if a.quick:
        a.batch, a.repeats = 4, 1
    if a.batch < 1 or a.repeats < 1:
        p.error("--batch and --repeats must be >= 1")
    return a


def _machine(numba, np, pd, cache_dir):
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        affinity = len(os.sched_getaffinity(0))
    except AttributeError:
        affinity = None
    return {
        "nproc": os.cpu_count(), "cpus_usable": affinity, "cpu_model": cpu,
        "loadavg_at_start": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "platform": platform.platform(), "python": sys.version.split()[0],
        "numba": numba.__version__, "numpy": np.__version__, "pandas": pd.__version__,
        "numba_threads": numba.get_num_threads(), "numba_num_threads_config": numba.config.NUMBA_NUM_THREADS,
        "numba_threading_layer": _threading_layer(numba),
        "numba_cache_dir": cache_dir or "(default: __pycache__ next to the sources)",
    }


def _threading_layer(numba):
    try:
        return numba.threading_layer()
    except ValueError:
        return None


def _use_fresh_numba_cache(use_cache: bool) -> str | None:
    """Point Numba at a fresh temporary cache (a cold compile) unless told otherwise; must run
    before the first numba import.  Returns the cache folder in force (None = Numba's default)."""
    if not use_cache and "NUMBA_CACHE_DIR" not in os.environ:
        os.environ["NUMBA_CACHE_DIR"] = tempfile.mkdtemp(prefix="oddit-bench-numba-")
    return os.environ.get("NUMBA_CACHE_DIR")


def _long_paths(vessel: str, n: int, seed: int):
    from oddit.sim.scenario import PATH_DEFAULTS, generate_waypoints

    spec = replace(PATH_DEFAULTS[vessel], n_waypoints=LONG_PATH_WAYPOINTS[vessel])
    return generate_waypoints(vessel, n_paths=n, seed=seed, spec=spec)


def _timed(scenarios) -> tuple[float, float, float]:
    """(wall s, simulated s over all missions, simulated s of the shortest mission) of one simulate call."""
    from oddit.sim.simulate import simulate

    t0 = time.perf_counter()
    df = simulate(scenarios)
    wall = time.perf_counter() - t0
    ends = df.groupby("mission")["t"].max()
    return wall, float(ends.sum()), float(ends.min())


def _one_mission(vessel: str, maneuver: str, duration: float, seed: int, world: str = "paper"):
    from oddit.sim.scenario import Scenario

    if maneuver == "waypoint":
        return Scenario(vessel, "waypoint", duration=duration, waypoints=_long_paths(vessel, 1, seed)[0], seed=seed,
                        world=world)
    return Scenario(vessel, "zigzag", duration=duration, seed=seed, world=world)


def _disturbance(kind: str, rng):
    from oddit.sim.scenario import EXTREME_ANGLES, SENSOR_SIGMAS, SPIKE_CURRENT, Disturbance

    if kind == "sensor":
        return Disturbance("sensor", float(rng.choice(SENSOR_SIGMAS)))
    if kind == "actuator":
        return Disturbance("actuator", float(rng.choice(EXTREME_ANGLES)))
    if kind == "current":
        return Disturbance("current", SPIKE_CURRENT)
    return Disturbance()


def _batch_scenarios(vessel: str, n: int, seed: int, world: str = "paper"):
    """n one-hour missions of the vessel's batch manoeuvre, cycling through the disturbances it can have."""
    import numpy as np

    from oddit.sim.scenario import ZIGZAG_ANGLES, Scenario, valid_disturbances
    from oddit.vessels import get_vessel

    maneuver = BATCH_MANEUVER[vessel]
    kinds = list(valid_disturbances(vessel, maneuver))
    rng = np.random.default_rng([seed, sum(map(ord, vessel))])   # stable across processes
    paths = _long_paths(vessel, n, seed) if maneuver == "waypoint" else None
    out = []
    for i in range(n):
        d = _disturbance(kinds[i % len(kinds)], rng)
        s = int(rng.integers(2**31))
        if maneuver == "waypoint":
            out.append(Scenario(vessel, "waypoint", duration=MISSION_S, waypoints=paths[i], disturbance=d, seed=s,
                                world=world))
        else:
            u0 = get_vessel(vessel).default_initial.get("u", 1.0)
            out.append(Scenario(vessel, "zigzag", duration=MISSION_S, disturbance=d, seed=s, world=world,
                                zigzag_delta=float(rng.choice(ZIGZAG_ANGLES)),
                                initial={"u": round(float(u0 * (1 + 0.1 * rng.uniform(-1, 1))), 4)}))
    return out, kinds


def warm_up(seed: int) -> dict:
    """Compile (or load from the cache) every (vessel, manoeuvre) kernel with one 60 s mission each."""
    compile_s = {}
    t_all = time.perf_counter()
    for vessel, maneuver in PAIRS:
        wall, _, _ = _timed([_one_mission(vessel, maneuver, WARMUP_S, seed)])
        _timed([_one_mission(vessel, maneuver, WARMUP_S, seed, "realistic")])    # the same kernel, warm
        compile_s[f"{vessel}/{maneuver}"] = round(wall, 3)
        print(f"  warm-up {vessel}/{maneuver}: {wall:.2f} s", flush=True)
    return {"per_pair_s": compile_s, "total_s": round(time.perf_counter() - t_all, 3),
            "note": "first 60 s mission of each pair: Numba compile (or cache load) + run"}


def single_missions(seed: int, repeats: int) -> list[dict]:
    """One one-hour mission per (vessel, manoeuvre) and world, the median wall time of ``repeats`` runs."""
    rows = []
    for vessel, maneuver in PAIRS:
        for world in WORLDS:
            sc = _one_mission(vessel, maneuver, MISSION_S, seed, world)
            runs = [_timed([sc]) for _ in range(repeats)]
            wall = statistics.median(r[0] for r in runs)
            sim = runs[0][1]
            ratio, per_hour = sim / wall, wall * 3600.0 / sim
            target = TARGETS["realistic_one_mission_x_realtime_min" if world == "realistic" else "one_mission_x_realtime_min"]
            rows.append({"vessel": vessel, "maneuver": maneuver, "world": world, "wall_s": round(wall, 4),
                         "wall_s_all": [round(r[0], 4) for r in runs], "sim_s": sim,
                         "x_realtime": round(ratio, 1), "wall_per_sim_hour_s": round(per_hour, 4),
                         "pass_wall_per_hour": per_hour <= TARGETS["one_mission_wall_per_sim_hour_s_max"],
                         "pass_x_realtime": ratio >= target})
            print(f"  single {vessel}/{maneuver} ({world}): {wall:.3f} s wall, {sim:.0f} s simulated, {ratio:.0f}x",
                  flush=True)
        paper, real = rows[-2], rows[-1]
        real["realistic_over_paper_wall_per_sim_hour"] = round(real["wall_per_sim_hour_s"] / paper["wall_per_sim_hour_s"], 3)
    return rows


def _one_by_one(scs, batch_wall: float, batch_sim: float) -> dict:
    """The same missions simulated one call each: the baseline the batch speed-up is measured against."""
    from oddit.sim.simulate import simulate

    t0 = time.perf_counter()
    sim1 = sum(float(simulate([sc]).groupby("mission")["t"].max().sum()) for sc in scs)
    wall1 = time.perf_counter() - t0
    print(f"  baseline {BASELINE_VESSEL} one by one: {wall1:.2f} s wall -> batch speed-up {wall1 / batch_wall:.2f}x",
          flush=True)
    return {"vessel": BASELINE_VESSEL, "n_missions": len(scs), "one_by_one_wall_s": round(wall1, 3),
            "one_by_one_sim_s": sim1, "one_by_one_x_realtime": round(sim1 / wall1, 1),
            "batch_wall_s": round(batch_wall, 3), "batch_speedup": round(wall1 / batch_wall, 2),
            "same_sim_s": abs(sim1 - batch_sim) < 1e-6}


def batches(seed: int, n: int) -> tuple[list[dict], dict | None]:
    """Per vessel and world, ``n`` missions in one simulate call; and the one-by-one baseline (paper
    world) for BASELINE_VESSEL."""
    rows, baseline = [], None
    for vessel in ("mariner", "container", "remus100", "npsauv", "otter"):
        for world in WORLDS:
            scs, kinds = _batch_scenarios(vessel, n, seed, world)
            wall, sim, sim_min = _timed(scs)
            ratio = sim / wall
            rows.append({"vessel": vessel, "maneuver": BATCH_MANEUVER[vessel], "world": world, "n_missions": len(scs),
                         "disturbances": {k: sum(s.disturbance.kind == k for s in scs) for k in kinds},
                         "wall_s": round(wall, 3), "sim_s": sim, "sim_s_min_mission": sim_min,
                         "x_realtime": round(ratio, 1), "missions_per_s": round(len(scs) / wall, 2),
                         "pass_wall": wall <= TARGETS["batch_wall_s_max"],
                         "pass_x_realtime": ratio >= TARGETS["batch_x_realtime_min"]})
            print(f"  batch {vessel}/{BATCH_MANEUVER[vessel]} x{len(scs)} ({world}): {wall:.2f} s wall, {sim:.0f} s "
                  f"simulated, {ratio:.0f}x, {len(scs) / wall:.1f} missions/s", flush=True)
            if vessel == BASELINE_VESSEL and world == "paper":
                baseline = _one_by_one(scs, wall, sim)
    return rows, baseline


def peak_rss_mb() -> float:
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return round(rss / 1024.0 if sys.platform != "darwin" else rss / 2**20, 1)   # Linux KiB, macOS bytes


def verdict(report: dict) -> dict:
    singles, rows = report["single_mission"], report["batch"]
    summary = {
        "one_mission_wall_per_sim_hour": all(r["pass_wall_per_hour"] for r in singles),
        "batch_wall": all(r["pass_wall"] for r in rows),
        "peak_rss": report["peak_rss_mb"] <= TARGETS["peak_rss_mb_max"],
        "one_mission_x_realtime": all(r["pass_x_realtime"] for r in singles),
        "batch_x_realtime": all(r["pass_x_realtime"] for r in rows),
    }
    summary["all"] = all(summary.values())
    return summary


def print_summary(report: dict) -> None:
    print(f"\n{'vessel/manoeuvre':22s} {'1-mission x':>11s} {'s/sim-h':>8s}  pass")
    for r in report["single_mission"]:
        ok = r["pass_wall_per_hour"] and r["pass_x_realtime"]
        print(f"{r['vessel'] + '/' + r['maneuver'] + ' ' + r['world'][0]:22s} {r['x_realtime']:11.0f} "
              f"{r['wall_per_sim_hour_s']:8.3f}  "
              f"{'PASS' if ok else 'FAIL'}")
    print(f"\n{'vessel (batch)':22s} {'wall s':>8s} {'x real':>8s} {'miss/s':>8s}  pass")
    for r in report["batch"]:
        ok = r["pass_wall"] and r["pass_x_realtime"]
        print(f"{r['vessel'] + '/' + r['maneuver'] + ' ' + r['world'][0]:22s} {r['wall_s']:8.2f} {r['x_realtime']:8.0f} "
              f"{r['missions_per_s']:8.2f}  {'PASS' if ok else 'FAIL'}")
    if report["baseline_one_by_one"]:
        print(f"\nbatch speed-up over one-by-one ({BASELINE_VESSEL}): {report['baseline_one_by_one']['batch_speedup']}x")
    s = report["pass"]
    print(f"peak RSS {report['peak_rss_mb']:.0f} MB ({'PASS' if s['peak_rss'] else 'FAIL'}); "
          f"compile {report['compile']['total_s']:.1f} s; all targets: {'PASS' if s['all'] else 'FAIL'}")


def main(argv=None) -> int:
    args = _parse(argv)
    cache_dir = _use_fresh_numba_cache(args.use_cache)
    import numba
    import numpy as np
    import pandas as pd

    report = {
        "benchmark": "oddit.sim.simulate", "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "settings": {"batch": args.batch, "repeats": args.repeats, "quick": args.quick, "mission_s": MISSION_S,
                     "warmup_s": WARMUP_S, "h": 0.05, "record_every": 1.0, "seed": args.seed,
                     "long_path_waypoints": LONG_PATH_WAYPOINTS, "batch_maneuver": BATCH_MANEUVER},
        "machine": _machine(numba, np, pd, cache_dir),
        "targets": TARGETS,
    }
    print(f"oddit simulate benchmark: batch {args.batch}, repeats {args.repeats}, "
          f"{report['machine']['numba_threads']} numba threads, nproc {report['machine']['nproc']}", flush=True)
    report["compile"] = warm_up(args.seed)
    report["single_mission"] = single_missions(args.seed, args.repeats)
    report["batch"], report["baseline_one_by_one"] = batches(args.seed, args.batch)
    report["peak_rss_mb"] = peak_rss_mb()
    report["pass"] = verdict(report)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(report, indent=2) + "\n")
    print_summary(report)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
