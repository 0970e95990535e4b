"""Command-line interface: ``oddit simulate | dataset | train | tune | calibrate | score | twins | detectors |
experiment | report | reproduce | warmup | vessel-card | inject``; each command's parser lives beside its
handler.

Degrees appear only here (rudder angles, actuator-fault angles); everything is converted to SI and
radians at this edge.  Bad input exits with code 2 and a one-line message naming the option and what
would be valid.  Building the parser imports no NumPy, pandas or torch (``--help`` is instant).
"""
from __future__ import annotations

import argparse
import logging
import sys

from .. import __version__
from ..errors import OdditError
from . import card, experiment, score, simulate, train, twins, warmup

__all__ = ["main", "build_parser"]

log = logging.getLogger("oddit")
COMMANDS = (simulate, train, score, twins, experiment, warmup, card)     # each adds its commands' parsers


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="oddit", description="Digital-twin OOD detection for autonomous vessels.")
    p.add_argument("--version", action="version", version=f"oddit {__version__}")
    sub = p.add_subparsers(dest="command", required=True)
    for module in COMMANDS:
        module.add_parsers(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except OdditError as e:
        parser.exit(2, f"oddit {args.command}: error: {e}\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
