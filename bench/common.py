"""What the benchmarks share: where results go, the machine they ran on, a decided detector measured on
test missions, and a pool that runs one function per twin.  Benchmarks run as modules from the checkout's
root (``python -m bench.scorers``), so they import ``oddit`` and this module without touching ``sys.path``."""
from __future__ import annotations

import concurrent.futures as cf
import datetime as dt
import json
import multiprocessing as mp
import os
import platform
import time
from pathlib import Path

import numpy as np

__all__ = ["ROOT", "RESULTS", "machine", "now", "measure", "run_all"]

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results"


def machine() -> dict:
    """The machine a result was measured on."""
    return {"platform": platform.platform(), "cpus": os.cpu_count(), "python": platform.python_version()}


def now() -> str:
    return dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")


def measure(detector, scores, clean, windows: dict) -> dict:
    """A decided ``Detector``'s test figures from its raw ``scores`` of disturbed missions (with ``ood``)
    and of their ``clean`` copies: AUROC, TNR@TPR95, event recall (an alarm inside the window
    ``windows[mission]`` = (onset, end) [s]), median delay with n, false-alarm episodes per hour over the
    clean hours (the clean copies as given: pass each distinct clean mission once)."""
    from oddit.eval import metrics as M

    out = {"detector": detector.name, "auroc": M.auroc(scores["ood"], scores["score"]),
           "tnr_at_tpr95": M.tnr_at_tpr(scores["ood"], scores["score"])}
    decided, delays = detector.decide(scores), []
    for m, g in decided.groupby("mission"):
        d = M.detection_delay(g["t"].to_numpy(), g["alarm"].to_numpy(), *windows[m])
        if np.isfinite(d):
            delays.append(d)
    c = detector.decide(clean)
    join = detector.decision_.logic.min_gap
    fa = sum(M.alarm_episodes(g["t"].to_numpy(), g["alarm"].to_numpy(), join) for _, g in c.groupby("mission"))
    hours = len(c) / 3600.0
    out.update(recall=len(delays) / len(windows), median_delay_s=float(np.median(delays)) if delays else None,
               delays_n=len(delays), false_alarms_per_hour=fa / hours if hours else None, clean_hours=hours,
               threshold=detector.threshold_, logic=detector.decision_.logic.describe())
    return out


def run_all(fn, twins: list[str], workers: int, out: str | Path, about: dict, *more) -> None:
    """``fn(twin, *more)`` per twin in spawned worker processes, each result printed as it comes;
    the JSON (date, machine, the calibrated rule, ``about``, wall time, results) written to ``out``."""
    started = time.perf_counter()
    results = []
    with cf.ProcessPoolExecutor(workers, mp_context=mp.get_context("spawn")) as ex:
        for r in ex.map(fn, twins, *more):
            results.append(r)
            print(json.dumps(r), flush=True)
    doc = {"date": now(), "machine": machine(),
           "threshold_rule": "calibrated, 1 false-alarm episode per hour, fitted on validation",
           **about, "seconds": round(time.perf_counter() - started, 1), "results": results}
    Path(out).write_text(json.dumps(doc, indent=1) + "\n")
