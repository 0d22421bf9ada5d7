"""*When* as the instructor's own rules: a classification tree over the binned state (issue 16).

Instructors act by rules of thumb that are conjunctions of ranges: in a run, halfway through,
30 s or more since the last action, for an extrovert. `timing` asks *when* by distance, and a
squared distance cannot draw such edges (at the instructor's own moments, left out one at a
time, its *when* reading is 0.3-0.45 against the 0.6 it needs, on a coach run). A tree draws
exactly those edges, and its path is the explanation in the instructor's words.

The classes are doing nothing (quiet ticks, weight 1; "not now", weight 2) and each action type
acted on (initiated or accepted, 1; passively accepted, 1/2). Each feature is cut into `BINS`
bins plus one for "missing" (no PRE answer yet: ask), placed first, so one threshold also says
"missing or not". A split is the (feature, threshold) with the largest weighted Gini gain; ties
go to the first feature in the schema and the lowest threshold, so the same instances give the
same tree.

Online. Each node keeps the weights of the classes that reached it, so an answer changes the
counts along its path at once and the next tick decides with it (O(depth)). The splits are
refitted from every stored instance when the memory has grown by `REFIT_GROWTH` since the last
fit (at least `REFIT_MIN` instances), so the schedule depends only on the count: a rebuild that
adds the same instances in order refits at the same moments and gives the same tree. An undo
is exact while no refit has happened since the instance came (its path's counts go back);
after one, `forget_last` says so and the caller rebuilds from storage.

The time since the last action is the instructor's learned gap's alone, once there is one (issue
32, finding (b)): the tree no longer splits on that feature, and the still moments sooner after
an action than the gap weigh a tenth (`SOON_WEIGHT`). The learner waits for the gap, then asks
the tree.

Deciding. At the leaf a state reaches, the instructor acted if the weight of the action types
acted there (each acted, less refused, where that is positive) is at least `ACT_SUPPORT` and
above `ACT_ODDS` times the weight of doing nothing. *Which* of them, and which style (the style
learner, among the styles learned for that action type), is Algorithm 3's reading per label
over its nearest instances (`per_label`, app/learning/vote.py), so the suggestions follow the
mix of what the instructor did (issue 32: ten suggestions of praise in a row from an instructor
who had initiated humour, time and "keep it up" four times each), and a refusal turns its
label down in that moment at once.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from app.learning.gap import GAP_MIN, GAP_QUANTILE, GAP_RECENT, SOON_WEIGHT, learned_gap, within_gap
from app.learning.knn import Evidence, as_state
from app.learning.splits import BINS, Condition, Tree, Walk, codes, edge, fit, ranges, thinned
from app.learning.timing import (
    ACT_WEIGHT,
    WHAT_THRESHOLD,
    WHEN_WEIGHT,
    FloatArray,
    TimingExplanation,
    TimingLearner,
)
from app.learning.vote import per_label

__all__ = [
    "GAP_MIN",
    "GAP_QUANTILE",
    "GAP_RECENT",
    "SOON_WEIGHT",
    "Condition",
    "TreeExplanation",
    "TreeLearner",
    "codes",
    "edge",
    "fit",
    "ranges",
]

FIT_QUIET = 8000  # quiet ticks a fit uses at most (thinned evenly, each then weighing more)
REFIT_MIN = 16  # refit after this many new instances at least...
REFIT_GROWTH = 0.1  # ...or 10 % of the memory, whichever is more
# A cold start that helps (issue 32): each of the first actions refits at once, so the next
# moment like it is met (a fresh learner made no suggestion in its first two minutes, waiting
# for 16 instances, most of them quiet ticks). 32 is two or three sessions' actions; a fit is
# 15-25 ms at that size (a coach session's 166-490 instances, 5-12 leaves), after that the
# growth schedule's one in 10 % holds.
EAGER_ACTIONS = 32
ACT_ODDS = 1.0  # acted weight above the weight of doing nothing at the leaf
ACT_SUPPORT = 2.0  # and at least two moments' worth: one moment alone is not a rule (MIN_LEAF)


@dataclass(frozen=True, slots=True)
class TreeExplanation(TimingExplanation):
    """`timing`'s explanation plus the leaf's path and counts."""

    path: tuple[Condition, ...] = ()
    leaf_acted: float = 0.0  # weight of the chosen action type at the leaf
    leaf_still: float = 0.0  # weight of doing nothing there
    gap: float | None = None  # the instructor's learned gap (feature value), if known
    within_gap: bool = False  # this state is sooner than that after the last action


class TreeLearner(TimingLearner):
    """`timing` with *when* (and the action type) from a tree of the instructor's own edges."""

    name = "tree"

    @property
    def threshold(self) -> float:
        """Act where more than this share of the leaf's weight acted."""
        return ACT_ODDS / (1.0 + ACT_ODDS)

    def __init__(self, n_features: int) -> None:
        super().__init__(n_features)
        self._tree = Tree(0)
        self._fitted = 0  # instances the splits were fitted on (all rows below this one)
        self._next_fit = REFIT_MIN
        self._b: NDArray[np.intp] = np.zeros((0, n_features), dtype=np.intp)
        # Per row: a still moment (quiet tick, "not now") sooner after the last action than the
        # learned gap when it was counted. The gap says why nothing was done there, so the tree
        # leaves it out (finding (b) below `gap`).
        self._soon: NDArray[np.bool_] = np.zeros(0, dtype=bool)
        # The feature that says how long since the robot last acted, if the state has one (the
        # dual learner sets it): the instructor's own gap between actions is read off it.
        self.gap_feature: int | None = None
        self._actions = 0  # instances acted on (not quiet, not refused) ever added: eager fits
        # Asked at 2 Hz by every live session of a shared learner, and changed only by an add,
        # a forget or a refit (issue 32 item 6: `acts_anywhere` and `gap` were a third of the
        # decision's time): each is kept until the next change.
        self._acts: bool | None = None
        self._gap_read: tuple[int | None, float | None] | None = None
        # A leaf's explanation, while nothing changed and its path does not depend on the state
        # beyond the leaf and the gap (one label acted there, or none): most ticks of a session
        # stay in one leaf, and each asked again what the last tick was told.
        self._changes = 0
        self._explained: dict[tuple[int, bool], TreeExplanation] = {}
        self._explained_at: tuple[int, int | None] = (0, None)
        self._float32 = struct.Struct(f"{n_features}f")
        self._splits()

    def _changed(self) -> None:
        """An add, a forget or a refit: what was kept until one is read afresh."""
        self._acts = None
        self._changes += 1

    def _splits(self) -> None:
        """After the splits change: walk them afresh (`Walk`)."""
        self._walk = Walk(self._tree, self.n_features)

    def _read(self, state: Sequence[float] | FloatArray) -> tuple[tuple[float, ...], list[int]]:
        """`as_state` and `codes` for one state in plain Python (a dozen numpy calls on 20 values
        were most of a decision): the values as the store rounds them (float32; NaN: missing)
        and their bin codes. A state `as_state` refuses is refused by it, with its reason."""
        x = np.asarray(state, dtype=np.float64)
        values = x.tolist()
        if x.shape != (self.n_features,) or not all(0.0 <= v <= 1.0 for v in values if v == v):
            x, present = as_state(x, self.n_features)  # raises, saying what is wrong
            values = np.where(present, x, math.nan).tolist()
        stored = self._float32.unpack(self._float32.pack(*values))
        return stored, [0 if v != v else min(int(v * BINS), BINS - 1) + 1 for v in stored]

    # -- memory ---------------------------------------------------------------------------------

    def _columns(self) -> int:
        return len(self._labels)

    def _weights_of(self, label: str, reward: float) -> tuple[float, float, float]:
        """(still, acted, refused) weight of one instance."""
        if label in WHEN_WEIGHT:
            return WHEN_WEIGHT[label], 0.0, 0.0
        if reward < 0:
            return 0.0, 0.0, 1.0
        return 0.0, ACT_WEIGHT.get(reward, 0.0), 0.0

    def _count(self, row: int, sign: float) -> None:
        """Add (1) or take back (−1) one stored row's weights along its path."""
        label = self._labels[self._label[row]]
        still, acted, refused = self._weights_of(label, float(self._reward[row]))
        if self._soon[row]:
            still *= SOON_WEIGHT
        tree = self._tree
        width = self._columns()
        if tree.acted.shape[1] < width:
            pad = width - tree.acted.shape[1]
            tree.acted = np.pad(tree.acted, ((0, 0), (0, pad)))
            tree.refused = np.pad(tree.refused, ((0, 0), (0, pad)))
        nodes = tree.path(self._b[row])
        col = int(self._label[row])
        tree.still[nodes] += sign * still
        tree.acted[nodes, col] += sign * acted
        tree.refused[nodes, col] += sign * refused

    def add(
        self,
        state: Sequence[float] | FloatArray,
        label: str,
        reward: float,
        *,
        context: str | None = None,
    ) -> None:
        super().add(state, label, reward, context=context)
        row = self._size - 1
        if len(self._b) < len(self._reward):
            grown = np.zeros((len(self._reward), self.n_features), dtype=np.intp)
            grown[: len(self._b)] = self._b
            self._b = grown
            soon = np.zeros(len(self._reward), dtype=bool)
            soon[: len(self._soon)] = self._soon
            self._soon = soon
        f = self.n_features
        self._b[row] = codes(self._x[row], self._z[row, 2 * f :].astype(bool))
        self._count_gap(row, 1.0)
        self._soon[row] = self._still[row] and bool(self._within_gap(row, row + 1)[0])
        acted = not self._still[row] and self._reward[row] >= 0
        if acted:
            self._actions += 1
        eager = acted and self._actions <= EAGER_ACTIONS
        if self.has_when and (self._size >= self._next_fit or eager):
            self.refit()
        else:
            self._count(row, 1.0)
        self._changed()

    def _moves_gap(self, row: int) -> bool:
        return self.gap_feature is not None and not self._still[row] and self._reward[row] > 0

    def _count_gap(self, row: int, sign: float) -> None:
        if self._moves_gap(row):
            self._gap_read = None  # its last actions changed

    def _within_gap(self, start: int, stop: int) -> NDArray[np.bool_]:
        """Which of the stored rows `start:stop` are still moments sooner after the last action
        than the learned gap (`within_gap`)."""
        g = self.gap_feature
        if g is None:
            return np.zeros(stop - start, dtype=bool)
        return within_gap(
            self._still[start:stop], self._b[start:stop, g], self._x[start:stop, g], self.gap()
        )

    def gap(self) -> float | None:
        """The instructor's gap between actions (`learned_gap`), kept until its actions change."""
        read = self._gap_read
        if read is not None and read[0] == self.gap_feature:
            return read[1]
        gap: float | None = None
        g = self.gap_feature
        if g is not None:
            n = self._size
            own = ~self._still[:n] & (self._reward[:n] > 0)
            gap = learned_gap(own, self._b[:n, g], self._x[:n, g])
        self._gap_read = (g, gap)
        return gap

    def refit(self) -> None:
        """Fit the splits again on the stored instances and count every one at its nodes."""
        n = self._size
        labels = self._label[:n]
        still = self._still[:n]
        quiet = self._quiet[:n]
        vote = self._vote[:n].copy()  # refused instances have no vote: they count at leaves
        b = self._b[:n]
        # Finding (b) (issue 32): *how soon after the last action* is the learned gap's alone.
        # A tree that also split on it kept an edge from its last refit (0.625 where the
        # instructor's drifting gap was 0.6), and two "too soon"s kept the robot silent past
        # the instructor's moment. So the still moments within the gap weigh `SOON_WEIGHT` only
        # (the gap explains them), and the tree splits on every feature but the time since the
        # last action (until a gap is read, after `GAP_MIN` actions, that edge is the tree's).
        self._soon[:n] = self._within_gap(0, n)
        keep, k = thinned(quiet, FIT_QUIET)
        fitting = keep & (vote > 0)
        soon = np.where(self._soon[:n], SOON_WEIGHT, 1.0)
        w = np.where(quiet, vote * k, vote) * soon
        y = np.where(still, 0, labels + 1)
        split_on = b
        if self.gap_feature is not None and self.gap() is not None:  # before one: the tree's
            split_on = b.copy()
            split_on[:, self.gap_feature] = 0  # one code for all: no split can gain on it
        tree = fit(split_on[fitting], y[fitting], w[fitting], self._columns() + 1)
        width = self._columns()
        acted_w = np.where(~still & (self._reward[:n] >= 0), vote, 0.0)
        refused_w = (~still & (self._reward[:n] < 0)).astype(np.float64)
        still_w = np.where(still, vote * soon, 0.0)
        tree.count(b, labels, width, still_w, acted_w, refused_w)
        self._tree = tree
        self._splits()
        self._changed()
        self._fitted = n
        self._next_fit = n + max(REFIT_MIN, math.ceil(REFIT_GROWTH * n))

    def forget_last(self, label: str) -> bool:
        """Exact while no refit has happened since that instance came; else False (rebuild)."""
        rows = self._rows.get(label)
        if rows is None or not self._counts.get(label):
            return False
        row = int(rows.view()[-1])
        if row < self._fitted:
            return False
        n = self._size
        if self._moves_gap(row) and self._still[row + 1 : n].any():
            return False  # the still moments after it were counted with the gap it moved
        self._count(row, -1.0)
        self._count_gap(row, -1.0)
        index = int(self._label[row])
        self._b[row : n - 1] = self._b[row + 1 : n]
        self._soon[row : n - 1] = self._soon[row + 1 : n]
        forgot = super().forget_last(label)
        if forgot and label not in self._counts:  # the label went: its columns go too
            self._tree.acted = np.delete(self._tree.acted, index, axis=1)
            self._tree.refused = np.delete(self._tree.refused, index, axis=1)
        self._changed()
        return forgot

    # -- asking ---------------------------------------------------------------------------------

    def acts_anywhere(self) -> bool:
        """Whether any leaf would act (gap aside): has the instructor shown it a moment yet?"""
        if self._acts is None:
            self._acts = self._acts_anywhere()
        return self._acts

    def _acts_anywhere(self) -> bool:
        if not self.has_when:
            return bool(self._what_labels())
        tree = self._tree
        leaves = tree.feature < 0
        net = tree.acted[leaves] - tree.refused[leaves]
        total = np.where(net > 0, net, 0.0).sum(axis=1)
        return bool(((total >= ACT_SUPPORT) & (total > ACT_ODDS * tree.still[leaves])).any())

    def leaf(self, state: Sequence[float] | FloatArray) -> int:
        """The leaf of the current splits this state reaches: the moment it is to the tree."""
        return self._walk.leaf(self._read(state)[1])

    def _what_vote(
        self, d: NDArray[np.float32], context: str | None
    ) -> tuple[dict[str, float], list[Evidence]]:
        """The style learner's *what* (and `timing`'s path before any *when*): per label."""
        eligible = self._group(False)
        if context in self._contexts:
            given = eligible[self._context[eligible] == self._contexts.index(context)]
            eligible = given if len(given) else eligible
        return self._per_label(d[eligible], eligible)

    def _per_label(
        self, d: NDArray[np.floating], rows: NDArray[np.intp]
    ) -> tuple[dict[str, float], list[Evidence]]:
        """`per_label` over the stored `rows` (d aligned with them), for the *what* labels."""
        return per_label(
            d, rows, self._label[rows], self._reward[rows], self._labels, self._what_labels()
        )

    def _nearest_label(
        self, x: FloatArray, present: NDArray[np.bool_], labels: Sequence[str]
    ) -> str:
        """Of `labels` (each acted at this leaf), the one whose own nearest moments read best."""
        rows = np.sort(np.concatenate([self._rows[label].view() for label in labels]))
        d = self._distances(x, present, self._what.weights(), rows=rows)[:, 0]
        scores, _ = self._per_label(d, rows)
        return max(labels, key=lambda label: scores[label])  # first of equals: stored first

    def explain(
        self, state: Sequence[float] | FloatArray, *, context: str | None = None
    ) -> TimingExplanation:
        labels = self._what_labels()
        if not labels or not self.has_when:
            return super().explain(state, context=context)
        x, b = self._read(state)
        tree = self._tree
        if tree.acted.shape[1] < self._columns():
            pad = self._columns() - tree.acted.shape[1]
            tree.acted = np.pad(tree.acted, ((0, 0), (0, pad)))
            tree.refused = np.pad(tree.refused, ((0, 0), (0, pad)))
        leaf, path, when_weights = self._walk.path(b)
        gap = self.gap()
        g = self.gap_feature
        soon = gap is not None and g is not None and x[g] == x[g] and x[g] < gap
        if self._explained_at != (self._changes, g):
            self._explained, self._explained_at = {}, (self._changes, g)
        known = self._explained.get((leaf, soon))
        if known is not None:
            return known
        net = (tree.acted[leaf] - tree.refused[leaf]).tolist()
        index = {label: i for i, label in enumerate(self._labels)}
        scores = {label: net[index[label]] for label in labels}
        best = max(labels, key=lambda label: scores[label])  # first of equals: stored first
        here = [label for label in labels if scores[label] > 0]  # acted here, net of refusals
        if len(here) > 1:
            best = self._nearest_label(*as_state(state, self.n_features), here)
        still = float(tree.still[leaf])
        acted = scores[best]
        total = sum(scores[label] for label in here) if here else acted
        act = total >= ACT_SUPPORT and total > ACT_ODDS * still and not soon
        chosen = best if act and acted > WHAT_THRESHOLD else None
        quiet = self._counts.get("quiet", 0)
        why = TreeExplanation(
            chosen,
            best,
            WHAT_THRESHOLD,
            scores,
            (),
            p_act=total / (total + still) if total + still > 0 else 0.0,
            moments=(round(acted), quiet, self._counts.get("wait", 0)),
            acted_at=(),
            when_weights=when_weights,
            has_when=True,
            act_threshold=ACT_ODDS / (1.0 + ACT_ODDS),
            path=path,
            leaf_acted=acted,
            leaf_still=still,
            gap=gap,
            within_gap=soon,
        )
        if len(here) <= 1:  # else the nearest moments of this very state chose among them
            self._explained[(leaf, soon)] = why
        return why
