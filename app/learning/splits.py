"""The tree the `tree` learner grows (issue 16): bin codes, weighted Gini splits grown best
first, the split arrays with per-node class weights, and a path read back as ranges.

Pure numpy and deterministic: ties go to the first feature in the schema and the lowest
threshold, then to the older leaf, so the same instances give the same tree.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
BINS = 40  # 0.025 wide: an instructor's edge (0.45, 0.85, 30 s) is met within half a bin
CODES = BINS + 1  # code 0: missing; 1..BINS: the value bins in order
MAX_DEPTH = 12
MAX_LEAVES = 128  # an instructor's handful of rules, each a few ranges, with room to spare
MIN_LEAF = 2.0  # weight on each side of a split: one moment alone is not a rule
MIN_GAIN = 1e-9


def codes(x: FloatArray, present: NDArray[np.bool_]) -> NDArray[np.intp]:
    """Bin codes of states (any shape ending in features): 0 missing, 1..BINS values."""
    b = np.minimum((np.where(present, x, 0.0) * BINS).astype(np.intp), BINS - 1) + 1
    return np.where(present, b, 0)


def edge(code: int) -> float:
    """The upper edge of a bin code as a feature value (code 0, missing: −1)."""
    return -1.0 if code == 0 else code / BINS


@dataclass(frozen=True, slots=True)
class Condition:
    """One step of a path: feature `feature` at most (`below`) or above `threshold`'s edge."""

    feature: int
    threshold: int  # the highest code on the "below" side
    below: bool


class Tree:
    """Split arrays and per-node class weights: still, acted per label, refused per label."""

    def __init__(self, n_labels: int) -> None:
        self.feature = np.full(1, -1, dtype=np.intp)  # −1: a leaf
        self.threshold = np.zeros(1, dtype=np.intp)
        self.left = np.zeros(1, dtype=np.intp)
        self.right = np.zeros(1, dtype=np.intp)
        self.still = np.zeros(1)
        self.acted = np.zeros((1, n_labels))
        self.refused = np.zeros((1, n_labels))

    def path(self, b: NDArray[np.intp]) -> list[int]:
        node, nodes = 0, [0]
        while self.feature[node] >= 0:
            go_left = b[self.feature[node]] <= self.threshold[node]
            node = int(self.left[node] if go_left else self.right[node])
            nodes.append(node)
        return nodes

    def leaves(self, b: NDArray[np.intp]) -> NDArray[np.intp]:
        """The leaf of each row of `b` (rows × features), level by level."""
        node = np.zeros(len(b), dtype=np.intp)
        rows = np.arange(len(b))
        for _ in range(MAX_DEPTH + 1):
            f = self.feature[node]
            inner = f >= 0
            if not inner.any():
                break
            i, fi = rows[inner], f[inner]
            go_left = b[i, fi] <= self.threshold[node[inner]]
            node[inner] = np.where(go_left, self.left[node[inner]], self.right[node[inner]])
        return node

    def ancestors(self) -> NDArray[np.intp]:
        """parent of each node (−1 for the root)."""
        parent = np.full(len(self.feature), -1, dtype=np.intp)
        inner = np.flatnonzero(self.feature >= 0)
        parent[self.left[inner]] = inner
        parent[self.right[inner]] = inner
        return parent

    def count(
        self,
        b: NDArray[np.intp],
        labels: NDArray[np.intp],
        width: int,
        still: FloatArray,
        acted: FloatArray,
        refused: FloatArray,
    ) -> None:
        """Count every row of `b` at each node of its path, leaf to root: its `still` weight,
        and its `acted` and `refused` weights in its label's column (of `width`)."""
        nodes = len(self.feature)
        self.still = np.zeros(nodes)
        self.acted = np.zeros((nodes, width))
        self.refused = np.zeros((nodes, width))
        node = self.leaves(b)
        parent = self.ancestors()
        rows = np.arange(len(b))
        while len(rows):
            at = node[rows]
            self.still += np.bincount(at, still[rows], nodes)
            cell = at * width + labels[rows]
            self.acted += np.bincount(cell, acted[rows], nodes * width).reshape(nodes, width)
            self.refused += np.bincount(cell, refused[rows], nodes * width).reshape(nodes, width)
            node[rows] = parent[at]
            rows = rows[node[rows] >= 0]


