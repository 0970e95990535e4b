"""Which installed twin a name means: a folder, a full twin name, or a vessel+manoeuvre name that
stands for the installed twin validation ranks best.

- A folder path (``data/twins/otter-waypoint-quick``, ``my-twin/``): that twin.
- A full twin name, a folder under the twins folder (``otter-waypoint-quick``, ``otter-waypoint-standard``):
  that twin.  A folder name is read first, so no name means two things as long as no folder is named
  like a vessel+manoeuvre (the shipped ones carry their profile).
- A vessel+manoeuvre name, ``<vessel>-<manoeuvre>[-unobserved]`` (``otter-waypoint``, and the old
  folder names): of the installed causal twins of that vessel, manoeuvre and current variant, the one
  whose recommended detector (``oddit.detect.calibration``) has the best validation AUROC (to 3
  decimals) and recall; on a tie, the one whose forecast alone does better (the paper's ODDIT's
  validation AUROC on it), then the quick profile, then the name.  Twins without a recommendation
  rank after those with one.  Only twins of the data's world count (``oddit.sim.instruments``: a
  log's ``world`` column; twins saved before the setting are of the paper world).
"""
from __future__ import annotations

import math
from pathlib import Path

from ..errors import ConfigError
from ..sim.instruments import DEFAULT_WORLD, check_world
from ..twin.installed import installed_twins, twins_dir, variant_name
from .calibration import recommendation
from .registry import ODDIT

__all__ = ["resolve_twin", "recommended_twin", "twin_rank", "variant_twins"]


def twin_rank(folder: str | Path) -> tuple:
    """The sort key of a twin among those of one vessel+manoeuvre name (smaller = better)."""
    rec = recommendation(folder)
    if rec is None:
        return (1,)
    v = rec.get("validation", {})
    best, oddit = v.get(rec["detector"], {}), v.get(ODDIT, {})
    return (0, -round(best.get("auroc", -math.inf), 3), -best.get("recall", -math.inf), -oddit.get("auroc", -math.inf))


def variant_twins(name: str, root: Path | None = None, world: str | None = None) -> list[tuple[str, dict]]:
    """(folder name, manifest) of the installed causal twins a vessel+manoeuvre ``name`` stands for
    (of ``world`` only, when given; a card vessel's twins are of their logs' world, whatever is asked)."""
    return [(n, m) for n, m in installed_twins(root) if m and variant_name(m) == name
            and m.get("future_controls") == "causal" and (world in (None, m.get("world", "paper")) or "card" in m)]


def recommended_twin(name: str, root: Path | None = None, world: str = DEFAULT_WORLD) -> Path | None:
    """The folder of the best installed twin of ``world`` for a vessel+manoeuvre ``name`` (see the
    module docstring); None when none is installed."""
    root = root or twins_dir()
    found = variant_twins(name, root, world)
    if not found:
        return None
    best = min(found, key=lambda nm: (*twin_rank(root / nm[0]), nm[1].get("profile", {}).get("name") != "quick", nm[0]))
    return root / best[0]


def resolve_twin(name_or_dir: str | Path, world: str | None = None) -> Path:
    """A twin folder from a folder path, a full twin name or a vessel+manoeuvre name (module docstring);
    ``world``: the data's (None: the default world, paper)."""
    p = Path(name_or_dir)
    if p.is_dir() or p.parent != Path("."):
        return p                      # a path: the loader says what is missing there
    root = twins_dir()
    if (root / str(name_or_dir)).is_dir():
        return root / str(name_or_dir)
    world = DEFAULT_WORLD if world is None else check_world(world)
    best = recommended_twin(str(name_or_dir), root, world)
    if best is not None:
        return best
    others = [n for n, _ in variant_twins(str(name_or_dir), root)]
    if others:
        raise ConfigError(f"no installed twin of the {world} world for {str(name_or_dir)!r} (installed of another "
                          f"world: {', '.join(sorted(others))}); train one with `oddit train --world {world}`, or "
                          "name a twin and score on purpose with --any-world")
    named = installed_twins(root)
    names = sorted({n for n, _ in named} | {variant_name(m) for _, m in named if m})
    raise ConfigError(f"no twin {str(name_or_dir)!r}: give a twin folder, an installed twin's name or a "
                      f"vessel+manoeuvre name; installed: {', '.join(names) or '(none)'}")
