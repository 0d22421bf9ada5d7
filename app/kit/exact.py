"""Small-sample statistics that name their method.

Spearman's rho: below `EXACT_BELOW` points its two-sided p is exact, from every one of the n!
pairings of the two rankings (the share whose |rho| is at least the observed one); from there on
SciPy's t approximation, which for 4-5 points is off (0.104 where the exact p is 0.133 for
rho = 0.8 on five points). Every result says which.

Two independent samples (the tutor's improvements by condition): SciPy's Mann-Whitney U, exact
up to 30 values without ties, else its normal approximation; named likewise.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import stats

EXACT_BELOW = 10  # 9! = 362,880 pairings: well under a second; 10! would be ten times that
TOLERANCE = 1e-9  # pairings whose |rho| equals the observed one, up to rounding, count as extreme
MANN_WHITNEY_EXACT = 30
SPEARMAN_EXACT = "exact permutation test over all n! pairings, two-sided"
SPEARMAN_T = "t approximation (SciPy spearmanr), two-sided"


@dataclass(frozen=True)
class Correlation:
    rho: float | None  # None: a side is constant, so rho is undefined
    p_value: float | None
    method: str
    n: int


@lru_cache(maxsize=EXACT_BELOW)
def _pairings(n: int) -> np.ndarray:
    """Every permutation of range(n), one per row (n! rows)."""
    return np.array(list(itertools.permutations(range(n))), dtype=np.int8).reshape(-1, n)


def _ranks(values: Sequence[float]) -> np.ndarray:
    return np.asarray(stats.rankdata(values), dtype=float)  # ties take their mean rank


def spearman(x: Sequence[float], y: Sequence[float]) -> Correlation:
    """Spearman's rho between two paired samples and its two-sided p, with the method used."""
    if len(x) != len(y):
        raise ValueError("the two samples must pair up")
    n = len(x)
    if n < 3 or len(set(x)) < 2 or len(set(y)) < 2:
        method = SPEARMAN_EXACT if n < EXACT_BELOW else SPEARMAN_T
        return Correlation(None, None, f"none: {method} needs 3 points and no constant side", n)
    rx, ry = _ranks(x), _ranks(y)
    rx, ry = rx - rx.mean(), ry - ry.mean()
    scale = math.sqrt(float(rx @ rx) * float(ry @ ry))
    rho = float(rx @ ry) / scale  # Pearson's r of the ranks
    if n >= EXACT_BELOW:
        return Correlation(rho, float(stats.spearmanr(x, y).pvalue), SPEARMAN_T, n)
    every = ry[_pairings(n)] @ rx / scale
    p = float(np.mean(np.abs(every) >= abs(rho) - TOLERANCE))
    return Correlation(rho, p, SPEARMAN_EXACT, n)


@dataclass(frozen=True)
class Comparison:
    statistic: float
    p_value: float
    method: str


def mann_whitney(a: Sequence[float], b: Sequence[float]) -> Comparison:
    """Do two independent samples differ in location? Exact U when small and untied."""
    ties = len(set(a) | set(b)) < len(a) + len(b)
    # The exact null distribution assumes no ties; 30 values keep its table small.
    exact = not ties and len(a) + len(b) <= MANN_WHITNEY_EXACT
    result = stats.mannwhitneyu(
        a, b, alternative="two-sided", method="exact" if exact else "asymptotic"
    )
    method = "Mann-Whitney U, " + ("exact" if exact else "normal approximation") + ", two-sided"
    return Comparison(float(result.statistic), float(result.pvalue), method)


__all__ = ["EXACT_BELOW", "Comparison", "Correlation", "mann_whitney", "spearman"]
