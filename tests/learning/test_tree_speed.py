"""The tree learner's 2 Hz path made fast (issue 32 item 6) gives exactly what it gave before.

`reference_explain`, `reference_gap` and `reference_acts_anywhere` are the code of commit
43614ac, kept here verbatim but for reading the learner's arrays: numpy's path walk, the gap and
the leaf test recomputed at every call, the path and its feature shares built per state. The
learner now walks plain lists, reads each leaf's path once a fit, keeps the gap, "acts
anywhere" and a leaf's explanation until the next add, forget or refit; every answer must be
equal, float for float.
"""

from __future__ import annotations

import random
from collections.abc import Sequence

import numpy as np
import pytest

from app.learning.knn import WAIT, as_state
from app.learning.rewards import QUIET
from app.learning.splits import Condition, codes
from app.learning.timing import WHAT_THRESHOLD, TimingLearner
from app.learning.tree import (
    ACT_ODDS,
    ACT_SUPPORT,
    GAP_MIN,
    GAP_QUANTILE,
    GAP_RECENT,
    TreeExplanation,
    TreeLearner,
)

LABELS = ("praise", "humour", "time", "check")


def reference_gap(learner: TreeLearner) -> float | None:
    # Since i32learn: over the last GAP_RECENT (+1) actions only; since the third stop of issue
    # 32 the value itself (the 5 % quantile's order statistic), not its bin's lower edge
    n, g = learner._size, learner.gap_feature
    if g is None:
        return None
    own = np.flatnonzero(~learner._still[:n] & (learner._reward[:n] > 0))[-GAP_RECENT:]
    present = [float(learner._x[row, g]) for row in own if learner._b[row, g] > 0]
    if len(present) < GAP_MIN:
        return None
    return sorted(present)[int(GAP_QUANTILE * len(present))]


def reference_acts_anywhere(learner: TreeLearner) -> bool:
    if not learner.has_when:
        return bool(learner._what_labels())
    tree = learner._tree
    leaves = tree.feature < 0
    net = tree.acted[leaves] - tree.refused[leaves]
    total = np.where(net > 0, net, 0.0).sum(axis=1)
    return bool(((total >= ACT_SUPPORT) & (total > ACT_ODDS * tree.still[leaves])).any())


def reference_explain(learner: TreeLearner, state: Sequence[float]) -> object:
    labels = learner._what_labels()
    if not labels or not learner.has_when:
        return TimingLearner.explain(learner, state)
    x, present = as_state(state, learner.n_features)
    tree = learner._tree
    if tree.acted.shape[1] < learner._columns():
        pad = learner._columns() - tree.acted.shape[1]
        tree.acted = np.pad(tree.acted, ((0, 0), (0, pad)))
        tree.refused = np.pad(tree.refused, ((0, 0), (0, pad)))
    b = codes(x, present)
    nodes = tree.path(b)
    leaf = nodes[-1]
    net = tree.acted[leaf] - tree.refused[leaf]
    scores = {label: float(net[learner._labels.index(label)]) for label in labels}
    best = max(labels, key=lambda label: scores[label])
    here = [label for label in labels if scores[label] > 0]
    if len(here) > 1:
        best = learner._nearest_label(x, present, here)
    still = float(tree.still[leaf])
    acted = scores[best]
    total = sum(scores[label] for label in here) if here else acted
    gap = reference_gap(learner)
    g = learner.gap_feature
    soon = gap is not None and g is not None and bool(present[g]) and x[g] < gap
    act = total >= ACT_SUPPORT and total > ACT_ODDS * still and not soon
    chosen = best if act and acted > WHAT_THRESHOLD else None
    path = tuple(
        Condition(
            int(tree.feature[a]),
            int(tree.threshold[a]),
            bool(b[tree.feature[a]] <= tree.threshold[a]),
        )
        for a in nodes[:-1]
    )
    used = np.zeros(learner.n_features)
    for c in path:
        used[c.feature] += 1.0
    quiet = learner._counts.get("quiet", 0)
    return TreeExplanation(
        chosen,
        best,
        WHAT_THRESHOLD,
        scores,
        (),
        p_act=total / (total + still) if total + still > 0 else 0.0,
        moments=(round(acted), quiet, learner._counts.get("wait", 0)),
        acted_at=(),
        when_weights=tuple(float(v) for v in used / max(used.sum(), 1.0)),
        has_when=True,
        act_threshold=ACT_ODDS / (1.0 + ACT_ODDS),
        path=path,
        leaf_acted=acted,
        leaf_still=still,
        gap=gap,
        within_gap=soon,
    )


