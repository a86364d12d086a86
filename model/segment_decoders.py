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

The back end enters as a pose table `succ[p, L]` (pose after item L from pose p, -1 when the
frame is infeasible there; `O` keeps the pose). The DP state is (position, class, pose), which is
the paper's `V_smm(r, L)` with the pose added: a segment's frame is executed from the pose the
previous segment left, so only feasible frame sequences are ever extended, and the result is the
best feasible structure, exactly. Without a map the table has one pose and every label keeps it.

Each DP cell keeps its k best partial scores (k-best Viterbi). Distinct paths are distinct
structures, and since `O` items have length one, distinct structures are distinct analyses.

Pruning (exact): `outside[r, c]` is the best completion score from position r ignoring the map,
an upper bound. Given `lower`, a score that k distinct feasible structures reach (found by
`decode`), any partial path that cannot reach `lower` even with the best completion is dropped.
"""
from __future__ import annotations

import numpy as np
from numba import njit

NEG = -np.inf


@njit(cache=True)
def outside_scores(seg: np.ndarray, cls: np.ndarray, trans: np.ndarray) -> np.ndarray:
    """`out[r, c]`: best score of items r..n plus the END transition, after an item of class c
    ends at r (the map ignored, so an upper bound for the backend search)."""
    n, dmax, nl = seg.shape
    nc1 = trans.shape[0]
    end = trans.shape[1] - 1
    out = np.full((n + 1, nc1), NEG)
    enter = np.full(nc1, NEG)  # best continuation that starts with an item of class c2 at r
    for c in range(nc1):
        out[n, c] = trans[c, end]
    for q in range(n - 1, -1, -1):
        for c2 in range(nc1):
            enter[c2] = NEG
        for lab in range(nl):
            c2 = cls[lab]
            for d in range(1, min(dmax, n - q) + 1):
                s = seg[q, d - 1, lab]
                if s == NEG:
                    continue
                v = s + out[q + d, c2]
                if v > enter[c2]:
                    enter[c2] = v
        for c in range(nc1):
            best = NEG
            for c2 in range(nc1 - 1):
                v = trans[c, c2] + enter[c2]
                if v > best:
                    best = v
            out[q, c] = best
    return out


@njit(cache=True)
def kbest_segments(
    seg: np.ndarray,
    cls: np.ndarray,
    trans: np.ndarray,
    succ: np.ndarray,
    k: int,
    lower: float,
    outside: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The k best structures: (scores (m,), item starts (m, n), item labels (m, n), lengths (m,)).

    seg: (n, D, NL) float64, -inf where an item is impossible; cls: (NL,) label -> class in
    0..NC-1; trans: (NC+1, NC+1), row NC = START, column NC = END; succ: (P, NL) int64, start pose
    0; lower: prune partial paths whose `score + outside` is below it (-inf: no pruning);
    outside: from `outside_scores` (ignored without pruning). Item i of result j covers
    `starts[j, i] .. starts[j, i+1]` (the last one up to n).
    """
    n, dmax, nl = seg.shape
    nc1 = trans.shape[0]
    nc = nc1 - 1
    npose = succ.shape[0]
    prune = lower > NEG
    tol = 1e-9 * (1.0 + abs(lower)) if prune else 0.0
    floor = lower - tol

    val = np.full((n + 1, nc1, npose, k), NEG)
    b_q = np.zeros((n + 1, nc1, npose, k), np.int32)
    b_c = np.zeros((n + 1, nc1, npose, k), np.int32)
    b_p = np.zeros((n + 1, nc1, npose, k), np.int32)
    b_j = np.zeros((n + 1, nc1, npose, k), np.int32)
    b_l = np.zeros((n + 1, nc1, npose, k), np.int32)
    val[0, nc, 0, 0] = 0.0

    ent = np.full((nc, k), NEG)  # best k ways to start an item of class c2 at q from pose p
    ent_c = np.zeros((nc, k), np.int32)
    ent_j = np.zeros((nc, k), np.int32)

    for q in range(n):
        for p in range(npose):
            alive = False
            for c in range(nc1):
                v = val[q, c, p, 0]
                if v > NEG and (not prune or v + outside[q, c] >= floor):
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
                            ent_c[c2, i] = ent_c[c2, i - 1]
                            ent_j[c2, i] = ent_j[c2, i - 1]
                            i -= 1
                        ent[c2, i] = v
                        ent_c[c2, i] = c
                        ent_j[c2, i] = j
            # extend by one item (q, q + d, lab), executed from pose p
            for lab in range(nl):
                p2 = succ[p, lab]
                if p2 < 0:
                    continue
                c2 = cls[lab]
                if ent[c2, 0] == NEG:
                    continue
                for d in range(1, min(dmax, n - q) + 1):
                    s = seg[q, d - 1, lab]
                    if s == NEG:
                        continue
                    r = q + d
                    for j in range(k):
                        e = ent[c2, j]
                        if e == NEG:
                            break
                        v = e + s
                        if prune and v + outside[r, c2] < floor:
                            break
                        if v <= val[r, c2, p2, k - 1]:
                            break
                        i = k - 1
                        while i > 0 and val[r, c2, p2, i - 1] < v:
                            val[r, c2, p2, i] = val[r, c2, p2, i - 1]
                            b_q[r, c2, p2, i] = b_q[r, c2, p2, i - 1]
                            b_c[r, c2, p2, i] = b_c[r, c2, p2, i - 1]
                            b_p[r, c2, p2, i] = b_p[r, c2, p2, i - 1]
                            b_j[r, c2, p2, i] = b_j[r, c2, p2, i - 1]
                            b_l[r, c2, p2, i] = b_l[r, c2, p2, i - 1]
                            i -= 1
                        val[r, c2, p2, i] = v
                        b_q[r, c2, p2, i] = q
                        b_c[r, c2, p2, i] = ent_c[c2, j]
                        b_p[r, c2, p2, i] = p
                        b_j[r, c2, p2, i] = ent_j[c2, j]
                        b_l[r, c2, p2, i] = lab

    # the k best complete structures, END transition added
    best = np.full(k, NEG)
    best_c = np.zeros(k, np.int32)
    best_p = np.zeros(k, np.int32)
    best_j = np.zeros(k, np.int32)
    for c in range(nc1):
        t = trans[c, nc]
        for p in range(npose):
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
                    best_c[i] = best_c[i - 1]
                    best_p[i] = best_p[i - 1]
                    best_j[i] = best_j[i - 1]
                    i -= 1
                best[i] = v
                best_c[i] = c
                best_p[i] = p
                best_j[i] = j
    m = 0
    while m < k and best[m] > NEG:
        m += 1
    starts = np.zeros((m, max(n, 1)), np.int64)
    labels = np.zeros((m, max(n, 1)), np.int64)
    lengths = np.zeros(m, np.int64)
    tmp_q = np.zeros(max(n, 1), np.int64)
    tmp_l = np.zeros(max(n, 1), np.int64)
    for a in range(m):
        r, c, p, j = n, best_c[a], best_p[a], best_j[a]
        cnt = 0
        while r > 0:
            q = b_q[r, c, p, j]
            tmp_q[cnt] = q
            tmp_l[cnt] = b_l[r, c, p, j]
            cnt += 1
            c, p, j = b_c[r, c, p, j], b_p[r, c, p, j], b_j[r, c, p, j]
            r = q
        for i in range(cnt):
            starts[a, i] = tmp_q[cnt - 1 - i]
            labels[a, i] = tmp_l[cnt - 1 - i]
        lengths[a] = cnt
    return best[:m].copy(), starts, labels, lengths


