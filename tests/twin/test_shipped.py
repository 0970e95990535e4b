"""The shipped twins load, match their vessels, score a fresh mission and carry their calibration (with
the recommended detector); a vessel+manoeuvre name stands for the installed twin validation ranks best."""
import json
import shutil

import numpy as np
import pytest

from oddit.detect import registry as R
from oddit.detect.calibration import CALIBRATION_FILE, read_calibration
from oddit.detect.recommend import recommended_twin, resolve_twin, twin_rank
from oddit.errors import ConfigError
from oddit.sim.instruments import APP_WORLD, WORLDS
from oddit.sim.pilots import PILOTS
from oddit.sim.scenario import Scenario
from oddit.sim.simulate import simulate
from oddit.twin import DigitalTwin
from oddit.twin.installed import installed_twins, profile_twins, twins_dir, variant_name

SHIPPED = [n for n, _ in installed_twins()]


@pytest.mark.parametrize("vessel,maneuver", sorted(PILOTS))
def test_every_pilot_has_a_shipped_quick_twin(vessel, maneuver):
    path = twins_dir() / f"{vessel}-{maneuver}-quick"
    twin = DigitalTwin.load(path)
    man = twin.manifest()
    assert (man["vessel"], man["maneuver"], man["profile"]["name"], man["future_controls"]) == \
        (vessel, maneuver, "quick", "causal")
    (_, _, rows, err), = twin.step_errors(simulate([Scenario(vessel, maneuver, duration=240.0, seed=123)]))
    assert len(rows) == 241 - 59 and np.isfinite(err).all()


@pytest.mark.parametrize("vessel,maneuver", sorted(PILOTS))
def test_every_pilot_has_a_shipped_quick_twin_of_the_realistic_world(vessel, maneuver):
    """The app opens in the realistic world (APP_WORLD): every vessel and manoeuvre it offers has a twin
    of that world, which a realistic mission's name resolves to."""
    path = twins_dir() / f"{vessel}-{maneuver}-quick-realistic"
    twin = DigitalTwin.load(path)
    assert (twin.vessel, twin.maneuver, twin.world, twin.manifest()["future_controls"]) == \
        (vessel, maneuver, APP_WORLD, "causal")
    assert resolve_twin(f"{vessel}-{maneuver}", world=APP_WORLD).name.endswith("-realistic")
    mission = simulate([Scenario(vessel, maneuver, duration=240.0, seed=123, world=APP_WORLD)])
    (_, _, rows, err), = twin.step_errors(mission)
    assert len(rows) == 241 - 59 and np.isfinite(err).all()


@pytest.mark.parametrize("name", SHIPPED)
def test_the_realistic_twins_are_heading_invariant_and_the_papers_keep_its_heading(name):
    """The app's world's twins see the heading only as its change (docs/twin.md); the paper world's
    reproduce the paper, with its absolute heading."""
    man = json.loads((twins_dir() / name / "manifest.json").read_text())
    assert man["profile"].get("heading", "absolute") == ("relative" if man.get("world") == "realistic" else "absolute")


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_twin_carries_its_calibration(name, monkeypatch):
    """Every shipped twin brings both rules' decisions in both modes for every detector that can score it
    (the steering ones where its pilot has a rudder), its envelope and its recommended detector, valid
    for its manifest: reading them never simulates."""
    monkeypatch.setattr("oddit.sim.simulate.simulate", lambda *a, **k: pytest.fail(f"{name}: reading simulated"))
    twin = DigitalTwin.load(twins_dir() / name)
    names = R.applicable_to(tuple(dict.fromkeys((*R.PAPER, *R.candidates_for(twin.world), *R.checks_for(twin.world)))),
                           twin)
    steered = (twin.vessel, twin.maneuver) in (("mariner", "waypoint"), ("mariner", "zigzag"), ("container", "zigzag"),
                                               ("remus100", "zigzag"))
    assert any(R.needs_plan(n) for n in names) == steered
    cal = read_calibration(twin, twins_dir() / name, ("causal", "recorded"), detectors=names)
    assert len(cal.decisions) == 2 * 2 * len(names) and all(np.isfinite(d.threshold) for d in cal.decisions.values())
    assert cal.decisions[("paper", R.ODDIT, "causal")].threshold == pytest.approx(twin.threshold_)   # own mode
    env = cal.envelope(twin)
    assert (env.lower_ < env.upper_).all()
    assert cal.recommended in R.applicable_to(R.candidates_for(twin.world), twin)
    v = cal.validation
    assert set(v) == set(R.applicable_to(R.candidates_for(twin.world), twin))
    assert (round(v[cal.recommended]["auroc"], 3), v[cal.recommended]["recall"]) == \
        max((round(x["auroc"], 3), x["recall"]) for x in v.values())


