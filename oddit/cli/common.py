"""What the commands share: number and file checks, atomic writes, progress bars, list options."""
from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from .. import validate as V
from ..errors import ConfigError, DataError

__all__ = ["number", "read_table", "check_out", "write_atomic", "write_table", "progress_bar", "alarm_logic",
           "csv_list", "MAGNITUDE_HELP", "FIDELITY_HELP", "WORLD_HELP",
           "disturbance_help", "disturbance_magnitude"]

MAGNITUDE_HELP = ("disturbance magnitude in the unit --disturbance's help gives: sensor noise sigma [m] (paper "
                  "2..8; realistic world: the fix error in multiples of nominal, 2..8), actuator fault rudder angle "
                  "[deg] (paper 40/45/50), current speed in the window [m/s] (paper 0.65; realistic: the random-walk "
                  "current plus the excess over nominal), ...; default: each kind's own")
WORLD_HELP = ("paper (the CLI's default: the paper's clean world, exact instruments, a constant current) or realistic "
              "(every logged value through the vessel's instruments, random-walk current, gusting wind on the "
              "surface vessels, the pilot steering on the measurements; the app's default; docs/simulator.md)")


def disturbance_help() -> str:
    """Every disturbance kind in words with its magnitude's unit and default (``--disturbance``'s help)."""
    from ..sim.scenario import KINDS, REALISTIC_SENSOR

    parts = []
    for k in KINDS.values():
        m = k.magnitude
        unit = f" [{m.unit}, default {m.default:g}]" if m else ""
        if k.name == "sensor":
            unit += f" (realistic: {REALISTIC_SENSOR.unit}, default {REALISTIC_SENSOR.default:g})"
        parts.append(f"{k.name}: {k.label}{unit}")
    return "the out-of-distribution episode (default none): " + "; ".join(parts)


def disturbance_magnitude(kind: str, typed: float | None, world: str) -> float:
    """``--magnitude`` as typed (in the kind's unit; None: its default) -> the SI value a Disturbance holds."""
    from ..sim.scenario import magnitude_of

    m = magnitude_of(kind, world)
    if m is None:
        if typed not in (None, 0):
            raise ConfigError(f"--disturbance {kind} takes no --magnitude; drop it")
        return 0.0
    value = m.default if typed is None else typed
    if m.degrees:
        lo = -90.0 if kind == "rudder-offset" else 0.0
        V.finite(f"--magnitude of {kind} ({m.label})", value, lo, 90.0, "deg", lo_open=True, hi_open=True)
    return m.to_si(value)


def number(text: str) -> float:
    """argparse type: a finite number (NaN and inf are refused where the option is named)."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number; got {text!r}") from None
    if not math.isfinite(v):
        raise argparse.ArgumentTypeError(f"expected a finite number; got {text!r}")
    return v


def read_table(path: str):
    import pandas as pd

    p = Path(path)
    if not p.is_file():
        raise DataError(f"file not found: {path}")
    try:
        return pd.read_parquet(p) if p.suffix == ".parquet" else pd.read_csv(p)
    except Exception as e:  # noqa: BLE001 - any reader failure is a data error for the user
        raise DataError(f"cannot read {path}: {e}") from None


def check_out(path: str, suffixes: tuple[str, ...] = (".csv", ".parquet"), option: str = "--out") -> Path:
    """An output file (``option``) that can be written, checked before any work is done."""
    p = Path(path)
    if suffixes and p.suffix not in suffixes:
        raise ConfigError(f"{option} must end in {' or '.join(suffixes)}; got {path!r}")
    if p.is_dir():
        raise ConfigError(f"{option} {path} is a folder; give a file name ending in {' or '.join(suffixes)}")
    try:
        p.parent.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise ConfigError(f"{option} {path}: cannot create the folder {p.parent} ({e.strerror or e})") from None
    if not os.access(p.parent, os.W_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise ConfigError(f"{option} {path} is not writable; give a path in a folder you can write to")
    return p


def write_atomic(path: str, write, suffixes: tuple[str, ...] = (".csv", ".parquet"), option: str = "--out") -> None:
    """``write(tmp)`` into a .part file renamed into place: a failed write leaves nothing behind."""
    p = check_out(path, suffixes, option)
    tmp = p.with_name(p.name + ".part")
    try:
        write(tmp)
        tmp.replace(p)
    except OSError as e:
        tmp.unlink(missing_ok=True)
        raise ConfigError(f"cannot write {option} {path}: {e.strerror or e}") from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_table(df, path: str) -> None:
    """A DataFrame to CSV or Parquet (by the suffix), atomically."""
    parquet = Path(path).suffix == ".parquet"
    write_atomic(path, lambda tmp: df.to_parquet(tmp, index=False) if parquet else df.to_csv(tmp, index=False))


def progress_bar(desc: str, unit: str = "mission", total: int = 1):
    """progress(done, total) on a tqdm bar on stderr; ``total``: what it shows before the first call."""
    from tqdm import tqdm

    bar = tqdm(total=total, desc=desc, unit=unit, file=sys.stderr)

    def update(done: int, total: int) -> None:
        bar.total = total
        bar.n = done
        bar.refresh()
        if done == total:
            bar.close()
    return update


def alarm_logic(a: argparse.Namespace, default):
    """The alarm logic of the chosen rule, with whatever --on-delay, --off-delay, --min-gap override."""
    from dataclasses import replace

    logic = default
    if a.on_delay is not None:
        k, sep, n = a.on_delay.partition("/")
        try:
            k, n = int(k), int(n if sep else k)
        except ValueError:
            raise ConfigError(f"--on-delay expects K/N, K of the last N seconds (e.g. 3/5); got {a.on_delay!r}") from None
        logic = replace(logic, k=k, n=n)
    if a.off_delay is not None:
        logic = replace(logic, off_delay=a.off_delay)
    if a.min_gap is not None:
        logic = replace(logic, min_gap=a.min_gap)
    return logic.validate()


def csv_list(text: str | None) -> tuple[str, ...]:
    return tuple(x.strip() for x in text.split(",") if x.strip()) if text else ()


FIDELITY_HELP = ("closed-loop choices: robust (default: heading anti-windup, R_switch 10 m for the AUVs, propellers "
                 "at speed from the start) or mss (every choice as the MSS SIM scripts; docs/simulator.md)")


