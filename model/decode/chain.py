"""Linear-chain decoding over the 37 IOB2 tags: plain Viterbi and the map-aware Viterbi, both k-best.

Scores are the paper's section 3 form: a start score for the first tag, a state score per
(token, tag) (`emit`, from the token features) and a transition score per pair of neighbouring tags:

    V_m(0, L) = start[L] + emit[0, L]
    V_m(i, L) = max_{L'} V_m(i - 1, L') + trans[L', L] + emit[i, L]

With `constrained=True` the chain only produces well-formed IOB2 (`I-X` only after `B-X`/`I-X`,
never first). The map-aware decoder puts the pose into the state, `V(i, L, p)`: `B-X` executes
frame X from the pose left by the previous tag (`succ[p, X]`; infeasible -> never extended), `I-X`
continues `B-X`/`I-X` at the same pose and `O` keeps the pose. For `O` and `B-X` the best over the
previous tags is taken once per pose, then pushed along the pose graph, so the cost per token is
O(active poses x 19 x 37 x k). States that provably cannot reach the k best are not stored: a
backward pass bounds what the rest of the sentence can add (the map ignored), and the plain
decoder's k + 1 best paths, with their infeasible segments relabelled, give a floor. Both decoders
are exact: they return the k highest scoring (feasible) tag sequences, best first; distinct tag sequences are
distinct analyses.

`k` in 1..5. Tag ids index `schema.segments.TAGS`: 0 is `O`, `1 + 2f` is `B-` and `2 + 2f` is `I-`
of frame f (`Frame.index`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from wayframe.model.decode.analysis import Analysis, with_actions
from wayframe.model.features.tokens import Vocabulary
from wayframe.model.jit import njit
from wayframe.schema.frames import VALID_FRAMES
from wayframe.schema.segments import TAGS, bio_to_segments

if TYPE_CHECKING:
    from wayframe.corpus.world.simulator import Simulator
    from wayframe.schema.pose import Pose

N_TAGS = len(TAGS)
N_FRAMES = len(VALID_FRAMES)
OUT = 0
MAX_K = 5
NEG_INF = -np.inf

TAG_KIND = np.array([0] + [1, 2] * N_FRAMES, dtype=np.int64)
"""0 = O, 1 = B-, 2 = I-."""
TAG_FRAME = np.array([-1] + [f for f in range(N_FRAMES) for _ in (0, 1)], dtype=np.int64)
"""The frame index of each B-/I- tag, -1 for O."""
# Read-only, as a compiled kernel sees a global array: a call from Python then has the argument
# type of a call from another kernel, and each kernel is compiled once (tests/model/test_jit.py).
TAG_KIND.setflags(write=False)
TAG_FRAME.setflags(write=False)
TAG_ID = {tag: i for i, tag in enumerate(TAGS)}


def _bio_masks() -> tuple[np.ndarray, np.ndarray]:
    trans = np.zeros((N_TAGS, N_TAGS))
    start = np.zeros(N_TAGS)
    for t in range(N_TAGS):
        if TAG_KIND[t] == 2:
            start[t] = NEG_INF
            for prev in range(N_TAGS):
                if TAG_FRAME[prev] != TAG_FRAME[t]:
                    trans[prev, t] = NEG_INF
    return trans, start


BIO_TRANS_MASK, BIO_START_MASK = _bio_masks()
"""Added to transition/start scores: 0 where IOB2 allows the tag, -inf where it does not."""


_BIT_INDEX = np.full(67, -1, dtype=np.int64)
_BIT_INDEX[[(1 << b) % 67 for b in range(64)]] = np.arange(64)
"""`_BIT_INDEX[(1 << b) % 67] == b` for b < 64 (2**b mod 67 differs for every such b): the index
of a one-bit mask (a pose's 37 tags fit one int64 in `_viterbi_backend1`)."""


@njit(cache=True)
def emissions(state_weights: np.ndarray, indptr: np.ndarray, indices: np.ndarray) -> np.ndarray:
    """emit[i, t] = sum of state_weights[f, t] over the features f of token i (CSR)."""
    n = indptr.shape[0] - 1
    n_tags = state_weights.shape[1]
    emit = np.zeros((n, n_tags))
    for i in range(n):
        for j in range(indptr[i], indptr[i + 1]):
            f = indices[j]
            for t in range(n_tags):
                emit[i, t] += state_weights[f, t]
    return emit


@njit(cache=True)
def _insert(scores: np.ndarray, backs: np.ndarray, s: float, b: int) -> None:
    """Insert (s, b) into the descending top-k list (scores, backs); ties keep the earlier entry."""
    k = scores.shape[0]
    if not s > scores[k - 1]:
        return
    j = k - 1
    while j > 0 and s > scores[j - 1]:
        scores[j] = scores[j - 1]
        backs[j] = backs[j - 1]
        j -= 1
    scores[j] = s
    backs[j] = b


@njit(cache=True, inline="always")
def _insert_at(scores: np.ndarray, backs: np.ndarray, t: int, q: int, s: float, b: int) -> None:
    """`_insert` into the top-k list scores[t, q, :] (no array views in the inner loop)."""
    k = scores.shape[2]
    if not s > scores[t, q, k - 1]:
        return
    j = k - 1
    while j > 0 and s > scores[t, q, j - 1]:
        scores[t, q, j] = scores[t, q, j - 1]
        backs[t, q, j] = backs[t, q, j - 1]
        j -= 1
    scores[t, q, j] = s
    backs[t, q, j] = b


@njit(cache=True)
def _viterbi1(emit: np.ndarray, trans: np.ndarray, start: np.ndarray):
    """`_viterbi` for k = 1 over plain (n, tags) arrays, transitions read into each tag from one
    contiguous row: the same candidates in the same order, the same sums (s + tr) + e and the
    same strict comparisons (ties keep the earlier tag), so the same score and path bit for bit."""
    n, n_tags = emit.shape
    into = np.ascontiguousarray(trans.T)  # into[t, tp] = trans[tp, t]
    v = np.full((n, n_tags), -np.inf)
    bp = np.full((n, n_tags), -1, dtype=np.int64)
    for t in range(n_tags):
        v[0, t] = start[t] + emit[0, t]
    for i in range(1, n):
        for t in range(n_tags):
            e = emit[i, t]
            if e == -np.inf:
                continue
            top = -np.inf
            arg = -1
            for tp in range(n_tags):
                s = v[i - 1, tp] + into[t, tp] + e
                if s > top:
                    top = s
                    arg = tp
            v[i, t] = top
            bp[i, t] = arg
    best = np.full(1, -np.inf)
    back = np.full(1, -1, dtype=np.int64)
    for t in range(n_tags):
        if v[n - 1, t] > best[0]:
            best[0] = v[n - 1, t]
            back[0] = t
    paths = np.full((1, n), -1, dtype=np.int64)
    if back[0] >= 0:
        t = back[0]
        for i in range(n - 1, -1, -1):
            paths[0, i] = t
            t = bp[i, t]
    return best, paths


@njit(cache=True)
def _viterbi(emit: np.ndarray, trans: np.ndarray, start: np.ndarray, k: int):
    if k == 1:
        return _viterbi1(emit, trans, start)
    n, n_tags = emit.shape
    v = np.full((n, n_tags, k), -np.inf)
    bp = np.full((n, n_tags, k), -1, dtype=np.int64)
    for t in range(n_tags):
        v[0, t, 0] = start[t] + emit[0, t]
    for i in range(1, n):
        for t in range(n_tags):
            e = emit[i, t]
            if e == -np.inf:
                continue
            for tp in range(n_tags):
                tr = trans[tp, t]
                if tr == -np.inf:
                    continue
                for r in range(k):
                    s = v[i - 1, tp, r]
                    if s == -np.inf:
                        break
                    _insert(v[i, t], bp[i, t], s + tr + e, tp * k + r)
    best = np.full(k, -np.inf)
    back = np.full(k, -1, dtype=np.int64)
    for t in range(n_tags):
        for r in range(k):
            if v[n - 1, t, r] == -np.inf:
                break
            _insert(best, back, v[n - 1, t, r], t * k + r)
    paths = np.full((k, n), -1, dtype=np.int64)
    for a in range(k):
        if back[a] < 0:
            continue
        t, r = back[a] // k, back[a] % k
        for i in range(n - 1, -1, -1):
            paths[a, i] = t
            b = bp[i, t, r]
            t, r = b // k, b % k
    return best, paths


@njit(cache=True)
def _viterbi_backend(
    emit: np.ndarray,
    trans: np.ndarray,
    start: np.ndarray,
    tag_kind: np.ndarray,
    tag_frame: np.ndarray,
    succ: np.ndarray,
    k: int,
    future: np.ndarray,
    floor: float,
):
    """V(i, p, L): the k best scores of tag sequences 0..i ending in tag L at pose p.

    Only three kinds of moves exist, so each live (pose, tag) state at i - 1 is extended directly:
    `O` (same pose), `I-X` after `B-X`/`I-X` (same pose), `B-X` to `succ[p, X]` when feasible.
    Arrays are laid out pose-major so that the tags of one pose are contiguous.

    Exact pruning: `future[i, L]` bounds from above what any completion after tag L at i can add
    (the map ignored), and `floor` is the k-th best score of feasible complete sequences already
    known; a partial score with `score + future < floor` can never reach the k best, so it is not
    stored.
    """
    n, n_tags = emit.shape
    n_poses, n_frames = succ.shape
    prev = np.full((n_poses, n_tags, k), -np.inf)
    cur = np.full((n_poses, n_tags, k), -np.inf)
    prev_on = np.zeros(n_poses, dtype=np.bool_)
    cur_on = np.zeros(n_poses, dtype=np.bool_)
    # back pointers are only read where a score is finite, so they need no initialisation
    bp = np.empty((n, n_poses, n_tags, k), dtype=np.int64)
    for t in range(n_tags):  # position 0, from the start pose (id 0)
        s = start[t] + emit[0, t]
        if s == -np.inf:
            continue
        q = 0
        if tag_kind[t] == 1:
            q = succ[0, tag_frame[t]]
        elif tag_kind[t] == 2:
            continue
        if q >= 0 and not s + future[0, t] < floor:
            prev[q, t, 0] = s
            prev_on[q] = True
    top_s = np.empty(k)
    top_b = np.empty(k, dtype=np.int64)
    live = np.empty(n_tags, dtype=np.int64)
    for i in range(1, n):
        for p in range(n_poses):
            if cur_on[p]:
                cur[p, :, :] = -np.inf
                cur_on[p] = False
        bpi = bp[i]
        for p in range(n_poses):
            if not prev_on[p]:
                continue
            n_live = 0
            for tp in range(n_tags):
                if prev[p, tp, 0] > -np.inf:
                    live[n_live] = tp
                    n_live += 1
            # O and B-X: the best over every live previous tag at pose p
            for x in range(-1, n_frames):
                if x < 0:
                    t, q = 0, p
                else:
                    q = succ[p, x]
                    if q < 0:
                        continue
                    t = 1 + 2 * x
                e = emit[i, t]
                if e == -np.inf:
                    continue
                bound = floor - e - future[i, t]  # a predecessor score below this cannot matter
                top_s[:] = -np.inf
                for j in range(n_live):
                    tp = live[j]
                    tr = trans[tp, t]
                    if tr == -np.inf:
                        continue
                    for r in range(k):
                        s = prev[p, tp, r]
                        if s == -np.inf or s + tr < bound:
                            break
                        _insert(top_s, top_b, s + tr, (p * n_tags + tp) * k + r)
                for r in range(k):
                    if top_s[r] == -np.inf:
                        break
                    _insert_at(cur, bpi, q, t, top_s[r] + e, top_b[r])
                    cur_on[q] = True
            # I-X: only after B-X or I-X, at the same pose
            for j in range(n_live):
                tp = live[j]
                if tag_kind[tp] == 0:
                    continue
                t = 2 + 2 * tag_frame[tp]
                tr = trans[tp, t]
                e = emit[i, t]
                if tr == -np.inf or e == -np.inf:
                    continue
                bound = floor - future[i, t]
                for r in range(k):
                    s = prev[p, tp, r] + tr + e
                    if s < bound or s == -np.inf:
                        break
                    _insert_at(cur, bpi, p, t, s, (p * n_tags + tp) * k + r)
                    cur_on[p] = True
        prev, cur = cur, prev
        prev_on, cur_on = cur_on, prev_on
    best = np.full(k, -np.inf)
    back = np.full(k, -1, dtype=np.int64)
    for p in range(n_poses):
        if not prev_on[p]:
            continue
        for t in range(n_tags):
            for r in range(k):
                if prev[p, t, r] == -np.inf:
                    break
                _insert(best, back, prev[p, t, r], (p * n_tags + t) * k + r)
    paths = np.full((k, n), -1, dtype=np.int64)
    for a in range(k):
        if back[a] < 0:
            continue
        b = back[a]
        for i in range(n - 1, -1, -1):
            r = b % k
            t = (b // k) % n_tags
            p = b // (k * n_tags)
            paths[a, i] = t
            if i > 0:
                b = bp[i, p, t, r]
    return best, paths


@njit(cache=True)
def _viterbi_backend1(
    emit: np.ndarray,
    trans: np.ndarray,
    start: np.ndarray,
    tag_kind: np.ndarray,
    tag_frame: np.ndarray,
    succ: np.ndarray,
    future: np.ndarray,
    floor: float,
):
    """`_viterbi_backend` for k = 1, with plain floats where that keeps k-long lists: the same states
    visited in the same order, the same comparisons (ties keep the earlier candidate) and the same
    sums, so the same best score bit for bit and the same path. Which (pose, tag) cells hold a
    score is a bit mask per pose (tags < 64), so a position starts without clearing rows and the
    live tags of a pose come out of its mask in ascending order; each pose walks only its feasible
    frames. Training (k = 1 throughout) spends most of a backend system's time here.
    """
    n, n_tags = emit.shape
    n_poses, n_frames = succ.shape
    prev = np.empty((n_poses, n_tags))
    cur = np.empty((n_poses, n_tags))
    prev_set = np.zeros(n_poses, dtype=np.int64)  # bit t: prev[p, t] holds a score (else -inf)
    cur_set = np.zeros(n_poses, dtype=np.int64)
    bp = np.empty((n, n_poses, n_tags), dtype=np.int64)
    # the frames feasible from each pose, ascending
    feas = np.empty((n_poses, n_frames), dtype=np.int64)
    n_feas = np.zeros(n_poses, dtype=np.int64)
    for p in range(n_poses):
        for x in range(n_frames):
            if succ[p, x] >= 0:
                feas[p, n_feas[p]] = x
                n_feas[p] += 1
    for t in range(n_tags):
        s = start[t] + emit[0, t]
        if s == -np.inf:
            continue
        q = 0
        if tag_kind[t] == 1:
            q = succ[0, tag_frame[t]]
        elif tag_kind[t] == 2:
            continue
        if q >= 0 and not s + future[0, t] < floor:
            prev[q, t] = s
            prev_set[q] |= 1 << t
    live = np.empty(n_tags, dtype=np.int64)
    for i in range(1, n):
        for p in range(n_poses):
            cur_set[p] = 0
        bpi = bp[i]
        for p in range(n_poses):
            m = prev_set[p]
            if m == 0:
                continue
            n_live = 0
            while m != 0:
                low = m & -m
                live[n_live] = _BIT_INDEX[low % 67]
                n_live += 1
                m ^= low
            for jx in range(-1, n_feas[p]):
                if jx < 0:
                    t, q = 0, p
                else:
                    x = feas[p, jx]
                    q = succ[p, x]
                    t = 1 + 2 * x
                e = emit[i, t]
                if e == -np.inf:
                    continue
                bound = floor - e - future[i, t]
                top = -np.inf
                top_b = -1
                for j in range(n_live):
                    tp = live[j]
                    tr = trans[tp, t]
                    if tr == -np.inf:
                        continue
                    s = prev[p, tp]
                    if s + tr < bound:
                        continue
                    if s + tr > top:
                        top = s + tr
                        top_b = p * n_tags + tp
                if top == -np.inf:
                    continue
                s = top + e
                bit = 1 << t
                if cur_set[q] & bit == 0 or s > cur[q, t]:
                    cur[q, t] = s
                    bpi[q, t] = top_b
                    cur_set[q] |= bit
            for j in range(n_live):
                tp = live[j]
                if tag_kind[tp] == 0:
                    continue
                t = 2 + 2 * tag_frame[tp]
                tr = trans[tp, t]
                e = emit[i, t]
                if tr == -np.inf or e == -np.inf:
                    continue
                s = prev[p, tp] + tr + e
                if s < floor - future[i, t] or s == -np.inf:
                    continue
                bit = 1 << t
                if cur_set[p] & bit == 0 or s > cur[p, t]:
                    cur[p, t] = s
                    bpi[p, t] = p * n_tags + tp
                    cur_set[p] |= bit
        prev, cur = cur, prev
        prev_set, cur_set = cur_set, prev_set
    best = np.full(1, -np.inf)
    back = np.full(1, -1, dtype=np.int64)
    for p in range(n_poses):
        m = prev_set[p]
        while m != 0:
            low = m & -m
            t = _BIT_INDEX[low % 67]
            m ^= low
            v = prev[p, t]
            if v > best[0]:
                best[0] = v
                back[0] = p * n_tags + t
    paths = np.full((1, n), -1, dtype=np.int64)
    if back[0] >= 0:
        b = back[0]
        for i in range(n - 1, -1, -1):
            t = b % n_tags
            p = b // n_tags
            paths[0, i] = t
            if i > 0:
                b = bp[i, p, t]
    return best, paths


@njit(cache=True)
def _future_bound(emit: np.ndarray, trans: np.ndarray) -> np.ndarray:
    """future[i, L]: the best score tags i+1..n-1 can add after tag L at i, ignoring the map."""
    n, n_tags = emit.shape
    future = np.zeros((n, n_tags))
    for i in range(n - 2, -1, -1):
        for t in range(n_tags):
            best = -np.inf
            for u in range(n_tags):
                s = trans[t, u] + emit[i + 1, u] + future[i + 1, u]
                if s > best:
                    best = s
            future[i, t] = best
    return future


@njit(cache=True)
def _repaired(
    path: np.ndarray, emit: np.ndarray, trans: np.ndarray, tag_kind: np.ndarray, tag_frame: np.ndarray, succ: np.ndarray
) -> np.ndarray:
    """A feasible, well-formed sequence close to `path`: left to right, each segment keeps its span
    and takes the best scoring frame feasible from the pose the earlier segments leave (its own
    when feasible), or becomes O when none is. Only a floor for pruning, so greedy is enough."""
    n = path.shape[0]
    out = path.copy()
    p = 0
    i = 0
    while i < n:
        if tag_kind[out[i]] != 1:
            i += 1
            continue
        end = i + 1
        while end < n and tag_kind[path[end]] == 2 and tag_frame[path[end]] == tag_frame[path[i]]:
            end += 1
        after = path[end] if end < n else -1
        best_x, best_s = -1, -np.inf
        for x in range(-1, succ.shape[1]):
            if x >= 0 and succ[p, x] < 0:
                continue
            first = 0 if x < 0 else 1 + 2 * x
            inner = 0 if x < 0 else 2 + 2 * x
            sc = emit[i, first] + (trans[out[i - 1], first] if i > 0 else 0.0)
            for j in range(i + 1, end):
                sc += emit[j, inner] + trans[first if j == i + 1 else inner, inner]
            if after >= 0:
                sc += trans[first if end == i + 1 else inner, after]
            if x == tag_frame[path[i]] and sc > -np.inf:
                best_x, best_s = x, sc  # its own frame, feasible: keep it
                break
            if sc > best_s:
                best_x, best_s = x, sc
        first = 0 if best_x < 0 else 1 + 2 * best_x
        inner = 0 if best_x < 0 else 2 + 2 * best_x
        out[i] = first
        for j in range(i + 1, end):
            out[j] = inner
        if best_x >= 0:
            p = succ[p, best_x]
        i = end
    return out


@njit(cache=True)
def _score(emit: np.ndarray, trans: np.ndarray, start: np.ndarray, path: np.ndarray) -> float:
    s = start[path[0]] + emit[0, path[0]]
    for i in range(1, path.shape[0]):
        s += trans[path[i - 1], path[i]] + emit[i, path[i]]
    return s


@njit(cache=True)
def best_tags(
    state: np.ndarray,
    trans: np.ndarray,
    start: np.ndarray,
    labels: np.ndarray,
    indptr: np.ndarray,
    indices: np.ndarray,
    succ: np.ndarray,
    hints: np.ndarray,
    backend: bool,
) -> np.ndarray:
    """The best tag ids of one instruction (CSR token features) in one compiled call: the path of
    `ChainScorer(...).best((indptr, indices), succ if backend else None, 1, hints)`, by the same
    steps on the same arrays (`hints`: (m, n), one per row). Training decodes every instruction
    in every epoch, and the Python steps between the kernels cost as much as the search."""
    n = indptr.shape[0] - 1
    if n == 0:
        return np.zeros(0, np.int64)
    emit = emissions(state, indptr, indices)
    for t in range(emit.shape[1]):
        if not labels[t]:
            emit[:, t] = -np.inf
    masked_trans = trans + BIO_TRANS_MASK
    masked_start = start + BIO_START_MASK
    if backend:
        best, paths = _decode_backend1(emit, masked_trans, masked_start, succ, hints, np.bool_(True))
    else:
        best, paths = _viterbi1(emit, masked_trans, masked_start)
    return paths[0].copy()


def _check_k(k: int) -> int:
    """Answers hold at most MAX_K analyses; the decoders find one more (`with_actions` drops the empty one)."""
    if not 1 <= k <= MAX_K + 1:
        raise ValueError(f"k must be between 1 and {MAX_K + 1}, not {k}")
    return int(k)


def _results(best: np.ndarray, paths: np.ndarray) -> list[tuple[float, tuple[int, ...]]]:
    return [(float(s), tuple(p.tolist())) for s, p in zip(best, paths) if s > -np.inf]


def decode(
    emit: np.ndarray, trans: np.ndarray, start: np.ndarray, k: int = 1, *, constrained: bool = True
) -> list[tuple[float, tuple[int, ...]]]:
    """The k best tag sequences `(score, tag ids)`, best first. `emit[i, t] = -inf` forbids a tag.

    `constrained=False` is the textbook Viterbi (CRFsuite's own decoder: it may emit `I-X` after
    `O`); the systems always decode constrained.
    """
    k = _check_k(k)
    n = emit.shape[0]
    if n == 0:
        return [(0.0, ())]
    if constrained:
        trans = trans + BIO_TRANS_MASK
        start = start + BIO_START_MASK
    best, paths = _viterbi(
        np.ascontiguousarray(emit, np.float64),
        np.ascontiguousarray(trans, np.float64),
        np.ascontiguousarray(start, np.float64),
        k,
    )
    return _results(best, paths)


def decode_backend(
    emit: np.ndarray,
    trans: np.ndarray,
    start: np.ndarray,
    succ: np.ndarray,
    k: int = 1,
    *,
    shortcut: bool = True,
    hints: Sequence[Sequence[int]] = (),
) -> list[tuple[float, tuple[int, ...]]]:
    """The k best well-formed tag sequences whose frames are feasible in turn from pose 0 of `succ`
    (`PoseGraph.succ`: pose id x frame index -> next pose id or -1). Never empty: all-O is feasible
    unless `emit` forbids it.

    Shortcut, exact: when the plain decoder's k best are all feasible and each scores clearly above
    the next (by more than rounding could blur), they are the k best feasible sequences, in that
    order, and the map-aware search would return exactly them: it is skipped, and their scores are
    summed in the order that search sums them. `shortcut=False` always searches (tests compare).

    `hints`: more tag sequences of this length (e.g. the gold one and the last prediction, in
    training), repaired and scored like the plain k + 1 best: feasible sequences that may raise the
    pruning floor. Any hints give the same result; good ones only make the search faster."""
    k = _check_k(k)
    n = emit.shape[0]
    if n == 0:
        return [(0.0, ())]
    succ = np.ascontiguousarray(succ, np.int64)
    if succ.ndim != 2 or succ.shape[1] != N_FRAMES or succ.shape[0] < 1:
        raise ValueError(f"succ must be (poses, {N_FRAMES}), not {succ.shape}")
    emit = np.ascontiguousarray(emit, np.float64)
    trans = np.ascontiguousarray(trans + BIO_TRANS_MASK, np.float64)
    start = np.ascontiguousarray(start + BIO_START_MASK, np.float64)
    # A floor for exact pruning: the k-th best of some distinct feasible sequences, namely the
    # plain k + 1 best repaired (infeasible segments relabelled with a feasible frame, or O).
    # k + 1 is the fewest the shortcut needs; a (k + 2)-th path cost more time than it pruned.
    # At k = 1 the plain best comes first alone: the runner-up only matters to the shortcut, so it
    # is found only when the best is feasible as it is (the best of a 2-best run is the 1-best).
    if k == 1:
        rows = [np.asarray(h, np.int64) for h in hints]
        fitting = [h for h in rows if h.shape == (n,)]
        packed = np.array(fitting, np.int64).reshape(len(fitting), n)
        return _results(*_decode_backend1(emit, trans, start, succ, packed, bool(shortcut)))
    plain_best, plain_paths = _viterbi(emit, trans, start, k + 1)
    known: dict[tuple[int, ...], float] = {}
    feasible_first = 0  # how many of the plain best, from the first on, are feasible as they are
    for a, (s, path) in enumerate(zip(plain_best, plain_paths)):
        if s > -np.inf:
            fixed = _repaired(path, emit, trans, TAG_KIND, TAG_FRAME, succ)
            known[tuple(fixed.tolist())] = _score(emit, trans, start, fixed)
            if feasible_first == a and np.array_equal(fixed, path):
                feasible_first += 1
    if shortcut and feasible_first >= k and _separated(plain_best, k):
        return [
            (_search_order_score(emit, trans, start, plain_paths[a]), tuple(plain_paths[a].tolist())) for a in range(k)
        ]
    for hint in hints:
        path = np.asarray(hint, np.int64)
        if path.shape == (n,) and _score(emit, trans, start, path) > -np.inf:
            fixed = _repaired(path, emit, trans, TAG_KIND, TAG_FRAME, succ)
            known[tuple(fixed.tolist())] = _score(emit, trans, start, fixed)
    feasible = sorted((v for v in known.values() if v > -np.inf), reverse=True)
    floor = feasible[k - 1] if len(feasible) >= k else -np.inf
    floor -= 1e-9 * (1.0 + abs(floor)) if np.isfinite(floor) else 0.0  # rounding must not prune a tie
    future = _future_bound(emit, trans)
    best, paths = _viterbi_backend(emit, trans, start, TAG_KIND, TAG_FRAME, succ, k, future, floor)
    return _results(best, paths)


@njit(cache=True)
def _separated(best: np.ndarray, k: int) -> bool:
    """Each of the first k scores exceeds the next one by more than rounding error (-inf: none)."""
    for a in range(k):
        nxt = best[a + 1]
        if not (best[a] > -np.inf and (nxt == -np.inf or best[a] - nxt > 1e-9 * (1.0 + abs(best[a])))):
            return False
    return True


@njit(cache=True)
def _search_order_score(emit: np.ndarray, trans: np.ndarray, start: np.ndarray, path: np.ndarray) -> float:
    """A path's score summed as `_viterbi_backend` sums it: ((s + trans) + emit) token by token."""
    s = start[path[0]] + emit[0, path[0]]
    for i in range(1, path.shape[0]):
        s = (s + trans[path[i - 1], path[i]]) + emit[i, path[i]]
    return s


@njit(cache=True)
def _same(a: np.ndarray, b: np.ndarray) -> bool:
    if a.shape[0] != b.shape[0]:
        return False
    for i in range(a.shape[0]):
        if a[i] != b[i]:
            return False
    return True


@njit(cache=True)
def _decode_backend1(
    emit: np.ndarray, trans: np.ndarray, start: np.ndarray, succ: np.ndarray, hints: np.ndarray, shortcut: bool
):
    """`decode_backend` at k = 1, every step in one compiled call: training decodes thousands of
    short sentences, and the Python steps between the kernels cost as much as the search. The same
    steps in the same order (see `decode_backend`); `hints` is (m, n), one hint per row. Returns
    (best, paths) like the kernels."""
    plain_best, plain_paths = _viterbi1(emit, trans, start)
    if plain_best[0] > -np.inf:
        if _same(_repaired(plain_paths[0], emit, trans, TAG_KIND, TAG_FRAME, succ), plain_paths[0]):
            # np.int64 / np.bool_ arguments: run-time values; a literal would compile another copy
            plain_best, plain_paths = _viterbi(emit, trans, start, np.int64(2))
    floor = -np.inf  # at k = 1 the floor is the best of the known feasible scores
    feasible_first = 0
    for a in range(plain_best.shape[0]):
        if plain_best[a] > -np.inf:
            fixed = _repaired(plain_paths[a], emit, trans, TAG_KIND, TAG_FRAME, succ)
            floor = max(floor, _score(emit, trans, start, fixed))
            if feasible_first == a and _same(fixed, plain_paths[a]):
                feasible_first += 1
    if shortcut and feasible_first >= 1 and _separated(plain_best, np.int64(1)):
        best = np.full(1, _search_order_score(emit, trans, start, plain_paths[0]))
        return best, plain_paths[:1].copy()
    for h in range(hints.shape[0]):
        if _score(emit, trans, start, hints[h]) > -np.inf:
            fixed = _repaired(hints[h], emit, trans, TAG_KIND, TAG_FRAME, succ)
            floor = max(floor, _score(emit, trans, start, fixed))
    if np.isfinite(floor):
        floor -= 1e-9 * (1.0 + abs(floor))  # rounding must not prune a tie
    future = _future_bound(emit, trans)
    return _viterbi_backend1(emit, trans, start, TAG_KIND, TAG_FRAME, succ, future, floor)


def path_score(emit: np.ndarray, trans: np.ndarray, start: np.ndarray, tags: tuple[int, ...]) -> float:
    """The score of one tag sequence (for tests and for scoring a given annotation)."""
    if not tags:
        return 0.0
    s = start[tags[0]] + sum(emit[i, t] for i, t in enumerate(tags))
    return float(s + sum(trans[a, b] for a, b in zip(tags, tags[1:])))


def tags_to_ids(tags: list[str] | tuple[str, ...]) -> tuple[int, ...]:
    return tuple(TAG_ID[t] for t in tags)


def ids_to_tags(ids: tuple[int, ...]) -> list[str]:
    return [TAGS[i] for i in ids]


# ---- the linear-chain scorer shared by crf, crf-backend, perceptron, perceptron-backend ---------


def frames_to_mask(frame_ids: set[int] | frozenset[int]) -> np.ndarray:
    """The label set: O plus B-/I- of the given frames (the frames seen in training)."""
    mask = np.zeros(N_TAGS, dtype=bool)
    mask[OUT] = True
    for f in frame_ids:
        mask[1 + 2 * f] = mask[2 + 2 * f] = True
    return mask


@dataclass(frozen=True)
class ChainScorer:
    """Linear-chain weights over a fixed vocabulary: `state[feature, tag]`, `trans[tag, tag]`,
    `start[tag]`; `labels` masks the tags the model may output (the frames seen in training)."""

    vocabulary: Vocabulary
    state: np.ndarray
    trans: np.ndarray
    start: np.ndarray
    labels: np.ndarray

    def __post_init__(self) -> None:
        f = len(self.vocabulary)
        if (
            self.state.shape != (f, N_TAGS)
            or self.trans.shape != (N_TAGS, N_TAGS)
            or self.start.shape != (N_TAGS,)
            or self.labels.shape != (N_TAGS,)
        ):
            raise ValueError(
                f"linear-chain weights: state {self.state.shape}, trans {self.trans.shape}, start "
                f"{self.start.shape}, labels {self.labels.shape} do not fit {f} features x {N_TAGS} tags"
            )

    def encode(self, tokens: Sequence[str]) -> tuple[np.ndarray, np.ndarray]:
        return self.vocabulary.encode_tokens(tokens)  # == encode(token_features(tokens)), cached ids

    def emit(self, encoded: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        e = emissions(self.state, encoded[0], encoded[1])
        e[:, ~self.labels] = -np.inf
        return e

    def best(
        self,
        encoded: tuple[np.ndarray, np.ndarray],
        succ: np.ndarray | None,
        k: int = 1,
        hints: Sequence[Sequence[int]] = (),
    ):
        """k best `(score, tag ids)`: plain when `succ` is None, else map-aware from pose 0 (`hints`:
        see `decode_backend`)."""
        e = self.emit(encoded)
        if succ is None:
            return decode(e, self.trans, self.start, k)
        return decode_backend(e, self.trans, self.start, succ, k, hints=hints)

    def analyses(
        self, tokens: Sequence[str], start: Pose, sim: Simulator | None, k: int, backend: bool
    ) -> list[Analysis]:
        succ = sim.pose_graph(start).succ if backend and sim is not None else None
        if backend and sim is None:
            raise ValueError("a backend system needs a simulator (the map) to decode")
        if not 1 <= k <= MAX_K:
            raise ValueError(f"k must be between 1 and {MAX_K}, not {k}")
        encoded = self.encode(list(tokens))

        def found(n: int) -> list[Analysis]:
            return [
                Analysis(tuple(bio_to_segments(ids_to_tags(path))), score)
                for score, path in self.best(encoded, succ, n)
            ]

        out = found(k)
        if any(not a.segments for a in out):  # the empty analysis is among them: one more to keep k
            out = found(k + 1)
        return with_actions(out, k)