class Walk:
    """A tree's splits as lists, for one state at a time in plain Python (no numpy scalars),
    with each leaf's path read once: one leaf, one path, while the splits stay."""

    def __init__(self, tree: Tree, n_features: int) -> None:
        self._lists = (
            tree.feature.tolist(),
            tree.threshold.tolist(),
            tree.left.tolist(),
            tree.right.tolist(),
        )
        self._n_features = n_features
        self._paths: dict[int, tuple[tuple[Condition, ...], tuple[float, ...]]] = {}

    def leaf(self, b: Sequence[int]) -> int:
        """The leaf bin codes `b` reach (`Tree.path`'s last node)."""
        feature, threshold, left, right = self._lists
        node = 0
        while (f := feature[node]) >= 0:
            node = left[node] if b[f] <= threshold[node] else right[node]
        return node

    def path(self, b: Sequence[int]) -> tuple[int, tuple[Condition, ...], tuple[float, ...]]:
        """The leaf `b` reaches, the conditions on the way and the share of them on each
        feature (the explanation's *when* weights)."""
        leaf = self.leaf(b)
        known = self._paths.get(leaf)
        if known is None:
            feature, threshold, left, right = self._lists
            steps: list[Condition] = []
            node = 0
            while (f := feature[node]) >= 0:
                below = b[f] <= threshold[node]
                steps.append(Condition(f, threshold[node], below))
                node = left[node] if below else right[node]
            features = np.array([c.feature for c in steps], dtype=np.intp)
            used = np.bincount(features, minlength=self._n_features).astype(np.float64)
            known = tuple(steps), tuple((used / max(float(used.sum()), 1.0)).tolist())
            self._paths[leaf] = known
        return leaf, *known


