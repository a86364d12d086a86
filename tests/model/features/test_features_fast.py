"""`Vocabulary.encode_tokens` (cached ids) must give exactly the CSR of `encode(token_features(...))`."""

from __future__ import annotations

import numpy as np
import pytest

from wayframe.corpus.datasets.dataset import load_dataset
from wayframe.model.features.tokens import Vocabulary, token_features
from wayframe.model.io.default_model import default_model


def _same(vocab: Vocabulary, tokens: list[str]) -> None:
    want_ptr, want_idx = vocab.encode(token_features(tokens))
    got_ptr, got_idx = vocab.encode_tokens(tokens)
    assert got_ptr.dtype == want_ptr.dtype == np.int64 and got_idx.dtype == want_idx.dtype == np.int64
    assert got_ptr.tolist() == want_ptr.tolist(), tokens
    assert got_idx.tolist() == want_idx.tolist(), tokens


@pytest.fixture(scope="module")
def corpus_tokens() -> list[list[str]]:
    return [[t.text for t in ex.instruction.tokens] for ex in load_dataset().examples()]


@pytest.fixture(scope="module")
def shipped_vocab() -> Vocabulary:
    return default_model("fs-backend").token_vocab


@pytest.fixture(scope="module")
def full_vocab(corpus_tokens: list[list[str]]) -> Vocabulary:
    """Every feature of the corpus: no feature dropped, so the order of all of them is compared."""
    return Vocabulary.fit(token_features(t) for t in corpus_tokens)


ODD = [
    [],
    ["left"],
    ["Zorbly"],
    [".", "."],
    ["end", "end", "end"],
    ["Turn", "LEFT", "!", "Enter", "the", "2nd", "door", "?", "then", "stop", ";"],
    ["xq", "Qx9", "at", "the", "dead", "end", ",", "go", "right", "into", "room", "214"],
    ["ÉCOLE", "straight-ahead", "left-hand", "a|b", "kwin=ent:door", "<s>", "</s>"],
]


def test_every_corpus_instruction_shipped_vocab(shipped_vocab: Vocabulary, corpus_tokens: list[list[str]]) -> None:
    assert len(corpus_tokens) > 100
    for tokens in corpus_tokens:
        _same(shipped_vocab, tokens)


def test_every_corpus_instruction_full_vocab(full_vocab: Vocabulary, corpus_tokens: list[list[str]]) -> None:
    for tokens in corpus_tokens:
        _same(full_vocab, tokens)
    # the full vocabulary drops nothing: the fast path keeps every feature string's id
    assert len(full_vocab.encode_tokens(corpus_tokens[0])[1]) == sum(map(len, token_features(corpus_tokens[0])))


@pytest.mark.parametrize("tokens", ODD, ids=lambda t: " ".join(t) or "empty")
def test_odd_and_unknown_tokens(tokens: list[str], shipped_vocab: Vocabulary, full_vocab: Vocabulary) -> None:
    _same(shipped_vocab, tokens)
    _same(full_vocab, tokens)
    _same(Vocabulary(()), tokens)  # nothing known: empty rows
    _same(Vocabulary(("bias", "EOS", "kwin=dir:left", "lw[-1]=<s>")), tokens)


def test_empty_instruction_shape(shipped_vocab: Vocabulary) -> None:
    indptr, indices = shipped_vocab.encode_tokens([])
    assert indptr.tolist() == [0] and indices.size == 0


def test_repeated_calls_use_cache_consistently(full_vocab: Vocabulary, corpus_tokens: list[list[str]]) -> None:
    """The per-token caches must not change a second answer (nor leak one vocabulary's ids into another)."""
    tokens = corpus_tokens[3]
    first = full_vocab.encode_tokens(tokens)
    other = Vocabulary(tuple(reversed(full_vocab.names)))
    _same(other, tokens)
    second = full_vocab.encode_tokens(tokens)
    assert first[0].tolist() == second[0].tolist() and first[1].tolist() == second[1].tolist()


def test_segment_model_encode_matches_string_path(corpus_tokens: list[list[str]]) -> None:
    model = default_model("fs-backend")
    for tokens in corpus_tokens[:60]:
        fast, slow = model.encode(tokens), model.encode_features(token_features(tokens))
        assert fast.n == slow.n == len(tokens)
        assert fast.tokens[0].tolist() == slow.tokens[0].tolist()
        assert fast.tokens[1].tolist() == slow.tokens[1].tolist()
        assert fast.segments.bidx.tolist() == slow.segments.bidx.tolist()
        assert fast.segments.bptr.tolist() == slow.segments.bptr.tolist()
