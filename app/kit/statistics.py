"""The analyses paper 000 reports (Section III.C, Figs. 4 and 5), as plain functions.

- Action distributions, normalised: how often each action was executed, over all actions.
- Jensen-Shannon divergence between two distributions, base 2, so it lies in [0, 1].
- Whether two participants' (or conditions') action counts differ: Fisher's exact test on the
  contingency table. 2 x 2 tables use the classic test; larger ones the Fisher-Freeman-Halton
  extension, enumerated exactly while the tables with the same margins number at most
  `EXACT_LIMIT`, and otherwise estimated by SciPy's seeded Monte Carlo test (random tables with
  the observed margins). The result names the method used.

The enumeration builds the tables column by column within the remaining row total, so it visits
only tables that exist (at most `EXACT_LIMIT`), never the product of every column's range: one
action against five of 30 each took 6.6 s that way, two against eight of 100 did not finish.
A `deadline` (time.monotonic) stops a test that runs past its budget with `TooLong`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
from scipy import special

EXACT_LIMIT = 200_000
PERMUTATIONS = 20_000
TOLERANCE = 1e-7  # tables as probable as the observed one, up to rounding, count as extreme


class TooLong(RuntimeError):
    """The test ran past its deadline."""


def _check(deadline: float | None) -> None:
    if deadline is not None and time.monotonic() > deadline:
        raise TooLong("the test ran past its time budget")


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


def _two_row_tables(first_row_total: int, columns: Sequence[int]) -> float:
    """How many 2 x k tables share these margins (a count, for choosing exact or Monte Carlo):
    the ways to reach each first-row total, column by column, as a running prefix sum."""
    ways = np.zeros(first_row_total + 1)
    ways[0] = 1.0
    for c in columns:
        summed = np.cumsum(ways)
        shifted = np.concatenate([np.zeros(c + 1), summed])[: first_row_total + 1]
        ways = summed - shifted  # ways[s] = sum of the old ways[s - c .. s]
    return float(ways[first_row_total])


def _exact_two_rows(table: np.ndarray, *, deadline: float | None = None) -> float:
    """Sum the probabilities of the 2 x k tables with these margins at most as probable as the
    observed one. Column by column, each partial first row keeps only the choices that leave a
    total the remaining columns can still hold, so every partial row extends to a real table."""
    observed = _log_probability(table)
    r1, cols = int(table[0].sum()), [int(c) for c in table.sum(axis=0)]
    rows, n = table.sum(axis=1), int(table.sum())
    lg = math.lgamma
    constant = sum(lg(int(r) + 1) for r in rows) + sum(lg(c + 1) for c in cols) - lg(n + 1)
    after = np.cumsum([0, *reversed(cols)])[::-1][1:]  # what the columns after each can hold
    remaining = np.array([r1], dtype=np.int64)
    partial = np.array([0.0])
    for c, room in zip(cols, after, strict=True):
        _check(deadline)
        # log of 1 / (a! (c - a)!): this column's share of the table's probability
        share = -(special.gammaln(np.arange(c + 1) + 1) + special.gammaln(c - np.arange(c + 1) + 1))
        # Per partial row, the first-row cells this column may take: enough left for the
        # columns after it, no more than it has. Only those are built, so memory stays within
        # the EXACT_LIMIT tables that exist.
        low = np.maximum(0, remaining - room)
        high = np.minimum(c, remaining)
        counts = high - low + 1
        which = np.repeat(np.arange(len(remaining)), counts)
        cell = (
            low[which]
            + np.arange(int(counts.sum()))
            - np.repeat(np.cumsum(counts) - counts, counts)
        )
        partial = partial[which] + share[cell]
        remaining = remaining[which] - cell
    logs = partial + constant
    return min(1.0, float(np.exp(logs[logs <= observed + TOLERANCE]).sum()))


def _monte_carlo(table: np.ndarray, *, seed: int) -> float:
    """SciPy's Monte Carlo Fisher test: random tables with the observed margins; the share at
    most as probable as the observed one."""
    from scipy import stats  # on use: ~1-2 s of imports that most tables here never need

    method = stats.MonteCarloMethod(n_resamples=PERMUTATIONS, rng=np.random.default_rng(seed))
    return float(stats.fisher_exact(table, method=method).pvalue)


def compare_counts(
    a: Mapping[str, int],
    b: Mapping[str, int],
    *,
    seed: int = 0,
    deadline: float | None = None,
) -> TestResult:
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
        from scipy import stats

        result = stats.fisher_exact(table)
        return TestResult(float(result.pvalue), "Fisher's exact test (2x2)", listed, columns)
    if _two_row_tables(int(table[0].sum()), [int(c) for c in table.sum(axis=0)]) <= EXACT_LIMIT:
        return TestResult(
            _exact_two_rows(table, deadline=deadline),
            "Fisher-Freeman-Halton exact test",
            listed,
            columns,
        )
    _check(deadline)
    p = _monte_carlo(table, seed=seed)
    method = f"Fisher-Freeman-Halton, Monte Carlo permutation test ({PERMUTATIONS} permutations)"
    return TestResult(p, method, listed, columns)


__all__ = ["TestResult", "TooLong", "compare_counts", "distribution", "jensen_shannon"]
