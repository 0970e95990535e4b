"""The standard profile's Optuna search: resumable, recorded, validation only."""
import json

import pytest

from oddit.errors import ConfigError
from oddit.twin import profiles
from oddit.twin.profiles import get_profile
from oddit.eval.tune import search, starting_points, trials_table, write_standard


def tiny(trial):
    """A search space of seconds per trial (the real one trains for minutes)."""
    return {"hidden": trial.suggest_categorical("hidden", [8, 16]), "layers": 1,
            "lr": trial.suggest_float("lr", 1e-3, 1e-2, log=True), "epochs_init": 1, "epochs_pred": 2,
            "stride": 30, "epochs_ae": 2, "ae_layout": trial.suggest_categorical("ae_layout", ["32-16-8", "64-32-16-8"])}


def test_a_search_is_recorded_resumes_and_gives_the_standard_profile(tmp_path, monkeypatch):
    journal = tmp_path / "study.journal"
    seen = []
    study = search("mariner", "zigzag", journal, trials=1, space=tiny, progress=lambda d, t: seen.append((d, t)))
    rows = trials_table(study)
    assert [r["state"] for r in rows] == ["COMPLETE"] and seen[-1] == (1, 1)
    assert 0.0 <= rows[0]["value"] <= 1.0 and rows[0]["fit_seconds"] > 0
    first = study.trials[0].params
    again = search("mariner", "zigzag", journal, trials=2, space=tiny)      # resumed from the file: one more trial
    assert len(again.trials) == 2 and again.trials[0].params == first
    monkeypatch.setattr(profiles, "STANDARD_FILE", tmp_path / "standard_profiles.json")
    entry, ours = write_standard("mariner-zigzag", again)
    saved = json.loads((tmp_path / "standard_profiles.json").read_text())
    assert ours and saved["mariner-zigzag"]["validation_auroc"] == again.best_value == entry["validation_auroc"]
    prof = get_profile("standard", "mariner-zigzag")
    assert prof.name == "standard" and prof.hidden == again.best_params["hidden"] and prof.epochs_pred == 2
    assert prof.ae_widths == {"32-16-8": (32, 16, 8), "64-32-16-8": (64, 32, 16, 8)}[again.best_params["ae_layout"]]
    with pytest.raises(ConfigError, match="no standard profile has been searched for otter-waypoint yet"):
        get_profile("standard", "otter-waypoint")


def test_a_trial_over_the_time_budget_is_pruned(tmp_path):
    study = search("mariner", "zigzag", tmp_path / "s.journal", trials=1, space=tiny, budget_s=1e-6)
    assert [r["state"] for r in trials_table(study)] == ["PRUNED"]


def test_bad_search_requests_are_refused(tmp_path):
    with pytest.raises(ConfigError, match="does not support maneuver 'zigzag'"):
        search("otter", "zigzag", tmp_path / "s.journal", trials=1, space=tiny)
    with pytest.raises(ConfigError, match="plan mode is not available for the npsauv waypoint pilot"):
        search("npsauv", "waypoint", tmp_path / "s.journal", mode="plan", trials=1, space=tiny)


def test_the_quick_baseline_is_the_installed_twins_validation_auroc(tmp_path, monkeypatch):
    from oddit.eval.tune import quick_baseline

    base = quick_baseline("mariner", "zigzag")           # the shipped quick twin, on the search's missions
    assert 0.7 < base <= 1.0                              # it sees rudder faults (test AUROC 0.88, causal)
    monkeypatch.setenv("ODDIT_TWINS", str(tmp_path))
    assert quick_baseline("mariner", "zigzag") is None


def tiny_controls(trial):
    return {**tiny(trial), "train_controls": trial.suggest_categorical("train_controls", ["held", "logged"])}


