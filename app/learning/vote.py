"""*Which* label, read per label over its nearest instances (issue 32): the `tree` learner's
*what*.

Algorithm 3's reading per label over its `NEAR` nearest instances, not a head count: each label
scores the mean of its likeness times r over its three nearest (likeness s / (d + s) in the
learned *what* metric), so where two labels share a leaf the one whose own moments are nearest
wins, and the suggestions follow the mix of what the instructor did rather than its most
common label. A refusal is the nearest instance of its label in the moment it was given, so it
turns that label down there at once.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from app.learning.knn import Evidence
from app.learning.timing import NEAR, WHAT_VOTE

# *What*'s scale of likeness: d is a mean of weighted squared differences (weights sum to 1);
# another kind of segment (walk against run) or another person's traits is about 0.02 away, the
# same person later in the same kind of moment about 0.001: so 0.01, between the two.
WHAT_SCALE = 0.01


def per_label(
    d: NDArray[np.floating],
    rows: NDArray[np.intp],
    of: NDArray[np.intp],
    reward: NDArray[np.floating],
    labels: Sequence[str],
    candidates: Sequence[str],
) -> tuple[dict[str, float], list[Evidence]]:
    """Algorithm 3's reading over the `NEAR` nearest of each label among `rows` (`d`, `of` their
    distances and label indices into `labels`, `reward` theirs too), for each of `candidates`:
    the mean of K(d)·r, a label with fewer instances counting 0 for the ones it lacks (one
    moment is not yet a habit). Ties: the instance stored first. K(d) = s / (d + s), 1 at the
    same state, ½ at d = s: Algorithm 3's Δ = 1 − d hardly tells people apart (another
    person's moment 0.98 alike, the same person's 1.00, on a coach run), so the nearer instances
    must weigh more than 2 % more."""
    scores = dict.fromkeys(candidates, 0.0)
    if not len(rows):
        return scores, []
    # float32 products: a state's distance to itself can come out a hair below 0
    near = np.maximum(np.asarray(d, dtype=np.float64), 0.0)
    order = np.lexsort((rows, near, of))  # by label, then distance, then storage
    grouped = of[order]
    starts = np.flatnonzero(np.concatenate([[True], grouped[1:] != grouped[:-1]]))
    ends = np.concatenate([starts[1:], [len(order)]])
    rank = np.arange(len(order)) - np.repeat(starts, ends - starts)
    take = order[rank < NEAR]
    r = reward[take]
    vote = np.where(r > 0, WHAT_VOTE[1.0], np.where(r < 0, WHAT_VOTE[-1.0], WHAT_VOTE[0.0]))
    weight = WHAT_SCALE / (near[take] + WHAT_SCALE) * vote
    sums = np.bincount(of[take], weight, minlength=len(labels)) / NEAR
    evidence: list[Evidence] = []
    for at in order[starts].tolist():  # the nearest of each label
        label = labels[int(of[at])]
        if label in scores:
            scores[label] = float(sums[of[at]])
            sim, r_at = 1.0 - float(near[at]), float(reward[at])
            evidence.append(Evidence(label, int(rows[at]), sim, r_at, sim * r_at))
    return scores, evidence
