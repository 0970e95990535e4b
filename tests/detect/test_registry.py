"""The grammar of detector names: every combination of the parts is a detector, anything else is refused
with the parts named; names are written in the registry only; a new scorer is one class and one line."""
import re
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from oddit.detect import registry as R
from oddit.detect.detector import make_detector
from oddit.detect.scorers import Scorer, score_frame
from oddit.errors import ConfigError, NotFittedError

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("name, canonical", [
    ("oddit", "oddit"), ("innovation+hold", "innovation+hold"), ("oddit-norm+steer+pos", "oddit-norm+pos+steer"),
    ("reactive+pos+hold", "reactive+pos+hold"), ("position-check+steer", "position-check+steer"),
    ("dtm-e+hold", "dtm-e+hold"), (" oddit+pos ", "oddit+pos")])
def test_every_combination_of_the_parts_is_a_detector(name, canonical):
    assert R.canonical(name) == canonical


@pytest.mark.parametrize("name, says", [
    ("lof", "its base 'lof' is no scorer"), ("pos", "pos is a check: add it to a base"),
    ("oddit+pos+pos", "names a check twice"), ("oddit+hold+pos", r"\+hold comes last, once"),
    ("oddit+hold+hold", r"\+hold comes last, once"), ("oddit+foo", "'foo' is no check"),
    ("position-check+pos", "is the pos check already"), ("", "a detector name is"), ("oddit+", "'' is no check")])
def test_anything_else_is_refused_naming_the_parts(name, says):
    with pytest.raises(ConfigError, match=says) as e:
        R.parse(name)
    assert "BASE" in str(e.value) or "check" in str(e.value)


def test_groups_and_the_paper_four():
    assert R.PAPER == ("oddit", "dtm-r", "dtm-e", "reactive")
    assert R.expand(["paper", "oddit", "oddit-norm+steer+pos"]) == (*R.PAPER, "oddit-norm+pos+steer")
    assert R.expand(["candidates"])[0] == "oddit" and len(R.expand(["candidates"])) == len(R.CANDIDATES)
    assert R.expand(["recommended", "oddit"], recommended="oddit-norm+pos") == ("oddit-norm+pos", "oddit")
    with pytest.raises(ConfigError, match="read from its calibration"):
        R.expand(["recommended"])


def test_the_registry_names_load_no_numpy():
    code = "import sys, oddit.detect.registry as R; R.canonical('oddit+pos'); print('numpy' in sys.modules)"
    assert subprocess.run([str(Path(__import__("sys").executable)), "-c", code], cwd=ROOT, capture_output=True,
                          text=True, check=True).stdout.strip() == "False"


def test_detector_names_are_written_in_the_registry_only():
    """No code outside the registry spells a composed detector name (tests and docs may)."""
    names = [n for n in (*R.SCORERS, *R.CANDIDATES) if n not in ("oddit",)]
    pattern = re.compile("|".join(rf"[\"'](?:{re.escape(n)})[\"',]" for n in sorted(names, key=len, reverse=True)))
    files = [p for d in ("oddit", "views", "bench") for p in (ROOT / d).rglob("*.py")]
    files += [ROOT / "app.py", ROOT / "appkit.py", ROOT / "Makefile"]
    found = [(str(p.relative_to(ROOT)), m.group()) for p in files if p != ROOT / "oddit/detect/registry.py"
             for m in pattern.finditer(p.read_text())]
    assert not found, f"detector names outside the registry: {found}"


class MeanSpeed(Scorer):
    """How far the surge speed is from its normal mean, in normal stds (the docs' example of a new scorer)."""

    needs_state = True

    def fit(self, missions, forecasts=None):
        u = self.twin.check(missions)["u"].to_numpy()
        self.mean_, self.std_ = float(u.mean()), float(u.std())
        return super().fit(missions, forecasts)

    def state(self):
        return {"mean": self.mean_, "std": self.std_}

    def with_state(self, state):
        self.mean_, self.std_ = state["mean"], state["std"]
        return self

    def score(self, missions, forecasts=None):
        if not hasattr(self, "mean_"):
            raise NotFittedError("fit first")
        out = []
        for m, g in self.twin.check(missions).groupby("mission"):
            rows = np.arange(self.twin.window - 1, len(g))
            out.append(score_frame(m, g, rows, np.abs(g["u"].to_numpy()[rows] - self.mean_) / self.std_))
        return pd.concat(out, ignore_index=True)


def test_a_new_scorer_is_one_class_and_one_registry_line(monkeypatch, twin, zigzag_data):
    monkeypatch.setitem(R.SCORERS, "mean-speed", f"{__name__}:MeanSpeed")
    train, fault, _ = zigzag_data
    det = make_detector("mean-speed+hold", twin).fit(train)            # composes with the parts at once
    s = det.score(fault)
    assert det.name == "mean-speed+hold" and {"score", "threshold", "alarm"} <= set(s.columns)
    assert det.threshold_ == pytest.approx(det.train_scores_.mean() + 3 * det.train_scores_.std())
    assert R.canonical("mean-speed+pos") == "mean-speed+pos" and not R.needs_plan("mean-speed")
