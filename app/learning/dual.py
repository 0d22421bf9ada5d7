"""The dual learner (paper 000, Section II.C, Algorithm 2): a style and an action-type learner.

Both see the same state. The style learner's suggestion sets the low-level style (eye colour) and
the style of task actions; a social-support suggestion needs both learners to agree on a pairing
that exists in the action space, else there is none.
"""

from __future__ import annotations

import random
from collections import deque
from collections.abc import Collection, Iterable, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np

from app.learning.actions import Action, ActionSpace
from app.learning.features import FeatureSchema
from app.learning.knn import RECENT, WAIT, AdaptedKNN, Explanation
from app.learning.registry import Classifier, make_classifier, samples_quiet
from app.learning.rewards import (
    ACTION_TYPE,
    QUIET,
    STYLE,
    TrainingExample,
    Validation,
    quiet_example,
    training_examples,
)
from app.learning.timing import TimingExplanation, TimingLearner
from app.learning.tree import TreeExplanation, TreeLearner, ranges

WHEN_FEATURES = 2  # the *when* features an explanation names: the two that weigh most

# How long since the robot last acted: the tree learner reads the instructor's gap off it.
GAP_FEATURE = "time_since_last_action"


@dataclass(frozen=True, slots=True)
class StoredInstance:
    """A training instance as persisted: the full state in its schema's layout."""

    learner: str
    label: str
    reward: int
    state: Sequence[float | None]
    feature_schema_version: int


# What a learner was told while a rebuild of it was under way, to tell the rebuilt one too.
JournalEntry = tuple[Literal["learn", "quiet", "forget"], tuple[TrainingExample, ...]]


@dataclass(frozen=True, slots=True)
class Decision:
    style: str | None  # the suggested style, if the style learner is confident
    action_type: str | None  # the suggested social-support action type, if confident
    action: Action | None  # the composed suggestion, when both agree on an existing pairing
    reason: str
    style_why: Explanation
    action_why: Explanation


def _describe(kind: str, why: Explanation) -> str:
    if why.best is None:
        return f"{kind}: no examples yet"
    score = why.scores[why.best]
    verdict = ">" if score > why.threshold else "<="
    text = f"{kind}: {why.best} scores {score:.2f} {verdict} threshold {why.threshold:.2f}"
    closest = next((e for e in why.evidence if e.label == why.best), None)
    if closest is not None:
        text += f" (closest example #{closest.instance}: similarity {closest.similarity:.2f}, "
        text += f"reward {closest.reward:+.0f})"
    return text


def _describe_when(why: TimingExplanation, names: Sequence[str], state: np.ndarray) -> str:
    """The evidence for *when*: the vote of the nearest moments, and where the instructor acted."""
    if isinstance(why, TreeExplanation):
        verdict = "acts" if why.suggestion is not None else "waits"
        text = f"when: {verdict}: here the instructor acted {why.leaf_acted:g} times "
        text += f"against {why.leaf_still:g} quiet"
        where = ranges(why.path, names)
        text += f" ({', '.join(where)})" if where else ""
        if why.gap is not None:
            text += f"; gap {why.gap:.3f}" + (" not yet passed" if why.within_gap else " passed")
        return text
    acted, quiet, not_now = why.moments
    verdict = ">" if why.p_act > why.act_threshold else "<="
    text = f"when: acts {why.p_act:.2f} {verdict} {why.act_threshold:.2f} ({acted} of the nearest "
    text += f"{sum(why.moments)} moments were actions, {quiet} quiet, {not_now} not now)"
    if why.acted_at and why.when_weights:
        top = np.argsort(-np.asarray(why.when_weights), kind="stable")[:WHEN_FEATURES]
        parts = []
        for i in top.tolist():
            now = "missing" if np.isnan(state[i]) else f"{state[i]:.2f}"
            parts.append(f"{names[i]} ≈ {why.acted_at[i]:.2f} (now {now})")
        text += "; the instructor acted at " + ", ".join(parts)
    return text


def _same_state(a: Sequence[float | None], b: Sequence[float | None]) -> bool:
    """Equal states, a missing feature (None or NaN) equal to a missing one."""

    def key(v: float | None) -> float | None:
        return None if v is None or v != v else float(v)

    return len(a) == len(b) and all(key(u) == key(v) for u, v in zip(a, b, strict=True))


