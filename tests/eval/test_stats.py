"""Statistics against known values (scipy, scikit-posthocs and hand computations)."""

import math

import pytest
from scipy import stats as sps

from oddit.eval import stats as S
from oddit.errors import DataError

A, B, C = [1, 2, 2, 3, 3, 4], [5, 6, 6, 7, 8, 8], [3, 4, 4, 5, 6, 9]


def test_kruskal_wallis():
    h, p = S.kruskal_wallis({"a": A, "b": B, "c": C})
    ref = sps.kruskal(A, B, C)
    assert h == pytest.approx(ref.statistic) and p == pytest.approx(ref.pvalue)
    with pytest.raises(DataError, match="two non-empty groups"):
        S.kruskal_wallis({"a": A})


def test_dunn_bonferroni_matches_scikit_posthocs():
    # values from scikit_posthocs.posthoc_dunn(..., p_adjust="bonferroni") 0.17.1 on the same data (ties included)
    d = S.dunn_bonferroni({"a": A, "b": B, "c": C}).set_index(["a", "b"])["p_adj"]
    assert d[("a", "b")] == pytest.approx(0.00293083, abs=1e-8)
    assert d[("a", "c")] == pytest.approx(0.10767717, abs=1e-8)
    assert d[("b", "c")] == pytest.approx(0.69165422, abs=1e-8)


def test_vargha_delaney():
    assert S.vargha_delaney_a12([5, 6, 7], [1, 2, 3]) == 1.0
    assert S.vargha_delaney_a12([1, 2, 3], [5, 6, 7]) == 0.0
    assert S.vargha_delaney_a12([1, 2], [1, 2]) == 0.5
    x, y = [3, 4, 5, 6], [1, 4, 2, 7]
    wins = sum((a > b) + 0.5 * (a == b) for a in x for b in y) / 16
    assert S.vargha_delaney_a12(x, y) == pytest.approx(wins)
    assert [S.a12_magnitude(v) for v in (0.55, 0.6, 0.7, 0.9, 0.1)] == \
        ["negligible", "small", "medium", "large", "large"]


def test_spearman_chi_square_cohens_h():
    r, p = S.spearman([2, 3, 4, 5, 6, 7, 8], [0.90, 0.91, 0.95, 0.94, 0.97, 0.99, 0.995])
    ref = sps.spearmanr([2, 3, 4, 5, 6, 7, 8], [0.90, 0.91, 0.95, 0.94, 0.97, 0.99, 0.995])
    assert r == pytest.approx(ref.statistic) and p == pytest.approx(ref.pvalue)
    chi2, p = S.chi_square_decisions(90, 100, 70, 100)
    ref = sps.chi2_contingency([[90, 10], [70, 30]])
    assert chi2 == pytest.approx(ref[0]) and p == pytest.approx(ref[1])
    assert S.chi_square_decisions(100, 100, 100, 100) == (0.0, 1.0)
    # by hand: 2 asin(sqrt 0.9) = 2.49809, 2 asin(sqrt 0.7) = 1.98231 (Cohen 1988, table 6.2.2: h = 0.52)
    assert S.cohens_h(0.9, 0.7) == pytest.approx(0.51578, abs=5e-5)
    assert S.cohens_h(0.7, 0.9) == pytest.approx(-0.51578, abs=5e-5)
    assert S.h_magnitude(S.cohens_h(0.9, 0.7)) == "medium"      # h = 0.516
    assert S.h_magnitude(S.cohens_h(0.5, 0.45)) == "negligible"
    with pytest.raises(DataError):
        S.cohens_h(1.2, 0.5)


def test_wilcoxon_paired_and_verdicts():
    # by hand: 6 pairs, every difference positive and distinct, so W = 0 and the exact two-sided
    # p = 2 / 2**6 = 0.03125
    a = [0.91, 0.82, 0.73, 0.95, 0.88, 0.64]
    b = [0.90, 0.80, 0.70, 0.91, 0.83, 0.58]
    w, p = S.wilcoxon_paired(a, b)
    assert w == 0.0 and p == pytest.approx(0.03125)
    assert S.wilcoxon_paired([0.5, 0.6], [0.5, 0.6]) == (0.0, 1.0)          # identical: no evidence
    with pytest.raises(DataError, match="same non-zero length"):
        S.wilcoxon_paired([1.0, 2.0], [1.0])
    assert S.verdict(0.01, "medium", +0.3) == "better" and S.verdict(0.01, "large", -1) == "worse"
    assert S.verdict(0.01, "negligible", +0.3) == "no difference"           # significant but negligible
    assert S.verdict(0.20, "large", +0.3) == "no difference"                # large but not significant


def test_rq4_says_better_only_when_significant_and_not_negligible():
    import pandas as pd

    from oddit.eval.report import _rq4

    rows = []
    for m in range(8):
        for det, correct in (("oddit", 950 - m), ("dtm-r", 700 + m), ("dtm-e", 950 - m + (1 if m % 2 else -1))):
            rows.append({"disturbance": "sensor", "vessel": "otter", "mode": "causal", "mission": m,
                         "detector": det, "n_correct": correct, "n_rows": 1000})
    t = _rq4(pd.DataFrame(rows)).set_index(["a", "b"])
    big = t.loc[("oddit", "dtm-r")]
    assert big["comparison"] == "better" and big["per_mission"] == "better" and big["missions"] == 8
    assert big["wilcoxon_p"] == pytest.approx(2 / 2**8)            # 8 pairs, all in favour of oddit
    tiny = t.loc[("oddit", "dtm-e")]                                # 0.1 % apart, either way
    assert tiny["magnitude"] == "negligible" and tiny["comparison"] == "no difference"
    assert tiny["wilcoxon_p"] > 0.05 and tiny["per_mission"] == "no difference"


def test_bootstrap_interval_of_a_mean_matches_the_normal_approximation():
    """100 values of 0 and 1: the mean's standard error is 0.05, so the 95 % interval is about 0.5 +- 0.098."""
    from oddit.eval.report import bootstrap_interval

    lo, hi = bootstrap_interval([0.0, 1.0] * 50)
    assert lo == pytest.approx(0.5 - 1.96 * 0.05, abs=0.015) and hi == pytest.approx(0.5 + 1.96 * 0.05, abs=0.015)
    assert bootstrap_interval([0.7] * 10) == pytest.approx((0.7, 0.7))
    assert all(map(math.isnan, bootstrap_interval([0.3, float("nan")])))


def test_rate_interval_resamples_missions_so_clustered_alarms_widen_it():
    """A rate's interval draws whole missions: where one mission of ten holds all 10 alarms, 0.9^10 = 35 % of
    resamples miss it, so the lower bound is 0; where each mission holds one alarm an hour, every resample
    gives 1/h; fewer than two missions give no interval."""
    from oddit.eval.report import rate_interval

    lo, hi = rate_interval([10] + [0] * 9, [1.0] * 10)
    assert lo == 0.0 and hi > 1.0                         # the point rate is 1/h
    assert rate_interval([1, 2, 3], [1.0, 2.0, 3.0]) == pytest.approx((1.0, 1.0))
    assert all(map(math.isnan, rate_interval([3], [1.0])))
    assert all(map(math.isnan, rate_interval([0, 0], [0.0, 0.0])))
