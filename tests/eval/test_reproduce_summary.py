"""bench.reproduce's per-seed grouping: vessels, plans and current variants run apart add up within a seed, a
rerun replaces."""
from bench.reproduce import experiments_by_seed
from oddit.eval.store import Store


def test_a_seeds_experiments_are_the_last_of_each_vessel(tmp_path):
    with Store(tmp_path / "r.duckdb") as s:
        e1 = s.create_experiment("a", config={"eval_seed": 0, "vessels": ["mariner", "otter"]})
        e2 = s.create_experiment("b", config={"eval_seed": 1, "vessels": ["mariner", "otter"]})
        e3 = s.create_experiment("c", config={"eval_seed": 0, "vessels": ["container"]})
        e4 = s.create_experiment("d", config={"eval_seed": 1, "vessels": ["otter"]})     # an Otter rerun
        e5 = s.create_experiment("e", config={"vessels": ["npsauv"]})                   # no seed: seed 0
        got = experiments_by_seed(s)
    assert got == {0: sorted([e1, e3, e5]), 1: sorted([e2, e4])}
    with Store(tmp_path / "r.duckdb", read_only=True) as s:
        assert experiments_by_seed(s, since=e3) == {0: sorted([e3, e5]), 1: [e4]}     # a later batch alone
        assert experiments_by_seed(s, since=e5 + 1) == {}


def test_plans_and_current_variants_run_apart_add_up(tmp_path):
    with Store(tmp_path / "r.duckdb") as s:
        e1 = s.create_experiment("a", config={"eval_seed": 5, "plan": "rq3", "currents": ["observed"], "vessels": ["otter"]})
        e2 = s.create_experiment("b", config={"eval_seed": 5, "plan": "rq3", "currents": ["unobserved"],
                                              "vessels": ["otter"]})
        e3 = s.create_experiment("c", config={"eval_seed": 5, "plan": "rq1", "currents": ["observed"], "vessels": ["otter"]})
        e4 = s.create_experiment("d", config={"eval_seed": 5, "plan": "rq3", "currents": ["observed"],
                                              "vessels": ["otter"]})                       # a rerun of e1
        assert experiments_by_seed(s) == {5: sorted([e2, e3, e4])}
    assert e1 < e4