class DualLearner:
    def __init__(
        self,
        space: ActionSpace,
        schema: FeatureSchema,
        *,
        classifier: str = "knn",
        seed: int = 0,
    ) -> None:
        self.space = space
        self.schema = schema
        self.classifier = classifier
        n = len(schema.active)
        self.style: Classifier = make_classifier(classifier, n_features=n, seed=seed)
        self.action_type: Classifier = make_classifier(classifier, n_features=n, seed=seed + 1)
        if isinstance(self.action_type, TreeLearner) and GAP_FEATURE in schema.active:
            self.action_type.gap_feature = schema.active.index(GAP_FEATURE)
        self._rng = random.Random(seed)
        # The examples given most recently, as objects: an undo takes back exactly these, never
        # another session's newer instance of the same label (the learner is engine-wide).
        self._given: deque[TrainingExample] = deque(maxlen=RECENT)
        self.journal: list[JournalEntry] | None = None

    def _learner(self, name: str) -> Classifier:
        if name == STYLE:
            return self.style
        if name == ACTION_TYPE:
            return self.action_type
        raise ValueError(f"unknown learner {name!r}; known: {STYLE}, {ACTION_TYPE}")

    def decide(
        self,
        state: Sequence[float | None],
        *,
        rng: random.Random | None = None,
        avoid: Collection[tuple[str, str]] = (),
        action_why: Explanation | None = None,
    ) -> Decision:
        """Algorithm 2: a style, an action type and their composition for a full state; never
        an {action type, style} in `avoid` (just turned down here: the next best style of that
        action type, if the style learner has one, else no suggestion). `action_why`: the
        action-type learner's explanation of the state, if the caller has it."""
        x = self.schema.project(state)
        if action_why is None:
            action_why = self.action_type.explain(x)
        if isinstance(self.style, TimingLearner):
            # The style learned for this action type (Table II pairs them), not for any.
            style_why: Explanation = self.style.explain(x, context=action_why.suggestion)
        else:
            style_why = self.style.explain(x)
        style, action_type = style_why.suggestion, action_why.suggestion
        if action_type is not None and isinstance(self.style, TimingLearner):
            style = self._paired_style(action_type, style_why.scores, avoid) or style
        action = None
        turned_down = (action_type, style) in avoid
        if (
            style is not None
            and action_type is not None
            and not turned_down
            and not self.space.is_task(action_type)
        ):
            action = self.space.resolve(action_type, style, rng or self._rng)
        parts = [_describe("style", style_why), _describe("action", action_why)]
        if isinstance(action_why, TimingExplanation) and action_why.has_when:
            parts.append(_describe_when(action_why, self.schema.active, x))
        reason = "; ".join(parts)
        if turned_down:
            reason += f"; {{{action_type}, {style}}} was just turned down here, so no suggestion"
        elif style is not None and action_type is not None and action is None:
            reason += f"; no {{{action_type}, {style}}} pairing, so no suggestion"
        return Decision(style, action_type, action, reason, style_why, action_why)

    def _paired_style(
        self,
        action_type: str,
        scores: dict[str, float],
        avoid: Collection[tuple[str, str]] = (),
    ) -> str | None:
        """The best-voted style that pairs with the action type (the learner's, not Table II's
        first): the *what* votes of the style learner, among the pairings that exist and were
        not just turned down."""
        if self.space.is_task(action_type):
            return None
        paired = [
            s
            for s in scores
            if scores[s] > 0 and self.space.exists(action_type, s) and (action_type, s) not in avoid
        ]
        return max(paired, key=lambda s: scores[s]) if paired else None

    @property
    def answers_at_once(self) -> bool:
        """Whether a session holds this learner's suggestions to the person's recent answers
        (issue 32, `app/learning/answers.py`): the learners that learn *when*. `knn` stays
        exactly Algorithm 3 (its own Δ·r already turns a refused label down where it was
        refused), `mlp` as the paper tried it."""
        return isinstance(self.action_type, TimingLearner)

    def same_moment(self, a: Sequence[float | None], b: Sequence[float | None]) -> bool:
        """Whether two full states are the same moment to the action-type learner: for `tree`
        the same leaf of its current splits; for `timing` (no leaves) any two are."""
        if isinstance(self.action_type, TreeLearner):
            tree = self.action_type
            return tree.leaf(self.schema.project(a)) == tree.leaf(self.schema.project(b))
        return True

    @property
    def needs_examples(self) -> bool:
        """Whether the learner has no moment yet in which it would suggest anything: the
        instructor has to show it first (issue 32: "show me: initiate what you would do").
        For `tree`, no leaf acts; for the others, no action has been taught."""
        if isinstance(self.action_type, TreeLearner):
            return not self.action_type.acts_anywhere()
        return not any(label not in (QUIET, WAIT) for label in self.action_type.labels)

    def gap(self) -> float | None:
        """The instructor's gap between actions as learned (in `time_since_last_action`'s
        units), if the action-type learner reads one and has."""
        return self.action_type.gap() if isinstance(self.action_type, TreeLearner) else None

    @property
    def samples_quiet(self) -> bool:
        """Whether the session should store quiet ticks for this learner (issue 16)."""
        return samples_quiet(self.action_type)

    def learn_quiet(self, state: Sequence[float | None]) -> list[TrainingExample]:
        """A sampled quiet tick: the instructor did nothing here; returns what was added."""
        if not self.samples_quiet:
            return []
        example = quiet_example(tuple(float("nan") if v is None else float(v) for v in state))
        self.action_type.add(self.schema.project(example.state), example.label, example.reward)
        if self.journal is not None:  # a rebuild under way must hear it too
            self.journal.append(("quiet", (example,)))
        return [example]

    def task_style(self, state: Sequence[float | None], *, default: str) -> str:
        """The style to give a task action: the style learner's suggestion, else `default`."""
        suggested = self.style.suggest(self.schema.project(state))
        return default if suggested is None else suggested

    def learn(
        self,
        *,
        action_type: str,
        style: str,
        state: Sequence[float | None],
        validation: Validation,
    ) -> list[TrainingExample]:
        """Algorithm 1: train both learners on a validated action; returns what was added."""
        full = tuple(float("nan") if v is None else float(v) for v in state)
        examples = training_examples(
            self.space, action_type=action_type, style=style, state=full, validation=validation
        )
        self.add_examples(examples)
        return examples

    def add_examples(self, examples: Sequence[TrainingExample]) -> None:
        """Train both learners on one decision's examples (Algorithm 1's output), in order."""
        self._add(examples)
        self._given.extend(examples)
        if self.journal is not None:
            self.journal.append(("learn", tuple(examples)))

    def _add(self, examples: Sequence[TrainingExample]) -> None:
        """Add one decision's examples; a timing style learner hears the action type too."""
        context = next((e.label for e in examples if e.learner == ACTION_TYPE), None)
        for example in examples:
            target = self._learner(example.learner)
            x = self.schema.project(example.state)
            if isinstance(target, TimingLearner) and example.learner == STYLE:
                target.add(x, example.label, example.reward, context=context)
            else:
                target.add(x, example.label, example.reward)

    def forget(self, examples: Sequence[TrainingExample]) -> bool:
        """Take back the newest examples (an undo); False if that cannot be done in place.

        In place only when these very examples are the newest this learner was given and its
        classifiers can take them back; otherwise nothing changes and the caller rebuilds from
        storage (where the undone instances are marked revoked).
        """
        if self.journal is not None:
            self.journal.append(("forget", tuple(examples)))
        k = len(examples)
        newest = list(self._given)[-k:] if k else []
        if len(newest) != k or any(a is not b for a, b in zip(newest, examples, strict=True)):
            return False
        for example in reversed(examples):
            if not self._learner(example.learner).forget_last(example.label):
                return False  # only the first can refuse (a classifier that never takes back)
            self._given.pop()
        return True

    def replay(self, journal: Sequence[JournalEntry]) -> bool:
        """Tell this (rebuilt) learner what its predecessor was told meanwhile; False if a
        forget could not be done in place, so another rebuild is needed."""
        exact = True
        for kind, examples in journal:
            if kind == "learn":
                self.add_examples(examples)
            elif kind == "quiet":
                self.learn_quiet(examples[0].state)
            elif not self.forget(examples):
                exact = False
        return exact

    def _replay(self, instances: Sequence[StoredInstance]) -> None:
        """Add stored instances in order, one decision at a time, as `learn` added them: a style
        instance and the action-type instance stored right after it with the same state and
        reward came from one decision (Algorithm 1 stores the style first)."""
        i = 0
        while i < len(instances):
            first = instances[i]
            if first.feature_schema_version != self.schema.version:
                raise ValueError(
                    f"instance of feature schema v{first.feature_schema_version} cannot "
                    f"rebuild a v{self.schema.version} learner"
                )
            group = [first]
            if first.learner == STYLE and i + 1 < len(instances):
                after = instances[i + 1]
                if (
                    after.learner == ACTION_TYPE
                    and after.label not in (QUIET, WAIT)
                    and after.reward == first.reward
                    and _same_state(after.state, first.state)
                ):
                    group.append(after)
            i += len(group)
            self._add(
                [
                    TrainingExample(
                        g.learner,
                        g.label,
                        g.reward,
                        tuple(float("nan") if v is None else float(v) for v in g.state),
                    )
                    for g in group
                ]
            )

    @classmethod
    def rebuild(
        cls,
        space: ActionSpace,
        schema: FeatureSchema,
        instances: Iterable[StoredInstance],
        *,
        classifier: str = "knn",
        seed: int = 0,
    ) -> DualLearner:
        """The learner that these stored instances, in order, make (threshold included)."""
        learner = cls(space, schema, classifier=classifier, seed=seed)
        if isinstance(learner.style, TimingLearner):
            learner._replay(list(instances))
            return learner
        pending: dict[str, tuple[list[Sequence[float]], list[str], list[float]]] = {
            STYLE: ([], [], []),
            ACTION_TYPE: ([], [], []),
        }
        for instance in instances:
            if instance.feature_schema_version != schema.version:
                raise ValueError(
                    f"instance of feature schema v{instance.feature_schema_version} cannot "
                    f"rebuild a v{schema.version} learner"
                )
            if instance.label == QUIET and not learner.samples_quiet:
                continue  # quiet ticks another learner stored: the paper's learner never had them
            states, labels, rewards = pending[instance.learner]
            states.append(list(schema.project(instance.state)))
            labels.append(instance.label)
            rewards.append(instance.reward)
        for name, (states, labels, rewards) in pending.items():
            target = learner._learner(name)
            if isinstance(target, AdaptedKNN):
                target.extend(
                    np.array(states).reshape(len(states), len(schema.active)), labels, rewards
                )
            else:
                for x, label, r in zip(states, labels, rewards, strict=True):
                    target.add(x, label, r)
        return learner