def test_start_from_tries_the_other_training_controls_first(tmp_path):
    import optuna

    journal = tmp_path / "study.journal"
    first = search("mariner", "zigzag", journal, trials=1, space=tiny_controls).trials[0].params
    other = {"held": "logged", "logged": "held"}[first["train_controls"]]
    again = search("mariner", "zigzag", journal, trials=2, space=tiny_controls, start_from="best")
    assert again.trials[1].params == {**first, "train_controls": other}          # the best trial, the other choice
    assert starting_points(again, "best") == []                                    # both are in the study now
    # quick's values, each choice; a trial from before the choice was searched counts as held
    study = optuna.create_study(direction="maximize")
    start = starting_points(study, "quick")
    assert [p["train_controls"] for p in start] == ["held", "logged"]
    assert {k: v for k, v in start[0].items() if k != "train_controls"} == {
        "hidden": 64, "layers": 2, "lr": 0.0025, "epochs_init": 30, "epochs_pred": 60, "stride": 10, "epochs_ae": 30,
        "ae_layout": "64-32-16-8"}
    old = {k: v for k, v in start[0].items() if k != "train_controls"}
    study.add_trial(optuna.trial.create_trial(params=old, distributions={
        k: optuna.distributions.CategoricalDistribution([v]) for k, v in old.items()}, value=0.5))
    assert [p["train_controls"] for p in starting_points(study, "quick")] == ["logged"]
    logged = start[1]
    dist = {k: optuna.distributions.CategoricalDistribution([v]) for k, v in logged.items()}
    study.add_trial(optuna.trial.create_trial(params=logged, distributions=dist, state=optuna.trial.TrialState.PRUNED))
    assert starting_points(study, "quick") == [logged]             # pruned (maybe by a busy machine): tried again
    study.enqueue_trial(logged)
    assert starting_points(study, "quick") == []                   # waiting to run
    with pytest.raises(ConfigError, match="has no finished trial yet"):
        starting_points(optuna.create_study(study_name="empty"), "best")


def test_a_better_recorded_profile_is_kept_and_a_new_study_can_start_from_it(tmp_path, monkeypatch):
    """A study whose journal is lost (a fresh clone) must not replace the shipped profile with a worse one,
    and --start-from standard tries the shipped values first."""
    import optuna

    path = tmp_path / "standard_profiles.json"
    monkeypatch.setattr(profiles, "STANDARD_FILE", path)
    with pytest.raises(ConfigError, match=r"no standard profile is recorded for mariner-zigzag .*start from quick"):
        search("mariner", "zigzag", tmp_path / "a.journal", trials=1, space=tiny_controls, start_from="standard")
    study = search("mariner", "zigzag", tmp_path / "a.journal", trials=1, space=tiny_controls)
    entry, ours = write_standard("mariner-zigzag", study, path)
    assert ours
    better = {**entry, "validation_auroc": study.best_value + 1e-3, "study": "elsewhere"}
    path.write_text(json.dumps({"mariner-zigzag": better}))
    kept, ours = write_standard("mariner-zigzag", study, path)
    assert not ours and kept == better and json.loads(path.read_text())["mariner-zigzag"] == better
    # other validation missions (another seed): the values are not comparable, so this study's is recorded
    entry, ours = write_standard("mariner-zigzag", study, path, seed=1)
    assert ours and entry["seed"] == 1 and entry["validation_auroc"] == study.best_value
    # --start-from standard: the recorded values with each training-controls choice, in a new study
    rec = {"hidden": 96, "layers": 1, "lr": 0.001, "epochs_init": 20, "epochs_pred": 40, "stride": 20, "epochs_ae": 40,
           "ae_layout": "128-64-32-16"}
    prof = {**rec, "name": "standard", "ae_widths": [128, 64, 32, 16], "train_controls": "logged", "batch": 128,
            "lr_ae": 0.002, "batch_ae": 256, "dropout": 0.0}
    del prof["ae_layout"]
    path.write_text(json.dumps({"mariner-zigzag": {"profile": prof, "validation_auroc": 0.9}}))
    start = starting_points(optuna.create_study(direction="maximize"), "standard", "mariner-zigzag")
    assert start == [{**rec, "train_controls": "held"}, {**rec, "train_controls": "logged"}]
    prof["ae_widths"] = [16, 8]
    path.write_text(json.dumps({"mariner-zigzag": {"profile": prof, "validation_auroc": 0.9}}))
    with pytest.raises(ConfigError, match="autoencoder layout 16-8 is not in the search space"):
        starting_points(optuna.create_study(direction="maximize"), "standard", "mariner-zigzag")
