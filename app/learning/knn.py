"""Adapted KNN (paper 000, Algorithm 3) with SPARC's dynamic threshold (docs/architecture.md).

For each label, take its closest stored instance p̂; the label's expected reward is Δ(p̂)·r(p̂).
Suggest the label with the largest expected reward if it is above the threshold, never `wait`.
The threshold starts at 0.8 and moves when an instance arrives for a label that already has
instances, using Δ*, the highest similarity between the new state and that label's instances
before the new one is added:
    r > 0 and Δ* < t:  t ← t − (t − Δ*)/10     (a good action the learner did not expect)
    r < 0 and Δ* > t:  t ← t + (Δ* − t)/5      (a refused action the learner was sure of)
Passive acceptance (r = 0) does not move it.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.learning.store import FloatArray, LabelBlock, rounded

WAIT = "wait"  # the label that means: do nothing now
INITIAL_THRESHOLD = 0.8
RECENT = 256  # how many of the newest adds can be taken back


@dataclass(frozen=True, slots=True)
class Evidence:
    """Why a label scores what it scores: its closest stored instance."""

    label: str
    instance: int  # place of that instance among everything the learner was given, from 0
    similarity: float
    reward: float
    expected_reward: float


@dataclass(frozen=True, slots=True)
class Explanation:
    suggestion: str | None
    best: str | None  # the label with the largest expected reward, suggested or not
    threshold: float
    scores: dict[str, float]  # expected reward per label, in label order
    evidence: tuple[Evidence, ...] = ()  # the closest instance of each label (KNN only)


def as_state(
    state: Sequence[float] | FloatArray, n_features: int
) -> tuple[FloatArray, NDArray[np.bool_]]:
    """The state as the store holds it (float32 values) and its present-feature mask.

    NaN marks a missing feature; it is zeroed in the values and False in the mask.
    """
    x = np.asarray(state, dtype=np.float64)
    if x.shape != (n_features,):
        raise ValueError(f"a state has {n_features} features, this one has shape {x.shape}")
    present = ~np.isnan(x)
    values = x[present]
    if not np.isfinite(values).all() or (values < 0).any() or (values > 1).any():
        raise ValueError("state features must lie in [0, 1] (NaN marks a missing one)")
    return rounded(np.where(present, x, 0.0)), present


def move_threshold(threshold: float, best_similarity: float, reward: float) -> float:
    """SPARC's threshold update for one new instance whose label already had instances."""
    if best_similarity == -math.inf:
        return threshold  # nothing comparable was stored: no evidence either way
    if reward > 0 and best_similarity < threshold:
        return threshold - (threshold - best_similarity) / 10
    if reward < 0 and best_similarity > threshold:
        return threshold + (best_similarity - threshold) / 5
    return threshold


