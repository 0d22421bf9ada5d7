"""A learner that learns *when* as well as *what* (issue 16): two stages over one memory.

Algorithm 3 suggests at nearly every tick because nothing tells it what the instructor chose
not to do, and its 20 equal features cannot see a timing window 0.15 wide. This learner keeps
every instance (state, label, reward) and asks two questions of them, each in its own learned
metric:

1. *When*: P(the instructor acts | state), a weighted vote of the `K_WHEN` nearest stored
   moments. Moments the instructor acted in (an action initiated or accepted, weight 1; passively
   accepted, 1/2) vote for acting; quiet supervised ticks (label `quiet`, sampled by the session,
   weight 1) and "not now" (`wait`, weight 2: the instructor said so) vote against. A refused
   suggestion says nothing about *when* (the instructor wanted something else, or nothing).
   Act only if P > `ACT_THRESHOLD`. A learner given no quiet or "not now" evidence at all (the
   style learner) has no *when* and always answers *what*.
2. *What*: the `K_WHAT` nearest action instances vote for their label with their reward (+1
   initiated or accepted, +1/4 passive, −1 refused); the best label with a positive vote wins.

The metrics: a feature's weight is its mutual information with the class (act or not for
*when*, the label for *what*, `app.learning.relevance`), learned from the instructor's own
choices, so the timing window in `action_progress` and the time since the last action come to
dominate *when* and the traits that tell people apart come into *what*. Distances are
d(x, q) = Σᵢ wᵢ dᵢ with dᵢ = (xᵢ − qᵢ)², 0 when both are missing and `MISSING_GAP` when only one
is (no PRE answer yet is evidence). Written with numpy rather than river or scikit-learn: both
stages are a few matrix-vector products over preallocated arrays, the relevance is a count
table, and both forget an instance exactly, which an SGD model cannot (undo).

Pure and deterministic: no randomness; ties go to the instance stored first; the same
instances in the same order give the same learner, and `forget_last` gives back exactly the
learner that never had that instance.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.learning.knn import WAIT, Evidence, Explanation, as_state
from app.learning.relevance import Relevance, bins
from app.learning.rewards import QUIET

FloatArray = NDArray[np.float64]
K_WHEN = 15  # nearest moments an explanation counts (actions, quiet, not now)
NEAR = 3  # moments per class whose mean distance decides *when*: one alone would be noise
K_WHAT = 7  # instances voting on *what*
# Above an even reading: a little late still meets the instructor's moment, early pre-empts it.
ACT_THRESHOLD = 0.6
WHAT_THRESHOLD = 0.0  # a label needs more reward than refusal among its nearest instances
MISSING_GAP = 1.0  # d for a feature missing on one side only: as far apart as values get
# The classes of *when*: doing nothing, and each label acted on (ACTED + its index), so a
# feature that marks one kind of moment (no PRE answer yet: time to ask) counts even where it
# says little about acting in general.
STILL, ACTED = 0, 1
# Dyadic weights keep the relevance counts exact under add then forget.
WHEN_WEIGHT = {QUIET: 1.0, WAIT: 2.0}
ACT_WEIGHT = {1.0: 1.0, 0.0: 0.5}  # by reward; refused (−1) moments do not vote on *when*
WHAT_VOTE = {1.0: 1.0, 0.0: 0.25, -1.0: -1.0}
INITIAL_CAPACITY = 64


@dataclass(frozen=True, slots=True)
class TimingExplanation(Explanation):
    """Algorithm 3's explanation plus the evidence for *when*."""

    p_act: float = 1.0  # the share of the nearest moments' weight that voted for acting
    moments: tuple[int, int, int] = (0, 0, 0)  # nearest moments: actions, quiet ticks, not-nows
    acted_at: tuple[float, ...] = ()  # mean state of the nearest moments the instructor acted in
    when_weights: tuple[float, ...] = ()  # the learned *when* weight of each feature
    has_when: bool = False
    act_threshold: float = ACT_THRESHOLD  # act when p_act is above this


