"""Algorithm 1: rewards per answer and the training examples a validated action gives."""

from __future__ import annotations

import pytest

from app.learning.actions import UnknownAction
from app.learning.knn import WAIT
from app.learning.rewards import (
    ACTION_TYPE,
    STYLE,
    TrainingExample,
    Validation,
    reward,
    training_examples,
)
from app.scenarios.c25k.actions import C25K_ACTIONS

STATE = (0.5,) * 20


class TestRewards:
    @pytest.mark.parametrize(
        ("validation", "expected"),
        [
            (Validation.EXPERT_INITIATED, 1),
            (Validation.ACCEPTED, 1),
            (Validation.PASSIVE_ACCEPTED, 0),
            (Validation.REFUSED, -1),
        ],
    )
    def test_algorithm_1(self, validation, expected):
        assert reward(validation) == expected


class TestTrainingExamples:
    @pytest.mark.parametrize(
        ("validation", "r"),
        [("expert_initiated", 1), ("accepted", 1), ("passive_accepted", 0), ("refused", -1)],
    )
    def test_a_social_action_trains_both_learners_with_the_same_reward(self, validation, r):
        examples = training_examples(
            C25K_ACTIONS,
            action_type="performance",
            style="challenging",
            state=STATE,
            validation=Validation(validation),
        )
        assert examples == [
            TrainingExample(STYLE, "challenging", r, STATE),
            TrainingExample(ACTION_TYPE, "performance", r, STATE),
        ]

    def test_not_now_stores_wait_with_plus_one_for_the_action_type_learner(self):
        examples = training_examples(
            C25K_ACTIONS,
            action_type="social",
            style="positive",
            state=STATE,
            validation=Validation.NOT_NOW,
        )
        assert examples == [TrainingExample(ACTION_TYPE, WAIT, 1, STATE)]

    def test_a_task_action_trains_the_style_learner_only(self):
        examples = training_examples(
            C25K_ACTIONS,
            action_type="run",
            style="sympathetic",
            state=STATE,
            validation=Validation.ACCEPTED,
        )
        assert examples == [TrainingExample(STYLE, "sympathetic", 1, STATE)]

    def test_not_now_cannot_delay_a_task_action(self):
        with pytest.raises(UnknownAction, match="task actions keep time"):
            training_examples(
                C25K_ACTIONS,
                action_type="walk",
                style="neutral",
                state=STATE,
                validation=Validation.NOT_NOW,
            )

    def test_a_pairing_that_does_not_exist_is_refused(self):
        with pytest.raises(UnknownAction, match=r"no \{social, neutral\} pairing"):
            training_examples(
                C25K_ACTIONS,
                action_type="social",
                style="neutral",
                state=STATE,
                validation=Validation.ACCEPTED,
            )