class AdaptedKNN:
    """Suggests a label for a state from rewarded examples; pure, vectorised, deterministic."""

    name = "knn"

    def __init__(self, n_features: int, *, threshold: float = INITIAL_THRESHOLD) -> None:
        if n_features < 1:
            raise ValueError("a learner needs at least one feature")
        self.n_features = n_features
        self._threshold = threshold
        self._blocks: dict[str, LabelBlock] = {}  # in order of each label's first instance
        self._count = 0
        # (label, threshold before) of recent adds, so the newest can be taken back (undo).
        self._recent: deque[tuple[str, float]] = deque(maxlen=RECENT)

    @property
    def threshold(self) -> float:
        return self._threshold

    @property
    def labels(self) -> list[str]:
        return list(self._blocks)

    def __len__(self) -> int:
        return self._count

    @property
    def nbytes(self) -> int:
        """Bytes held by the instance arrays (capacity included)."""
        return sum(b.nbytes for b in self._blocks.values())

    def add(self, state: Sequence[float] | FloatArray, label: str, reward: float) -> None:
        """Store one {state, label, reward} instance and move the threshold."""
        x, present = as_state(state, self.n_features)
        reward = _checked_reward(reward)
        before = self._threshold
        block = self._blocks.get(label)
        if block is None:
            block = self._blocks[label] = LabelBlock(self.n_features)
        elif block.size:
            _, best = block.closest(x, present)
            self._threshold = move_threshold(self._threshold, best, reward)
        block.append(x[None, :], present[None, :], np.array([reward]), np.array([self._count]))
        self._recent.append((label, before))
        self._count += 1

    def forget_last(self, label: str) -> bool:
        """Take back the newest instance if it is of `label`, threshold and all; else False."""
        if not self._recent or self._recent[-1][0] != label:
            return False
        _, before = self._recent.pop()
        block = self._blocks[label]
        block.drop_last()
        if block.size == 0:
            # A label without instances is a label never given: it must not be offered (an
            # empty block once crashed every session's next decision, issue 22).
            del self._blocks[label]
        self._threshold = before
        self._count -= 1
        return True

    def extend(self, states: FloatArray, labels: Sequence[str], rewards: Sequence[float]) -> None:
        """`add` for many instances in order, with the same result, computed blockwise."""
        states = np.asarray(states, dtype=np.float64)
        if states.ndim != 2 or states.shape[1] != self.n_features or len(states) != len(labels):
            raise ValueError(f"expected {len(labels)} states of {self.n_features} features")
        present = ~np.isnan(states)
        values = states[present]
        if not np.isfinite(values).all() or (values < 0).any() or (values > 1).any():
            raise ValueError("state features must lie in [0, 1] (NaN marks a missing one)")
        x = rounded(np.where(present, states, 0.0))
        r = np.array([_checked_reward(v) for v in rewards], dtype=np.float64)
        label_array = np.array(labels, dtype=object)
        best = np.full(len(states), np.nan)  # Δ* per instance; NaN where the label was new
        for label in dict.fromkeys(labels):
            picked = np.flatnonzero(label_array == label)
            block = self._blocks.get(label)
            if block is None:
                block = self._blocks[label] = LabelBlock(self.n_features)
            start = block.size
            block.append(x[picked], present[picked], r[picked], self._count + picked)
            best[picked] = block.prior_best(start)
        for i in range(len(states)):
            before = self._threshold
            if not math.isnan(best[i]):
                self._threshold = move_threshold(self._threshold, float(best[i]), float(r[i]))
            self._recent.append((labels[i], before))
        self._count += len(states)

    @classmethod
    def restore(
        cls,
        states: FloatArray,
        labels: Sequence[str],
        rewards: Sequence[float],
        *,
        threshold: float,
    ) -> AdaptedKNN:
        """A learner from a snapshot: these instances and the threshold saved with them.

        No replay: replaying the threshold costs O(n²/labels) similarities (about 3 s at 10^5
        instances here, minutes at 10^6), so a saved threshold is the fast way back.
        """
        knn = cls(states.shape[1], threshold=threshold)
        states = np.asarray(states, dtype=np.float64)
        present = ~np.isnan(states)
        x = rounded(np.where(present, states, 0.0))
        r = np.array([_checked_reward(v) for v in rewards], dtype=np.float64)
        label_array = np.array(labels, dtype=object)
        for label in dict.fromkeys(labels):
            picked = np.flatnonzero(label_array == label)
            block = knn._blocks[label] = LabelBlock(knn.n_features)
            block.append(x[picked], present[picked], r[picked], picked)
        knn._count = len(states)
        return knn

    def _evidence(self, x: FloatArray, present: NDArray[np.bool_]) -> list[Evidence]:
        found = []
        for label, block in self._blocks.items():
            row, sim = block.closest(x, present)
            if row < 0:
                continue
            reward = float(block.rewards[row])
            found.append(Evidence(label, int(block.order[row]), sim, reward, sim * reward))
        return found

    def expected_rewards(self, state: Sequence[float] | FloatArray) -> dict[str, float]:
        """Per stored label: Δ(closest instance) · its reward."""
        x, present = as_state(state, self.n_features)
        return {e.label: e.expected_reward for e in self._evidence(x, present)}

    def explain(self, state: Sequence[float] | FloatArray) -> Explanation:
        """The suggestion with the closest instance of each label and the threshold."""
        x, present = as_state(state, self.n_features)
        evidence = self._evidence(x, present)
        if not evidence:
            return Explanation(None, None, self._threshold, {})
        # Equal scores: `wait` wins (doing nothing is the safe reading of a tie), then the label
        # stored first (max keeps the first of equals).
        top = max(evidence, key=lambda e: (e.expected_reward, e.label == WAIT))
        chosen = top.label if top.expected_reward > self._threshold and top.label != WAIT else None
        scores = {e.label: e.expected_reward for e in evidence}
        return Explanation(chosen, top.label, self._threshold, scores, tuple(evidence))

    def suggest(self, state: Sequence[float] | FloatArray) -> str | None:
        """The best label if above the threshold; None otherwise and for `wait`."""
        return self.explain(state).suggestion


def _checked_reward(reward: float) -> float:
    value = float(reward)
    if not math.isfinite(value) or not -1.0 <= value <= 1.0:
        raise ValueError(
            f"a reward lies in [-1, 1] (Algorithm 1 gives -1, 0 or +1), not {reward!r}"
        )
    return value
