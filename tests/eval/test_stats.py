"""Statistics against known values (scipy, scikit-posthocs and hand computations)."""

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
