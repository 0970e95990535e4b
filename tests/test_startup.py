"""Fast start: light imports for help and argument errors, and simulator kernels that later
processes load from Numba's on-disk cache instead of compiling (counted, not timed)."""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("numba", "torch", "pandas", "duckdb")


def _modules_after(code: str, env=None) -> dict:
    """Run ``code`` in a fresh interpreter; which heavy modules it imported (and its exit code)."""
    probe = ("import sys, json\ncode = 0\ntry:\n" + "".join(f"    {line}\n" for line in code.splitlines())
             + "except SystemExit as e:\n    code = e.code\n"
             f"print(json.dumps({{'heavy': [m for m in {HEAVY!r} if m in sys.modules], 'code': code}}))")
    r = subprocess.run([sys.executable, "-c", probe], cwd=ROOT, capture_output=True, text=True, timeout=600,
                       env={**os.environ, **(env or {})})
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize("argv", [["--help"], ["simulate", "--help"], ["score", "--help"],
                                  ["simulate", "--vessel", "oter", "--out", "x.csv"], ["nonsense"]])
def test_help_and_argument_errors_import_nothing_heavy(argv):
    got = _modules_after(f"from oddit.cli import main\nmain({argv!r})")
    assert got["code"] in (0, 2) and got["heavy"] == []


def test_simulate_never_imports_torch_or_duckdb(tmp_path):
    got = _modules_after(f"from oddit.cli import main\nmain(['simulate', '--vessel', 'otter', '--maneuver', "
                         f"'waypoint', '--duration', '30', '--out', {str(tmp_path / 'o.csv')!r}])")
    assert got["code"] == 0 and "torch" not in got["heavy"] and "duckdb" not in got["heavy"]
    assert "pandas" not in got["heavy"]        # a CSV is written from the arrays
    assert (tmp_path / "o.csv").exists()


def test_score_never_imports_torch_or_duckdb(tmp_path):
    """Scoring runs the twin's networks in NumPy: torch is for training only."""
    mission = tmp_path / "o.csv"
    got = _modules_after(f"from oddit.cli import main\nmain(['simulate', '--vessel', 'otter', '--maneuver', "
                         f"'waypoint', '--duration', '200', '--out', {str(mission)!r}])\n"
                         f"main(['score', '--twin', 'otter-waypoint', '--input', {str(mission)!r}, "
                         f"'--out', {str(tmp_path / 's.csv')!r}])")
    assert got["code"] == 0 and "torch" not in got["heavy"] and "duckdb" not in got["heavy"]
    assert (tmp_path / "s.csv").stat().st_size > 0


def test_the_app_shell_imports_no_torch():
    got = _modules_after("import appkit\nfrom oddit.detect.registry import PAPER\nfrom oddit.vessels import UNITS")
    assert "torch" not in got["heavy"] and "duckdb" not in got["heavy"]


def test_a_second_process_loads_the_runner_from_the_cache(tmp_path):
    code = ("from oddit.sim.simulate import simulate, batch_runner\n"
            "from oddit.sim.scenario import Scenario\n"
            "simulate([Scenario('mariner', 'zigzag', duration=20.0)])\n"
            "s = batch_runner('mariner', 'zigzag').stats\n"
            "print(sum(s.cache_hits.values()), sum(s.cache_misses.values()))")
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba")}
    runs = [subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=900,
                           env=env) for _ in range(2)]
    assert all(r.returncode == 0 for r in runs), runs[0].stderr + runs[1].stderr
    (hits1, miss1), (hits2, miss2) = (map(int, r.stdout.split()[-2:]) for r in runs)
    assert miss1 == 1 and hits1 == 0          # the first process compiles it ...
    assert hits2 == 1 and miss2 == 0          # ... and the second loads it


def test_the_warm_up_loads_every_kernel_the_pages_and_commands_run():
    """``oddit warmup`` (make run/test) leaves nothing to compile later: each vessel's simulators, plan mode's
    pilots, the EKF's prediction and the open-loop runner have a signature once it has run."""
    from oddit.app.warmup import STEPS, warm_up
    from oddit.sim.simulate import _propagate_for, batch_runner, open_loop_runner
    from oddit.twin.plan import PLAN_PILOTS, _kernels
    from oddit.vessels import VESSEL_NAMES, get_vessel

    seen = []
    warm_up(lambda done, total, what: seen.append((done, total)))
    assert seen[-1] == (STEPS, STEPS) and len(seen) == STEPS + 1
    kernels = {f"{v} {m} simulator": batch_runner(v, m) for v in VESSEL_NAMES for m in get_vessel(v).maneuvers}
    kernels |= {f"{v} {m} plan {i}": k for v, m in PLAN_PILOTS for i, k in enumerate(_kernels(v, m))}
    kernels |= {f"{v} EKF prediction": _propagate_for(v) for v in VESSEL_NAMES}
    kernels |= {f"{v} open loop": open_loop_runner(v) for v in VESSEL_NAMES}
    assert not [name for name, k in kernels.items() if not k.signatures]


def test_the_warm_up_shares_the_vessels_out_between_processes():
    """``oddit warmup --jobs N``: every vessel in exactly one share, the two longest to compile (the Mariner's and
    Remus 100's kernels) in different shares with two processes, every share warmed; no process is refused."""
    from oddit.app.warmup import _steps, vessel_parts
    from oddit.vessels import VESSEL_NAMES

    for n in (1, 2, 3, 5, 9):
        parts = vessel_parts(n)
        assert len(parts) == min(n, 5) and sorted(v for p in parts for v in p) == sorted(VESSEL_NAMES)
    first, second = vessel_parts(2)
    assert "mariner" in first and "remus100" in second
    assert not [w for w, _ in _steps(["otter"]) if "otter" not in w] and len(_steps(["otter"])) == 3
    r = subprocess.run([sys.executable, "-m", "oddit", "warmup", "--jobs", "2"], cwd=ROOT, capture_output=True,
                       text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    shares = {line.split(" ")[0] for line in r.stdout.splitlines() if line.startswith("[") and "loading" in line}
    assert {"[mariner,", "[remus100,"} <= shares and "warm in" in r.stdout.splitlines()[-1]
    bad = subprocess.run([sys.executable, "-m", "oddit", "warmup", "--jobs", "0"], cwd=ROOT, capture_output=True,
                         text=True, timeout=120)
    assert bad.returncode != 0 and "--jobs needs a whole number of processes >= 1" in bad.stderr
