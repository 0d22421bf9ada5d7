"""Turn a validated action into robot commands: eye colour, then speech, lean or animation."""

from __future__ import annotations

from dataclasses import dataclass

from app.behaviour.dialogues import PART, Dialogues, Utterance, spoken_duration
from app.learning.actions import ActionSpace
from app.robot.vocabulary import ANIMATE, EYE_COLOUR, LEAN, SAY

# About 150 words a minute, plus a breath: how long the robot is busy speaking.
SECONDS_PER_WORD = 0.4
SPEECH_PAUSE_S = 0.5
LEANS = {"get_closer": "forward", "back_off": "back"}
ANIMATION = "cheer"


@dataclass(frozen=True, slots=True)
class Performance:
    utterance: Utterance | None
    commands: tuple[tuple[str, str], ...]
    speaking_s: float


class BehaviourManager:
    def __init__(self, space: ActionSpace, dialogues: Dialogues) -> None:
        self.space = space
        self.dialogues = dialogues

    def plan(
        self,
        *,
        action: str,
        style: str,
        last_index: int | None,
        name: str,
        avoid: str | None = None,
        duration_s: float | None = None,
        remaining_s: float | None = None,
        segment_kind: str = "run",
    ) -> Performance:
        """The commands for one action; the utterance is the participant's next unheard one,
        never `avoid` (the line they were offered or told last) while there is another."""
        commands: list[tuple[str, str]] = [(EYE_COLOUR, self.space.eye_colour(style))]
        if action in LEANS:
            commands.append((LEAN, LEANS[action]))
            return Performance(None, tuple(commands), 0.0)
        values = {
            "name": name,
            "duration": spoken_duration(duration_s or 0),
            "remaining": spoken_duration(remaining_s or 0),
            "part": PART.get(segment_kind, segment_kind),
        }
        utterance = self.dialogues.next(action, style, last_index=last_index, avoid=avoid, **values)
        if action == "animation":
            commands.append((ANIMATE, ANIMATION))
        commands.append((SAY, utterance.text))
        speaking = len(utterance.text.split()) * SECONDS_PER_WORD + SPEECH_PAUSE_S
        return Performance(utterance, tuple(commands), speaking)
