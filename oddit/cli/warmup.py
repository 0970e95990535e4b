"""``oddit warmup``: every simulator kernel compiled into Numba's cache once, so later commands start fast."""
from __future__ import annotations

import argparse

__all__ = ["add_parsers"]


def add_parsers(sub) -> None:
    u = sub.add_parser("warmup", help="compile (first time) or load every simulator kernel and torch once",
                       description="Compile every simulator kernel into Numba's on-disk cache (the first run on "
                                   "a machine: about a minute) so that later commands start in about a second.")
    u.add_argument("--quiet", action="store_true", help="print nothing")
    u.set_defaults(func=cmd_warmup)


def cmd_warmup(a: argparse.Namespace) -> int:
    from ..app.warmup import warm_up

    def show(done: int, total: int, what: str) -> None:
        if not a.quiet:
            print(f"[{done}/{total}] {'loading ' + what if done < total else 'ready'}", flush=True)

    seconds = warm_up(show)
    if not a.quiet:
        print(f"warm in {seconds:.1f} s: later processes load every kernel from Numba's cache")
    return 0
