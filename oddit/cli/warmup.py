"""``oddit warmup``: every simulator kernel compiled into Numba's cache once, so later commands start fast."""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

__all__ = ["add_parsers"]


def add_parsers(sub) -> None:
    u = sub.add_parser("warmup", help="compile (first time) or load every simulator kernel and torch once",
                       description="Compile every simulator kernel into Numba's on-disk cache (the first run on "
                                   "a machine: about 2.5 min on 2 cores) so that later commands start in about a "
                                   "second.")
    u.add_argument("--quiet", action="store_true", help="print nothing")
    u.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="compile in N processes, the vessels shared out between them (default: one per CPU, at "
                        "most one per vessel; 1: in this process)")
    u.add_argument("--vessels", help=argparse.SUPPRESS)     # one process's share (--jobs)
    u.set_defaults(func=cmd_warmup)


def cmd_warmup(a: argparse.Namespace) -> int:
    from ..errors import ConfigError

    jobs = (os.cpu_count() or 1) if a.jobs is None else a.jobs
    if jobs < 1:
        raise ConfigError(f"--jobs needs a whole number of processes >= 1; got {a.jobs}")
    vessels = a.vessels.split(",") if a.vessels else None

    if vessels is not None:                        # one share, in a process of its own
        _warm(vessels, a.quiet)
        return 0
    t0 = time.perf_counter()
    if jobs == 1:
        _warm(None, a.quiet)
    else:
        _in_processes(jobs, a.quiet)
    if not a.quiet:
        print(f"warm in {time.perf_counter() - t0:.1f} s: later processes load every kernel from Numba's cache")
    return 0


def _warm(vessels: list[str] | None, quiet: bool, common: bool | None = None) -> None:
    """``warm_up`` in this process, its progress printed (with the share's vessels when it is one share)."""
    from ..app.warmup import warm_up

    who = f"{', '.join(vessels)} " if vessels else ""

    def show(done: int, total: int, what: str) -> None:
        if not quiet and (done < total or not vessels):
            print(f"[{who}{done}/{total}] {'loading ' + what if done < total else 'ready'}", flush=True)

    warm_up(show, vessels, common)


def _in_processes(jobs: int, quiet: bool) -> None:
    """The first share of the vessels (and the dashboard's libraries) here, each other share in an ``oddit
    warmup`` process of its own: on a warm cache this takes no longer than one process."""
    from ..app.warmup import vessel_parts
    from ..errors import DataError

    first, *rest = vessel_parts(jobs)
    cmd = [sys.executable, "-m", "oddit", "warmup", *(["--quiet"] if quiet else [])]
    children = [subprocess.Popen([*cmd, "--vessels", ",".join(part)]) for part in rest]
    try:
        _warm(first, quiet, common=True)
        failed = [c.args[-1] for c in children if c.wait() != 0]
    finally:
        for c in children:
            if c.poll() is None:
                c.kill()
                c.wait()
    if failed:
        raise DataError(f"the warm-up of {'; '.join(failed)} failed (its error is above); run `oddit warmup --jobs 1`")
