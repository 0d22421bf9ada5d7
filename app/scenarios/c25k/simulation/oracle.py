"""The simulated expert as its own learner: the ceiling a learner is measured against.

`insitu simulate --compare knn,timing,expert` runs the expert's own policy in the learner's
seat: in supervised sessions it suggests exactly what the expert would initiate, and in
autonomous sessions it acts exactly where the expert would. Its row of the comparison is the
best any learner can score on these people, this programme and these metrics: what the
expert's silences and mistakes cost acceptance, how far the autonomous weeks' distribution of
actions drifts from the taught weeks' by itself (JS divergence), and how its own timing scores
on "met" and "within". It learns nothing and is not offered to live sessions.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from app.learning.knn import Explanation
from app.scenarios.c25k.simulation.expert import ExpertPolicy
from app.scenarios.c25k.state import C25K_SCHEMA

NAME = "expert"


class ExpertOracle:
    """One of the dual learner's two seats (`part`: 0 action type, 1 style), read off the policy."""

    threshold = 0.0

    def __init__(self, policy: ExpertPolicy, active: Sequence[str], *, part: int) -> None:
        self.name = NAME
        self.policy, self.part = policy, part
        self._at = [C25K_SCHEMA.names.index(name) for name in active]

    @property
    def labels(self) -> list[str]:
        return sorted({rule.do[self.part] for rule in self.policy.rules})

    def __len__(self) -> int:
        return 0

    def _full(self, state: Sequence[float] | NDArray[np.float64]) -> list[float | None]:
        full: list[float | None] = [None] * len(C25K_SCHEMA.names)
        for i, value in zip(self._at, state, strict=True):
            full[i] = None if math.isnan(float(value)) else float(value)
        return full

    def suggest(self, state: Sequence[float] | NDArray[np.float64]) -> str | None:
        wanted = self.policy.wanted(self._full(state))
        return None if wanted is None else wanted[self.part]

    def explain(self, state: Sequence[float] | NDArray[np.float64]) -> Explanation:
        label = self.suggest(state)
        scores = {name: float(name == label) for name in self.labels}
        return Explanation(label, label, self.threshold, scores)

    def expected_rewards(self, state: Sequence[float] | NDArray[np.float64]) -> dict[str, float]:
        return self.explain(state).scores

    def add(self, state: Sequence[float] | NDArray[np.float64], label: str, reward: float) -> None:
        """The expert knows already: nothing to learn."""

    def forget_last(self, label: str) -> bool:
        return True
