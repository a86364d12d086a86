"""Exact k-best Viterbi over segmentations, with the map's pose in the search state (numba).

One decoder serves the three segment systems. A structure covers the tokens `0..n` with items
`(q, r, L)`: label `L = 0` is non-action text (`O`, always one token long), `L = 1 + frame.index`
an action segment. The score of a structure is

    sum over items of  trans[class(prev), class(L)] + seg[q, r - q - 1, L]
    + trans[START, class(first)] + trans[class(last), END]

where `class` maps labels to the classes the segment transition sees (the semi-Markov model: the
label itself, so `seg_trans<L' -> L>`; the frame-segment model: `O` or `I`). `seg` already holds
everything inside a segment (segment features and, for the frame-segment model, the slot chains
`V_P(q, r)`); the models build it with prefix sums.

The back end enters as the pose table `succ[p, f]` of `PoseGraph` (pose after frame f from pose
p, -1 when infeasible; `O` keeps the pose). The DP state is (position, class, pose): the paper's
`V_smm(r, L)` with the pose added. A segment's frame is executed from the pose the previous
segment left, so only feasible frame sequences are ever extended, and the result is the best
feasible structure, exactly. Without a map the table has one pose that every frame keeps.

Each DP cell keeps its k best partial scores (k-best Viterbi). Distinct paths are distinct
structures, and since `O` items have length one, distinct structures are distinct analyses.

Pruning, exact: `outside[r, c]` is the best map-free completion after an item of class c ends at
r (an upper bound on any completion), and from a pose where no frame is feasible (a room) only
`O` tokens can follow, so its bound is the all-`O` completion. A beam search over poses first
finds up to k feasible structures; the k-th best of their scores (or of all-`O`, always feasible)
is a floor that the true k best reach, and the exact search drops every partial path whose
score plus bound stays below it. Nothing that could reach the floor is dropped.
"""

from __future__ import annotations

import numpy as np

from wayframe.model.jit import njit

NEG = -np.inf
BEAM = 1
"""Poses per position in the beam search that finds the pruning floor."""

Items = tuple[tuple[int, int, int], ...]
"""A structure as (start, end, label) items covering all tokens."""


