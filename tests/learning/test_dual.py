"""The dual learner: Table II composition (Algorithm 2), task styles, feature removal, rebuild."""

from __future__ import annotations

import random

import numpy as np
import pytest

from app.learning.dual import DualLearner, StoredInstance
from app.learning.rewards import Validation
from app.scenarios.c25k.actions import C25K_ACTIONS
from app.scenarios.c25k.state import C25K_SCHEMA, FACIAL_FEATURES

STATE = tuple([0.5] * 20)


def learner(**options) -> DualLearner:
    return DualLearner(C25K_ACTIONS, C25K_SCHEMA, **options)


def taught(action_type: str, style: str, *, state=STATE, **options) -> DualLearner:
    dual = learner(**options)
    dual.learn(
        action_type=action_type, style=style, state=state, validation=Validation.EXPERT_INITIATED
    )
    return dual


class TestComposition:
    def test_an_empty_learner_suggests_nothing(self):
        decision = learner().decide(STATE)
        assert (decision.style, decision.action_type, decision.action) == (None, None, None)
        assert "no examples yet" in decision.reason

    def test_both_learners_agreeing_on_a_pairing_compose_the_action(self):
        decision = taught("social", "positive").decide(STATE)
        assert (decision.style, decision.action_type) == ("positive", "social")
        assert decision.action is not None
        assert decision.action.name == "humour"
        assert "threshold 0.80" in decision.reason

    def test_a_pairing_that_does_not_exist_gives_no_suggestion(self):
        dual = learner()
        # Teach the style learner neutral and the action learner social, separately.
        dual.style.add(np.array(STATE), "neutral", 1)
        dual.action_type.add(np.array(STATE), "social", 1)
        decision = dual.decide(STATE)
        assert (decision.style, decision.action_type, decision.action) == (
            "neutral",
            "social",
            None,
        )
        assert "no {social, neutral} pairing" in decision.reason

    def test_without_a_confident_style_there_is_no_suggestion(self):
        dual = taught("social", "positive")
        far = tuple([0.0] * 20)  # Δ = 1 − 20·0.25/20 = 0.75 <= 0.8 for both learners
        assert dual.decide(far).action is None

    def test_sympathetic_social_draws_with_the_given_generator(self):
        dual = taught("social", "sympathetic")
        names = {dual.decide(STATE, rng=random.Random(s)).action.name for s in range(30)}
        assert names == {"sympathise", "challenge"}

    def test_not_now_teaches_wait_so_the_learner_holds_back(self):
        dual = taught("time", "positive")
        assert dual.decide(STATE).action is not None
        dual.learn(action_type="time", style="positive", state=STATE, validation=Validation.NOT_NOW)
        # wait (Δ 1 · +1) now ties time (Δ 1 · +1) at this very state, and a tie is read as
        # "do nothing": the learner holds back here.
        decision = dual.decide(STATE)
        assert (decision.action_type, decision.action) == (None, None)
        assert decision.action_why.best == "wait"


class TestTaskStyle:
    def test_task_actions_take_the_style_learners_suggestion(self):
        dual = taught("run", "challenging")
        assert dual.task_style(STATE, default="neutral") == "challenging"
        assert len(dual.action_type) == 0  # the programme's timing is not learned

    def test_without_a_suggestion_task_actions_keep_the_default(self):
        assert learner().task_style(STATE, default="neutral") == "neutral"


def random_teaching(dual: DualLearner, n: int, seed: int) -> list[StoredInstance]:
    """Teach `dual` n random validated actions; return what would be stored."""
    rng = np.random.default_rng(seed)
    pairs = [p for p in C25K_ACTIONS.pairings if p[0] not in ("run", "walk")]
    answers = list(Validation)
    stored = []
    for _ in range(n):
        state = rng.random(20).tolist()
        if rng.random() < 0.1:
            state[8] = None  # no heart-rate reading yet
        action_type, style = pairs[rng.integers(len(pairs))]
        validation = answers[rng.integers(len(answers))]
        for example in dual.learn(
            action_type=action_type, style=style, state=state, validation=validation
        ):
            stored.append(
                StoredInstance(example.learner, example.label, example.reward, example.state, 1)
            )
    return stored


class TestRebuild:
    @pytest.mark.parametrize("classifier", ["knn", "mlp"])
    def test_a_learner_rebuilt_from_its_instances_is_identical(self, classifier):
        live = learner(classifier=classifier, seed=5)
        stored = random_teaching(live, 400, seed=1)
        rebuilt = DualLearner.rebuild(
            C25K_ACTIONS, C25K_SCHEMA, stored, classifier=classifier, seed=5
        )
        assert rebuilt.style.threshold == live.style.threshold
        assert rebuilt.action_type.threshold == live.action_type.threshold
        for query in np.random.default_rng(2).random((40, 20)).tolist():
            a, b = (
                live.decide(query, rng=random.Random(0)),
                rebuilt.decide(query, rng=random.Random(0)),
            )
            assert (a.style, a.action_type, a.action) == (b.style, b.action_type, b.action)
            assert a.style_why.scores == b.style_why.scores
            assert a.action_why.scores == b.action_why.scores

    def test_rebuilding_without_the_facial_features_learns_on_eighteen(self):
        live = learner()
        stored = random_teaching(live, 300, seed=4)
        schema = C25K_SCHEMA.without(FACIAL_FEATURES)
        rebuilt = DualLearner.rebuild(C25K_ACTIONS, schema, stored)
        assert rebuilt.style.n_features == 18
        # The same as teaching an 18-feature learner directly on the projected states.
        direct = DualLearner(C25K_ACTIONS, schema)
        for instance in stored:
            target = direct.style if instance.learner == "style" else direct.action_type
            target.add(schema.project(instance.state), instance.label, instance.reward)
        assert rebuilt.style.threshold == direct.style.threshold
        assert rebuilt.action_type.threshold == direct.action_type.threshold
        query = [0.3] * 20
        assert rebuilt.decide(query).style_why == direct.decide(query).style_why

    def test_facial_features_stop_mattering_once_switched_off(self):
        # Two instances that differ only in lip pull (feature 10): +1 at 0, −1 at 1.
        smiling = [0.5] * 20
        smiling[10] = 1.0
        neutral_face = [0.5] * 20
        neutral_face[10] = 0.0
        stored = [
            StoredInstance("style", "positive", 1, tuple(neutral_face), 1),
            StoredInstance("style", "positive", -1, tuple(smiling), 1),
        ]
        with_face = DualLearner.rebuild(C25K_ACTIONS, C25K_SCHEMA, stored)
        without = DualLearner.rebuild(C25K_ACTIONS, C25K_SCHEMA.without(FACIAL_FEATURES), stored)
        assert with_face.decide(neutral_face).style == "positive"
        # Without the face both states are the same; the latest (refused) decides.
        assert without.decide(neutral_face).style is None
        assert without.style.expected_rewards(np.full(18, 0.5)) == {"positive": -1.0}

    def test_instances_of_another_schema_version_are_refused(self):
        stored = [StoredInstance("style", "positive", 1, STATE, 2)]
        with pytest.raises(ValueError, match="schema v2"):
            DualLearner.rebuild(C25K_ACTIONS, C25K_SCHEMA, stored)

    def test_an_unknown_classifier_is_refused(self):
        with pytest.raises(ValueError, match="unknown classifier 'svm'"):
            learner(classifier="svm")