def free_succ(n_labels: int) -> np.ndarray:
    """The pose table without a map: one pose that every label keeps."""
    return np.zeros((1, n_labels), np.int64)


def map_succ(frame_succ: np.ndarray) -> np.ndarray:
    """PoseGraph.succ (P, 18) -> the decoder's (P, 19) table: label 0 (`O`) keeps the pose."""
    frame_succ = np.asarray(frame_succ)
    keep = np.arange(frame_succ.shape[0], dtype=np.int64)[:, None]
    return np.ascontiguousarray(np.concatenate([keep, frame_succ.astype(np.int64)], axis=1))


Items = tuple[tuple[int, int, int], ...]
"""A structure as (start, end, label) items covering all tokens."""


def _unpack(n: int, scores: np.ndarray, starts: np.ndarray, labels: np.ndarray,
            lengths: np.ndarray) -> list[tuple[float, Items]]:
    out: list[tuple[float, Items]] = []
    for a in range(scores.shape[0]):
        m = int(lengths[a])
        qs = [int(x) for x in starts[a, :m]] + [n]
        out.append((float(scores[a]), tuple((qs[i], qs[i + 1], int(labels[a, i])) for i in range(m))))
    return out


def _feasible(items: Items, succ: np.ndarray) -> bool:
    p = 0
    for _, _, lab in items:
        p = int(succ[p, lab])
        if p < 0:
            return False
    return True


def _score_all_outside(seg: np.ndarray, cls: np.ndarray, trans: np.ndarray) -> float:
    n = seg.shape[0]
    c_o, start, end = int(cls[0]), trans.shape[0] - 1, trans.shape[1] - 1
    if n == 0:
        return float(trans[start, end])
    total = trans[start, c_o] + trans[c_o, end] + (n - 1) * trans[c_o, c_o] + seg[:, 0, 0].sum()
    return float(total)


def decode(seg: np.ndarray, cls: np.ndarray, trans: np.ndarray, succ: np.ndarray | None = None,
           k: int = 1, *, prune: bool = True) -> list[tuple[float, Items]]:
    """The k best distinct structures (best first) whose labels are feasible in sequence in `succ`
    (None: no map). With a map and `prune`, an unconstrained k-best run first supplies the
    answer when its structures are all feasible, and otherwise a lower bound for exact pruning.
    """
    seg = np.ascontiguousarray(seg, dtype=np.float64)
    cls = np.ascontiguousarray(cls, dtype=np.int64)
    trans = np.ascontiguousarray(trans, dtype=np.float64)
    n, _, nl = seg.shape
    if not 1 <= k <= 64:
        raise ValueError(f"k must be between 1 and 64, not {k}")
    if n == 0:
        return [(float(trans[-1, -1]), ())]
    no_bound = np.zeros((1, 1))
    free = free_succ(nl)
    if succ is None:
        return _unpack(n, *kbest_segments(seg, cls, trans, free, k, NEG, no_bound))
    succ = np.ascontiguousarray(succ, dtype=np.int64)
    lower = NEG
    outside = no_bound
    if prune:
        wide = _unpack(n, *kbest_segments(seg, cls, trans, free, k + 4, NEG, no_bound))
        ok = [w for w in wide if _feasible(w[1], succ)]
        if len(ok) >= k and all(_feasible(w[1], succ) for w in wide[:k]):
            return ok[:k]
        feasible_scores = [s for s, _ in ok]
        if not any(all(lab == 0 for _, _, lab in items) for _, items in ok):
            feasible_scores.append(_score_all_outside(seg, cls, trans))
        if len(feasible_scores) >= k:
            lower = sorted(feasible_scores, reverse=True)[k - 1]
            outside = outside_scores(seg, cls, trans)
    return _unpack(n, *kbest_segments(seg, cls, trans, succ, k, lower, outside))