@njit(cache=True)
def outside_scores(seg: np.ndarray, cls: np.ndarray, trans: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(out, edge): `out[r, c]` is the best score of items r..n plus END after an item of class c
    ends at r; `edge[q, lab]` the best any item (q, q+d, lab) adds with its completion (both
    ignore the map: upper bounds for the map search)."""
    n, dmax, nl = seg.shape
    nc1 = trans.shape[0]
    end = trans.shape[1] - 1
    out = np.full((n + 1, nc1), NEG)
    edge = np.full((max(n, 1), nl), NEG)
    enter = np.full(nc1, NEG)  # best continuation that starts with an item of class c2 at q
    for c in range(nc1):
        out[n, c] = trans[c, end]
    for q in range(n - 1, -1, -1):
        for c2 in range(nc1):
            enter[c2] = NEG
        for lab in range(nl):
            c2 = cls[lab]
            best = NEG
            for d in range(1, min(dmax, n - q) + 1):
                v = seg[q, d - 1, lab] + out[q + d, c2]
                if v > best:
                    best = v
            edge[q, lab] = best
            if best > enter[c2]:
                enter[c2] = best
        for c in range(nc1):
            best = NEG
            for c2 in range(nc1 - 1):
                v = trans[c, c2] + enter[c2]
                if v > best:
                    best = v
            out[q, c] = best
    return out, edge


@njit(cache=True)
def _outside_o(seg: np.ndarray, cls: np.ndarray, trans: np.ndarray) -> np.ndarray:
    """`out_o[r, c]`: the all-`O` completion after an item of class c ends at r."""
    n = seg.shape[0]
    nc1 = trans.shape[0]
    end = trans.shape[1] - 1
    co = cls[0]
    out = np.full((n + 1, nc1), NEG)
    tail = trans[co, end]  # O tokens r..n-1 after an O at r-1
    for c in range(nc1):
        out[n, c] = trans[c, end]
    for r in range(n - 1, -1, -1):
        for c in range(nc1):
            out[r, c] = trans[c, co] + seg[r, 0, 0] + tail
        tail = trans[co, co] + seg[r, 0, 0] + tail
    return out


@njit(cache=True, inline="always")  # inlined: its two callers pass `top` in two layouts
def _beam_poses(top, active, m_act, out_q, out_o_q, dead, keep, keep_score) -> int:
    """The beam step of the searches at position q: of the poses `active[:m_act]`, the
    `keep.shape[0]` whose best entry (`top[c, p]`: the best score of class c at pose p) plus its
    completion bound is highest go to `keep`, best first (ties keep the earlier pose); returns how
    many were kept."""
    beam = keep.shape[0]
    for i in range(beam):
        keep_score[i] = NEG
    for a in range(m_act):
        p = active[a]
        bp = NEG
        for c in range(top.shape[0]):
            v = top[c, p]
            if v > NEG:
                v += out_o_q[c] if dead[p] else out_q[c]
                if v > bp:
                    bp = v
        if bp > keep_score[beam - 1]:
            i = beam - 1
            while i > 0 and keep_score[i - 1] < bp:
                keep_score[i] = keep_score[i - 1]
                keep[i] = keep[i - 1]
                i -= 1
            keep_score[i] = bp
            keep[i] = p
    kept = 0
    for i in range(beam):
        if keep_score[i] > NEG:
            kept += 1
    return kept


@njit(cache=True)
def _search(seg, cls, trans, succ, k, floor, prune, out, edge, out_o, dead, beam):
    """The k-best DP. Returns (best scores (k,), their final entries, back pointers)."""
    n, dmax, nl = seg.shape
    nc1 = trans.shape[0]
    nc = nc1 - 1
    npose = succ.shape[0]

    val = np.full((n + 1, nc1, npose, k), NEG)
    # back pointers, valid where val is finite: the item (q * nl + label) and the previous
    # entry (class, pose, rank) packed into one integer
    b_item = np.empty((n + 1, nc1, npose, k), np.int64)
    b_prev = np.empty((n + 1, nc1, npose, k), np.int64)
    # poses that have any entry at each position, in order of first arrival
    active = np.empty((n + 1, npose), np.int64)
    n_active = np.zeros(n + 1, np.int64)
    seen = np.zeros((n + 1, npose), np.bool_)
    val[0, nc, 0, 0] = 0.0
    active[0, 0] = 0
    n_active[0] = 1
    seen[0, 0] = True

    ent = np.full((nc, k), NEG)  # best k ways to start an item of class c2 at q from pose p
    ent_prev = np.zeros((nc, k), np.int64)
    keep = np.zeros(max(beam, 1), np.int64)
    keep_score = np.full(max(beam, 1), NEG)

    for q in range(n):
        m_act = n_active[q]
        if beam > 0 and m_act > beam:
            m_act = _beam_poses(val[q, :, :, 0], active[q], m_act, out[q], out_o[q], dead, keep, keep_score)
        for a in range(m_act):
            p = keep[a] if beam > 0 and n_active[q] > beam else active[q, a]
            if prune:
                alive = False
                for c in range(nc1):
                    v = val[q, c, p, 0]
                    if v > NEG and v + (out_o[q, c] if dead[p] else out[q, c]) >= floor:
                        alive = True
                if not alive:
                    continue
            # merge the cell lists of (q, *, p) through the segment transition into each class
            for c2 in range(nc):
                for j in range(k):
                    ent[c2, j] = NEG
                for c in range(nc1):
                    t = trans[c, c2]
                    for j in range(k):
                        v = val[q, c, p, j]
                        if v == NEG:
                            break
                        v += t
                        if v <= ent[c2, k - 1]:
                            break
                        i = k - 1
                        while i > 0 and ent[c2, i - 1] < v:
                            ent[c2, i] = ent[c2, i - 1]
                            ent_prev[c2, i] = ent_prev[c2, i - 1]
                            i -= 1
                        ent[c2, i] = v
                        ent_prev[c2, i] = (c * npose + p) * k + j
            # extend by one item (q, q + d, lab), executed from pose p
            for lab in range(nl):
                p2 = p if lab == 0 else succ[p, lab - 1]
                if p2 < 0:
                    continue
                c2 = cls[lab]
                if ent[c2, 0] == NEG:
                    continue
                if prune and ent[c2, 0] + edge[q, lab] < floor:
                    continue
                for d in range(1, min(dmax, n - q) + 1):
                    s = seg[q, d - 1, lab]
                    if s == NEG:
                        continue
                    r = q + d
                    bound = 0.0
                    if prune:
                        bound = out_o[r, c2] if dead[p2] else out[r, c2]
                    for j in range(k):
                        e = ent[c2, j]
                        if e == NEG:
                            break
                        v = e + s
                        if prune and v + bound < floor:
                            break
                        if v <= val[r, c2, p2, k - 1]:
                            break
                        if not seen[r, p2]:
                            seen[r, p2] = True
                            active[r, n_active[r]] = p2
                            n_active[r] += 1
                        i = k - 1
                        while i > 0 and val[r, c2, p2, i - 1] < v:
                            val[r, c2, p2, i] = val[r, c2, p2, i - 1]
                            b_item[r, c2, p2, i] = b_item[r, c2, p2, i - 1]
                            b_prev[r, c2, p2, i] = b_prev[r, c2, p2, i - 1]
                            i -= 1
                        val[r, c2, p2, i] = v
                        b_item[r, c2, p2, i] = q * nl + lab
                        b_prev[r, c2, p2, i] = ent_prev[c2, j]

    # the k best complete structures, END transition added
    best = np.full(k, NEG)
    best_at = np.zeros(k, np.int64)
    for a in range(n_active[n]):
        p = active[n, a]
        for c in range(nc1):
            t = trans[c, nc]
            for j in range(k):
                v = val[n, c, p, j]
                if v == NEG:
                    break
                v += t
                if v <= best[k - 1]:
                    break
                i = k - 1
                while i > 0 and best[i - 1] < v:
                    best[i] = best[i - 1]
                    best_at[i] = best_at[i - 1]
                    i -= 1
                best[i] = v
                best_at[i] = (c * npose + p) * k + j
    return best, best_at, b_item, b_prev


@njit(cache=True)
def _search_k1(seg, cls, trans, succ, floor, prune, out, edge, out_o, dead, beam):
    """`_search` at k = 1 (training's decode, with the map and pruning): one score per (position,
    class, pose) instead of a k-long list, the same states in the same order, the same sums,
    bounds and strict comparisons, so the same best score and back pointers, shaped as `_search`
    returns them."""
    n, dmax, nl = seg.shape
    nc1 = trans.shape[0]
    nc = nc1 - 1
    npose = succ.shape[0]
    val = np.full((n + 1, nc1, npose), NEG)
    b_item = np.empty((n + 1, nc1, npose), np.int64)
    b_prev = np.empty((n + 1, nc1, npose), np.int64)
    active = np.empty((n + 1, npose), np.int64)
    n_active = np.zeros(n + 1, np.int64)
    seen = np.zeros((n + 1, npose), np.bool_)
    val[0, nc, 0] = 0.0
    active[0, 0] = 0
    n_active[0] = 1
    seen[0, 0] = True
    ent = np.full(nc, NEG)
    ent_prev = np.zeros(nc, np.int64)
    keep = np.zeros(max(beam, 1), np.int64)
    keep_score = np.full(max(beam, 1), NEG)
    for q in range(n):
        m_act = n_active[q]
        beamed = beam > 0 and m_act > beam
        if beamed:
            m_act = _beam_poses(val[q], active[q], m_act, out[q], out_o[q], dead, keep, keep_score)
        for a in range(m_act):
            p = keep[a] if beamed else active[q, a]
            if prune:
                alive = False
                for c in range(nc1):
                    v = val[q, c, p]
                    if v > NEG and v + (out_o[q, c] if dead[p] else out[q, c]) >= floor:
                        alive = True
                if not alive:
                    continue
            for c2 in range(nc):
                ent[c2] = NEG
                for c in range(nc1):
                    v = val[q, c, p]
                    if v == NEG:
                        continue
                    v += trans[c, c2]
                    if v <= ent[c2]:
                        continue
                    ent[c2] = v
                    ent_prev[c2] = c * npose + p
            for lab in range(nl):
                p2 = p if lab == 0 else succ[p, lab - 1]
                if p2 < 0:
                    continue
                c2 = cls[lab]
                e = ent[c2]
                if e == NEG:
                    continue
                if prune and e + edge[q, lab] < floor:
                    continue
                for d in range(1, min(dmax, n - q) + 1):
                    s = seg[q, d - 1, lab]
                    if s == NEG:
                        continue
                    r = q + d
                    v = e + s
                    if prune and v + (out_o[r, c2] if dead[p2] else out[r, c2]) < floor:
                        continue
                    if v <= val[r, c2, p2]:
                        continue
                    if not seen[r, p2]:
                        seen[r, p2] = True
                        active[r, n_active[r]] = p2
                        n_active[r] += 1
                    val[r, c2, p2] = v
                    b_item[r, c2, p2] = q * nl + lab
                    b_prev[r, c2, p2] = ent_prev[c2]
    best = np.full(1, NEG)
    best_at = np.zeros(1, np.int64)
    for a in range(n_active[n]):
        p = active[n, a]
        for c in range(nc1):
            v = val[n, c, p]
            if v == NEG:
                continue
            v += trans[c, nc]
            if v <= best[0]:
                continue
            best[0] = v
            best_at[0] = c * npose + p
    return best, best_at, b_item.reshape((n + 1, nc1, npose, 1)), b_prev.reshape((n + 1, nc1, npose, 1))


@njit(cache=True)
def _search1(seg, cls, trans, succ):
    """`_search` for one pose, k = 1 and no pruning (the map-free systems' decode, in training and
    prediction), over (position, class) arrays: the same candidates, the same sums and the same
    strict comparisons (ties keep the earlier item), so the same best score and back pointers,
    shaped as `_search` returns them. The items from q are walked by length, then label: a cell
    (r, class) still sees its candidates in label order (all from the one length r - q), and the
    scores of one length are a contiguous row."""
    n, dmax, nl = seg.shape
    nc1 = trans.shape[0]
    nc = nc1 - 1
    val = np.full((n + 1, nc1), NEG)
    b_item = np.empty((n + 1, nc1), np.int64)
    b_prev = np.empty((n + 1, nc1), np.int64)
    val[0, nc] = 0.0
    ent = np.empty(nc)
    ent_prev = np.zeros(nc, np.int64)
    allowed = np.ones(nl, np.bool_)
    for lab in range(1, nl):
        allowed[lab] = succ[0, lab - 1] >= 0
    lab_ent = np.empty(nl)  # per label: the best entry score of its class, NEG if it cannot start
    for q in range(n):
        reached = False
        for c in range(nc1):
            if val[q, c] > NEG:
                reached = True
        if not reached:
            continue
        for c2 in range(nc):
            ent[c2] = NEG
            for c in range(nc1):
                v = val[q, c]
                if v == NEG:
                    continue
                v += trans[c, c2]
                if v > ent[c2]:
                    ent[c2] = v
                    ent_prev[c2] = c
        for lab in range(nl):
            lab_ent[lab] = ent[cls[lab]] if allowed[lab] else NEG
        for d in range(1, min(dmax, n - q) + 1):
            r = q + d
            scores = seg[q, d - 1]
            for lab in range(nl):
                e = lab_ent[lab]
                s = scores[lab]
                if e == NEG or s == NEG:
                    continue
                c2 = cls[lab]
                v = e + s
                if v > val[r, c2]:
                    val[r, c2] = v
                    b_item[r, c2] = q * nl + lab
                    b_prev[r, c2] = ent_prev[c2]
    best = np.full(1, NEG)
    best_at = np.zeros(1, np.int64)
    for c in range(nc1):
        v = val[n, c]
        if v == NEG:
            continue
        v += trans[c, nc]
        if v > best[0]:
            best[0] = v
            best_at[0] = c
    return best, best_at, b_item.reshape((n + 1, nc1, 1, 1)), b_prev.reshape((n + 1, nc1, 1, 1))


@njit(cache=True)
def _backtrack(n, nl, k, npose, best, best_at, b_item, b_prev):
    m = 0
    while m < k and best[m] > NEG:
        m += 1
    starts = np.zeros((m, max(n, 1)), np.int64)
    labels = np.zeros((m, max(n, 1)), np.int64)
    lengths = np.zeros(m, np.int64)
    tmp_q = np.zeros(max(n, 1), np.int64)
    tmp_l = np.zeros(max(n, 1), np.int64)
    for a in range(m):
        r, at = n, best_at[a]
        cnt = 0
        while r > 0:
            j = at % k
            p = (at // k) % npose
            c = at // (k * npose)
            item = b_item[r, c, p, j]
            at = b_prev[r, c, p, j]
            tmp_q[cnt] = item // nl
            tmp_l[cnt] = item % nl
            cnt += 1
            r = tmp_q[cnt - 1]
        for i in range(cnt):
            starts[a, i] = tmp_q[cnt - 1 - i]
            labels[a, i] = tmp_l[cnt - 1 - i]
        lengths[a] = cnt
    return best[:m].copy(), starts, labels, lengths


@njit(cache=True)
def kbest_segments(seg, cls, trans, succ, k, prune):
    """The k best structures: (scores (m,), item starts (m, n), item labels (m, n), lengths (m,)).

    seg: (n, D, NL) float64, -inf where an item is impossible; cls: (NL,) label -> class in
    0..NC-1; trans: (NC+1, NC+1), row NC = START, column NC = END; succ: (P, NL-1) integers, the
    pose after frame label L (column L-1) or -1, start pose 0, label 0 (`O`) keeps the pose;
    prune: find a floor with the beam search and prune below it (exact either way). Item i of
    result j covers `starts[j, i] .. starts[j, i+1]` (the last one up to n).
    """
    n, dmax, nl = seg.shape
    npose = succ.shape[0]
    dead = np.zeros(npose, np.bool_)
    # `_search` takes these as run-time values: a literal `False` or `0` in a call would make numba
    # compile (and cache) one more specialisation of it per literal
    off = k < 0
    no_beam = k * 0
    if not prune:
        if k == 1 and npose == 1:
            best, best_at, b_item, b_prev = _search1(seg, cls, trans, succ)
        else:
            dummy = np.zeros((1, 1))
            best, best_at, b_item, b_prev = _search(
                seg, cls, trans, succ, k, NEG, off, dummy, dummy, dummy, dead, no_beam
            )
        return _backtrack(n, nl, k, npose, best, best_at, b_item, b_prev)
    for p in range(npose):
        dead[p] = True
        for f in range(nl - 1):
            if succ[p, f] >= 0:
                dead[p] = False
                break
    out, edge = outside_scores(seg, cls, trans)
    out_o = _outside_o(seg, cls, trans)
    if k == 1:
        best, best_at, b_item, b_prev = _search_k1(
            seg, cls, trans, succ, NEG, off, out, edge, out_o, dead, no_beam + BEAM
        )
    else:
        best, best_at, b_item, b_prev = _search(
            seg, cls, trans, succ, k, NEG, off, out, edge, out_o, dead, no_beam + BEAM
        )
    scores, starts, labels, lengths = _backtrack(n, nl, k, npose, best, best_at, b_item, b_prev)
    m = scores.shape[0]
    floor = NEG
    if m == k:
        floor = scores[k - 1]
    elif m == k - 1:
        # all-O is feasible too: a k-th structure unless the beam found it already
        has_o = False
        for a in range(m):
            all_o = True
            for i in range(lengths[a]):
                if labels[a, i] != 0:
                    all_o = False
            if all_o:
                has_o = True
        if not has_o:
            floor = min(scores[m - 1] if m > 0 else np.inf, out_o[0, trans.shape[0] - 1])
    if floor > NEG:
        floor -= 1e-9 * (1.0 + abs(floor))
    if k == 1:
        best, best_at, b_item, b_prev = _search_k1(
            seg, cls, trans, succ, floor, floor > NEG, out, edge, out_o, dead, no_beam
        )
    else:
        best, best_at, b_item, b_prev = _search(
            seg, cls, trans, succ, k, floor, floor > NEG, out, edge, out_o, dead, no_beam
        )
    return _backtrack(n, nl, k, npose, best, best_at, b_item, b_prev)


def free_succ(n_labels: int) -> np.ndarray:
    """The pose table without a map: one pose that every frame keeps."""
    return np.zeros((1, n_labels - 1), np.int64)


def unpack(
    n: int, scores: np.ndarray, starts: np.ndarray, labels: np.ndarray, lengths: np.ndarray
) -> list[tuple[float, Items]]:
    """`kbest_segments`' arrays -> (score, items) per structure, best first."""
    out: list[tuple[float, Items]] = []
    for a in range(scores.shape[0]):
        m = int(lengths[a])
        qs = starts[a, :m].tolist()  # Python ints, as int() of each would give
        out.append((float(scores[a]), tuple(zip(qs, [*qs[1:], n], labels[a, :m].tolist()))))
    return out


def search_inputs(n_labels: int, succ: np.ndarray | None, prune: bool = True) -> tuple[np.ndarray, bool]:
    """The pose table and pruning flag `kbest_segments` takes for `decode(..., succ, prune=...)`
    (checked; one array type, so the kernel is compiled once)."""
    if succ is None:
        return free_succ(n_labels), False
    if succ.dtype.kind != "i" or succ.ndim != 2 or succ.shape[1] != n_labels - 1:
        raise ValueError(
            f"pose table: expected integers of shape (poses, {n_labels - 1}), got {succ.dtype} {succ.shape}"
        )
    # one array type per argument (int64, C order, writable: a read-only array is another numba
    # type), so that the kernel is compiled once
    return np.require(succ, np.int64, ["C", "W"]), bool(prune)


def decode(
    seg: np.ndarray,
    cls: np.ndarray,
    trans: np.ndarray,
    succ: np.ndarray | None = None,
    k: int = 1,
    *,
    prune: bool = True,
) -> list[tuple[float, Items]]:
    """The k best distinct structures (best first, with scores) whose frames are feasible in
    sequence in the pose table `succ` (`PoseGraph.succ`; None: no map). `prune=False` runs the
    plain exhaustive DP (for tests: the answer is the same)."""
    seg = np.require(seg, np.float64, ["C", "W"])
    cls = np.require(cls, np.int64, ["C", "W"])
    trans = np.require(trans, np.float64, ["C", "W"])
    n, _, nl = seg.shape
    if not 1 <= k <= 64:
        raise ValueError(f"k must be between 1 and 64, not {k}")
    if n == 0:
        return [(float(trans[-1, -1]), ())]
    table, prune = search_inputs(nl, succ, prune)
    return unpack(n, *kbest_segments(seg, cls, trans, table, k, prune))
