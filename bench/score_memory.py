"""Scoring benchmark: peak memory and wall time of ``oddit score`` on long logs, as whole processes.

    python -m bench.score_memory [--out bench/results/score_memory.json] [--big-rows 2000000 | --big-rows 0]

Cases (Remus 100 waypoint missions sailed on past the last waypoint, scored as ``oddit score --twin
remus100-waypoint`` does by default: the installed twin validation ranks best, its recommended detector,
causal mode, calibrated rule; both named in the result):
  * a 24 h log at 1 Hz (86,400 rows): ``oddit score`` as shipped (step errors streamed in chunks), and
    the baseline of holding every window's forecasts at once (``DigitalTwin.forecasts`` passed to the
    same detector), in the same run, so the ratio is like for like;
  * a file of ``--big-rows`` rows (several 24 h missions), which must finish without running out of
    memory (skipped with 0).
Peak memory is each child process's own maximum resident set size. Targets are the issue's; this is a
benchmark, not a test: it never fails on a missed target.
"""
from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from bench.common import RESULTS, ROOT, machine, now
TARGETS = {"day_peak_gb": 1.5, "day_wall_s": 60.0}
TWIN = "remus100-waypoint"
DAY = 86_400.0

BASELINE = """
import sys, pandas as pd
from oddit.detect.calibration import read_calibration
from oddit.twin import DigitalTwin
df = pd.read_parquet(sys.argv[1])
tw = DigitalTwin.load(sys.argv[2])
det = read_calibration(tw, sys.argv[2], detectors=(sys.argv[3],)).detector(sys.argv[3], tw, "causal", "calibrated")
f = tw.forecasts(df)                          # every window's forecasts held at once (the old way)
det.score(df, f).to_parquet(sys.argv[4], index=False)
"""


PEAK = ("import atexit, resource, sys\n"
        "atexit.register(lambda: print('PEAK_KB', resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, file=sys.stderr))\n")


def child(code: str, *args: str) -> dict:
    """Wall time and peak resident memory of one process running ``code`` with ``args`` (it must succeed)."""
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-c", PEAK + code, *args], cwd=ROOT, capture_output=True, text=True,
                       timeout=7200)
    wall = time.perf_counter() - t0
    if r.returncode != 0:
        raise RuntimeError(f"{args[:3]} failed (rc {r.returncode}): {r.stderr[-800:]}")
    kb = int(r.stderr.rsplit("PEAK_KB", 1)[1].split()[0])
    return {"wall_s": round(wall, 2), "peak_gb": round(kb / 1024**2, 3)}


ODDIT = "import sys\nfrom oddit.cli import main\nsys.argv = ['oddit', *sys.argv[1:]]\nsys.exit(main())\n"


def log_file(path: Path, n_missions: int) -> int:
    from oddit.sim.scenario import Scenario
    from oddit.sim.simulate import simulate

    scs = [Scenario("remus100", "waypoint", duration=DAY, stop_at_last_waypoint=False, seed=100 + i, vc_noise=0.004)
           for i in range(n_missions)]
    df = simulate(scs)
    df.to_parquet(path, index=False)
    return len(df)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(RESULTS / "score_memory.json"))
    ap.add_argument("--big-rows", type=int, default=2_000_000, help="rows of the big file (0 = skip it)")
    a = ap.parse_args()
    from oddit.detect.calibration import recommendation
    from oddit.detect.recommend import resolve_twin

    folder = resolve_twin(TWIN)
    detector = recommendation(folder)["detector"]
    oddit = ["score", "--twin", TWIN]
    with tempfile.TemporaryDirectory(prefix="oddit-score-bench-") as tmp:
        tmp = Path(tmp)
        rows = log_file(tmp / "day.parquet", 1)
        results = {"day": {"rows": rows, "streamed": child(ODDIT, *oddit, "--input", str(tmp / "day.parquet"),
                                                           "--out", str(tmp / "s.parquet"))}}
        results["day"]["baseline_all_windows"] = child(BASELINE, str(tmp / "day.parquet"), str(folder), detector,
                                                       str(tmp / "b.parquet"))
        import pandas as pd

        diff = (pd.read_parquet(tmp / "s.parquet")["score"] - pd.read_parquet(tmp / "b.parquet")["score"]).abs()
        results["day"]["scores_max_abs_difference"] = float(diff.max())
        results["day"]["peak_ratio_baseline_over_streamed"] = round(
            results["day"]["baseline_all_windows"]["peak_gb"] / results["day"]["streamed"]["peak_gb"], 2)
        if a.big_rows:
            n = max(1, math.ceil(a.big_rows / (DAY + 1)))
            big_rows = log_file(tmp / "big.parquet", n)
            results["big"] = {"rows": big_rows, "missions": n,
                              "streamed": child(ODDIT, *oddit, "--input", str(tmp / "big.parquet"), "--out",
                                                str(tmp / "sb.parquet"))}
    day = results["day"]["streamed"]
    out = {"benchmark": "score_memory", "date": now(), "machine": machine(),
           "twin": TWIN, "twin_folder": folder.name, "detector": detector, "mode": "causal", "rule": "calibrated",
           "targets": TARGETS, "results": results,
           "met": {"day_peak": day["peak_gb"] <= TARGETS["day_peak_gb"], "day_wall": day["wall_s"] <= TARGETS["day_wall_s"],
                   "big_finished": "big" in results}}
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(out, indent=1))
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
