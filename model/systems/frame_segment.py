"""`fs` and `fs-backend`: the paper's frame-segment model (section 4), averaged perceptron.

A structure is a semi-Markov chain of segments with, inside each action segment, one Markov chain
per slot (action, entity, side, ordinal) whose filler stays the same over the segment. Its score is
the sum of its parts:

- `state<P>_t`: token t's features x slot filler P, for the four fillers of its segment's frame;
- `trans<P -> P>`: one weight per filler, for each adjacent token pair inside a segment;
- `seg_state<I, q, r>` and `seg_state<P, q, r>`: segment features (`model.segment_features`) of an
  action segment [q, r), once for any frame and once with each of its four slot fillers ("the
  segment contains a door word" x `E`, "it follows an exit word" x `G`): the paper's segment
  features, factorized like the token states so that they too are shared between frames;
- `seg_trans<c' -> c>` between neighbouring items, c in {O, I}, with START and END.

Non-action text: each `O` token is a one-token item of class `O` with its own state features
(token features x `O`) and the segment transitions O->I, I->O, O->O, I->I; action segments
right next to each other are joined by I->I.

So a segment's score for frame f is `seg_state<I>(q, r) + sum over f's slots P of (V_P(q, r) +
seg_state<P>(q, r))` with `V_P(q, r) = sum_{t in [q, r)} state<P>_t + (r - q - 1) trans<P -> P>`
(the paper's single-label chains), read off prefix sums. (With the segment features shared by all
frames only, fs-backend scored 82.0% on dev-real and 74.6% in mixed CV; with them per filler too,
85.0% and 78.5%.) The paper's slot-wise maxima could combine fillers into an invalid
frame (G with D, S with 1); here each segment maximises over the 18 valid frames only, which is
the slot-wise maximum restricted to valid combinations, so an invalid frame is never produced.
`fs-backend` runs the same scores through the map-aware decoder (pose in the state, exact).

Weight layout (F token features, S segment features):
`state[F, 12] | trans_fill[11] | seg_state[S, 12] | seg_trans[3, 3]` (columns G E H D L R S 1 2 3 Z O;
seg_state's last column is the any-frame one; seg_trans rows O, I, START and columns O, I, END).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from wayframe.model.decode.segments import Items, kbest_segments, search_inputs, unpack
from wayframe.model.features.segments import (
    KEYWORD_CLASSES,
    csr_rows_sum,
    max_segment_rows,
    rows_csr,
    segment_input_arrays,
    segment_scores,
    segment_scores_integral_kernel,
    segment_scores_kernel,
    write_segment_rows,
)
from wayframe.model.jit import njit
from wayframe.model.systems.perceptron import SparseVector
from wayframe.model.systems.segment_model import N_LABELS, Encoded, SegmentModel, kernel_inputs
from wayframe.schema.frames import FILLERS, SLOTS, VALID_FRAMES

if TYPE_CHECKING:
    from wayframe.corpus.world.simulator import Simulator
    from wayframe.model.decode.analysis import Analysis
    from wayframe.schema.pose import Pose

FILLER_COLUMNS: tuple[str, ...] = tuple(f for slot in SLOTS for f in FILLERS[slot])
"""G E H D L R S 1 2 3 Z; the `O` column follows."""
N_FILLERS = len(FILLER_COLUMNS)
O_COLUMN = N_FILLERS
N_COLUMNS = N_FILLERS + 1
FRAME_COLUMNS = np.array([[FILLER_COLUMNS.index(f.slot(slot)) for slot in SLOTS] for f in VALID_FRAMES], dtype=np.int64)
"""(18, 4): the filler column of each frame's slots."""
CLASSES = np.array([0] + [1] * len(VALID_FRAMES), dtype=np.int64)
"""Label -> segment class: O -> 0, any frame -> I (1)."""


@njit(cache=True)
def frame_segment_scores(
    state: np.ndarray, trans_fill: np.ndarray, seg_state: np.ndarray, frame_columns: np.ndarray
) -> np.ndarray:
    """(n, D, 19) item scores from token state scores (n, 12), filler transitions (11,) and segment
    scores (n, D): prefix sums per filler column, then each valid frame's four slot chains."""
    n, dmax = seg_state.shape[0], seg_state.shape[1]
    nf = trans_fill.shape[0]
    cum = np.zeros((n + 1, nf))
    for t in range(n):
        for c in range(nf):
            cum[t + 1, c] = cum[t, c] + state[t, c]
    nframes = frame_columns.shape[0]
    out = np.full((n, dmax, 1 + nframes), -np.inf)
    chain = np.zeros(nf)  # per filler column: its chain V_P(q, r) plus its segment score
    for q in range(n):
        out[q, 0, 0] = state[q, nf]
        for d in range(1, min(dmax, n - q) + 1):
            r = q + d
            for c in range(nf):
                chain[c] = cum[r, c] - cum[q, c] + (d - 1) * trans_fill[c] + seg_state[q, d - 1, c]
            base = seg_state[q, d - 1, nf]
            row = out[q, d - 1]
            for f in range(nframes):
                v = base  # summed in a local, in the same order as adding into `out`, so the same floats
                for slot in range(4):
                    v += chain[frame_columns[f, slot]]
                row[1 + f] = v
    return out


