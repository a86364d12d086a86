"""The segment decoder kernel against brute-force enumeration of every structure."""

from __future__ import annotations

import numpy as np
import pytest

from wayframe.model.decode.segments import NEG, decode, outside_scores


def enumerate_structures(seg, cls, trans, succ):
    """Every structure (items covering all tokens) feasible in `succ`, with its score."""
    n, dmax, nl = seg.shape
    start, end = trans.shape[0] - 1, trans.shape[1] - 1
    found = []

    def rec(q, c, p, score, items):
        if q == n:
            found.append((score + trans[c, end], tuple(items)))
            return
        for lab in range(nl):
            p2 = p if succ is None or lab == 0 else succ[p, lab - 1]
            if p2 < 0:
                continue
            for d in range(1, min(dmax, n - q) + 1):
                s = seg[q, d - 1, lab]
                if s == NEG:
                    continue
                items.append((q, q + d, lab))
                rec(q + d, cls[lab], p2, score + trans[c, cls[lab]] + s, items)
                items.pop()

    rec(0, start, 0, 0.0, [])
    found.sort(key=lambda t: -t[0])
    return found


def structure_score(items, seg, cls, trans):
    c = trans.shape[0] - 1
    total = 0.0
    for q, r, lab in items:
        total += trans[c, cls[lab]] + seg[q, r - q - 1, lab]
        c = cls[lab]
    return total + trans[c, trans.shape[1] - 1]


def random_problem(rng, *, factorized: bool, with_map: bool):
    n = int(rng.integers(0, 7))
    dmax = int(rng.integers(1, 7))
    nl = int(rng.integers(2, 6))
    seg = rng.normal(size=(n, dmax, nl))
    seg[:, 1:, 0] = NEG  # O items are one token long
    seg[rng.random(seg.shape) < 0.15] = NEG
    seg[:, 0, 0] = rng.normal(size=n)  # O always possible, as in the models
    if factorized:
        cls = np.array([0] + [1] * (nl - 1))
    else:
        cls = np.arange(nl)
    nc = int(cls.max()) + 1
    trans = rng.normal(size=(nc + 1, nc + 1))
    succ = None
    if with_map:
        npose = int(rng.integers(1, 13))
        frame_succ = rng.integers(0, npose, size=(npose, nl - 1))
        frame_succ[rng.random(frame_succ.shape) < 0.55] = -1
        succ = frame_succ
    return seg, cls, trans, succ


@pytest.mark.parametrize("seed", range(120))
@pytest.mark.parametrize("factorized", [False, True])
@pytest.mark.parametrize("with_map", [False, True])
def test_kbest_matches_brute_force(seed, factorized, with_map):
    rng = np.random.default_rng(1000 * seed + 10 * factorized + with_map)
    seg, cls, trans, succ = random_problem(rng, factorized=factorized, with_map=with_map)
    truth = enumerate_structures(seg, cls, trans, succ)
    k = int(rng.integers(1, 6))
    for prune in (True, False):
        got = decode(seg, cls, trans, succ, k, prune=prune)
        assert len(got) == min(k, len(truth))
        np.testing.assert_allclose([s for s, _ in got], [s for s, _ in truth[: len(got)]], rtol=0, atol=1e-9)
        assert len({items for _, items in got}) == len(got)  # distinct
        for score, items in got:
            assert abs(structure_score(items, seg, cls, trans) - score) < 1e-9
            if succ is not None:
                p = 0
                for _, _, lab in items:
                    p = p if lab == 0 else succ[p, lab - 1]
                    assert p >= 0
            bounds = [0] + [r for _, r, _ in items]
            assert [q for q, _, _ in items] == bounds[:-1] and bounds[-1] == seg.shape[0]


def test_map_search_is_exact_where_the_free_best_is_infeasible():
    # two tokens; label 1 alone is best but infeasible from the start pose, label 2 is feasible
    seg = np.full((2, 2, 3), NEG)
    seg[:, 0, 0] = 0.0
    seg[0, 1, 1] = 10.0
    seg[0, 1, 2] = 3.0
    cls = np.array([0, 1, 1])
    trans = np.zeros((3, 3))
    succ = np.array([[-1, 0]])
    assert decode(seg, cls, trans, None, 1)[0] == (10.0, ((0, 2, 1),))
    assert decode(seg, cls, trans, succ, 2) == [(3.0, ((0, 2, 2),)), (0.0, ((0, 1, 0), (1, 2, 0)))]


def test_outside_is_the_best_completion():
    rng = np.random.default_rng(7)
    for _ in range(30):
        seg, cls, trans, _ = random_problem(rng, factorized=bool(rng.integers(2)), with_map=False)
        n = seg.shape[0]
        out, _ = outside_scores(seg, cls, trans)
        start = trans.shape[0] - 1
        if n:
            best = enumerate_structures(seg, cls, trans, None)[0][0]
            assert abs(out[0, start] - best) < 1e-9
        else:
            assert out[0, start] == trans[start, -1]


