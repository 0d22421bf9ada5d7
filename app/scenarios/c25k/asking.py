"""When a C25K tick asks the learner (issue 35): only when its answer can reach anything.

The action-type learner's `explain` and Algorithm 2's `decide` ran every tick of every session
(a quarter of the server's loop at 100 sessions), although a tick's decision reaches only two
things: the moderator, through the candidate it is offered, and readiness, through `would_act`.
A tick where neither can take it asks nothing, and since asking has no other effect (the
learners' caches aside) the run is the same, event for event, as if it had asked:

- the moderator lets a learner candidate go at most `CANDIDATE_TTL_S` after it was offered
  (then it is stale), and only once `min_interval_s` has passed since the last suggestion (the
  gap doubles after suggestions that timed out, and an answer resets it: `min_interval_s` is
  the shortest it can be by then). While that gap outlasts a candidate offered now, none is;
- readiness counts a tick where the learner would act at most once per `min_interval_s`
  (`Projection.counting`); between two counted acts it counts nothing.

The coin Algorithm 2 tosses for a pairing of two actions ({social, sympathetic}: sympathise or
challenge) is this tick's own (`Coin`): drawn from the run's sequence, it would move with every
tick that did or did not ask.
"""

from __future__ import annotations

import random
from typing import TYPE_CHECKING

from app.learning.readiness import Readiness
from app.moderation.moderator import CANDIDATE_TTL_S

if TYPE_CHECKING:
    from app.scenarios.c25k.coaching import Coaching

# The gate errs open by a millisecond: the moderator compares differences of clock readings,
# which may round a hair either way of the sums here.
MARGIN_S = 0.001


class Projection(Readiness):
    """Readiness that says when a would-act counts."""

    def counting(self, now: float) -> bool:
        """Whether `would_act(now, True)` would count: no act counted in the last
        `min_interval_s` (the rate it projects lets one through per interval, as the moderator
        would unsupervised)."""
        last = self._last_projected
        return last is None or now - last >= self.min_interval_s


class Coin(random.Random):
    """Algorithm 2's coin, tossed afresh each tick: the first draw after `at(tick)` comes from
    a generator seeded with the run's seed and the tick's number, as `random.Random` would be,
    so a tick's draw does not depend on which ticks before it drew (or asked at all). Seeding
    costs ~30 µs, so it happens only when a tick draws."""

    def __init__(self, seed: int) -> None:
        self._seed = seed
        self._due: str | None = None
        super().__init__(f"coin:{seed}")

    def at(self, tick: int) -> None:
        """The draws that follow are this tick's."""
        self._due = f"coin:{self._seed}:{tick}"

    def _fresh(self) -> None:
        if self._due is not None:
            due, self._due = self._due, None
            super().seed(due)

    def random(self) -> float:
        self._fresh()
        return super().random()

    def getrandbits(self, k: int, /) -> int:
        self._fresh()
        return super().getrandbits(k)


def asks(run: Coaching, now: float) -> bool:
    """Whether this tick asks the learner (see the module's doc). The heuristic's rule is asked
    every tick: it keeps its own state."""
    if run.heuristic is not None or run.readiness.counting(now):
        return True
    m = run.moderator
    last = m.last_suggested_at
    return last is None or now + CANDIDATE_TTL_S + MARGIN_S >= last + m.min_interval_s
