"""The paper's statistics: Kruskal-Wallis, Dunn + Bonferroni, Vargha-Delaney A12, Spearman,
chi-square on decisions, Cohen's h.  One observation = one test mission's metric."""
from __future__ import annotations

import itertools
import math

import numpy as np
import pandas as pd
from scipy import stats as sps

from ..errors import DataError

__all__ = ["kruskal_wallis", "dunn_bonferroni", "vargha_delaney_a12", "a12_magnitude", "spearman",
           "chi_square_decisions", "cohens_h", "h_magnitude", "ALPHA"]

ALPHA = 0.05


def _groups(groups: dict) -> dict[str, np.ndarray]:
    g = {str(k): np.asarray(v, dtype=float) for k, v in groups.items()}
    if len(g) < 2 or any(v.size == 0 for v in g.values()):
        raise DataError("need at least two non-empty groups")
    if any(not np.isfinite(v).all() for v in g.values()):
        raise DataError("groups contain NaN values; drop undefined metrics first")
    return g


def kruskal_wallis(groups: dict) -> tuple[float, float]:
    """H statistic and p-value across groups (dict name -> observations)."""
    g = _groups(groups)
    res = sps.kruskal(*g.values())
    return float(res.statistic), float(res.pvalue)


def dunn_bonferroni(groups: dict) -> pd.DataFrame:
    """Dunn's pairwise test on joint ranks with tie correction, Bonferroni-adjusted (capped at 1).

    Returns one row per pair: a, b, z, p (raw), p_adj.
    """
    g = _groups(groups)
    names = list(g)
    allv = np.concatenate(list(g.values()))
    ranks = sps.rankdata(allv)
    N = allv.size
    _, counts = np.unique(allv, return_counts=True)
    tie = (counts**3 - counts).sum() / (12.0 * (N - 1))
    mean_rank, sizes, pos = {}, {}, 0
    for k in names:
        n = g[k].size
        mean_rank[k] = ranks[pos:pos + n].mean()
        sizes[k] = n
        pos += n
    pairs = list(itertools.combinations(names, 2))
    rows = []
    for a, b in pairs:
        se = math.sqrt((N * (N + 1) / 12.0 - tie) * (1 / sizes[a] + 1 / sizes[b]))
        z = (mean_rank[a] - mean_rank[b]) / se if se > 0 else 0.0
        p = 2 * sps.norm.sf(abs(z))
        rows.append({"a": a, "b": b, "z": z, "p": p, "p_adj": min(1.0, p * len(pairs))})
    return pd.DataFrame(rows)


def vargha_delaney_a12(x, y) -> float:
    """A12 = P(X > Y) + 0.5 P(X = Y): probability that an observation of x beats one of y."""
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    if x.size == 0 or y.size == 0:
        raise DataError("A12 needs two non-empty samples")
    r = sps.rankdata(np.concatenate([x, y]))
    return float((r[: x.size].sum() / x.size - (x.size + 1) / 2) / y.size)


def a12_magnitude(a12: float) -> str:
    """Scaled magnitude |2 A12 - 1|: negligible < 0.147 <= small < 0.33 <= medium < 0.474 <= large."""
    d = abs(2 * a12 - 1)
    return "negligible" if d < 0.147 else "small" if d < 0.33 else "medium" if d < 0.474 else "large"


def spearman(x, y) -> tuple[float, float]:
    """Spearman's r_s and p-value (e.g. disturbance magnitude vs metric)."""
    res = sps.spearmanr(np.asarray(x, dtype=float), np.asarray(y, dtype=float))
    return float(res.statistic), float(res.pvalue)


def chi_square_decisions(correct_a: int, total_a: int, correct_b: int, total_b: int) -> tuple[float, float]:
    """Chi-square test of independence on correct/incorrect decision counts of two methods (2 x 2)."""
    table = np.array([[correct_a, total_a - correct_a], [correct_b, total_b - correct_b]])
    if (table < 0).any() or table.sum(axis=1).min() == 0:
        raise DataError(f"invalid decision counts {table.tolist()}")
    if (table.sum(axis=0) == 0).any():
        return 0.0, 1.0          # both methods identical in every decision
    chi2, p, _, _ = sps.chi2_contingency(table)
    return float(chi2), float(p)


def cohens_h(p1: float, p2: float) -> float:
    """Cohen's h = 2 asin sqrt(p1) - 2 asin sqrt(p2) for two proportions."""
    for p in (p1, p2):
        if not 0 <= p <= 1:
            raise DataError(f"proportions must lie in [0, 1]; got {p}")
    return float(2 * math.asin(math.sqrt(p1)) - 2 * math.asin(math.sqrt(p2)))


def wilcoxon_paired(a, b) -> tuple[float, float]:
    """Paired Wilcoxon signed-rank test of two methods' metrics on the same missions (two-sided):
    (statistic, p). Pairs that tie are dropped (zero method "wilcox"); all tied gives (0.0, 1.0)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape or a.size == 0:
        raise DataError(f"a paired test needs two samples of the same non-zero length; got {a.size} and {b.size}")
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok], b[ok]
    if a.size == 0 or np.all(a == b):
        return 0.0, 1.0
    res = sps.wilcoxon(a, b, zero_method="wilcox", alternative="two-sided")
    return float(res.statistic), float(res.pvalue)


def verdict(p: float, magnitude: str, sign: float, alpha: float = 0.05) -> str:
    """"better"/"worse" only when the test is significant and the effect is not negligible; else "no difference"."""
    if not (p < alpha) or magnitude == "negligible" or sign == 0:
        return "no difference"
    return "better" if sign > 0 else "worse"


def h_magnitude(h: float) -> str:
    """Cohen's conventions: negligible < 0.2 <= small < 0.5 <= medium < 0.8 <= large."""
    h = abs(h)
    return "negligible" if h < 0.2 else "small" if h < 0.5 else "medium" if h < 0.8 else "large"
