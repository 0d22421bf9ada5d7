"""A person's answers teach at once (issue 32): what one instructor just turned down, for one
person, in which moment. Counts and times only; no I/O.

The learner hears a refusal or a "not now" at once, but one answer among the instructor's many
earlier choices at the same leaf need not tip it (a refused "Great job, you really went for
it!" came back word for word 21 s later; "Brilliant effort, Alex!" 18 s after a "not now").
So the session also remembers the answer itself, for the instructor's own gap between actions:
in the same moment (the learner's `same_moment`: for `tree`, the same leaf), a refused
{action type, style} is not suggested again, and after a "not now" nothing is.

What the robot has just done holds too, in any moment: an action the instructor initiated or
let run is not suggested again to that person within the gap (a person at the tablet tapped
"keep the pace" and was offered "keep the pace" 5 s later, spoken 11 s after the first; told to
speed up 7 times in 5½ minutes, the learner echoing each one the instructor had made).
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from itertools import pairwise

# Until the learner has read the instructor's gap off its actions (`tree`: 10 of them): the
# 30 s the paper's phase 3 left between suggestions, inside the shipped experts' 20-45 s.
DEFAULT_GAP_S = 30.0
KEPT = 16  # answers and actions remembered: more than a 90 s gap's worth at 10 s between them

State = tuple[float | None, ...]


@dataclass(frozen=True, slots=True)
class TurnedDown:
    at: float
    action_type: str
    style: str
    state: State
    not_now: bool  # "not now": nothing was right here; else this action was wrong
    done: bool = False  # not turned down but just done: not again so soon, in any moment
    chosen: bool = False  # done, and the instructor's own choice (initiated or accepted)


@dataclass
class RecentAnswers:
    _kept: deque[TurnedDown] = field(default_factory=lambda: deque(maxlen=KEPT))

    def turned_down(
        self, now: float, *, action_type: str, style: str, state: State, not_now: bool
    ) -> None:
        """A learner suggestion the instructor refused (or said "not now" to)."""
        self._kept.append(TurnedDown(now, action_type, style, state, not_now))

    def done(self, now: float, *, action_type: str, style: str, chosen: bool = True) -> None:
        """An action the robot performed for this person: `chosen` by the instructor
        (initiated, accepted), or not (a suggestion let run, the robot's own alone)."""
        self._kept.append(
            TurnedDown(now, action_type, style, (), not_now=False, done=True, chosen=chosen)
        )

    def spacing(self) -> float | None:
        """The shortest time between two actions the instructor chose one after the other that
        are still remembered: their rhythm, before a gap is learned. None before two. What
        ran without their choice does not count: a suggestion let run 9 s before their next
        initiative made the learner echo that one 11 s later (a tester's session, issue 32)."""
        chosen = [a.at for a in self._kept if a.done and a.chosen]
        return min((b - a for a, b in pairwise(chosen)), default=None)

    def holding(
        self,
        now: float,
        state: State,
        *,
        gap_s: float,
        same: Callable[[State, State], bool],
        done_s: float | None = None,
    ) -> list[TurnedDown]:
        """The answers that still hold in this state: within `gap_s`, in the same moment; and
        the actions just done, within `done_s` (default `gap_s`), in any moment."""
        done_s = gap_s if done_s is None else done_s
        return [
            a
            for a in self._kept
            if (
                now - a.at < done_s
                if a.done
                else now - a.at < gap_s and a.state and same(a.state, state)
            )
        ]