class FrameSegmentModel(SegmentModel):
    """The frame-segment model; `backend=True` is `fs-backend`."""

    name: ClassVar[str] = "fs"

    @classmethod
    def layout_dim(cls, n_token_features: int, n_segment_features: int) -> int:
        return n_token_features * N_COLUMNS + N_FILLERS + n_segment_features * N_COLUMNS + 9

    def _offsets(self) -> tuple[int, int, int]:
        a = len(self.token_vocab) * N_COLUMNS
        b = a + N_FILLERS
        return a, b, b + self.layout.size * N_COLUMNS

    def _scores(self, w: np.ndarray, x: Encoded, integral: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        a, b, c = self._offsets()
        state = csr_rows_sum(*x.tokens, w[:a].reshape(-1, N_COLUMNS))
        seg_state = segment_scores(x.segments, w[b:c].reshape(-1, N_COLUMNS), self._longest(x), integral)
        seg = frame_segment_scores(state, w[a:b], seg_state, FRAME_COLUMNS)
        return seg, CLASSES, w[c : c + 9].reshape(3, 3)

    def decode_items(
        self, w: np.ndarray, x: Encoded, succ: np.ndarray | None, k: int = 1, *, integral: bool = False
    ) -> list[tuple[float, Items]]:
        """`_scores` and `segment_decoders.decode` in one compiled call (`_kbest`): the same
        kernels on the same arrays, without a Python round trip and a numba dispatch between
        them (on text not seen before, with the CPU caches cold, each dispatch cost as much as a
        short kernel)."""
        if x.n == 0 or not 1 <= k <= 64:
            return super().decode_items(w, x, succ, k, integral=integral)  # decode's own answer or error
        table, prune = search_inputs(N_LABELS, succ)
        a, b, c = self._offsets()
        w = np.require(w, np.float64, ["C", "W"])
        kbest = _kbest_integral if integral else _kbest
        return unpack(
            x.n, *kbest(*kernel_inputs(x), w, a, b, c, self._longest(x), FRAME_COLUMNS, CLASSES, table, k, prune)
        )

    def predict(self, tokens: Sequence[str], start: Pose, sim: Simulator, k: int = 1) -> list[Analysis]:
        """`SegmentModel.predict` with the token CSR and the segment inputs worked out inside the
        compiled call too (`_kbest_of_rows`): one numba dispatch per decode, the same arrays and scores."""
        if not tokens:
            return super().predict(tokens, start, sim, k)
        rows = np.array(self.token_vocab.token_rows(list(tokens)), dtype=np.int64)
        n = len(tokens)
        layout = self.layout
        a, b, c = self._offsets()
        dmax = min(self.max_len, n)  # `_longest`

        def decode_items(w: np.ndarray, succ: np.ndarray | None, m: int) -> list[tuple[float, Items]]:
            table, prune = search_inputs(N_LABELS, succ)
            w = np.require(w, np.float64, ["C", "W"])
            arrays = (rows, layout.boundary, layout.keyword, layout.period, len(KEYWORD_CLASSES), layout.n_boundary)
            kbest = _kbest_of_rows(*arrays, w, a, b, c, dmax, FRAME_COLUMNS, CLASSES, table, m, prune)
            return unpack(n, *kbest)

        return self._analyses(decode_items, start, sim, k)

    def _phi_items(self, x: Encoded, items: Items) -> SparseVector:
        a, b, c = self._offsets()
        arr = np.array(items, dtype=np.int64).reshape(-1, 3)
        return _phi(arr, *kernel_inputs(x), a, b, c, FRAME_COLUMNS)


@njit(cache=True)
def _kbest(
    indptr,
    indices,
    bptr,
    bidx,
    has_prefix,
    period_prefix,
    exits,
    nb,
    w,
    a,
    b,
    c,
    dmax,
    frame_columns,
    classes,
    succ,
    k,
    prune,
):
    """`kbest_segments` of `FrameSegmentModel._scores`' tables (see `decode_items`)."""
    state = csr_rows_sum(indptr, indices, w[:a].reshape((a // N_COLUMNS, N_COLUMNS)))
    seg_weights = w[b:c].reshape(((c - b) // N_COLUMNS, N_COLUMNS))
    seg_state = segment_scores_kernel(bptr, bidx, has_prefix, period_prefix, exits, seg_weights, nb, dmax)
    seg = frame_segment_scores(state, w[a:b], seg_state, frame_columns)
    return kbest_segments(seg, classes, w[c : c + 9].reshape((3, 3)), succ, k, prune)


@njit(cache=True)
def _kbest_integral(
    indptr,
    indices,
    bptr,
    bidx,
    has_prefix,
    period_prefix,
    exits,
    nb,
    w,
    a,
    b,
    c,
    dmax,
    frame_columns,
    classes,
    succ,
    k,
    prune,
):
    """`_kbest` for integer weights (training's raw weights): the segment scores from
    `segment_scores_integral_kernel`, the same floats. A kernel of its own, so that prediction
    does not compile it."""
    state = csr_rows_sum(indptr, indices, w[:a].reshape((a // N_COLUMNS, N_COLUMNS)))
    seg_weights = w[b:c].reshape(((c - b) // N_COLUMNS, N_COLUMNS))
    seg_state = segment_scores_integral_kernel(bptr, bidx, has_prefix, period_prefix, exits, seg_weights, nb, dmax)
    seg = frame_segment_scores(state, w[a:b], seg_state, frame_columns)
    return kbest_segments(seg, classes, w[c : c + 9].reshape((3, 3)), succ, k, prune)


@njit(cache=True)
def _kbest_of_rows(
    rows, boundary, keyword, period, n_classes, nb, w, a, b, c, dmax, frame_columns, classes, succ, k, prune
):
    """`_kbest` from `Vocabulary.token_rows` alone: the token CSR and `segment_inputs`' arrays
    made here (see `predict`)."""
    indptr, indices = rows_csr(rows)
    bptr, bidx, has_prefix, period_prefix, exits = segment_input_arrays(
        indptr, indices, boundary, keyword, period, n_classes
    )
    return _kbest(
        indptr,
        indices,
        bptr,
        bidx,
        has_prefix,
        period_prefix,
        exits,
        nb,
        w,
        a,
        b,
        c,
        dmax,
        frame_columns,
        classes,
        succ,
        k,
        prune,
    )


@njit(cache=True)
def _phi(items, indptr, indices, bptr, bidx, has_prefix, period_prefix, exits, nb, a, b, c, frame_columns):
    """phi(x, y) of the structure `items` (m, 3) as (indices, values); see the weight layout."""
    seg_max = max_segment_rows(bptr, has_prefix.shape[0])
    size = 1
    for i in range(items.shape[0]):
        size += 1 + 4 * (indptr[items[i, 1]] - indptr[items[i, 0]]) + 4 + 6 * seg_max
    idx = np.empty(size, np.int64)
    val = np.ones(size)
    m = 0
    prev = 2  # START
    for i in range(items.shape[0]):
        q, r, lab = items[i, 0], items[i, 1], items[i, 2]
        cls = 0 if lab == 0 else 1
        idx[m] = c + prev * 3 + cls
        m += 1
        if lab == 0:
            for t in range(indptr[q], indptr[r]):
                idx[m] = indices[t] * N_COLUMNS + O_COLUMN
                m += 1
        else:
            for t in range(indptr[q], indptr[r]):
                for slot in range(4):
                    idx[m] = indices[t] * N_COLUMNS + frame_columns[lab - 1, slot]
                    m += 1
            if r - q > 1:
                for slot in range(4):
                    idx[m] = a + frame_columns[lab - 1, slot]
                    val[m] = r - q - 1.0
                    m += 1
            m0 = m
            m = write_segment_rows(bptr, bidx, has_prefix, period_prefix, exits, nb, q, r, idx, m)
            rows = idx[m0:m].copy()
            m = m0
            for row in rows:  # each segment feature: its generic column and its four fillers'
                idx[m] = b + row * N_COLUMNS + O_COLUMN
                m += 1
                for slot in range(4):
                    idx[m] = b + row * N_COLUMNS + frame_columns[lab - 1, slot]
                    m += 1
        prev = cls
    idx[m] = c + prev * 3 + 2
    m += 1
    return idx[:m].copy(), val[:m].copy()


assert N_LABELS == 1 + FRAME_COLUMNS.shape[0]
