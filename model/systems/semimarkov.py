"""`semimarkov`: the semi-Markov model of Cohen & Sarawagi (2004) with atomic frame labels, averaged
perceptron, decoded with the paper's `V_sm` recursion (`model.segment_decoders`, no map).

Labels are `O` (non-action text: one-token items) and the 18 frames as atomic labels. An item
[q, r) with label L scores

- `seg_state<L, q, r>`: the segment features (`model.segment_features`) x L;
- `inside<L>`: the token features of every token in [q, r) x L (a bag over the segment; this is
  the semi-Markov model's only view of the words inside, the frame-segment model factorizes it);
- `seg_trans<L' -> L>` between neighbouring items, with START and END.

Weight layout (F token features, S segment features, 19 labels):
`inside[F, 19] | seg_state[S, 19] | seg_trans[20, 20]` (row 19 START, column 19 END).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np

from wayframe.model.decode.segments import NEG, Items, kbest_segments, search_inputs, unpack
from wayframe.model.features.segments import (
    csr_rows_sum,
    max_segment_rows,
    segment_scores,
    segment_scores_integral_kernel,
    write_segment_rows,
)
from wayframe.model.jit import njit
from wayframe.model.systems.perceptron import SparseVector
from wayframe.model.systems.segment_model import N_LABELS, Encoded, SegmentModel, kernel_inputs

CLASSES = np.arange(N_LABELS, dtype=np.int64)
"""Each label is its own class for the segment transitions."""
N_TRANS = N_LABELS + 1


class SemiMarkovModel(SegmentModel):
    """Semi-Markov chain of atomically labelled segments (no map variant)."""

    name: ClassVar[str] = "semimarkov"
    has_backend: ClassVar[bool] = False

    @classmethod
    def layout_dim(cls, n_token_features: int, n_segment_features: int) -> int:
        return (n_token_features + n_segment_features) * N_LABELS + N_TRANS * N_TRANS

    def _offsets(self) -> tuple[int, int]:
        a = len(self.token_vocab) * N_LABELS
        return a, a + self.layout.size * N_LABELS

    def _scores(self, w: np.ndarray, x: Encoded, integral: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a, b = self._offsets()
        state = csr_rows_sum(*x.tokens, w[:a].reshape(-1, N_LABELS))
        seg = segment_scores(x.segments, w[a:b].reshape(-1, N_LABELS), self._longest(x), integral)
        return with_inside(seg, state, NEG), CLASSES, w[b : b + N_TRANS * N_TRANS].reshape(N_TRANS, N_TRANS)

    def decode_items(
        self, w: np.ndarray, x: Encoded, succ: np.ndarray | None, k: int = 1, *, integral: bool = False
    ) -> list[tuple[float, Items]]:
        """Training's decode (integer weights) as one compiled call (`_kbest_integral`): the same
        kernels on the same arrays as `_scores` then `decode`, one numba dispatch instead of four
        and no argument checks in between. Prediction keeps the separate kernels."""
        if not integral or x.n == 0 or not 1 <= k <= 64:
            return super().decode_items(w, x, succ, k, integral=integral)
        table, prune = search_inputs(N_LABELS, succ)
        a, b = self._offsets()
        w = np.require(w, np.float64, ["C", "W"])
        return unpack(x.n, *_kbest_integral(*kernel_inputs(x), w, a, b, self._longest(x), CLASSES, table, k, prune))

    def _phi_items(self, x: Encoded, items: Items) -> SparseVector:
        a, b = self._offsets()
        arr = np.array(items, dtype=np.int64).reshape(-1, 3)
        return _phi(arr, *kernel_inputs(x), a, b)


@njit(cache=True)
def with_inside(seg: np.ndarray, state: np.ndarray, neg: float) -> np.ndarray:
    """`seg` plus each item's inside score (the sum of its tokens' `state` rows, from prefix sums);
    O items longer than one token get `neg`. The arithmetic of the numpy form it replaced, term by
    term: prefix sums as `np.cumsum` accumulates them (the first row copied, then added in order),
    `seg + (cum[r] - cum[q])` with r capped at n (-inf past the end stays -inf)."""
    n, dmax, n_labels = seg.shape
    cum = np.zeros((n + 1, n_labels))
    for t in range(n):
        for lab in range(n_labels):
            cum[t + 1, lab] = state[t, lab] if t == 0 else cum[t, lab] + state[t, lab]
    out = np.empty((n, dmax, n_labels))
    for q in range(n):
        for d in range(dmax):
            r = min(q + d + 1, n)
            for lab in range(n_labels):
                out[q, d, lab] = seg[q, d, lab] + (cum[r, lab] - cum[q, lab])
            if d >= 1:
                out[q, d, 0] = neg
    return out


@njit(cache=True)
def _kbest_integral(
    indptr, indices, bptr, bidx, has_prefix, period_prefix, exits, nb, w, a, b, dmax, classes, succ, k, prune
):
    """`kbest_segments` of `SemiMarkovModel._scores(w, x, integral=True)`' tables (see `decode_items`;
    `classes` is `CLASSES`, passed in: a global array is read-only in a kernel, another argument type)."""
    state = csr_rows_sum(indptr, indices, w[:a].reshape((a // N_LABELS, N_LABELS)))
    seg_weights = w[a:b].reshape(((b - a) // N_LABELS, N_LABELS))
    seg = segment_scores_integral_kernel(bptr, bidx, has_prefix, period_prefix, exits, seg_weights, nb, dmax)
    trans = w[b : b + N_TRANS * N_TRANS].reshape((N_TRANS, N_TRANS))
    return kbest_segments(with_inside(seg, state, NEG), classes, trans, succ, k, prune)


@njit(cache=True)
def _phi(items, indptr, indices, bptr, bidx, has_prefix, period_prefix, exits, nb, a, b):
    """phi(x, y) of the structure `items` (m, 3) as (indices, values); see the weight layout."""
    seg_max = max_segment_rows(bptr, has_prefix.shape[0])
    size = 1
    for i in range(items.shape[0]):
        size += 1 + (indptr[items[i, 1]] - indptr[items[i, 0]]) + seg_max
    idx = np.empty(size, np.int64)
    m = 0
    prev = N_LABELS  # START
    for i in range(items.shape[0]):
        q, r, lab = items[i, 0], items[i, 1], items[i, 2]
        idx[m] = b + prev * N_TRANS + lab
        m += 1
        for t in range(indptr[q], indptr[r]):
            idx[m] = indices[t] * N_LABELS + lab
            m += 1
        m0 = m
        m = write_segment_rows(bptr, bidx, has_prefix, period_prefix, exits, nb, q, r, idx, m)
        for t in range(m0, m):
            idx[t] = a + idx[t] * N_LABELS + lab
        prev = lab
    idx[m] = b + prev * N_TRANS + N_LABELS
    m += 1
    return idx[:m].copy(), np.ones(m)
