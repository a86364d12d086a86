"""The map-aware chain decoder's shortcut (plain k best all feasible and clearly separated) and its
pruning hints (gold, last prediction, anything) return exactly what the full map-aware search
returns, scores bit for bit, and perceptron-backend trains to the identical weights with them."""

from __future__ import annotations

import numpy as np
import pytest

import wayframe.model.decode.chain as chain
from tests.helpers.chain_scores import random_chain_scores
from tests.helpers.toydata import START, toy_examples, toy_map
from wayframe.corpus.world.simulator import Simulator
from wayframe.model.decode.chain import N_TAGS, decode_backend
from wayframe.model.systems.registry import train_system


def _tables() -> list[np.ndarray]:
    sim = Simulator(toy_map())
    return [sim.pose_graph(ex.instruction.start).succ for ex in toy_examples(6)]


@pytest.mark.parametrize("integer", [True, False])
def test_the_shortcut_returns_what_the_full_search_returns(integer: bool) -> None:
    rng = np.random.default_rng(3 if integer else 4)
    tables = _tables()
    taken = 0
    for trial in range(300):
        n = int(rng.integers(1, 14))
        emit, trans, start = random_chain_scores(rng, n, integer)
        emit[:, rng.random(N_TAGS) < 0.3] = -np.inf  # labels the model does not know
        emit[:, 0] = np.maximum(emit[:, 0], -1.0)  # O stays possible
        if trial % 3 == 0:  # a strong O bias: the plain best is all O, always feasible
            emit[:, 0] += 8
        succ = tables[trial % len(tables)]
        for k in (1, 2, 3, 5):
            fast = decode_backend(emit, trans, start, succ, k)
            full = decode_backend(emit, trans, start, succ, k, shortcut=False)
            assert fast == full, (trial, k)
            hints = [full[0][1], tuple(int(t) for t in rng.integers(0, N_TAGS, n)), tuple([0] * n), (0,) * (n + 1)]
            assert decode_backend(emit, trans, start, succ, k, shortcut=False, hints=hints) == full, (trial, k)
            plain = chain.decode(emit, trans, start, k)
            taken += fast == plain
    assert taken > 100  # the shortcut case does occur (and is then the plain answer)


def test_perceptron_backend_trains_to_the_same_weights_without_shortcut_or_hints(monkeypatch) -> None:
    """Training's one-call decode (`best_tags`: shortcut, gold and last-prediction hints) against
    the public `decode_backend` with neither, step by step through 4 epochs: identical weights."""
    import wayframe.model.systems.chain_perceptron as chain_perceptron

    examples = toy_examples(80)
    maps = {"toy": toy_map()}
    fast = train_system("perceptron-backend", examples, maps, epochs=4)
    calls = []

    def full_search(state, trans, start, labels, indptr, indices, succ, hints, backend):
        calls.append(1)
        emit = chain.emissions(state, indptr, indices)
        emit[:, ~labels] = -np.inf
        return np.array(decode_backend(emit, trans, start, succ, 1, shortcut=False)[0][1], np.int64)

    monkeypatch.setattr(chain_perceptron, "best_tags", full_search)
    full = train_system("perceptron-backend", examples, maps, epochs=4)
    assert len(calls) >= 4 * 80
    a, meta_a = fast.to_arrays()
    b, meta_b = full.to_arrays()
    assert meta_a == meta_b and a.keys() == b.keys()
    assert all(np.array_equal(a[key], b[key]) for key in a)
    sim = Simulator(toy_map())
    for ex in toy_examples(15, seed=9):
        assert fast.predict(ex.instruction.words, START, sim, k=3) == full.predict(
            ex.instruction.words, START, sim, k=3
        )


@pytest.mark.parametrize("integer", [True, False])
def test_the_one_best_search_is_the_k_best_search_at_k_1_bit_for_bit(integer: bool) -> None:
    """`_viterbi_backend1` (the k = 1 kernel training uses) against `_viterbi_backend` with k = 1: the
    same score bytes and path, with ties (integer weights), forbidden tags and pruning floors."""
    rng = np.random.default_rng(11 if integer else 12)
    tables = _tables()
    pruned = 0
    for trial in range(300):
        n = int(rng.integers(1, 16))
        emit, trans, start = random_chain_scores(rng, n, integer)
        emit[:, rng.random(N_TAGS) < 0.3] = -np.inf
        emit[rng.random((n, N_TAGS)) < 0.05] = -np.inf  # a tag forbidden at one token only
        emit[:, 0] = np.maximum(emit[:, 0], -1.0)  # O stays possible: all-O gives a finite floor
        trans = trans + chain.BIO_TRANS_MASK
        start = start + chain.BIO_START_MASK
        succ = tables[trial % len(tables)]
        future = chain._future_bound(emit, trans)
        all_o = chain._score(emit, trans, start, np.zeros(n, np.int64))
        for floor in (-np.inf, all_o - 1e-9, all_o + float(rng.normal(0, 2))):
            one = chain._viterbi_backend1(emit, trans, start, chain.TAG_KIND, chain.TAG_FRAME, succ, future, floor)
            k1 = chain._viterbi_backend(emit, trans, start, chain.TAG_KIND, chain.TAG_FRAME, succ, 1, future, floor)
            assert one[0].tobytes() == k1[0].tobytes() and np.array_equal(one[1], k1[1]), (trial, floor)
            pruned += bool(np.isfinite(floor))
    assert pruned == 600


@pytest.mark.parametrize("integer", [True, False])
def test_the_one_call_decode_is_the_scorers_best(integer: bool) -> None:
    """`best_tags` (training's decode) against `ChainScorer.best(..., k=1)`, with and without the
    map, with hints and with labels the model does not know: the same tags."""
    from wayframe.model.decode.chain import ChainScorer, best_tags, frames_to_mask
    from wayframe.model.features.tokens import Vocabulary, token_features

    rng = np.random.default_rng(5 if integer else 6)
    words = [ex.instruction.words for ex in toy_examples(40, seed=3)]
    vocab = Vocabulary.fit([token_features(list(w)) for w in words])
    tables = _tables()
    for trial, w in enumerate(words):
        f = len(vocab)
        state, trans, start = random_chain_scores(rng, f, integer)
        labels = frames_to_mask(set(rng.choice(18, size=int(rng.integers(1, 19)), replace=False).tolist()))
        scorer = ChainScorer(vocab, state, trans, start, labels)
        encoded = scorer.encode(list(w))
        n = len(w)
        hints = np.array([rng.integers(0, N_TAGS, n), np.zeros(n)], np.int64)
        succ = tables[trial % len(tables)]
        want_free = scorer.best(encoded, None, 1)[0][1]
        want_map = scorer.best(encoded, succ, 1)[0][1]
        assert tuple(best_tags(state, trans, start, labels, *encoded, succ, hints, False).tolist()) == want_free
        assert tuple(best_tags(state, trans, start, labels, *encoded, succ, hints, True).tolist()) == want_map
