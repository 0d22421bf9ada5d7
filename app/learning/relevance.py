"""Feature relevance learned from the instructor's choices: mutual information per feature.

Each feature is cut into `BINS` equal bins over [0, 1] plus one bin for "missing" (a missing
feature can be the evidence: no PRE answer yet). For every instance we add its weight to the
count of (feature, bin, class). A feature's relevance is the mutual information between its bin
and the class, I(F; C) = Σ p(b, c) log p(b, c) / (p(b) p(c)): features whose values tell the
classes apart (where in a run, how long since the last action) weigh much; those the instructor
ignores (noisy facial units, for most instructors) weigh close to nothing.

Counts are sums of dyadic weights (1, 0.5, 2, ...), so adding then removing an instance gives
back exactly the counts of never having added it: `forget` is exact, and the same instances in
any order give the same relevance.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
BINS = 10  # 0.1 wide: finer than the 0.15 timing windows instructors use, coarse enough to fill
FLOOR = 0.005  # each feature keeps this share (10 % in all), so none is ever blind


def bins(x: FloatArray, present: NDArray[np.bool_]) -> NDArray[np.intp]:
    """The bin of each feature: 0..BINS-1 for a value, BINS when missing."""
    b = np.minimum((np.where(present, x, 0.0) * BINS).astype(np.intp), BINS - 1)
    return np.where(present, b, BINS)


class Relevance:
    """Weighted (feature, bin, class) counts and the feature weights they give."""

    def __init__(self, n_features: int) -> None:
        self.n_features = n_features
        self._counts = np.zeros((0, n_features, BINS + 1))  # class × feature × bin
        self._weights: FloatArray | None = None

    def _grow(self, cls: int) -> None:
        if cls >= len(self._counts):
            extra = np.zeros((cls + 1 - len(self._counts), self.n_features, BINS + 1))
            self._counts = np.concatenate([self._counts, extra])

    def add(self, b: NDArray[np.intp], cls: int, weight: float) -> None:
        self._grow(cls)
        self._counts[cls, np.arange(self.n_features), b] += weight
        self._weights = None

    def drop_class(self, cls: int) -> None:
        """Forget a class whose counts are back to zero (its last instance was taken back)."""
        if cls < len(self._counts):
            self._counts = np.delete(self._counts, cls, axis=0)
        self._weights = None

    def information(self) -> FloatArray:
        """I(F; C) per feature, in nats; zeros while fewer than two classes have weight."""
        counts = self._counts
        total = counts[:, 0, :].sum()
        per_class = counts[:, 0, :].sum(axis=1)
        if total <= 0 or (per_class > 0).sum() < 2:
            return np.zeros(self.n_features)
        joint = counts / total  # p(c, f, b)
        p_bin = joint.sum(axis=0)  # p(f, b)
        p_class = (per_class / total)[:, None, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            terms = np.where(joint > 0, joint * np.log(joint / (p_class * p_bin[None])), 0.0)
        return np.asarray(terms.sum(axis=(0, 2)), dtype=np.float64)

    def weights(self) -> FloatArray:
        """Feature weights summing to 1: mutual information, plus a small floor for each."""
        if self._weights is None:
            info = np.maximum(self.information(), 0.0)
            share = info / info.sum() if info.sum() > 0 else np.full(len(info), 1 / len(info))
            w = (1 - FLOOR * self.n_features) * share + FLOOR
            self._weights = w / w.sum()
        return self._weights
