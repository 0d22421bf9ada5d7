"""Classifiers by name, so a session picks its learner from a setting: the shipped ones and any
a package registers as an `insitu.learners` entry point (a callable of (n_features, seed)).

The contract a plug-in is held to (docs/learning.md, "Plug-in learners"): `suggest` and
`explain(...).suggestion` give None (nothing now) or a label the learner was given by `add`,
never `wait` or `quiet` (stored evidence of doing nothing, not actions). A plug-in is wrapped
so that a label outside that fails at once with `LearnerContractError`, naming the learner, the
label and what it may say, instead of deep in the session's loop.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from importlib.metadata import EntryPoint, entry_points
from typing import Protocol, cast

import numpy as np
from numpy.typing import NDArray

from app.learning.knn import AdaptedKNN, Explanation
from app.learning.mlp import OnlineMLP
from app.learning.timing import TimingLearner
from app.learning.tree import TreeLearner
from app.settings import check_learner, known_learners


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


class LearnerContractError(RuntimeError):
    """A plug-in learner suggested a label it may not (see the module's docstring)."""


NOT_ACTIONS = frozenset({"wait", "quiet"})  # what "not now" and quiet ticks store


class Contracted:
    """A plug-in learner, its suggestions held to the contract; everything else passes through."""

    def __init__(self, inner: Classifier, *, entry: str) -> None:
        self._inner, self._entry = inner, entry
        self._taught: set[str] = set()

    @property
    def inner(self) -> Classifier:
        """The plug-in's own object."""
        return self._inner

    def __getattr__(self, name: str) -> object:
        return getattr(self._inner, name)

    def __len__(self) -> int:
        return len(self._inner)

    def add(self, state: Sequence[float] | NDArray[np.float64], label: str, reward: float) -> None:
        self._inner.add(state, label, reward)
        self._taught.add(label)

    def _checked(self, label: str | None) -> str | None:
        if label is None or (label in self._taught and label not in NOT_ACTIONS):
            return label
        may = ", ".join(sorted(self._taught - NOT_ACTIONS)) or "nothing yet: it was taught none"
        raise LearnerContractError(
            f"learner {self._entry!r} suggested {label!r}, which it may not: a learner suggests "
            f"None (nothing now) or a label it was taught ({may}), never 'wait' or 'quiet'"
        )

    def suggest(self, state: Sequence[float] | NDArray[np.float64]) -> str | None:
        return self._checked(self._inner.suggest(state))

    def explain(self, state: Sequence[float] | NDArray[np.float64]) -> Explanation:
        why = self._inner.explain(state)
        self._checked(why.suggestion)
        return why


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


def _plugins() -> dict[str, EntryPoint]:
    return {point.name: point for point in entry_points(group="insitu.learners")}


known = known_learners
check_name = check_learner


def make_classifier(name: str, *, n_features: int, seed: int = 0) -> Classifier:
    """A new, empty classifier of the named kind: shipped, or a plug-in's (held to the
    contract by `Contracted`)."""
    factory = CLASSIFIERS.get(name)
    if factory is not None:
        return factory(n_features, seed)
    plugins = _plugins()
    if name not in plugins:
        check_name(name)
    made: Classifier = plugins[name].load()(n_features, seed)
    return cast(Classifier, Contracted(made, entry=name))
