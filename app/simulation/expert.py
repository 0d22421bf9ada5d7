"""A scripted instructor: simple expert rules, a reaction time, and sometimes no answer.

Enough to drive the supervised loop headlessly; rich simulated people are a later issue. The
rules read the Table III state: what the participant is doing, their heart rate and speed,
and who they are (extroverts are challenged, the less emotionally stable sympathised with).
"""

from __future__ import annotations

import random
from dataclasses import dataclass

from app.moderation.moderator import Answer

# Table III positions
TASK, SESSION, ACTION_PROGRESS, ACTION_DURATION, SINCE_LAST = 0, 1, 3, 4, 5
SPEED_AVERAGE, HEART_RATE, MOTIVATION, EXTROVERSION, STABILITY = 6, 8, 9, 15, 18


@dataclass(frozen=True, slots=True)
class Move:
    """What the instructor does now: answer the pending item, or initiate an action."""

    answer: Answer | None = None
    initiate: tuple[str, str] | None = None


def _feature(state: tuple[float | None, ...], index: int, default: float = 0.5) -> float:
    value = state[index]
    return default if value is None else value


class ScriptedInstructor:
    def __init__(self, *, seed: int, reaction_s: float = 1.5, silence: float = 0.1) -> None:
        self._rng = random.Random(seed)
        self.reaction_s = reaction_s
        self.silence = silence  # chance of letting a suggestion time out

    def wanted(self, state: tuple[float | None, ...]) -> tuple[str, str] | None:
        """The {action type, style} this instructor would choose in this state, if any."""
        if not state:
            return None
        running = _feature(state, TASK) == 1.0
        progress = _feature(state, ACTION_PROGRESS)
        if _feature(state, SINCE_LAST) < 0.5:
            return None  # acted within the last 30 s: let them run
        if running and _feature(state, HEART_RATE) >= 0.85:
            return ("performance", "sympathetic")
        if running and progress >= 0.85:
            return ("reward", "positive")
        if running and 0.45 <= progress <= 0.6:
            if _feature(state, EXTROVERSION) >= 0.6:
                return ("social", "challenging")
            if _feature(state, STABILITY) < 0.45:
                return ("social", "sympathetic")
            return ("time", "positive")
        if _feature(state, MOTIVATION, default=-1) < 0 and _feature(state, SESSION) > 0.1:
            return ("check_user", "sympathetic")
        return None

    def answer(
        self, *, action_type: str, style: str, task: bool, state: tuple[float | None, ...]
    ) -> Answer | None:
        """Accept what it would have done, refuse the rest; None: no answer (timeout)."""
        if self._rng.random() < self.silence:
            return None
        if task:
            return Answer.ACCEPT
        wanted = self.wanted(state)
        if wanted == (action_type, style):
            return Answer.ACCEPT
        return Answer.NOT_NOW if wanted is None else Answer.REFUSE
