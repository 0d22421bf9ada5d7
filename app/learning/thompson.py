"""Thompson sampling over which category helps a person most: the tutor's faster policy (issue 25).

Paper 001's premise is that people differ in which social support helps them. The model says
so directly: for each person one of the K categories is their best; a support of the best
category earns a reward around `best_mean`, any other around `other_mean`, with noise variance
`noise_var`; before anything is seen, category a is the best with probability `share[a]`. All
four numbers are estimated from the people who came before (empirical Bayes,
`population_prior`), so the tutor starts from what a lab has learned, and each person's
posterior is theirs alone. Hypothesis h ("category h is the best") after rewards r on arms a:

    log P(h | r) = log share[h] + Σ_{a = h} f(r) + const,   f(r) = (b − o)(2r − b − o) / (2σ²)

with b, o the best and other means (the normal log-likelihood ratio of a reward under "best"
against "other"). To choose, draw h from this posterior and give h (probability matching);
`probabilities()` is the posterior itself, exact, so it is what `choose()` does. One reward moves
its category's log-odds by its full evidence, where Exp3 moves a log weight by γ/K of it: seven
puzzles (about 25 rounds) find most people's best category (docs/tutor.md).
"""

from __future__ import annotations

import bisect
import itertools
import math
import random
import statistics
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from app.learning.exp3 import _jsonable

# With nobody before: a middle pace earns 0.5 (see the tutor's reward); the best category is
# taken to speed a person up by a fifth of that, supports being noisy one by one.
DEFAULT_BEST, DEFAULT_OTHER, DEFAULT_NOISE_VAR = 0.6, 0.45, 0.2**2
MIN_NOISE_VAR = 0.05**2  # never trust a spread estimated from a few people below this
MIN_PEOPLE = 3  # fewer earlier people than this: the defaults


@dataclass(frozen=True, slots=True)
class Prior:
    """What earlier people say: the reward of a best and of another category, the noise, and
    how often each category was someone's best."""

    best_mean: float
    other_mean: float
    noise_var: float
    share: tuple[float, ...]
    people: int = 0  # how many people it was estimated from (0: the defaults)

    @classmethod
    def default(cls, k: int) -> Prior:
        return cls(DEFAULT_BEST, DEFAULT_OTHER, DEFAULT_NOISE_VAR, (1.0 / k,) * k)

    def as_dict(self) -> dict[str, Any]:
        return {
            "best_mean": self.best_mean,
            "other_mean": self.other_mean,
            "noise_var": self.noise_var,
            "share": list(self.share),
            "people": self.people,
        }


def population_prior(k: int, people: Iterable[Sequence[tuple[int, float]]]) -> Prior:
    """Empirical Bayes over earlier people's (arm, reward) histories.

    Each earlier person's best category is the one whose rewards had the highest mean (of those
    given at least twice, else of all they were given); the best and other means are the means
    of the rewards on such and on the other categories, the noise the pooled variance about
    them, and each share the people whose best it was, with one more for every category
    (Laplace) so no category is ever ruled out in advance.
    """
    best_rewards: list[float] = []
    other_rewards: list[float] = []
    bests = [0] * k
    count = 0
    for history in people:
        by_arm: dict[int, list[float]] = {}
        for arm, reward in history:
            by_arm.setdefault(arm, []).append(reward)
        if not by_arm:
            continue
        count += 1
        tried = {a: r for a, r in by_arm.items() if len(r) > 1} or by_arm
        best = max(sorted(tried), key=lambda a: statistics.fmean(tried[a]))
        bests[best] += 1
        for arm, rewards in by_arm.items():
            (best_rewards if arm == best else other_rewards).extend(rewards)
    if count < MIN_PEOPLE or not best_rewards or not other_rewards:
        return Prior.default(k)
    b, o = statistics.fmean(best_rewards), statistics.fmean(other_rewards)
    if b <= o:  # nobody's best stood out: no evidence of a difference to learn from
        return Prior.default(k)
    residuals = [(r - b) ** 2 for r in best_rewards] + [(r - o) ** 2 for r in other_rewards]
    noise_var = max(statistics.fmean(residuals), MIN_NOISE_VAR)
    share = tuple((n + 1) / (count + k) for n in bests)
    return Prior(b, o, noise_var, share, people=count)


class Thompson:
    """K arms: `probabilities()`, `choose()`, then `update(arm, reward)` with a reward in [0, 1]."""

    name = "thompson"

    def __init__(self, k: int = 4, *, prior: Prior | None = None, seed: int = 0) -> None:
        if k < 1:
            raise ValueError(f"k must be at least 1, got {k}")
        self.k = k
        self.prior = prior or Prior.default(k)
        if len(self.prior.share) != k:
            raise ValueError(f"the prior has {len(self.prior.share)} arms, not {k}")
        self.seed = seed
        self.rounds = 0
        self.evidence = [0.0] * k  # Σ f(r) per arm
        self._rng = random.Random(seed)

    def evidence_of(self, reward: float) -> float:
        """f(r): how much one reward says its category is the best rather than another."""
        p = self.prior
        gap = p.best_mean - p.other_mean
        return gap * (2 * reward - p.best_mean - p.other_mean) / (2 * p.noise_var)

    def probabilities(self) -> list[float]:
        """The posterior probability that each category is this person's best."""
        logs = [math.log(s) + e for s, e in zip(self.prior.share, self.evidence, strict=True)]
        top = max(logs)
        weights = [math.exp(v - top) for v in logs]
        total = math.fsum(weights)
        return [w / total for w in weights]

    def choose(self) -> int:
        """Draw a category from the posterior with this learner's own generator."""
        cumulative = list(itertools.accumulate(self.probabilities()))
        u = self._rng.random() * cumulative[-1]
        return min(bisect.bisect_right(cumulative, u), self.k - 1)

    def update(self, arm: int, reward: float, *, p: float | None = None) -> None:
        """Add one reward in [0, 1] to `arm` (`p`, Exp3's importance weight, is not needed)."""
        if isinstance(arm, bool) or not isinstance(arm, int) or not 0 <= arm < self.k:
            raise ValueError(f"arm must be an integer in [0, {self.k}), got {arm!r}")
        if isinstance(reward, bool) or not isinstance(reward, int | float):
            raise ValueError(f"reward must be a number, got {reward!r}")
        if not math.isfinite(reward) or not 0.0 <= reward <= 1.0:
            raise ValueError(f"reward must lie in [0, 1], got {reward}")
        self.evidence[arm] += self.evidence_of(float(reward))
        self.rounds += 1

    def state(self) -> dict[str, Any]:
        return {
            "k": self.k,
            "seed": self.seed,
            "rounds": self.rounds,
            "evidence": list(self.evidence),
            "prior": self.prior.as_dict(),
            "rng": _jsonable(self._rng.getstate()),
        }

    @classmethod
    def from_state(cls, state: dict[str, Any]) -> Thompson:
        p = state["prior"]
        prior = Prior(
            p["best_mean"], p["other_mean"], p["noise_var"], tuple(p["share"]), p["people"]
        )
        learner = cls(k=state["k"], prior=prior, seed=state["seed"])
        learner.rounds = state["rounds"]
        learner.evidence = [float(e) for e in state["evidence"]]
        version, internal, gauss = state["rng"]
        learner._rng.setstate((version, tuple(internal), gauss))
        return learner
