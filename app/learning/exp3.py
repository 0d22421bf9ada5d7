"""Exp3 (paper 001, Algorithm 1; Auer et al. 2002): a seeded, pure adversarial bandit.

The weights are kept as logarithms and shifted so that the largest is 0 after every update, so
they can neither overflow nor underflow however long the run: the paper's `w_i(t+1) = w_i(t)
exp(gamma x_hat / K)` becomes `log w_i += gamma x_hat / K`. With `p_i >= gamma / K`, the estimated
reward `x_hat = x / p_i` is at most `K / gamma`, so one update moves a log weight by at most 1.
K is a handful of arms (4 support categories), so plain floats beat numpy's per-call overhead
here: a round (choose and update) costs about 2 µs, and the distribution is recomputed only when
an update changes it.
"""

from __future__ import annotations

import bisect
import itertools
import math
import random
from typing import Any


class Exp3:
    """K arms; `probabilities()`, `choose()`, then `update(arm, reward)` with a reward in [0, 1]."""

    def __init__(self, k: int = 4, gamma: float = 0.1, seed: int = 0) -> None:
        if k < 1:
            raise ValueError(f"k must be at least 1, got {k}")
        if not (0.0 <= gamma <= 1.0) or not math.isfinite(gamma):
            raise ValueError(f"gamma must lie in [0, 1], got {gamma}")
        self.k = k
        self.gamma = gamma
        self.seed = seed
        self.rounds = 0
        self._log_w = [0.0] * k
        self._p = [1.0 / k] * k
        self._cumulative = list(itertools.accumulate(self._p))
        self._rng = random.Random(seed)

    def probabilities(self) -> list[float]:
        """p_i = (1 - gamma) w_i / sum_j w_j + gamma / K (Eq. 2)."""
        return list(self._p)

    def _renew(self) -> None:
        top = max(self._log_w)
        self._log_w = [v - top for v in self._log_w]
        w = [math.exp(v) for v in self._log_w]
        total = math.fsum(w)
        self._p = [(1.0 - self.gamma) * wi / total + self.gamma / self.k for wi in w]
        self._cumulative = list(itertools.accumulate(self._p))

    def choose(self) -> int:
        """Draw an arm from the current distribution with this learner's own generator."""
        u = self._rng.random() * self._cumulative[-1]
        return min(bisect.bisect_right(self._cumulative, u), self.k - 1)

    def update(self, arm: int, reward: float, *, p: float | None = None) -> None:
        """Credit `reward` in [0, 1] to `arm`; `p` is the probability the arm had when it was
        drawn, if other updates came in between (by default, its probability now)."""
        if isinstance(arm, bool) or not isinstance(arm, int) or not 0 <= arm < self.k:
            raise ValueError(f"arm must be an integer in [0, {self.k}), got {arm!r}")
        if isinstance(reward, bool) or not isinstance(reward, int | float):
            raise ValueError(f"reward must be a number, got {reward!r}")
        if not math.isfinite(reward):
            raise ValueError(f"reward must be a finite number, got {reward!r}")
        if not 0.0 <= reward <= 1.0:
            raise ValueError(f"reward must lie in [0, 1], got {reward}")
        if p is None:
            p = self._p[arm]
        elif not math.isfinite(p) or not 0.0 < p <= 1.0:
            raise ValueError(f"probability must lie in (0, 1], got {p}")
        estimated = reward / p
        self._log_w[arm] += self.gamma * estimated / self.k
        self._renew()
        self.rounds += 1

    @property
    def log_weights(self) -> list[float]:
        """The log weights, shifted so that the largest is 0 (only differences matter)."""
        return list(self._log_w)

    def state(self) -> dict[str, Any]:
        """Everything needed to carry on exactly where this learner is, as JSON-ready data."""
        return {
            "k": self.k,
            "gamma": self.gamma,
            "seed": self.seed,
            "rounds": self.rounds,
            "log_weights": self.log_weights,
            "rng": _jsonable(self._rng.getstate()),
        }

    @classmethod
    def from_state(cls, state: dict[str, Any]) -> Exp3:
        learner = cls(k=state["k"], gamma=state["gamma"], seed=state["seed"])
        learner.rounds = state["rounds"]
        learner._log_w = [float(v) for v in state["log_weights"]]
        learner._renew()
        version, internal, gauss = state["rng"]
        learner._rng.setstate((version, tuple(internal), gauss))
        return learner


def _jsonable(rng_state: tuple[Any, ...]) -> list[Any]:
    version, internal, gauss = rng_state
    return [version, list(internal), gauss]


def time_reward(seconds: float, *, reference_s: float) -> float:
    """Task performance as a reward in [0, 1]: solving in no time is 1, at `reference_s` or
    slower 0, linearly between (paper 001: the reward is the time taken to complete the puzzle)."""
    if not math.isfinite(seconds) or seconds < 0:
        raise ValueError(f"solving time must be a finite, non-negative number, got {seconds}")
    if not math.isfinite(reference_s) or reference_s <= 0:
        raise ValueError(f"reference time must be positive, got {reference_s}")
    return max(0.0, 1.0 - seconds / reference_s)