def state(rng: random.Random, n: int) -> list[float]:
    """A random state: values on and between the bin edges, about one in eight missing."""
    return [
        float("nan")
        if rng.random() < 0.125
        else rng.choice([rng.random(), rng.randint(0, 40) / 40])
        for _ in range(n)
    ]


def instance(rng: random.Random, x: list[float]) -> tuple[str, float]:
    """An instructor's rule of thumb with noise: acts where feature 0 is high and 1 low."""
    if x[0] == x[0] and x[0] > 0.6 and rng.random() < 0.7:
        return rng.choice(LABELS), rng.choice([1.0, 1.0, 1.0, 0.0, -1.0])
    return (WAIT, 1.0) if rng.random() < 0.1 else (QUIET, 0.0)


def same(learner: TreeLearner, queries: list[list[float]]) -> None:
    assert learner.acts_anywhere() == reference_acts_anywhere(learner)
    assert learner.gap() == reference_gap(learner)
    for q in queries:  # twice: the second is the leaf's kept explanation, where one is kept
        assert learner.explain(q) == reference_explain(learner, q)
        assert learner.explain(q) == reference_explain(learner, q)
        assert learner.leaf(q) == learner._tree.path(codes(*as_state(q, learner.n_features)))[-1]


@pytest.mark.parametrize("seed", range(6))
def test_the_fast_path_answers_as_the_reference_through_adds_refits_and_forgets(seed):
    rng = random.Random(seed)
    n = 6
    learner = TreeLearner(n)
    learner.gap_feature = 5
    queries = [state(rng, n) for _ in range(25)]
    for step in range(420):
        x = state(rng, n)
        label, reward = instance(rng, x)
        learner.add(x, label, reward)
        if step % 7 == 0:
            same(learner, queries)
        if step % 29 == 0 and rng.random() < 0.5:
            learner.forget_last(label)  # exact before a refit, refused after: either way, same
            same(learner, queries)
    same(learner, queries)
    assert len(learner._tree.feature) > 3  # a tree with splits was compared, not the root alone


def test_a_cached_gap_follows_the_gap_feature_set_after_it_was_read():
    learner = TreeLearner(2)
    assert learner.gap() is None
    learner.gap_feature = 1
    # Twelve +1 actions at since = 0.5 (code 21): the 5 % quantile falls in code 21, so the gap
    # is its lower edge, 20/40 = 0.5; before GAP_MIN = 10 of them there is none.
    for i in range(12):
        learner.add([0.1, 0.5], "praise", 1.0)
        learner.add([0.9, 0.1], QUIET, 0.0)
        assert learner.gap() == (None if i + 1 < GAP_MIN else 0.5)
    learner.gap_feature = None
    assert learner.gap() is None


def test_one_state_is_read_in_plain_python_as_as_state_and_codes_read_it():
    rng = random.Random(11)
    learner = TreeLearner(8)
    # Edges and the values just below them whose float32 rounding lands on the edge (a bin up).
    tricky = [0.0, 1.0, 0.025, 0.5, 0.975, 0.9999999999, 0.0249999999, 0.74999999999]
    for _ in range(400):
        q = [rng.choice([*tricky, float("nan"), rng.random()]) for _ in range(8)]
        x, present = as_state(q, 8)
        stored, b = learner._read(q)
        assert b == codes(x, present).tolist()
        assert [v if p else None for v, p in zip(stored, present, strict=True)] == [
            float(v) if p else None for v, p in zip(x, present, strict=True)
        ]
        assert [v != v for v in stored] == (~present).tolist()
    assert learner._read(tricky)[1] == [1, 40, 2, 21, 40, 40, 2, 31]


@pytest.mark.parametrize(
    "bad", [[0.5] * 7, [0.5] * 7 + [1.5], [0.5] * 7 + [-0.1], [0.5] * 7 + [float("inf")]]
)
def test_a_state_as_state_refuses_is_refused_with_its_reason(bad):
    learner = TreeLearner(8)
    with pytest.raises(ValueError) as fast:
        learner._read(bad)
    with pytest.raises(ValueError) as reference:
        as_state(bad, 8)
    assert str(fast.value) == str(reference.value)