def test_a_vessel_and_manoeuvre_name_loads_the_twin_validation_ranks_best():
    for name in {variant_name(m) for _, m in installed_twins() if m}:
        assert resolve_twin(name) == recommended_twin(name)          # the default world's
        groups = {w: [twins_dir() / n for n, m in installed_twins()
                      if m and variant_name(m) == name and m.get("world", "paper") == w] for w in WORLDS}
        assert all(recommended_twin(name, world=w) is None for w, g in groups.items() if not g)
        for world, group in ((w, g) for w, g in groups.items() if g):   # each world's best among its own twins
            best = recommended_twin(name, world=world)
            assert best in group and resolve_twin(name, world=world) == best
            assert twin_rank(best) == min(twin_rank(g) for g in group)
    assert resolve_twin("otter-waypoint-quick") == twins_dir() / "otter-waypoint-quick"    # a full name: that twin
    assert resolve_twin(str(twins_dir() / "otter-waypoint-quick")) == twins_dir() / "otter-waypoint-quick"
    with pytest.raises(ConfigError, match="no twin 'oter-waypoint'.*installed: .*otter-waypoint, "):
        resolve_twin("oter-waypoint")


def test_ranking_by_hand(tmp_path, monkeypatch):
    """Of two twins of one vessel+manoeuvre, the better recommended validation AUROC (3 decimals) wins, then
    recall, then the paper's ODDIT's validation AUROC on it (the forecast); an uncalibrated one ranks last."""
    source = twins_dir() / "otter-waypoint-quick"
    monkeypatch.setenv("ODDIT_TWINS", str(tmp_path))
    for n in ("a", "b"):
        shutil.copytree(source, tmp_path / n)

    def figures(n, auroc, recall, oddit):
        f = tmp_path / n / CALIBRATION_FILE
        cal = json.loads(f.read_text())
        cal["recommended"]["validation"] = {"x": {"auroc": auroc, "recall": recall}, "oddit": {"auroc": oddit, "recall": 0}}
        cal["recommended"]["detector"] = "x"
        f.write_text(json.dumps(cal))

    figures("a", 0.9991, 1.0, 0.80)
    figures("b", 0.9994, 1.0, 0.90)
    assert recommended_twin("otter-waypoint") == tmp_path / "b"          # a tie at 0.999: the better forecast
    figures("a", 0.9996, 1.0, 0.80)
    assert recommended_twin("otter-waypoint") == tmp_path / "a"          # 1.000 beats 0.999
    (tmp_path / "a" / CALIBRATION_FILE).unlink()
    assert recommended_twin("otter-waypoint") == tmp_path / "b"          # uncalibrated: last


def test_the_installed_twins_of_a_profile_are_found_by_their_pair(tmp_path):
    """``profile_twins``: reproduce --profile standard takes these where they exist."""
    assert set(profile_twins("quick")) >= {"mariner-zigzag", "otter-waypoint-unobserved"}
    assert profile_twins("standard", tmp_path) == {}
    shutil.copytree(twins_dir() / "otter-waypoint-unobserved-quick", tmp_path / "otter-copy")
    assert profile_twins("quick", tmp_path) == {"otter-waypoint-unobserved": tmp_path / "otter-copy"}
