"""Instance storage for one label: capacity-doubling arrays and the Δ similarity over them.

Δ(x, x') = 1 − Σᵢ (x'ᵢ − xᵢ)² / n (paper 000, Algorithm 3). A missing feature (NaN) is left out
of both the sum and n, so a state without a heart-rate reading is compared on the 19 others.

States are held in single precision: seven significant digits is more than any normalised
sensor reading carries, and it halves the memory a decision streams through. The hot path
screens with BLAS, Σ(x − q)² = ‖x‖² − 2x·q + ‖q‖², in float32; the few rows within
`SCREEN_SLACK` of the best are then recomputed by the formula in float64 with `math.fsum`
(exactly rounded), so a result never depends on which path found it (live `add` or bulk
rebuild), and ties are real ties.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]
Mask = NDArray[np.bool_]
DTYPE = np.float32
# Far above float32's rounding error on Δ (~1e-6 for 20 features in [0,1]), far below any
# difference between states that matters.
SCREEN_SLACK = 1e-4
INITIAL_CAPACITY = 64
_BULK_QUERIES = 256  # rows per block when replaying many instances at once
_BULK_ROWS = 16384  # 256 x 16384 floats: a 16 MB scratch matrix


def rounded(x: FloatArray) -> FloatArray:
    """A state as the store holds it: rounded to float32, carried as float64."""
    return x.astype(DTYPE).astype(np.float64)


def exact_similarity(
    row: NDArray[np.floating], row_mask: Mask | None, query: FloatArray, query_mask: Mask
) -> float:
    """Δ by the formula, exactly rounded; -inf when the two share no present feature."""
    if row_mask is None and query_mask.all():
        diff = row.astype(np.float64) - query
        return 1.0 - math.fsum((diff * diff).tolist()) / len(diff)
    valid = query_mask if row_mask is None else (query_mask & row_mask)
    n = int(valid.sum())
    if n == 0:
        return -math.inf
    diff = row[valid].astype(np.float64) - query[valid]
    return 1.0 - math.fsum((diff * diff).tolist()) / n


class LabelBlock:
    """The stored instances of one label, in insertion order."""

    __slots__ = ("_mask", "_norms", "_order", "_rewards", "_x", "n_features", "n_partial", "size")

    def __init__(self, n_features: int, capacity: int = INITIAL_CAPACITY) -> None:
        self.n_features = n_features
        self.size = 0
        self.n_partial = 0  # rows with a missing feature; they force the masked path
        self._x = np.zeros((capacity, n_features), dtype=DTYPE)  # a missing feature is 0
        self._norms = np.zeros(capacity, dtype=DTYPE)  # ‖x‖² over the present features
        self._rewards = np.zeros(capacity)
        self._order = np.zeros(capacity, dtype=np.int32)  # place among all instances given
        self._mask: Mask | None = None  # allocated with the first partial row

    @property
    def nbytes(self) -> int:
        held = self._x.nbytes + self._norms.nbytes + self._rewards.nbytes + self._order.nbytes
        return held + (0 if self._mask is None else self._mask.nbytes)

    @property
    def x(self) -> NDArray[np.float32]:
        return self._x[: self.size]

    @property
    def rewards(self) -> FloatArray:
        return self._rewards[: self.size]

    @property
    def order(self) -> NDArray[np.int32]:
        return self._order[: self.size]

    def mask(self) -> Mask | None:
        return None if self._mask is None else self._mask[: self.size]

    def _grow(self, needed: int) -> None:
        capacity = len(self._norms)
        if needed <= capacity:
            return
        while capacity < needed:
            capacity *= 2

        def grown(a: NDArray[np.generic]) -> NDArray[np.generic]:
            b = np.zeros((capacity, *a.shape[1:]), dtype=a.dtype)
            b[: self.size] = a[: self.size]
            return b

        self._x = grown(self._x)  # type: ignore[assignment]
        self._norms = grown(self._norms)  # type: ignore[assignment]
        self._rewards = grown(self._rewards)  # type: ignore[assignment]
        self._order = grown(self._order)  # type: ignore[assignment]
        if self._mask is not None:
            self._mask = grown(self._mask)  # type: ignore[assignment]

    def append(
        self, rows: FloatArray, masks: Mask, rewards: FloatArray, order: NDArray[np.integer]
    ) -> None:
        """Store rows (missing features already zeroed) with their masks, rewards and order."""
        k = len(rows)
        self._grow(self.size + k)
        end = self.size + k
        self._x[self.size : end] = rows
        stored = self._x[self.size : end].astype(np.float64)
        self._norms[self.size : end] = np.einsum("ij,ij->i", stored, stored)
        self._rewards[self.size : end] = rewards
        self._order[self.size : end] = order
        partial = ~masks.all(axis=1)
        if partial.any() and self._mask is None:
            self._mask = np.ones((len(self._norms), self.n_features), dtype=bool)
        if self._mask is not None:
            self._mask[self.size : end] = masks
        self.n_partial += int(partial.sum())
        self.size = end

    def drop_last(self) -> None:
        """Forget the newest row (an undone decision); its space is reused by the next."""
        if self.size == 0:
            raise IndexError("no instance to drop")
        self.size -= 1
        if self._mask is not None and not self._mask[self.size].all():
            self.n_partial -= 1
            self._mask[self.size] = True
        self._x[self.size] = 0

    def screen(
        self, queries: FloatArray, query_masks: Mask, start: int = 0, stop: int | None = None
    ) -> NDArray[np.floating]:
        """Approximate Δ, queries × rows start..stop; -inf where nothing is comparable."""
        stop = self.size if stop is None else stop
        x = self._x[start:stop]
        if self.n_partial == 0 and query_masks.all():
            q = queries.astype(DTYPE)
            sq = q @ x.T  # x·q, in place from here on
            sq *= -2.0
            sq += self._norms[start:stop]
            sq += np.einsum("ij,ij->i", q, q)[:, None]
            sq *= -1.0 / self.n_features
            sq += 1.0
            return sq
        # Masked: Σ over features present in both, and n the count of those.
        w = query_masks.astype(DTYPE)
        q = np.where(query_masks, queries, 0.0).astype(DTYPE)
        m = (np.ones_like(x) if self._mask is None else self._mask[start:stop]).astype(DTYPE)
        sq = w @ (x * x).T - 2.0 * (q @ x.T) + (q * q) @ m.T
        n = w @ m.T
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(n > 0, 1.0 - sq / np.maximum(n, 1.0), -np.inf)

    def _refine(self, rows: list[int], query: FloatArray, query_mask: Mask) -> tuple[int, float]:
        mask = self.mask()
        found, found_sim = -1, -math.inf
        for i in rows:
            sim = exact_similarity(self._x[i], None if mask is None else mask[i], query, query_mask)
            if sim >= found_sim:  # >=: the latest of equally close rows
                found, found_sim = i, sim
        return found, found_sim

    def closest(self, query: FloatArray, query_mask: Mask) -> tuple[int, float]:
        """Row index and exact Δ of the closest stored instance; ties go to the latest stored.

        The latest wins a tie because it is the expert's newest word on that very state.
        """
        if self.size == 0:
            return -1, -math.inf
        approx = self.screen(query[None, :], query_mask[None, :])[0]
        best = float(approx.max())
        if best == -math.inf:
            return -1, -math.inf
        candidates = np.flatnonzero(approx >= best - SCREEN_SLACK)
        return self._refine(candidates.tolist(), query, query_mask)

    def prior_best(self, start: int) -> FloatArray:
        """Δ* of each row from `start` on: its exact best Δ against the rows stored before it.

        NaN for the label's very first row (it moves nothing), -inf where nothing compares.
        """
        out = np.full(self.size - start, np.nan)
        mask = self.mask()
        for q0 in range(max(start, 1), self.size, _BULK_QUERIES):
            q1 = min(q0 + _BULK_QUERIES, self.size)
            queries = self.x[q0:q1].astype(np.float64)
            qmask = np.ones_like(queries, dtype=bool) if mask is None else mask[q0:q1]
            running = np.full(q1 - q0, -np.inf)
            hits: list[tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.floating]]] = []
            for r0 in range(0, q1 - 1, _BULK_ROWS):
                r1 = min(r0 + _BULK_ROWS, q1 - 1)
                approx = self.screen(queries, qmask, r0, r1)
                if r1 > q0:  # the chunk reaches the queries: only rows stored before each count
                    approx[np.arange(r0, r1)[None, :] >= np.arange(q0, q1)[:, None]] = -np.inf
                running = np.maximum(running, approx.max(axis=1))
                k, j = np.nonzero(approx >= (running - SCREEN_SLACK)[:, None])
                hits.append((k, j + r0, approx[k, j]))
            ks = np.concatenate([h[0] for h in hits])
            js = np.concatenate([h[1] for h in hits])
            vs = np.concatenate([h[2] for h in hits])
            keep = vs >= running[ks] - SCREEN_SLACK
            candidates: dict[int, list[int]] = {}
            for qi, j in zip(ks[keep].tolist(), js[keep].tolist(), strict=True):
                candidates.setdefault(qi, []).append(j)
            for qi in range(q1 - q0):
                rows = candidates.get(qi, [])
                found = self._refine(rows, queries[qi], qmask[qi])[1] if rows else -math.inf
                out[q0 + qi - start] = found
        return out
