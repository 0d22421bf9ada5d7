"""Classifiers by name, so a session picks its learner from a setting."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from importlib.metadata import entry_points
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from app.learning.knn import AdaptedKNN, Explanation
from app.learning.mlp import OnlineMLP
from app.learning.timing import TimingLearner
from app.learning.tree import TreeLearner


class Classifier(Protocol):
    """What the dual learner needs of each of its two learners."""

    name: str

    @property
    def threshold(self) -> float: ...

    @property
    def labels(self) -> list[str]: ...

    def __len__(self) -> int: ...

    def add(
        self, state: Sequence[float] | NDArray[np.float64], label: str, reward: float
    ) -> None: ...

    def expected_rewards(
        self, state: Sequence[float] | NDArray[np.float64]
    ) -> dict[str, float]: ...

    def explain(self, state: Sequence[float] | NDArray[np.float64]) -> Explanation: ...

    def suggest(self, state: Sequence[float] | NDArray[np.float64]) -> str | None: ...

    def forget_last(self, label: str) -> bool: ...


def _knn(n_features: int, seed: int) -> Classifier:
    return AdaptedKNN(n_features)  # deterministic: needs no seed


def _mlp(n_features: int, seed: int) -> Classifier:
    return OnlineMLP(n_features, seed=seed)


def _timing(n_features: int, seed: int) -> Classifier:
    return TimingLearner(n_features)  # deterministic: needs no seed


def _tree(n_features: int, seed: int) -> Classifier:
    return TreeLearner(n_features)  # deterministic: needs no seed


CLASSIFIERS: dict[str, Callable[[int, int], Classifier]] = {
    "knn": _knn,
    "mlp": _mlp,
    "timing": _timing,
    "tree": _tree,
}
DEFAULT = "tree"  # the learner that learns *when* (issue 16); `knn` is the paper's


def samples_quiet(classifier: Classifier) -> bool:
    """Whether this classifier learns from sampled quiet ticks (the `quiet` label)."""
    return bool(getattr(classifier, "samples_quiet", False))


def make_classifier(name: str, *, n_features: int, seed: int = 0) -> Classifier:
    """A new, empty classifier of the named kind: shipped, or a plug-in's (the `insitu.learners`
    entry points, each a callable of (n_features, seed))."""
    factory = CLASSIFIERS.get(name)
    if factory is None:
        plugins = {point.name: point for point in entry_points(group="insitu.learners")}
        if name not in plugins:
            known = ", ".join(sorted({*CLASSIFIERS, *plugins}))
            raise ValueError(f"unknown classifier {name!r}; known: {known}")
        factory = plugins[name].load()
    return factory(n_features, seed)
