"""Algorithm 3 followed literally, in plain Python: the benchmark's baseline and a test oracle.

Slow on purpose: a loop over every stored instance for every label, as the paper writes it.
Missing features are not supported here; ties are broken as in `AdaptedKNN`.
"""

from __future__ import annotations

from collections.abc import Sequence

from app.learning.knn import INITIAL_THRESHOLD, WAIT, move_threshold


class LiteralKNN:
    def __init__(self, n_features: int) -> None:
        self.n_features = n_features
        self.threshold = INITIAL_THRESHOLD
        self.instances: list[tuple[list[float], str, float]] = []

    def similarity(self, x: Sequence[float], x_prime: Sequence[float]) -> float:
        return 1 - sum((x_prime[i] - x[i]) ** 2 for i in range(self.n_features)) / self.n_features

    def add(self, state: Sequence[float], label: str, reward: float) -> None:
        same = [x for x, s, _ in self.instances if s == label]
        if same:
            best = max(self.similarity(x, state) for x in same)
            self.threshold = move_threshold(self.threshold, best, reward)
        self.instances.append((list(state), label, reward))

    def expected_rewards(self, state: Sequence[float]) -> dict[str, float]:
        labels = dict.fromkeys(s for _, s, _ in self.instances)
        expected: dict[str, float] = {}
        for label in labels:
            best_sim, best_reward = -float("inf"), 0.0
            for x, s, r in self.instances:
                if s != label:
                    continue
                sim = self.similarity(x, state)
                if sim >= best_sim:
                    best_sim, best_reward = sim, r
            expected[label] = best_sim * best_reward
        return expected

    def suggest(self, state: Sequence[float]) -> str | None:
        expected = self.expected_rewards(state)
        if not expected:
            return None
        best = max(expected, key=lambda label: (expected[label], label == WAIT))
        return best if expected[best] > self.threshold and best != WAIT else None
