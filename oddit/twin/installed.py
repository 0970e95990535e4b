"""Where installed twins live: ``$ODDIT_TWINS`` or the checkout's ``data/twins`` (the shipped defaults)."""
from __future__ import annotations

import os
from pathlib import Path

from ..errors import ConfigError

__all__ = ["twins_dir", "installed_twins", "resolve_twin", "default_twin_path"]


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


def default_twin_path(vessel: str, maneuver: str, current: str = "observed") -> Path:
    """The shipped twin of a (vessel, manoeuvre) pair (it may not exist); ``current="unobserved"``:
    its variant without the measured current as an input."""
    return twins_dir() / f"{vessel}-{maneuver}{'' if current == 'observed' else '-' + current}"


def profile_twins(profile: str, root: Path | None = None) -> dict[str, Path]:
    """The installed causal twins of a training profile by the name of their (vessel, manoeuvre,
    current) pair (``mariner-zigzag``, ``otter-waypoint-unobserved``), e.g. the ``standard`` ones beside
    the shipped quick twins: what an experiment of that profile uses; the first folder in name order wins."""
    out: dict[str, Path] = {}
    root = root or twins_dir()
    for name, m in installed_twins(root):
        if m and m.get("profile", {}).get("name") == profile and m.get("future_controls") == "causal":
            current = m.get("current", "observed")
            key = f"{m['vessel']}-{m.get('maneuver')}" + ("" if current == "observed" else f"-{current}")
            out.setdefault(key, root / name)
    return out


def resolve_twin(name_or_dir: str) -> Path:
    """A twin folder, or the name of an installed twin (``remus100-waypoint``)."""
    p = Path(name_or_dir)
    if p.is_dir() or p.parent != Path("."):
        return p                      # a path: the loader says what is missing there
    if (twins_dir() / name_or_dir).is_dir():
        return twins_dir() / name_or_dir
    names = [n for n, _ in installed_twins()]
    raise ConfigError(f"no twin folder {name_or_dir!r}; installed twins: {', '.join(names) or '(none)'}")