def _gini_gain(hist: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """For class weights per (feature, code, class): the Gini gain of every threshold, and the
    weights left and right of it."""
    left = np.cumsum(hist, axis=1)  # codes ≤ t
    total = left[:, -1:, :]
    right = total - left
    wl, wr, w = left.sum(axis=2), right.sum(axis=2), total.sum(axis=2)
    with np.errstate(divide="ignore", invalid="ignore"):
        gl = 1.0 - np.where(wl > 0, (left**2).sum(axis=2) / wl**2, 1.0)
        gr = 1.0 - np.where(wr > 0, (right**2).sum(axis=2) / wr**2, 1.0)
        g = 1.0 - (total**2).sum(axis=2) / w**2
        gain = g - (wl * gl + wr * gr) / w
    return np.nan_to_num(gain, nan=0.0), wl, wr


def _best_split(
    b: NDArray[np.intp], y: NDArray[np.intp], w: FloatArray, rows: NDArray[np.intp], n_classes: int
) -> tuple[float, int, int]:
    """(weighted gain, feature, threshold) of the best split of `rows`; gain 0 if none."""
    if len(rows) < 2 or len(np.unique(y[rows])) < 2:
        return 0.0, -1, 0
    n_features = b.shape[1]
    offsets = (np.arange(n_features) * CODES)[None, :]
    flat = ((offsets + b[rows]) * n_classes + y[rows][:, None]).ravel()
    hist = np.bincount(flat, np.repeat(w[rows], n_features), n_features * CODES * n_classes)
    per_code = hist.astype(np.float64).reshape(n_features, CODES, n_classes)
    gain, wl, wr = _gini_gain(per_code)
    gain[(wl < MIN_LEAF) | (wr < MIN_LEAF)] = 0.0
    best = int(np.argmax(gain))  # first of equals: schema order, lowest threshold
    f, t = divmod(best, CODES)
    if gain[f, t] <= MIN_GAIN:
        return 0.0, -1, 0
    return float(gain[f, t] * w[rows].sum()), f, _tight(per_code[f], t)


def _tight(per_code: FloatArray, t: int) -> int:
    """Where in the stretch of codes no row holds, just above `t` (every threshold in it parts
    the rows alike, with the same gain), the split goes: next to the side that acts more (the
    smaller share of class 0, doing nothing), so that side reaches no further than the
    instructor was seen to act. The lowest threshold alone stretched a side that acts above it
    down to the last still moment below: after a gap explains the still moments sooner than
    it (finding (b)) nothing is seen just before a window, and a window that opens at 0.31 of a
    walk acted from 0.2 when week 2's longer walks first reached there after the gap (issue 32,
    third stop; precision 0.30, "not now" each time at the tablet)."""
    weight = per_code.sum(axis=1)
    above = np.flatnonzero(weight[t + 1 :] > 0)
    if not len(above):
        return t
    last = t + int(above[0])  # the highest code before the next one a row holds
    left, right = per_code[: t + 1].sum(axis=0), per_code[t + 1 :].sum(axis=0)
    still_left, still_right = left[0] / left.sum(), right[0] / right.sum()
    return last if still_right < still_left else t


def fit(b: NDArray[np.intp], y: NDArray[np.intp], w: FloatArray, n_classes: int) -> Tree:
    """Grow a tree on bin codes `b`, classes `y` (0: still) and weights `w`; splits only.

    Best first: the leaf whose split gains the most weighted Gini is split next (ties: the
    older leaf), up to `MAX_LEAVES` leaves and `MAX_DEPTH` levels."""
    feature: list[int] = [-1]
    threshold: list[int] = [0]
    left: list[int] = [0]
    right: list[int] = [0]
    root = np.arange(len(y))
    frontier: list[tuple[float, int, int, int, NDArray[np.intp], int]] = []

    def push(node: int, rows: NDArray[np.intp], depth: int) -> None:
        if depth >= MAX_DEPTH:
            return
        gain, f, t = _best_split(b, y, w, rows, n_classes)
        if f >= 0:
            heapq.heappush(frontier, (-gain, node, f, t, rows, depth))

    push(0, root, 0)
    leaves = 1
    while frontier and leaves < MAX_LEAVES:
        _, node, f, t, rows, depth = heapq.heappop(frontier)
        go_left = b[rows, f] <= t
        feature[node], threshold[node] = f, t
        for side, chosen in ((left, rows[go_left]), (right, rows[~go_left])):
            side[node] = len(feature)
            feature.append(-1)
            threshold.append(0)
            left.append(0)
            right.append(0)
            push(side[node], chosen, depth + 1)
        leaves += 1
    tree = Tree(0)
    tree.feature = np.array(feature, dtype=np.intp)
    tree.threshold = np.array(threshold, dtype=np.intp)
    tree.left = np.array(left, dtype=np.intp)
    tree.right = np.array(right, dtype=np.intp)
    return tree


def thinned(quiet: NDArray[np.bool_], cap: int) -> tuple[NDArray[np.bool_], float]:
    """Which rows a fit uses, and the weight a kept quiet tick carries: every quiet tick up
    to `cap` of them, else every k-th in storage order (k = ⌈quiet / cap⌉) weighing k. Set by
    the instances alone, so a rebuild thins the same way."""
    count = int(quiet.sum())
    if count <= cap:
        return np.ones(len(quiet), dtype=bool), 1.0
    k = math.ceil(count / cap)
    order = np.cumsum(quiet) - 1  # each quiet tick's number among the quiet ticks
    return ~quiet | (order % k == 0), float(k)


def ranges(path: Sequence[Condition], names: Sequence[str]) -> list[str]:
    """The leaf's conditions as one range per feature, in the order the path first names them:
    "action_progress 0.450-0.600", "time_since_last_action ≥ 0.500", "motivation missing"."""
    bounds: dict[int, list[float]] = {}
    missing: dict[int, bool] = {}
    for c in path:
        lo, hi = bounds.setdefault(c.feature, [0.0, 1.0])
        if c.threshold == 0:  # code 0 alone on the "below" side: missing or not
            missing[c.feature] = c.below
            continue
        if c.below:
            bounds[c.feature][1] = min(hi, edge(c.threshold))
        else:
            bounds[c.feature][0] = max(lo, edge(c.threshold))
            missing[c.feature] = False
    out = []
    for f, (lo, hi) in bounds.items():
        name = names[f]
        if missing.get(f):
            out.append(f"{name} missing")
        elif lo > 0 and hi < 1:
            out.append(f"{name} {lo:.3f}-{hi:.3f}")
        elif lo > 0:
            out.append(f"{name} ≥ {lo:.3f}")
        elif hi < 1:
            out.append(f"{name} < {hi:.3f}")
        else:
            out.append(f"{name} present")
    return out
