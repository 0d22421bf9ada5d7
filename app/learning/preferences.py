"""Activity preferences from explicit and implicit feedback (paper 002, Sections 3.2 and 4.4).

`PreferenceQ` is the paper's Eq. 3 with a constant step, `Q(a) <- Q(a) + alpha (r - Q(a))`, every
Q-value starting at 5 (so every activity is equally likely at first) and kept in [0, 5] because
every reward is. Selection is Boltzmann over Q / temperature; the paper's "we also foster less
visited activities" is a separate step, `less_visited_bonus`, because the paper gives no formula
for it and a study may want it off.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence

import numpy as np

MAX_REWARD = 5.0


class UnknownActivity(KeyError, ValueError):
    """An action this learner was not built with."""


def _check_reward(value: float, *, name: str, high: float = MAX_REWARD) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
        raise ValueError(f"{name} must be a number, got {value!r}")
    if not math.isfinite(value) or not 0.0 <= value <= high:
        raise ValueError(f"{name} must be a finite number in [0, {high:g}], got {value!r}")
    return float(value)


class PreferenceQ:
    """One Q-value per action for one user, with how often each was updated."""

    def __init__(self, actions: Iterable[str], alpha: float = 0.5, initial: float = 5.0) -> None:
        self.actions = list(dict.fromkeys(actions))
        if not self.actions:
            raise ValueError("at least one action is needed")
        if not math.isfinite(alpha) or not 0.0 < alpha <= 1.0:
            raise ValueError(f"alpha must lie in (0, 1], got {alpha}")
        self.alpha = alpha
        initial = _check_reward(initial, name="initial Q-value")
        self._q = dict.fromkeys(self.actions, initial)
        self.updates = dict.fromkeys(self.actions, 0)

    @property
    def q(self) -> dict[str, float]:
        return dict(self._q)

    def update(self, action: str, reward: float) -> float:
        """Eq. 3 for a reward in [0, 5]; returns the new Q-value."""
        if action not in self._q:
            raise UnknownActivity(action)
        reward = _check_reward(reward, name="reward")
        self._q[action] += self.alpha * (reward - self._q[action])
        self.updates[action] += 1
        return self._q[action]

    def boltzmann(self, temperature: float = 5.0) -> dict[str, float]:
        """The plain softmax of Q / temperature."""
        if not math.isfinite(temperature) or temperature <= 0:
            raise ValueError(f"temperature must be positive, got {temperature}")
        q = np.array([self._q[a] for a in self.actions]) / temperature
        e = np.exp(q - q.max())
        p = e / e.sum()
        return {a: float(v) for a, v in zip(self.actions, p, strict=True)}

    def selection(self, temperature: float = 5.0, bonus: float = 1.0) -> dict[str, float]:
        """What the robot draws from: Boltzmann, then the less-visited bonus by update counts."""
        return less_visited_bonus(self.boltzmann(temperature), self.updates, bonus=bonus)

    def choose(
        self, rng: np.random.Generator, *, temperature: float = 5.0, bonus: float = 1.0
    ) -> str:
        p = self.selection(temperature, bonus)
        return str(rng.choice(list(p), p=list(p.values())))


def less_visited_bonus(
    probabilities: Mapping[str, float], visits: Mapping[str, int], *, bonus: float = 1.0
) -> dict[str, float]:
    """Raise the chance of activities done less often: p'(a) ∝ p(a) (1 + bonus / (1 + n(a))).

    An activity never done has its weight multiplied by 1 + bonus, one done nine times by
    1 + bonus / 10; `bonus=0` leaves the distribution as it is.
    """
    if not math.isfinite(bonus) or bonus < 0:
        raise ValueError(f"bonus must be a non-negative number, got {bonus}")
    weights = {a: p * (1.0 + bonus / (1 + visits.get(a, 0))) for a, p in probabilities.items()}
    total = math.fsum(weights.values())
    return {a: w / total for a, w in weights.items()}


def implicit_reward(user_selected: bool, completed: bool, typical_time: bool) -> float:
    """Eq. 5: r_implicit = 2 US + 2 AR + ET, each metric 0 or 1."""
    return 2.0 * bool(user_selected) + 2.0 * bool(completed) + 1.0 * bool(typical_time)


def combined_reward(implicit: float, explicit: float | None = None) -> float:
    """Eq. 6: the mean of the explicit rating (Eq. 4) and the implicit reward when the user was
    asked, the implicit reward alone when not."""
    implicit = _check_reward(implicit, name="implicit reward")
    if explicit is None:
        return implicit
    explicit = _check_reward(explicit, name="explicit rating")
    return (explicit + implicit) / 2.0


def typical_time(execution_s: float, history_s: Sequence[float]) -> bool:
    """ET: whether an execution time lies within [mu - sigma, mu + sigma] of the activity's earlier
    execution times over all users (population sigma). With fewer than two earlier times there is
    no spread to judge by, so the time counts as typical."""
    if not math.isfinite(execution_s) or execution_s < 0:
        raise ValueError(f"execution time must be a finite, non-negative number, got {execution_s}")
    if len(history_s) < 2:
        return True
    h = np.asarray(history_s, dtype=float)
    mu, sigma = float(h.mean()), float(h.std())
    return mu - sigma <= execution_s <= mu + sigma