class TimingLearner:
    """*When* from action moments against quiet ticks and not-nows; *what* from the actions."""

    name = "timing"
    samples_quiet = True  # the session should store quiet ticks for it (`quiet` instances)

    def __init__(self, n_features: int) -> None:
        if n_features < 1:
            raise ValueError("a learner needs at least one feature")
        self.n_features = n_features
        self._size = 0
        self._x = np.zeros((INITIAL_CAPACITY, n_features))  # a missing feature is 0
        # [x², x, present] side by side: every distance, in every metric, is one product.
        self._z = np.zeros((INITIAL_CAPACITY, 3 * n_features), dtype=np.float32)
        self._label = np.zeros(INITIAL_CAPACITY, dtype=np.intp)
        self._reward = np.zeros(INITIAL_CAPACITY)
        self._vote = np.zeros(INITIAL_CAPACITY)  # weight in the *when* vote (0: none)
        self._still = np.zeros(INITIAL_CAPACITY, dtype=bool)  # quiet tick or "not now"
        self._quiet = np.zeros(INITIAL_CAPACITY, dtype=bool)
        self._context = np.full(INITIAL_CAPACITY, -1, dtype=np.intp)  # index in `_contexts`
        self._contexts: list[str] = []
        self._labels: list[str] = []  # in order of first instance
        self._rows: dict[str, _Rows] = {}  # each label's rows, in storage order
        self._groups = {True: _Rows(), False: _Rows()}  # still or not: see `_group`
        self._counts: dict[str, int] = {}
        self._when = Relevance(n_features)
        self._what = Relevance(n_features)  # classes: the labels, in `_labels` order

    @property
    def threshold(self) -> float:
        return ACT_THRESHOLD

    @property
    def labels(self) -> list[str]:
        return list(self._labels)

    def __len__(self) -> int:
        return self._size

    def _arrays(self) -> tuple[NDArray[np.generic], ...]:
        return (
            *(self._x, self._z, self._label, self._reward),
            *(self._vote, self._still, self._quiet, self._context),
        )

    @property
    def nbytes(self) -> int:
        return sum(a.nbytes for a in self._arrays())

    @property
    def has_when(self) -> bool:
        """Whether any quiet tick or "not now" was given: without one there is no *when*."""
        return any(label in self._rows for label in WHEN_WEIGHT)

    # -- memory ---------------------------------------------------------------------------------

    def _grow(self) -> None:
        capacity = 2 * len(self._reward)

        def grown(a: NDArray[np.generic]) -> NDArray[np.generic]:
            b = np.zeros((capacity, *a.shape[1:]), dtype=a.dtype)
            b[: self._size] = a[: self._size]
            return b

        (
            self._x,
            self._z,
            self._label,
            self._reward,
            self._vote,
            self._still,
            self._quiet,
            self._context,
        ) = (grown(a) for a in self._arrays())  # type: ignore[assignment]

    def _tally(self, label: str, reward: float, b: NDArray[np.intp], sign: float) -> None:
        """Add (sign 1) or take back (sign −1) an instance's counts in both relevances."""
        if label in WHEN_WEIGHT:
            self._when.add(b, STILL, sign * WHEN_WEIGHT[label])
        elif reward in ACT_WEIGHT:
            index = self._labels.index(label)
            self._when.add(b, ACTED + index, sign * ACT_WEIGHT[reward])
            self._what.add(b, index, sign * ACT_WEIGHT[reward])

    def _what_labels(self) -> list[str]:
        return [label for label in self._labels if label not in WHEN_WEIGHT]

    def add(
        self,
        state: Sequence[float] | FloatArray,
        label: str,
        reward: float,
        *,
        context: str | None = None,
    ) -> None:
        """Store one instance and count it into the relevances: O(features), no search.

        `context`: what else was chosen with it (for a style: the action type it styled); a
        *what* vote asked in that context counts the instances given in it."""
        x, present = as_state(state, self.n_features)
        r = _checked_reward(reward)
        if label not in self._counts:
            self._labels.append(label)
            self._counts[label] = 0
            self._rows[label] = _Rows()
        if self._size == len(self._reward):
            self._grow()
        i = self._size
        self._x[i] = x
        f = self.n_features
        self._z[i, :f], self._z[i, f : 2 * f], self._z[i, 2 * f :] = x * x, x, present
        self._label[i], self._reward[i] = self._labels.index(label), r
        self._vote[i] = WHEN_WEIGHT.get(label, ACT_WEIGHT.get(r, 0.0))
        self._still[i], self._quiet[i] = label in WHEN_WEIGHT, label == QUIET
        if context is not None and context not in self._contexts:
            self._contexts.append(context)
        self._context[i] = -1 if context is None else self._contexts.index(context)
        self._rows[label].append(i)
        self._groups[label in WHEN_WEIGHT].append(i)
        self._size += 1
        self._counts[label] += 1
        self._tally(label, r, bins(x, present), 1.0)

    def forget_last(self, label: str) -> bool:
        """Take back the newest instance of `label` exactly; False if there is none."""
        if not self._counts.get(label):
            return False
        index = self._labels.index(label)
        n = self._size
        row = self._rows[label].pop()
        x, present = self._x[row].copy(), self._z[row, 2 * self.n_features :].astype(bool)
        r = float(self._reward[row])
        self._tally(label, r, bins(x, present), -1.0)
        for a in self._arrays():
            a[row : n - 1] = a[row + 1 : n]
        self._size = n - 1
        self._groups[label in WHEN_WEIGHT].remove(row)
        for rows in (*self._rows.values(), *self._groups.values()):
            rows.shift_after(row)
        self._counts[label] -= 1
        if self._counts[label] == 0:  # its only instance: the label goes, as if never seen
            del self._counts[label]
            del self._rows[label]
            self._labels.pop(index)
            labels = self._label[: self._size]
            labels[labels > index] -= 1
            self._what.drop_class(index)  # its counts are exactly zero again
            self._when.drop_class(ACTED + index)
        return True

    # -- asking ---------------------------------------------------------------------------------

    def _distances(
        self,
        x: FloatArray,
        present: NDArray[np.bool_],
        *metrics: FloatArray,
        rows: NDArray[np.intp] | None = None,
    ) -> NDArray[np.float32]:
        """d to every stored instance (or to `rows` only, in that order) in each metric
        (columns); see the module doc.

        Σᵢ wᵢ [mᵢ qᵢ' (xᵢ − qᵢ)² + c (mᵢ + qᵢ' − 2 mᵢ qᵢ')] with m, q' the present masks, as
        one product of [x², x, m] with a coefficient per metric, plus a constant.
        """
        mq = present.astype(np.float64)
        c = MISSING_GAP
        coef, const = [], []
        for w in metrics:
            a = w * mq
            coef.append(np.concatenate([a, -2.0 * a * x, a * x * x + c * w - 2.0 * c * a]))
            const.append(c * float(mq @ w))
        matrix = np.array(coef, dtype=np.float32).T
        d = (self._z[: self._size] if rows is None else self._z[rows]) @ matrix
        d += np.array(const, dtype=np.float32)
        return d

    def distances(
        self, state: Sequence[float] | FloatArray, weights: Sequence[float] | FloatArray
    ) -> FloatArray:
        """d from `state` to every stored instance, in storage order, in the metric `weights`."""
        x, present = as_state(state, self.n_features)
        return self._distances(x, present, np.asarray(weights, dtype=np.float64))[:, 0].astype(
            np.float64
        )

    def relevance(self) -> tuple[FloatArray, FloatArray]:
        """The learned feature weights: for *when* and for *what*."""
        return self._when.weights(), self._what.weights()

    def _nearest(self, d: NDArray[np.floating], rows: NDArray[np.intp], k: int) -> NDArray[np.intp]:
        """The k nearest of `rows`, by distance then storage order (a stable tie rule)."""
        if len(rows) > k:
            kth = np.partition(d[rows], k - 1)[k - 1]
            rows = rows[d[rows] <= kth]
        order = np.lexsort((rows, d[rows]))
        return np.asarray(rows[order][:k], dtype=np.intp)

    def _group(self, still: bool) -> NDArray[np.intp]:
        """The rows of the quiet ticks and not-nows (`still`), or of the rest, in storage order."""
        return self._groups[still].view()

    def _when_vote(
        self, d: NDArray[np.float32]
    ) -> tuple[float, dict[str, float], tuple[int, int, int], dict[str, NDArray[np.intp]]]:
        """Two readings of *when*. The vote: of the `K_WHEN` nearest moments, the share of vote
        weight that acted. Per label acted on: d_still / (d_label + d_still), each the mean
        effective distance of its `NEAR` nearest moments (distance / vote weight: a "not now"
        counts as if twice as close); above 1/2, this state is nearer where the instructor did
        that than where it did nothing. Class by class, not by a head count, so that a rare
        moment (asking "how are you feeling?" once a session) is not outvoted by the quiet
        ticks around it.
        """
        vote = self._vote[: self._size]
        still_rows = self._group(True)
        d_still, _ = _mean_nearest(d[still_rows] / vote[still_rows], still_rows)
        scores: dict[str, float] = {}
        near: dict[str, NDArray[np.intp]] = {}
        for label in self._what_labels():
            rows = self._rows[label].view()
            rows = rows[vote[rows] > 0]  # refused moments say nothing about *when*
            if not len(rows):
                continue
            d_label, nearest = _mean_nearest(d[rows] / vote[rows], rows)
            total = d_label + d_still
            scores[label] = 0.5 if total == 0 else d_still / total
            near[label] = nearest
        voters = np.flatnonzero(vote > 0)
        rows = self._nearest(d, voters, K_WHEN)
        still = self._still[rows]
        acted = rows[~still]
        total = float(vote[rows].sum())
        p = float(vote[acted].sum()) / total if total > 0 else 0.0
        quiet = int(self._quiet[rows].sum())
        return p, scores, (len(acted), quiet, len(rows) - len(acted) - quiet), near

    def _what_vote(
        self, d: NDArray[np.float32], context: str | None
    ) -> tuple[dict[str, float], list[Evidence]]:
        eligible = self._group(False)
        if context in self._contexts:
            given = eligible[self._context[eligible] == self._contexts.index(context)]
            eligible = given if len(given) else eligible
        rows = self._nearest(d, eligible, K_WHAT)
        scores = dict.fromkeys(self._what_labels(), 0.0)
        evidence: dict[str, Evidence] = {}
        for i in rows.tolist():
            label, r = self._labels[self._label[i]], float(self._reward[i])
            scores[label] += WHAT_VOTE[r] / K_WHAT
            if label not in evidence:  # the nearest of its label
                sim = 1.0 - float(d[i])
                evidence[label] = Evidence(label, i, sim, r, sim * r)
        return scores, list(evidence.values())

    def explain(
        self, state: Sequence[float] | FloatArray, *, context: str | None = None
    ) -> TimingExplanation:
        """The suggestion, *what* scores per label, and the *when* vote behind it."""
        x, present = as_state(state, self.n_features)
        if not self._what_labels():
            return TimingExplanation(None, None, WHAT_THRESHOLD, {})
        has_when = self.has_when
        metrics = (
            (self._what.weights(), self._when.weights()) if has_when else (self._what.weights(),)
        )
        d = self._distances(x, present, *metrics)
        scores, evidence = self._what_vote(d[:, 0], context)
        best = max(scores, key=lambda label: scores[label])  # first of equals: stored first
        chosen = best if scores[best] > WHAT_THRESHOLD else None
        if not has_when:
            return TimingExplanation(chosen, best, WHAT_THRESHOLD, scores, tuple(evidence))
        vote, when, moments, near = self._when_vote(d[:, 1])
        if vote > ACT_THRESHOLD:  # the nearest moments mostly acted: any label may act
            when = {label: max(when.get(label, 0.0), vote) for label in scores}
        due = [label for label in scores if when.get(label, 0.0) > ACT_THRESHOLD]
        # *What* among the labels whose moment it is; first of equals: stored first.
        pick = max(due, key=lambda label: scores[label]) if due else None
        chosen = pick if pick is not None and scores[pick] > WHAT_THRESHOLD else None
        shown = chosen or max(when, key=lambda label: when[label], default=None)
        acted_at: tuple[float, ...] = ()
        if shown is not None and shown in near:
            acted_at = tuple(float(v) for v in self._x[near[shown]].mean(axis=0))
        return TimingExplanation(
            chosen,
            best,
            WHAT_THRESHOLD,
            scores,
            tuple(evidence),
            p_act=0.0 if shown is None else when.get(shown, 0.0),
            moments=moments,
            acted_at=acted_at,
            when_weights=tuple(float(v) for v in self._when.weights()),
            has_when=True,
            act_threshold=ACT_THRESHOLD,
        )

    def expected_rewards(self, state: Sequence[float] | FloatArray) -> dict[str, float]:
        """Per action label: its *what* vote; `wait`: the *when* vote against acting."""
        why = self.explain(state)
        scores = dict(why.scores)
        if why.has_when:
            scores[WAIT] = 1.0 - why.p_act
        return scores

    def suggest(self, state: Sequence[float] | FloatArray) -> str | None:
        return self.explain(state).suggestion


