"""Where installed twins live: ``$ODDIT_TWINS`` or the checkout's ``data/twins`` (the shipped defaults).

A shipped folder is named ``<vessel>-<manoeuvre>[-unobserved]-<profile>`` (``otter-waypoint-quick``,
``otter-waypoint-standard``).  The name without the profile, ``variant_name`` (``otter-waypoint``), is
the vessel+manoeuvre name that stands for the best of them (``oddit.detect.recommend``).  A twin of
the realistic world (``oddit.sim.instruments``) carries ``-realistic`` after its profile
(``otter-waypoint-quick-realistic``); the vessel+manoeuvre name stands for the best twin of the
data's world.
"""
from __future__ import annotations

import os
from pathlib import Path

__all__ = ["twins_dir", "installed_twins", "variant_name", "profile_twins"]


def twins_dir() -> Path:
    return Path(os.environ.get("ODDIT_TWINS", Path(__file__).resolve().parents[2] / "data" / "twins"))


def installed_twins(root: Path | None = None, errors: dict[str, str] | None = None) -> list[tuple[str, dict | None]]:
    """(name, manifest or None if it is not a valid twin manifest) of every twin folder under ``root``;
    ``errors`` (if given) receives name -> why for the invalid ones."""
    from ..errors import TwinFormatError
    from .manifest import read_manifest

    out = []
    for man in sorted((root or twins_dir()).glob("*/manifest.json")):
        try:
            out.append((man.parent.name, read_manifest(man.parent)))
        except TwinFormatError as e:
            out.append((man.parent.name, None))
            if errors is not None:
                errors[man.parent.name] = str(e)
    return out


def variant_name(manifest: dict) -> str:
    """The vessel+manoeuvre name of a twin's manifest: ``vessel-maneuver`` and ``-unobserved`` for a
    twin without the measured current as an input (``mariner-zigzag``, ``otter-waypoint-unobserved``); a
    card vessel's twin (``oddit.cards``): its vessel's name (``harbour-ship``)."""
    current = manifest.get("current", "observed")
    base = manifest["vessel"] if "card" in manifest else f"{manifest['vessel']}-{manifest.get('maneuver')}"
    return base + ("" if current == "observed" else f"-{current}")


def profile_twins(profile: str, root: Path | None = None, world: str = "paper") -> dict[str, Path]:
    """The installed causal twins of a training profile and world by their vessel+manoeuvre name
    (``mariner-zigzag``, ``otter-waypoint-unobserved``), e.g. the ``standard`` ones: what an experiment
    of that profile uses; the first folder in name order wins."""
    out: dict[str, Path] = {}
    root = root or twins_dir()
    for name, m in installed_twins(root):
        if (m and m.get("profile", {}).get("name") == profile and m.get("future_controls") == "causal"
                and m.get("world", "paper") == world):
            out.setdefault(variant_name(m), root / name)
    return out
