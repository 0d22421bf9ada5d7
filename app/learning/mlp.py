"""A small multi-layer perceptron trained online on the same instances as the KNN.

Paper 000 trialled an MLP before settling on the adapted KNN; this one sits behind the same
interface so a session can pick either by name. One tanh hidden layer and a softmax over the
labels seen so far (the output layer grows with them). Each `add` takes one SGD step on the new
instance plus a few replayed earlier ones, weighted by reward: r > 0 pulls the label's
probability up (−r·log p), r < 0 pushes it down (−|r|·log(1 − p)), r = 0 (passive acceptance)
teaches nothing. A missing feature is fed as 0.5, the middle of its range. Seeded: the same
instances in the same order give the same weights.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from app.learning.knn import WAIT, Explanation, as_state

FloatArray = NDArray[np.float64]


class OnlineMLP:
    name = "mlp"

    def __init__(
        self,
        n_features: int,
        *,
        hidden: int = 32,
        learning_rate: float = 0.2,
        replay: int = 16,
        threshold: float = 0.5,
        seed: int = 0,
    ) -> None:
        self.n_features = n_features
        self.learning_rate = learning_rate
        self.replay = replay
        self._threshold = threshold
        self._rng = np.random.default_rng(seed)
        self._w1 = self._rng.normal(0.0, 1.0 / math.sqrt(n_features), (n_features, hidden))
        self._b1 = np.zeros(hidden)
        self._w2 = np.zeros((hidden, 0))
        self._b2 = np.zeros(0)
        self._labels: dict[str, int] = {}
        self._x = np.zeros((64, n_features))
        self._y = np.zeros(64, dtype=np.int32)
        self._r = np.zeros(64)
        self._size = 0

    @property
    def threshold(self) -> float:
        return self._threshold

    @property
    def labels(self) -> list[str]:
        return list(self._labels)

    def __len__(self) -> int:
        return self._size

    def _input(self, state: Sequence[float] | FloatArray) -> FloatArray:
        x, present = as_state(state, self.n_features)
        return np.where(present, x, 0.5)

    def _forward(self, x: FloatArray) -> tuple[FloatArray, FloatArray]:
        h = np.tanh(x @ self._w1 + self._b1)
        z = h @ self._w2 + self._b2
        z = z - z.max(axis=-1, keepdims=True)
        p = np.exp(z)
        return h, p / p.sum(axis=-1, keepdims=True)

    def _label_index(self, label: str) -> int:
        if label not in self._labels:
            self._labels[label] = len(self._labels)
            column = self._rng.normal(0.0, 0.1, (self._w2.shape[0], 1))
            self._w2 = np.hstack([self._w2, column])
            self._b2 = np.append(self._b2, 0.0)
        return self._labels[label]

    def _store(self, x: FloatArray, y: int, r: float) -> None:
        if self._size == len(self._r):
            self._x = np.vstack([self._x, np.zeros_like(self._x)])
            self._y = np.concatenate([self._y, np.zeros_like(self._y)])
            self._r = np.concatenate([self._r, np.zeros_like(self._r)])
        self._x[self._size], self._y[self._size], self._r[self._size] = x, y, r
        self._size += 1

    def add(self, state: Sequence[float] | FloatArray, label: str, reward: float) -> None:
        """Store the instance and take one reward-weighted SGD step."""
        x = self._input(state)
        r = float(reward)
        if not math.isfinite(r) or not -1.0 <= r <= 1.0:
            raise ValueError(f"a reward lies in [-1, 1], not {reward!r}")
        y = self._label_index(label)
        self._store(x, y, r)
        earlier = self._size - 1
        picked = (
            self._rng.choice(earlier, size=min(self.replay, earlier), replace=False)
            if earlier
            else np.zeros(0, dtype=np.int64)
        )
        batch = np.concatenate([[self._size - 1], picked]).astype(np.int64)
        self._step(self._x[batch], self._y[batch], self._r[batch])

    def _step(self, x: FloatArray, y: NDArray[np.int32], r: FloatArray) -> None:
        h, p = self._forward(x)
        onehot = np.zeros_like(p)
        onehot[np.arange(len(y)), y] = 1.0
        p_y = p[np.arange(len(y)), y]
        # dL/dz per example: pull for r > 0, push away for r < 0, nothing for r = 0.
        pull = r[:, None] * (p - onehot)
        push_scale = (-r * p_y / np.maximum(1.0 - p_y, 1e-6))[:, None]
        push = push_scale * (onehot - p)
        dz = np.where((r > 0)[:, None], pull, np.where((r < 0)[:, None], push, 0.0)) / len(y)
        dh = (dz @ self._w2.T) * (1.0 - h * h)
        self._w2 -= self.learning_rate * (h.T @ dz)
        self._b2 -= self.learning_rate * dz.sum(axis=0)
        self._w1 -= self.learning_rate * (x.T @ dh)
        self._b1 -= self.learning_rate * dh.sum(axis=0)

    def forget_last(self, label: str) -> bool:
        """A network cannot take back one SGD step: the caller rebuilds from storage."""
        return False

    def expected_rewards(self, state: Sequence[float] | FloatArray) -> dict[str, float]:
        """Per label: the network's probability that it is the expert's choice here."""
        if not self._labels:
            return {}
        _, p = self._forward(self._input(state))
        return {label: float(p[i]) for label, i in self._labels.items()}

    def explain(self, state: Sequence[float] | FloatArray) -> Explanation:
        scores = self.expected_rewards(state)
        if not scores:
            return Explanation(None, None, self._threshold, {})
        best = max(scores, key=lambda label: scores[label])
        chosen = best if scores[best] > self._threshold and best != WAIT else None
        return Explanation(chosen, best, self._threshold, scores)

    def suggest(self, state: Sequence[float] | FloatArray) -> str | None:
        return self.explain(state).suggestion
