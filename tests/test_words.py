"""Issue 23, item 4: the card says why in the instructor's words; the learner's line stays one
tap away."""

from __future__ import annotations

from app.learning.actions import Action
from app.learning.dual import Decision
from app.learning.knn import Evidence, Explanation
from app.scenarios.c25k import words


def decision(*, similarity: float, reward: float) -> Decision:
    style = Explanation("sympathetic", "sympathetic", 0.8, {"sympathetic": similarity})
    evidence = (Evidence("performance", 11, similarity, reward, similarity * reward),)
    action = Explanation("performance", "performance", 0.8, {"performance": similarity}, evidence)
    chosen = Action("speed_down", "performance", "sympathetic")
    return Decision("sympathetic", "performance", chosen, "style: ... action: ...", style, action)


def test_what_was_chosen_how_alike_and_this_moment() -> None:
    said = words.why(
        decision(similarity=0.92, reward=1), name="Jo", kind="run", into_s=40, heart_rate=151.6
    )
    assert said == (
        "You chose speed down in a moment 92 % like this one. Now Jo: 0:40 into a run, 152 bpm."
    )


def test_no_heart_rate_is_left_out_and_the_warm_up_is_named() -> None:
    said = words.why(
        decision(similarity=0.85, reward=1), name="Sam", kind="warmup", into_s=125, heart_rate=None
    )
    assert said is not None and said.endswith("Now Sam: 2:05 into the warm-up.")


def test_nothing_to_say_without_an_action() -> None:
    d = decision(similarity=0.9, reward=1)
    none = Decision(d.style, None, None, d.reason, d.style_why, d.action_why)
    assert words.why(none, name="Jo", kind="run", into_s=1, heart_rate=None) is None
