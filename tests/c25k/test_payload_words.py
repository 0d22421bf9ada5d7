"""The why in the instructor's words goes with what became of a suggestion and with what the
robot did (`decision.words`, `action_executed.words`; docs/protocol.md): in autonomous mode no
card shows it, and the tablet's list of what the robot did had only the action to go on."""

from __future__ import annotations

from app.behaviour.dialogues import Utterance
from app.behaviour.manager import Performance
from app.moderation.moderator import Candidate, Origin, Resolution
from app.scenarios.c25k import payloads

WORDS = "Keep the pace. You chose a cue about pace of any kind twice in moments like this."
STATE = (0.5,) * 20


def candidate(origin: Origin, words: str | None) -> Candidate:
    return Candidate("performance", "positive", "maintain", origin, STATE, "...", words=words)


class TestTheWordsTravelWithTheAction:
    def test_an_autonomous_action_carries_the_learners_words(self) -> None:
        c = candidate(Origin.LEARNER, WORDS)
        plan = Performance(Utterance("Keep it just like that.", 2), (("say", "..."),), 2.0)
        executed = payloads.executed(c, None, plan, eye_colour="green", dialogue="maintain")
        decided = payloads.decision(
            Resolution(c, None, execute=True, outcome="autonomous"), None, trained=False
        )
        assert executed["words"] == WORDS and decided["words"] == WORDS
        assert executed["utterance"] == "Keep it just like that."

    def test_an_initiated_action_has_none(self) -> None:
        c = candidate(Origin.INSTRUCTOR, None)
        plan = Performance(None, (), 0.0)
        executed = payloads.executed(c, None, plan, eye_colour="green", dialogue="maintain")
        assert executed["words"] is None
