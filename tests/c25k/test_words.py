"""Why a suggestion was made, in the instructor's words (issue 23, item 4; issue 16): for the
tree learner its leaf's conditions in C25K's terms and how often the instructor chose this there;
for the nearest-example learners the closest example; and what this moment is. The learner's
line stays one tap away."""

from __future__ import annotations

from app.learning.actions import Action
from app.learning.dual import Decision
from app.learning.knn import Evidence, Explanation
from app.learning.tree import Condition, TreeExplanation
from app.scenarios.c25k import words
from app.scenarios.c25k.state import C25K_SCHEMA

NAMES = C25K_SCHEMA.names
F = {name: i for i, name in enumerate(NAMES)}
ACTION = Action("challenge", "social", "challenging")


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
        "Speed down. You chose a cue about pace of any kind in a moment 92 % like this one. "
        "Now Jo: 0:40 into a run, 152 bpm."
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


def tree(path, *, acted=14.0, still=0.0, gap=None, action_type="social") -> Decision:
    why = TreeExplanation(
        action_type,
        action_type,
        0.0,
        {action_type: acted},
        path=tuple(path),
        leaf_acted=acted,
        leaf_still=still,
        gap=gap,
        has_when=True,
    )
    style = Explanation("challenging", "challenging", 0.0, {})
    return Decision("challenging", action_type, ACTION, "", style, why)


def say(d: Decision, name: str = "Jo") -> str | None:
    return words.why(d, name=name, kind="run", into_s=40, heart_rate=151.6, features=NAMES)


def test_a_run_halfway_in_after_the_gap() -> None:
    path = [
        Condition(F["task_action_type"], 30, below=False),  # ≥ 0.75: a run
        Condition(F["time_since_last_action"], 20, below=False),  # ≥ 0.5: 30 s
        Condition(F["action_progress"], 18, below=False),  # ≥ 0.45
        Condition(F["action_progress"], 24, below=True),  # < 0.6
    ]
    assert say(tree(path, gap=0.5)) == (
        "A challenge. You chose a social remark of any kind 14 times and never let one pass in "
        "moments like this: in a run; 30 s or more since the robot last acted; 45-60% into the "
        "segment. Now Jo: 0:40 into a run, 152 bpm. You leave about 30 s between actions."
    )


def test_a_missing_answer_and_a_heart_rate() -> None:
    path = [
        Condition(F["motivation"], 0, below=True),  # missing
        Condition(F["heart_rate"], 34, below=False),  # ≥ 0.85: 1.7x resting
    ]
    text = say(tree(path, acted=2, still=1, action_type="check_user"), "Sam")
    assert text == (
        "You chose a check-in twice and let it pass once in moments like this: not yet said how "
        "they feel; heart rate 1.7x resting or more. Now Sam: 0:40 into a run, 152 bpm."
    )


def test_a_walk_or_the_warm_up_and_a_trait() -> None:
    path = [
        Condition(F["task_action_type"], 30, below=True),  # < 0.75: warm-up or walk
        Condition(F["extroversion"], 24, below=False),  # ≥ 0.6
    ]
    text = say(tree(path, acted=5, still=3))
    assert text is not None
    assert text.startswith(
        "A challenge. You chose a social remark of any kind 5 times and let it pass 3 times in "
        "moments like this: in the warm-up or a walk; extroversion 0.60 or more."
    )


def test_the_card_names_the_first_three_conditions() -> None:
    path = [Condition(F[name], 20, below=False) for name in NAMES[:6]]
    text = say(tree(path))
    assert text is not None
    assert (
        "50% or more through the session; 50% or more through the programme (and 3 more)." in text
    )


class TestTheWhyNamesWhatTheRobotWillDo:
    """A cue about pace is keep the pace, speed up or speed down (Table II): the learner counts
    the type, so the card said "You chose a cue about pace 5 times" for all three, and the
    instructor could not tell a "speed up" from a "keep the pace" by its why."""

    PATH = (Condition(F["task_action_type"], 30, below=False),)  # a run

    def pace(self, action: str, style: str) -> str | None:
        d = tree(self.PATH, acted=5, still=1, action_type="performance")
        chosen = Action(action, "performance", style)
        return say(Decision(style, "performance", chosen, "", d.style_why, d.action_why))

    def test_speed_up_and_keep_the_pace_say_which(self) -> None:
        up, keep = self.pace("speed_up", "challenging"), self.pace("maintain", "positive")
        assert up is not None and up.startswith(
            "Speed up. You chose a cue about pace of any kind 5 times and let it pass once in "
            "moments like this: in a run."
        )
        assert keep is not None and keep.startswith("Keep the pace. You chose a cue about pace")
        down = self.pace("speed_down", "sympathetic")
        assert down is not None and down.startswith("Speed down. You chose a cue about pace")

    def test_a_type_of_one_action_is_not_said_twice(self) -> None:
        d = tree(self.PATH, acted=3, action_type="time")
        chosen = Action("time", "time", "positive")
        text = say(Decision("positive", "time", chosen, "", d.style_why, d.action_why))
        assert text is not None and text.startswith("You chose a cue about time 3 times")


def test_a_moment_only_let_pass_is_not_chosen_0_times() -> None:
    """A passive acceptance weighs less than a choice at the leaf: where only they made it act,
    the card said "You chose a cue about pace of any kind 0 times and let it pass once"."""
    path = [Condition(F["task_action_type"], 30, below=False)]
    text = say(tree(path, acted=0.4, still=1, action_type="time"))
    assert text is not None and text.startswith(
        "You never chose a cue about time but let it pass once in moments like this: in a run."
    )
