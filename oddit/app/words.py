"""Bridge language: faults as a crew names them, speeds in knots and angles in degrees.

What a trainer's class reads (the brief, the banner, the debrief); the tester's view keeps the
library's own names (``oddit.sim.scenario.KINDS``, ``oddit.inject.KINDS``) beside them.
"""
from __future__ import annotations

import math

from ..eval.plots import KNOTS_PER_MS

__all__ = ["fault_name", "log_fault_name", "side", "knots"]


def knots(speed_ms: float) -> str:
    """A speed [m/s] as a bridge says it: ``"1.6 kn"``."""
    return f"{speed_ms * KNOTS_PER_MS:.1f} kn"


def side(turn_rate: float) -> str | None:
    """The side a vessel turns to from its yaw rate r [rad/s] (NED: r > 0 turns to starboard); None: no turn."""
    if not math.isfinite(turn_rate) or abs(turn_rate) < 1e-4:
        return None
    return "starboard" if turn_rate > 0 else "port"


def fault_name(kind: str, magnitude: float = 0.0, world: str = "paper", vessel: str | None = None,
               turning: str | None = None) -> str:
    """A simulated disturbance (``oddit.sim.scenario.Disturbance``: its kind and magnitude in SI units)
    in a crew's words.  ``turning``: the side the vessel turns to under a jammed rudder, once known
    (``side`` of its yaw rate; the jam's side follows the helm at the onset, so the brief cannot say it)."""
    deg = math.degrees(magnitude)
    to = f" to {turning}" if turning else ""
    if kind == "none":
        return "no fault"
    if kind == "sensor":
        return (f"GNSS position noisy ({magnitude:g}x its usual error)" if world == "realistic"
                else f"GNSS position noisy (spread {magnitude:g} m)")
    if kind == "actuator":
        return f"rudder jammed hard over at {deg:.0f}°{to}"
    if kind == "current":
        return f"current surge to {knots(magnitude)}"
    if kind == "gnss-jump":
        return f"GNSS position jumped {magnitude:g} m"
    if kind == "gnss-freeze":
        return "GNSS position frozen"
    if kind == "gnss-drift":
        return f"GNSS position drifting {60 * magnitude:g} m per minute"
    if kind == "rudder-stuck":
        return f"rudder jammed where it stood{to}"
    if kind == "rudder-rate":
        return f"steering gear slow: rudder at {100 * magnitude:.0f} % of its rate"
    if kind == "rudder-offset":
        return f"rudder {abs(deg):.0f}° off its order"
    if kind == "thruster":
        which = "port thruster" if vessel == "otter" else "propeller"
        return f"{which} at {100 * magnitude:.0f} % thrust"
    return kind.replace("-", " ")


def log_fault_name(kind: str, magnitude: float = 0.0, control: str | None = None, unit: str = "") -> str:
    """An instrument fault written into a log (``oddit.inject``: magnitude in metres for the GNSS kinds,
    the control's canonical unit, radians for angles, for the control kinds) in a crew's words."""
    what = (control or "control").replace("_", " ")
    amount = f"{math.degrees(magnitude):+.0f}°" if unit == "rad" else f"{magnitude:+g} {unit}".strip()
    return {"gnss-noise": f"GNSS position noisy (spread {magnitude:g} m)",
            "gnss-jump": f"GNSS position jumped {magnitude:g} m",
            "gnss-freeze": "GNSS position frozen",
            "control-freeze": f"{what} reading frozen",
            "control-bias": f"{what} reading off by {amount}",
            "control-drift": f"{what} reading drifting {amount} per minute"}.get(kind, kind.replace("-", " "))
