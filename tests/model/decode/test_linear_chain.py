"""Linear-chain decoders against brute-force enumeration of every tag sequence."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tests.helpers.chain_scores import random_chain_scores
from wayframe.model.decode.chain import (
    N_FRAMES,
    N_TAGS,
    TAG_FRAME,
    TAG_KIND,
    decode,
    decode_backend,
    emissions,
    path_score,
)


def _all_sequences(tags: list[int], n: int) -> np.ndarray:
    return np.array(list(itertools.product(tags, repeat=n)), dtype=np.int64).reshape(-1, n)


def _scores(seqs: np.ndarray, emit, trans, start) -> np.ndarray:
    n = seqs.shape[1]
    s = start[seqs[:, 0]] + emit[np.arange(n)[None, :], seqs].sum(axis=1)
    for i in range(1, n):
        s = s + trans[seqs[:, i - 1], seqs[:, i]]
    return s


def _well_formed(seqs: np.ndarray) -> np.ndarray:
    kind, frame = TAG_KIND[seqs], TAG_FRAME[seqs]
    ok = kind[:, 0] != 2
    for i in range(1, seqs.shape[1]):
        ok &= (kind[:, i] != 2) | (frame[:, i - 1] == frame[:, i])
    return ok


def _feasible(seqs: np.ndarray, succ: np.ndarray) -> np.ndarray:
    pose = np.zeros(len(seqs), dtype=np.int64)
    ok = np.ones(len(seqs), dtype=bool)
    for i in range(seqs.shape[1]):
        b = ok & (TAG_KIND[seqs[:, i]] == 1)
        nxt = succ[pose[b], TAG_FRAME[seqs[b, i]]]
        pose[b] = np.maximum(nxt, 0)
        ok[np.flatnonzero(b)[nxt < 0]] = False
    return ok


def _random_problem(rng, n: int, frames: list[int]):
    tags = [0] + [t for f in frames for t in (1 + 2 * f, 2 + 2 * f)]
    emit = np.full((n, N_TAGS), -np.inf)
    emit[:, tags] = np.round(rng.normal(size=(n, len(tags))), 3)
    trans = np.round(rng.normal(size=(N_TAGS, N_TAGS)), 3)
    start = np.round(rng.normal(size=N_TAGS), 3)
    return tags, emit, trans, start


def _random_pose_graph(rng, n_poses: int, density: float = 0.3) -> np.ndarray:
    """A random small map's pose table: each frame feasible from a pose with probability `density`
    (dense tables make the plain best path feasible more often, which exercises the pruning floor)."""
    succ = rng.integers(0, n_poses, size=(n_poses, N_FRAMES))
    succ[rng.random(succ.shape) > density] = -1
    return succ


def _expect_same(got, brute_scores: np.ndarray, seqs: np.ndarray, k: int, emit, trans, start) -> None:
    order = np.sort(brute_scores)[::-1][:k]
    assert len(got) == min(k, len(brute_scores))
    np.testing.assert_allclose([s for s, _ in got], order, atol=1e-9)
    paths = [p for _, p in got]
    assert len(set(paths)) == len(paths), "k-best analyses must be distinct"
    valid = {tuple(s) for s in seqs}
    for score, path in got:
        assert path in valid
        assert path_score(emit, trans, start, path) == pytest.approx(score)


@pytest.mark.parametrize("seed", range(40))
def test_plain_viterbi_equals_brute_force(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 7))
    frames = sorted(rng.choice(N_FRAMES, size=2 if n > 4 else 3, replace=False).tolist())
    tags, emit, trans, start = _random_problem(rng, n, frames)
    seqs = _all_sequences(tags, n)
    k = int(rng.integers(1, 6))
    for constrained in (True, False):
        keep = _well_formed(seqs) if constrained else np.ones(len(seqs), bool)
        got = decode(emit, trans, start, k, constrained=constrained)
        _expect_same(got, _scores(seqs[keep], emit, trans, start), seqs[keep], k, emit, trans, start)


@pytest.mark.parametrize("density", [0.3, 0.9])
@pytest.mark.parametrize("seed", range(40))
def test_map_aware_viterbi_equals_brute_force(seed: int, density: float) -> None:
    rng = np.random.default_rng(1000 + seed)
    n = int(rng.integers(1, 7))
    frames = sorted(rng.choice(N_FRAMES, size=2 if n > 4 else 3, replace=False).tolist())
    tags, emit, trans, start = _random_problem(rng, n, frames)
    succ = _random_pose_graph(rng, int(rng.integers(1, 7)), density)
    seqs = _all_sequences(tags, n)
    keep = _well_formed(seqs) & _feasible(seqs, succ)
    k = int(rng.integers(1, 6))
    got = decode_backend(emit, trans, start, succ, k)
    _expect_same(got, _scores(seqs[keep], emit, trans, start), seqs[keep], k, emit, trans, start)


@pytest.mark.parametrize("seed", range(6))
def test_all_37_tags_short_inputs(seed: int) -> None:
    """Every tag allowed, every frame possibly feasible: length 3 (37^3 sequences)."""
    rng = np.random.default_rng(50 + seed)
    tags, emit, trans, start = _random_problem(rng, 3, list(range(N_FRAMES)))
    seqs = _all_sequences(tags, 3)
    succ = _random_pose_graph(rng, 4)
    got = decode(emit, trans, start, 5)
    wf = _well_formed(seqs)
    _expect_same(got, _scores(seqs[wf], emit, trans, start), seqs[wf], 5, emit, trans, start)
    keep = wf & _feasible(seqs, succ)
    got = decode_backend(emit, trans, start, succ, 5)
    _expect_same(got, _scores(seqs[keep], emit, trans, start), seqs[keep], 5, emit, trans, start)


def test_backend_never_executes_an_infeasible_frame() -> None:
    """With no frame feasible, the only answer is all-O even when B- tags score far higher."""
    emit = np.zeros((4, N_TAGS))
    emit[:, 1::2] = 10.0
    succ = np.full((1, N_FRAMES), -1)
    got = decode_backend(emit, np.zeros((N_TAGS, N_TAGS)), np.zeros(N_TAGS), succ, 5)
    assert got == [(0.0, (0, 0, 0, 0))]
    assert decode(emit, np.zeros((N_TAGS, N_TAGS)), np.zeros(N_TAGS))[0][0] == 40.0


def test_empty_input_and_bad_k() -> None:
    z = np.zeros((0, N_TAGS))
    assert decode(z, np.zeros((N_TAGS, N_TAGS)), np.zeros(N_TAGS)) == [(0.0, ())]
    with pytest.raises(ValueError):
        decode(
            np.zeros((2, N_TAGS)), np.zeros((N_TAGS, N_TAGS)), np.zeros(N_TAGS), k=7
        )  # one more than MAX_K answers hold is allowed: with_actions drops the empty one


def test_emissions_sum_feature_rows() -> None:
    w = np.arange(12, dtype=np.float64).reshape(4, 3)
    indptr = np.array([0, 2, 2, 3])
    indices = np.array([0, 3, 1])
    np.testing.assert_allclose(emissions(w, indptr, indices), [[9, 11, 13], [0, 0, 0], [3, 4, 5]])


@pytest.mark.parametrize("integer", [True, False])
def test_the_one_best_viterbi_is_the_first_of_the_two_best_bit_for_bit(integer: bool) -> None:
    """`_viterbi` at k = 1 (its own loop, which training runs) against the head of its k = 2 list:
    the same score bytes and the same path, with ties (integer weights) and forbidden tags."""
    from wayframe.model.decode import chain

    rng = np.random.default_rng(21 if integer else 22)
    for trial in range(300):
        n = int(rng.integers(1, 20))
        emit, trans, start = random_chain_scores(rng, n, integer)
        emit[:, rng.random(N_TAGS) < 0.3] = -np.inf
        emit[rng.random((n, N_TAGS)) < 0.05] = -np.inf
        trans = trans + chain.BIO_TRANS_MASK
        start = start + chain.BIO_START_MASK
        one_s, one_p = chain._viterbi(emit, trans, start, 1)
        two_s, two_p = chain._viterbi(emit, trans, start, 2)
        assert one_s[:1].tobytes() == two_s[:1].tobytes(), trial
        assert np.array_equal(one_p[0], two_p[0]) or one_s[0] == -np.inf, trial