@pytest.mark.parametrize("integer", [True, False])
def test_the_one_pose_one_best_search_is_the_general_search_bit_for_bit(integer: bool) -> None:
    """`_search1` (the map-free systems' k = 1 decode) against `_search` at one pose and k = 1: the
    same score bytes and the same structure, with ties (integer scores), impossible items and a
    one-pose table that forbids some frames."""
    from wayframe.model.decode import segments as sd

    rng = np.random.default_rng(31 if integer else 32)
    dead, dummy = np.zeros(1, np.bool_), np.zeros((1, 1))
    for trial in range(400):
        n, dmax, nl = int(rng.integers(1, 25)), int(rng.integers(1, 12)), int(rng.integers(2, 20))
        seg = rng.integers(-3, 4, (n, dmax, nl)).astype(float) if integer else rng.normal(size=(n, dmax, nl))
        seg[:, 1:, 0] = NEG
        seg[rng.random(seg.shape) < 0.2] = NEG
        cls = np.array([0] + [1] * (nl - 1)) if trial % 2 else np.arange(nl)
        nc = int(cls.max()) + 1
        trans = rng.integers(-2, 3, (nc + 1, nc + 1)).astype(float) if integer else rng.normal(size=(nc + 1, nc + 1))
        succ = np.zeros((1, nl - 1), np.int64)
        if trial % 3 == 0:
            succ[0, rng.random(nl - 1) < 0.4] = -1
        general = sd._search(seg, cls, trans, succ, 1, NEG, False, dummy, dummy, dummy, dead, 0)
        one = sd._search1(seg, cls, trans, succ)
        assert one[0].tobytes() == general[0].tobytes(), trial
        a = sd._backtrack(n, nl, 1, 1, *general)
        b = sd._backtrack(n, nl, 1, 1, *one)
        assert all(np.array_equal(x, y) for x, y in zip(a, b)), trial


@pytest.mark.parametrize("integer", [True, False])
def test_the_one_best_map_search_is_the_general_search_bit_for_bit(integer: bool) -> None:
    """`_search_k1` (k = 1 with a map: training's decode) against `_search` at k = 1, in both of
    `kbest_segments`' passes (the beam that finds a floor, and the pruned exact search) and
    unpruned: the same score bytes and the same structure, with ties and rooms (dead poses)."""
    from wayframe.model.decode import segments as sd

    rng = np.random.default_rng(41 if integer else 42)
    checked = 0
    for trial in range(300):
        n, dmax, nl = int(rng.integers(1, 20)), int(rng.integers(1, 10)), int(rng.integers(2, 20))
        seg = rng.integers(-3, 4, (n, dmax, nl)).astype(float) if integer else rng.normal(size=(n, dmax, nl))
        seg[:, 1:, 0] = NEG
        seg[rng.random(seg.shape) < 0.2] = NEG
        seg[:, 0, 0] = np.maximum(seg[:, 0, 0], -2.0)  # O always possible, as in the models
        cls = np.array([0] + [1] * (nl - 1)) if trial % 2 else np.arange(nl)
        nc = int(cls.max()) + 1
        trans = rng.integers(-2, 3, (nc + 1, nc + 1)).astype(float) if integer else rng.normal(size=(nc + 1, nc + 1))
        npose = int(rng.integers(1, 15))
        succ = rng.integers(0, npose, size=(npose, nl - 1))
        succ[rng.random(succ.shape) < 0.6] = -1
        dead = np.array([not (succ[p] >= 0).any() for p in range(npose)])
        out, edge = sd.outside_scores(seg, cls, trans)
        out_o = sd._outside_o(seg, cls, trans)
        beam_best = sd._search(seg, cls, trans, succ, 1, NEG, False, out, edge, out_o, dead, 1)[0][0]
        for floor, prune, beam in (
            (NEG, False, 1),
            (NEG, False, 0),
            (beam_best - 1e-9, True, 0),
            (beam_best + 1.0, True, 0),
        ):
            general = sd._search(seg, cls, trans, succ, 1, floor, prune, out, edge, out_o, dead, beam)
            one = sd._search_k1(seg, cls, trans, succ, floor, prune, out, edge, out_o, dead, beam)
            assert one[0].tobytes() == general[0].tobytes(), trial
            a = sd._backtrack(n, nl, 1, npose, *general)
            b = sd._backtrack(n, nl, 1, npose, *one)
            assert all(np.array_equal(x, y) for x, y in zip(a, b)), trial
            checked += a[0].shape[0]
    assert checked > 600  # most searches find a structure
