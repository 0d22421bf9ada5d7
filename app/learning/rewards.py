"""Rewards from the expert's answers (paper 000, Algorithm 1) and the training examples they make.

Expert-initiated and accepted: +1. Passively accepted (timed out and ran): 0. Refused: −1.
"Not now" stores the `wait` label with +1 for the action-type learner: the expert says that
nothing was right here, which is how the learner learns *when* to do nothing.

A quiet tick (supervised, nothing pending, nothing initiated or accepted around it) stores the
`quiet` label with 0 for the action-type learner, for the learners that learn from it (issue 16):
the instructor's silence is evidence for doing nothing, weaker than a "not now".
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from app.learning.actions import ActionSpace, UnknownAction
from app.learning.knn import WAIT


class Validation(enum.StrEnum):
    EXPERT_INITIATED = "expert_initiated"
    ACCEPTED = "accepted"
    PASSIVE_ACCEPTED = "passive_accepted"
    REFUSED = "refused"
    NOT_NOW = "not_now"


REWARDS = {
    Validation.EXPERT_INITIATED: 1,
    Validation.ACCEPTED: 1,
    Validation.PASSIVE_ACCEPTED: 0,
    Validation.REFUSED: -1,
    Validation.NOT_NOW: 1,  # for `wait`, not for the suggested action
}

STYLE = "style"
ACTION_TYPE = "action_type"
QUIET = "quiet"  # a sampled supervised tick where the instructor did nothing


@dataclass(frozen=True, slots=True)
class TrainingExample:
    learner: str  # STYLE or ACTION_TYPE
    label: str
    reward: int
    state: tuple[float, ...]


def reward(validation: Validation) -> int:
    """Algorithm 1's reward for an answer."""
    return REWARDS[Validation(validation)]


def training_examples(
    space: ActionSpace,
    *,
    action_type: str,
    style: str,
    state: tuple[float, ...],
    validation: Validation,
) -> list[TrainingExample]:
    """The style and action-type examples one validated action gives (Algorithm 1).

    A task action (run, walk) trains the style learner only: its timing is the programme's, so
    the action-type learner must never learn to suggest one.
    """
    validation = Validation(validation)
    if not space.exists(action_type, style):
        raise UnknownAction(f"there is no {{{action_type}, {style}}} pairing")
    task = space.is_task(action_type)
    if validation is Validation.NOT_NOW:
        if task:
            raise UnknownAction("task actions keep time: 'not now' applies to suggestions only")
        return [TrainingExample(ACTION_TYPE, WAIT, reward(validation), state)]
    r = reward(validation)
    examples = [TrainingExample(STYLE, style, r, state)]
    if not task:
        examples.append(TrainingExample(ACTION_TYPE, action_type, r, state))
    return examples


def quiet_example(state: tuple[float, ...]) -> TrainingExample:
    """The training example a sampled quiet tick gives: `quiet`, reward 0, action-type learner."""
    return TrainingExample(ACTION_TYPE, QUIET, 0, state)