def _mean_nearest(
    e: NDArray[np.floating], rows: NDArray[np.intp]
) -> tuple[float, NDArray[np.intp]]:
    """Mean of the `NEAR` smallest `e` (one per row of `rows`) and those rows; inf if none."""
    if not len(rows):
        return math.inf, rows
    if len(rows) > NEAR:
        pick = np.argpartition(e, NEAR - 1)[:NEAR]
        e, rows = e[pick], rows[pick]
    return float(np.sort(e.astype(np.float64)).mean()), rows


class _Rows:
    """One label's rows in storage order: a capacity-doubling int array."""

    __slots__ = ("_a", "_n")

    def __init__(self) -> None:
        self._a = np.zeros(16, dtype=np.intp)
        self._n = 0

    def append(self, row: int) -> None:
        if self._n == len(self._a):
            self._a = np.concatenate([self._a, np.zeros_like(self._a)])
        self._a[self._n] = row
        self._n += 1

    def remove(self, row: int) -> None:
        """Take out one row (present once)."""
        a = self._a[: self._n]
        at = int(np.searchsorted(a, row))
        a[at:-1] = a[at + 1 :].copy()
        self._n -= 1

    def pop(self) -> int:
        self._n -= 1
        return int(self._a[self._n])

    def shift_after(self, row: int) -> None:
        """A row before these was taken out: those after it move up one."""
        a = self._a[: self._n]
        a[a > row] -= 1

    def view(self) -> NDArray[np.intp]:
        return self._a[: self._n]


def _checked_reward(reward: float) -> float:
    value = float(reward)
    if value not in (-1.0, 0.0, 1.0):
        if not math.isfinite(value):
            raise ValueError(f"a reward is finite, not {reward!r}")
        raise ValueError(f"a reward is −1, 0 or +1 (Algorithm 1), not {reward!r}")
    return value
