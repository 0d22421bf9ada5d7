"""The "why" in the instructor's words (issues 16 and 23, item 4): the tree's ranges said in
C25K's terms, with how often the instructor chose this there."""

from __future__ import annotations

from app.learning.dual import Decision
from app.learning.knn import Explanation
from app.learning.tree import Condition, TreeExplanation
from app.scenarios.c25k.state import C25K_SCHEMA
from app.scenarios.c25k.words import describe

NAMES = C25K_SCHEMA.names
F = {name: i for i, name in enumerate(NAMES)}


def decision(path, *, acted=14.0, still=0.0, gap=None, action_type="social") -> Decision:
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
    return Decision("challenging", action_type, None, "", style, why)


def test_a_run_halfway_in_after_the_gap():
    path = [
        Condition(F["task_action_type"], 30, below=False),  # ≥ 0.75: a run
        Condition(F["time_since_last_action"], 20, below=False),  # ≥ 0.5: 30 s
        Condition(F["action_progress"], 18, below=False),  # ≥ 0.45
        Condition(F["action_progress"], 24, below=True),  # < 0.6
    ]
    text = describe(decision(path, gap=0.5), NAMES, person="Jo")
    assert text == (
        "Now for Jo: in a run; 30 s or more since the robot last acted; 45-60% into the "
        "segment. In moments like this you chose a social remark 14 times and never let one "
        "pass. You leave about 30 s between actions."
    )


def test_a_missing_answer_and_a_heart_rate():
    path = [
        Condition(F["motivation"], 0, below=True),  # missing
        Condition(F["heart_rate"], 34, below=False),  # ≥ 0.85: 1.7x resting
    ]
    text = describe(decision(path, acted=2, still=1, action_type="check_user"), NAMES, person="Sam")
    assert text == (
        "Now for Sam: not yet said how they feel; heart rate 1.7x resting or more. In moments "
        "like this you chose a check-in twice and let it pass once."
    )


def test_a_walk_or_the_warm_up_and_a_trait():
    path = [
        Condition(F["task_action_type"], 30, below=True),  # < 0.75: warm-up or walk
        Condition(F["extroversion"], 24, below=False),  # ≥ 0.6
    ]
    text = describe(decision(path, acted=5, still=3), NAMES, person="Jo")
    assert text.startswith("Now for Jo: in the warm-up or a walk; extroversion 0.60 or more.")
    assert text.endswith("you chose a social remark 5 times and let it pass 3 times.")


def test_the_card_names_the_first_four_conditions():
    path = [Condition(F[name], 20, below=False) for name in NAMES[:6]]
    text = describe(decision(path), NAMES, person="Jo")
    assert "(and 2 more)." in text
    assert "50% or more through the session" in text


def test_another_learner_gets_a_plain_sentence():
    style = Explanation("positive", "positive", 0.0, {})
    why = Explanation("reward", "reward", 0.0, {})
    text = describe(Decision("positive", "reward", None, "", style, why), NAMES, person="Jo")
    assert text == "The moments you taught that look most like this one had praise."
