"""*When* as odds of a moment against doing nothing, counted per label (issue 16).

`timing` asks *when* by distance: is this state nearer the moments the instructor acted in than
the quiet ticks? A squared distance cannot draw a sharp edge (heart rate at 0.85, halfway
through a run, 30 s since the last action), and 19 other features blur the one that marks the
moment, so at the instructor's own moments it mostly stays quiet (leave-one-out on a coach run:
a *when* score of 0.3-0.45 at true moments, against the 0.6 it needs).

This learner keeps `timing`'s memory, its *what* vote and its style learner, and replaces the
*when* by counted odds. Each feature is cut into `BINS` bins 0.05 wide plus one for "missing";
for every class (doing nothing: quiet ticks and not-nows; each label acted on) we count the
weighted instances in each (feature, bin). The log odds of label L against doing nothing at
state x are

    log (n_L + α) / (n_still + α) + Σ_f log p(b_f | L) / p(b_f | still),
    p(b | c) = (count(c, f, b) + M p(b)) / (n_c + M),
    p(b) = (count(f, b) + α) / (n + α (BINS + 1)) over every class,

naive Bayes over the binned state, each class's bin shares shrunk towards the feature's own
(an m-estimate): a feature whose bins say nothing about the class adds nothing, however few
the label's moments (shrinking towards uniform bins would count every such feature against
a rare label). A product of per-feature ratios behaves like the
conjunction of ranges instructors use: every feature must be where that label's moments were.
A bin neither class has seen says nothing (its term is 0), so a participant the learner has not
met is not taken for a moment by the smoothing alone. The label with the largest odds acts if
they exceed `ACT_ODDS` and the *what* vote does not refuse it (`timing`'s nearest-instance vote,
negative where the instructor refused it here).

Counts are sums of dyadic weights, so `forget_last` is exact and the same instances give the
same learner in any order; a decision is a handful of table lookups (O(labels × features)) plus
`timing`'s *what* vote, so it is faster than `timing`'s two-metric search.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from app.learning.timing import (
    ACT_WEIGHT,
    ACTED,
    STILL,
    WHAT_THRESHOLD,
    WHEN_WEIGHT,
    FloatArray,
    TimingExplanation,
    TimingLearner,
)

BINS = 20  # 0.05 wide: an instructor's edges (0.45, 0.85) fall on them or within 0.025
ALPHA = 0.5  # Jeffreys' smoothing of the class weights and of the pooled bins
M = 2.0  # how many instances' worth of the pooled bins each class's bins start from
# Odds of acting against doing nothing, in the sampled evidence (one idle tick in 20 is kept):
# above 4, the state looks like this label's moments four times more than like quiet.
ACT_ODDS = 4.0
LOG_ACT_ODDS = math.log(ACT_ODDS)
# A label is out where the instructor never did it although, were the bin irrelevant to it,
# it would have been seen there this many times (its weight × the bin's share of quiet ticks):
# the "never within 30 s of the last action" of an instructor's habit, learned, not a cap.
VETO_EXPECTED = float(__import__("os").environ.get("ONSET_VETO", "3"))


def fine_bins(x: FloatArray, present: NDArray[np.bool_]) -> NDArray[np.intp]:
    """The bin of each feature: 0..BINS-1 for a value, BINS when missing."""
    b = np.minimum((np.where(present, x, 0.0) * BINS).astype(np.intp), BINS - 1)
    return np.where(present, b, BINS)


class OnsetTable:
    """Weighted (class, feature, bin) counts and per-class sums of the present values."""

    def __init__(self, n_features: int) -> None:
        self.n_features = n_features
        self.counts = np.zeros((0, n_features, BINS + 1))
        self.sums = np.zeros((0, n_features))  # Σ weight · value, for "acts at ≈ …"
        self.present = np.zeros((0, n_features))  # Σ weight where present

    def _grow(self, cls: int) -> None:
        if cls >= len(self.counts):
            extra = cls + 1 - len(self.counts)
            f = self.n_features
            self.counts = np.concatenate([self.counts, np.zeros((extra, f, BINS + 1))])
            self.sums = np.concatenate([self.sums, np.zeros((extra, f))])
            self.present = np.concatenate([self.present, np.zeros((extra, f))])

    def add(self, x: FloatArray, present: NDArray[np.bool_], cls: int, weight: float) -> None:
        self._grow(cls)
        self.counts[cls, np.arange(self.n_features), fine_bins(x, present)] += weight
        self.sums[cls] += weight * np.where(present, x, 0.0)
        self.present[cls] += weight * present

    def drop_class(self, cls: int) -> None:
        if cls < len(self.counts):
            self.counts = np.delete(self.counts, cls, axis=0)
            self.sums = np.delete(self.sums, cls, axis=0)
            self.present = np.delete(self.present, cls, axis=0)

    def log_odds(
        self, b: NDArray[np.intp], classes: Sequence[int]
    ) -> tuple[FloatArray, FloatArray]:
        """Per class in `classes`: its log odds against STILL at bins `b`, and each feature's
        term (rows: classes, columns: features)."""
        f = np.arange(self.n_features)
        if len(self.counts) <= STILL or not classes:
            return np.zeros(len(classes)), np.zeros((len(classes), self.n_features))
        n = self.counts[:, 0, :].sum(axis=1)  # weight per class
        at = self.counts[:, f, b]  # class × feature: the count in this state's bin
        cls = np.asarray(classes, dtype=np.intp)
        pooled = (at.sum(axis=0) + ALPHA) / (n.sum() + ALPHA * (BINS + 1))
        p_class = (at[cls] + M * pooled) / (n[cls, None] + M)
        p_still = (at[STILL] + M * pooled) / (n[STILL] + M)
        terms = np.log(p_class) - np.log(p_still)[None, :]
        unseen = (at[cls] + at[STILL][None, :]) == 0  # a bin nobody has: no evidence
        terms[unseen] = 0.0
        prior = np.log((n[cls] + ALPHA) / (n[STILL] + ALPHA))
        expected = n[cls, None] * at[STILL][None, :] / max(float(n[STILL]), 1e-12)
        never = (at[cls] == 0) & (expected >= VETO_EXPECTED)
        odds = prior + terms.sum(axis=1)
        odds[never.any(axis=1)] = -np.inf
        return odds, terms

    def mean_state(self, cls: int) -> FloatArray:
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.present[cls] > 0, self.sums[cls] / self.present[cls], np.nan)


class OnsetLearner(TimingLearner):
    """`timing` with *when* from counted odds per label (see the module doc)."""

    name = "onset"

    def __init__(self, n_features: int) -> None:
        super().__init__(n_features)
        self._onset = OnsetTable(n_features)

    def _tally(self, label: str, reward: float, b: NDArray[np.intp], sign: float) -> None:
        super()._tally(label, reward, b, sign)
        x, present = self._pending
        if label in WHEN_WEIGHT:
            self._onset.add(x, present, STILL, sign * WHEN_WEIGHT[label])
        elif reward in ACT_WEIGHT:
            cls = ACTED + self._labels.index(label)
            self._onset.add(x, present, cls, sign * ACT_WEIGHT[reward])

    def add(
        self,
        state: Sequence[float] | FloatArray,
        label: str,
        reward: float,
        *,
        context: str | None = None,
    ) -> None:
        from app.learning.knn import as_state

        self._pending = as_state(state, self.n_features)
        super().add(state, label, reward, context=context)

    def forget_last(self, label: str) -> bool:
        rows = self._rows.get(label)
        if rows is None or not self._counts.get(label):
            return False
        row = int(rows.view()[-1])
        f = self.n_features
        self._pending = (self._x[row].copy(), self._z[row, 2 * f :].astype(bool))
        index = self._labels.index(label)
        forgot = super().forget_last(label)
        if forgot and label not in self._counts:
            self._onset.drop_class(ACTED + index)
        return forgot

    def explain(
        self, state: Sequence[float] | FloatArray, *, context: str | None = None
    ) -> TimingExplanation:
        from app.learning.knn import as_state

        x, present = as_state(state, self.n_features)
        labels = self._what_labels()
        if not labels:
            return TimingExplanation(None, None, WHAT_THRESHOLD, {})
        if not self.has_when:
            return super().explain(state, context=context)
        d = self._distances(x, present, self._what.weights())
        scores, evidence = self._what_vote(d[:, 0], context)
        best = max(scores, key=lambda label: scores[label])
        classes = [ACTED + self._labels.index(label) for label in labels]
        odds, terms = self._onset.log_odds(fine_bins(x, present), classes)
        # The most likely moment among the labels the nearest instances do not refuse here.
        allowed = [i for i, label in enumerate(labels) if scores[label] >= WHAT_THRESHOLD]
        top = max(allowed, key=lambda i: (odds[i], scores[labels[i]]), default=None)
        chosen = labels[top] if top is not None and odds[top] > LOG_ACT_ODDS else None
        shown = top if top is not None else int(np.argmax(odds))
        p_act = 0.0 if odds[shown] == -np.inf else 1.0 / (1.0 + math.exp(-float(odds[shown])))
        relevance = np.abs(terms[shown])
        weights = relevance / relevance.sum() if relevance.sum() > 0 else relevance
        cls = classes[shown]
        n = self._onset.counts[:, 0, :].sum(axis=1)
        wait = float(self._onset.counts[STILL, 0, :].sum()) if len(n) else 0.0
        quiet = self._counts.get("quiet", 0)
        return TimingExplanation(
            chosen,
            best,
            WHAT_THRESHOLD,
            scores,
            tuple(evidence),
            p_act=p_act,
            moments=(self._counts.get(labels[shown], 0), quiet, max(int(wait) - quiet, 0) // 2),
            acted_at=tuple(float(v) for v in self._onset.mean_state(cls)),
            when_weights=tuple(float(v) for v in weights),
            has_when=True,
            act_threshold=ACT_ODDS / (1.0 + ACT_ODDS),
        )
