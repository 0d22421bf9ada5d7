"""A person's answers teach at once (issue 32): what one instructor just turned down, for one
person, in which moment. Counts and times only; no I/O.

The learner hears a refusal or a "not now" at once, but one answer among the instructor's many
earlier choices at the same leaf need not tip it (a refused "Great job, you really went for
it!" came back word for word 21 s later; "Brilliant effort, Alex!" 18 s after a "not now").
So the session also remembers the answer itself, for the instructor's own gap between actions:
in the same moment (the learner's `same_moment`: for `tree`, the same leaf), a refused
{action type, style} is not suggested again, and after a "not now" nothing is.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

# Until the learner has read the instructor's gap off its actions (`tree`: 10 of them): the
# 30 s the paper's phase 3 left between suggestions, inside the shipped experts' 20-45 s.
DEFAULT_GAP_S = 30.0
KEPT = 8  # answers remembered: more than a gap's worth at the moderator's 10 s between them

State = tuple[float | None, ...]


@dataclass(frozen=True, slots=True)
class TurnedDown:
    at: float
    action_type: str
    style: str
    state: State
    not_now: bool  # "not now": nothing was right here; else this action was wrong


@dataclass
class RecentAnswers:
    _kept: deque[TurnedDown] = field(default_factory=lambda: deque(maxlen=KEPT))

    def turned_down(
        self, now: float, *, action_type: str, style: str, state: State, not_now: bool
    ) -> None:
        """A learner suggestion the instructor refused (or said "not now" to)."""
        self._kept.append(TurnedDown(now, action_type, style, state, not_now))

    def holding(
        self, now: float, state: State, *, gap_s: float, same: Callable[[State, State], bool]
    ) -> list[TurnedDown]:
        """The answers that still hold in this state: within `gap_s`, in the same moment."""
        return [a for a in self._kept if now - a.at < gap_s and a.state and same(a.state, state)]
