"""Curated demo scenarios for the Live twin (``presets.json`` beside this module).

Each is a scenario where the vessel's twin warned before the vessel's state left its normal envelope,
with no false alarm, as played by the Live page by default (the installed twin validation ranks best,
its recommended detector, causal mode, calibrated rule; ``free_scenario``: a path or zigzag of no
plan).  They are chosen by their outcome (``bench/studies/presets.py``) to show the twin at its best in
a demonstration; they are not an evaluation (docs/evaluation.md is).
"""
from __future__ import annotations

import json
from pathlib import Path

__all__ = ["PRESETS_FILE", "load_presets"]

PRESETS_FILE = Path(__file__).with_name("presets.json")


def load_presets(path: Path = PRESETS_FILE) -> list[dict]:
    """The presets (name, vessel, maneuver, disturbance, magnitude in the page's unit, seed, onset,
    and what was measured: lead_s, false_alarms); [] when the file is missing or unreadable."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return []
    keys = {"name", "vessel", "maneuver", "disturbance", "magnitude", "seed", "onset"}
    return [p for p in data.get("presets", []) if isinstance(p, dict) and keys <= set(p)]
