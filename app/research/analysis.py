"""The analyses paper 000 reports (Section III.C, Figs. 4 and 5), as plain functions.

- Action distributions, normalised: how often each action was executed, over all actions.
- Jensen-Shannon divergence between two distributions, base 2, so it lies in [0, 1].
- Whether two participants' (or conditions') action counts differ: Fisher's exact test on the
  contingency table. 2 x 2 tables use the classic test; larger ones the Fisher-Freeman-Halton
  extension, enumerated exactly while the tables with the same margins number at most
  `EXACT_LIMIT`, and otherwise estimated by a seeded Monte Carlo permutation test. The result
  names the method used.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats

EXACT_LIMIT = 200_000
PERMUTATIONS = 20_000
TOLERANCE = 1e-7  # tables as probable as the observed one, up to rounding, count as extreme


def distribution(
    counts: Mapping[str, int], labels: Sequence[str] | None = None
) -> dict[str, float]:
    """Counts normalised to sum to one, over `labels` (default: the counted ones)."""
    names = list(labels) if labels is not None else sorted(counts)
    total = sum(counts.get(n, 0) for n in names)
    if total == 0:
        return dict.fromkeys(names, 0.0)
    return {n: counts.get(n, 0) / total for n in names}


def jensen_shannon(p: Mapping[str, float], q: Mapping[str, float]) -> float:
    """JSD(P || Q) in bits: 0 for identical distributions, 1 for disjoint ones."""
    names = sorted(set(p) | set(q))
    a = np.array([p.get(n, 0.0) for n in names], dtype=float)
    b = np.array([q.get(n, 0.0) for n in names], dtype=float)
    if a.sum() == 0 or b.sum() == 0:
        raise ValueError("a distribution with no mass has no divergence")
    a, b = a / a.sum(), b / b.sum()
    m = (a + b) / 2

    def kl(x: np.ndarray, y: np.ndarray) -> float:
        mask = x > 0
        return float(np.sum(x[mask] * np.log2(x[mask] / y[mask])))

    return max(0.0, min(1.0, (kl(a, m) + kl(b, m)) / 2))


@dataclass(frozen=True)
class TestResult:
    p_value: float
    method: str
    table: list[list[int]]
    columns: list[str]


def _log_probability(table: np.ndarray) -> float:
    rows, cols, n = table.sum(axis=1), table.sum(axis=0), table.sum()
    lg = math.lgamma
    return (
        sum(lg(r + 1) for r in rows)
        + sum(lg(c + 1) for c in cols)
        - lg(n + 1)
        - sum(lg(v + 1) for v in table.flat)
    )


def _two_row_tables(first_row_total: int, columns: Sequence[int]) -> int:
    """How many 2 x k tables share these margins (a count, for choosing exact or Monte Carlo)."""
    ways = {0: 1}
    for c in columns:
        nxt: dict[int, int] = {}
        for s, w in ways.items():
            for a in range(min(c, first_row_total - s) + 1):
                nxt[s + a] = nxt.get(s + a, 0) + w
        ways = nxt
        if sum(ways.values()) > EXACT_LIMIT * 10:
            return EXACT_LIMIT + 1
    return ways.get(first_row_total, 0)


def _exact_two_rows(table: np.ndarray) -> float:
    observed = _log_probability(table)
    r1, cols = int(table[0].sum()), [int(c) for c in table.sum(axis=0)]
    total = 0.0
    for first in itertools.product(*(range(c + 1) for c in cols)):
        if sum(first) != r1:
            continue
        candidate = np.array([first, [c - a for c, a in zip(cols, first, strict=True)]])
        lp = _log_probability(candidate)
        if lp <= observed + TOLERANCE:
            total += math.exp(lp)
    return min(1.0, total)


def _monte_carlo(table: np.ndarray, *, seed: int) -> float:
    """Shuffle column labels against row labels, keeping both margins; count tables at most as
    probable as the observed one. (k + 1) / (n + 1) keeps the estimate above zero."""
    observed = _log_probability(table)
    rows = np.repeat(np.arange(table.shape[0]), table.sum(axis=1))
    cols = np.repeat(np.arange(table.shape[1]), table.sum(axis=0))
    rng = np.random.default_rng(seed)
    extreme = 0
    for _ in range(PERMUTATIONS):
        shuffled = rng.permutation(cols)
        t = np.zeros_like(table)
        np.add.at(t, (rows, shuffled), 1)
        extreme += _log_probability(t) <= observed + TOLERANCE
    return (extreme + 1) / (PERMUTATIONS + 1)


def compare_counts(a: Mapping[str, int], b: Mapping[str, int], *, seed: int = 0) -> TestResult:
    """Do these two sets of action counts come from the same distribution? Columns that
    neither has are dropped; a table with one column left cannot differ (p = 1)."""
    columns = sorted(n for n in set(a) | set(b) if a.get(n, 0) + b.get(n, 0) > 0)
    table = np.array(
        [[a.get(c, 0) for c in columns], [b.get(c, 0) for c in columns]], dtype=np.int64
    )
    listed = table.tolist()
    if len(columns) < 2 or table.sum(axis=1).min() == 0:
        return TestResult(1.0, "none: fewer than two actions or an empty row", listed, columns)
    if len(columns) == 2:
        result = stats.fisher_exact(table)
        return TestResult(float(result.pvalue), "Fisher's exact test (2x2)", listed, columns)
    if _two_row_tables(int(table[0].sum()), [int(c) for c in table.sum(axis=0)]) <= EXACT_LIMIT:
        return TestResult(
            _exact_two_rows(table), "Fisher-Freeman-Halton exact test", listed, columns
        )
    p = _monte_carlo(table, seed=seed)
    method = f"Fisher-Freeman-Halton, Monte Carlo permutation test ({PERMUTATIONS} permutations)"
    return TestResult(p, method, listed, columns)


__all__ = ["TestResult", "compare_counts", "distribution", "jensen_shannon"]
