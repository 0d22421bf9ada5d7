"""The tutor's support policies (paper 001 and issue 25), and how each one's reward is measured.

`exp3`: the paper's Algorithm 1, exactly; each support is credited with the pace the user kept
from it to the next support (or to the end), in seconds per correct move (`stretch_reward`).

`thompson`: Thompson sampling with an empirical-Bayes prior (`app/learning/thompson.py`), the
default. Each support is credited with the *median* gap between the user's next `WINDOW` moves
after it (fewer if the next support comes first; `window_reward`): a stall of 20-40 s, which
the user model's difficulty rules make common just where supports are given, moves a mean pace
by several seconds a move but a median by one gap at most. Both rewards are
`max(0, 1 - pace / (2 * baseline))` against the user's own pre-interaction pace (mean seconds
per correct move for `exp3`, median gap for `thompson`), so keeping one's own pace earns 0.5.
"""

from __future__ import annotations

import enum
import itertools
import statistics
from collections.abc import Sequence
from typing import Any, Protocol

from app.learning.exp3 import Exp3, time_reward
from app.learning.thompson import Prior, Thompson

WINDOW = 8  # moves after a support that speak for it (docs/tutor.md: 5, 8 and 12 compared)


class Policy(enum.StrEnum):
    EXP3 = "exp3"
    THOMPSON = "thompson"


class Learner(Protocol):
    """What the tutor needs of its policy."""

    rounds: int

    def probabilities(self) -> list[float]: ...

    def choose(self) -> int: ...

    def update(self, arm: int, reward: float, *, p: float | None = None) -> None: ...

    def state(self) -> dict[str, Any]: ...


def make_learner(
    policy: Policy, *, k: int, gamma: float, seed: int, prior: Prior | None = None
) -> Exp3 | Thompson:
    if policy is Policy.EXP3:
        return Exp3(k=k, gamma=gamma, seed=seed)
    return Thompson(k, prior=prior, seed=seed)


def credit(
    policy: Policy,
    *,
    at: float,
    end: float,
    correct_moves: int,
    moves: Sequence[float],
    baseline_pace_s: float,
    baseline_gap_s: float,
) -> tuple[float, float, float]:
    """A support given `at`, its stretch ending at `end` (the next support or the solve) with
    `correct_moves` in it: its reward, the pace that earned it and the baseline it was held to.

    exp3 (the paper's): seconds per correct move over the stretch. thompson: the median gap of
    the user's next WINDOW moves (`moves`: the puzzle's move times) within the stretch.
    """
    if policy is Policy.EXP3:
        pace, baseline = (end - at) / max(correct_moves, 1), baseline_pace_s
    else:
        after = [t for t in moves if at < t <= end][:WINDOW]
        pace = median_gap(after, start=at) if after else end - at
        baseline = baseline_gap_s
    return time_reward(pace, reference_s=2 * baseline), pace, baseline


def median_gap(times: Sequence[float], *, start: float) -> float:
    """The median of the gaps between `start` and each of the moves at `times` in turn."""
    points = [start, *times]
    return statistics.median(b - a for a, b in itertools.pairwise(points))
