"""Token features and the vocabulary."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wayframe.model.features.tokens import Vocabulary, keyword_classes, token_features, word_shape


def test_feature_families_of_one_token() -> None:
    tokens = "Go straight . Take the 2nd door on the left".split()
    feats = token_features(tokens)
    assert len(feats) == len(tokens)
    f = feats[5]  # 2nd
    for expected in [
        "bias",
        "w=2nd",
        "lw=2nd",
        "shape=dx",
        "pre1=2",
        "suf2=nd",
        "lw[-1]=the",
        "lw[+1]=door",
        "lw[-2]=take",
        "kw=ord:2",
        "kw[+1]=ent:door",
        "kwin=verb:take",
    ]:
        assert expected in f, expected
    assert "after_period" in feats[3] and "before_period" in feats[1]
    assert "BOS" in feats[0] and "EOS" in feats[-1] and "BOS" not in feats[1]
    assert "lw[-2]=<s>" in feats[0] and "lw[+1]=</s>" in feats[-1]


def test_keyword_classes_and_shapes() -> None:
    assert keyword_classes("Second") == ["ord:2"]
    assert set(keyword_classes("end")) == {"ord:Z", "end:end"}
    assert keyword_classes("hallway") == ["ent:hall"]
    assert keyword_classes("banana") == []
    assert word_shape("Left") == "Xx" and word_shape("214") == "d" and word_shape(",") == ","


def test_vocabulary_encodes_csr_and_drops_unknown_features() -> None:
    vocab = Vocabulary.fit([[["a", "b"], ["b", "c"]]])
    assert vocab.names == ("a", "b", "c")
    indptr, indices = vocab.encode([["c", "zzz", "a"], [], ["b"]])
    np.testing.assert_array_equal(indptr, [0, 2, 2, 3])
    np.testing.assert_array_equal(indices, [2, 0, 1])
    assert indptr.dtype == np.int64 and indices.dtype == np.int64
    again = Vocabulary.from_json(vocab.to_json())
    assert again == vocab and again.index["c"] == 2


def test_vocabulary_min_count_and_bad_input() -> None:
    vocab = Vocabulary.fit([[["a", "b"]], [["a"]]], min_count=2)
    assert vocab.names == ("a",)
    with pytest.raises(ValueError):
        Vocabulary(("a", "a"))
    with pytest.raises(ValueError):
        Vocabulary.from_json({"a": 1})


_WORDS = ["left", "Right", "the", "2nd", "door", "hall", "end", ".", ",", "then", "Room", "x"]


@settings(max_examples=80, deadline=None)
@given(st.lists(st.sampled_from(_WORDS), min_size=1, max_size=9))
def test_window_and_keyword_features_follow_their_definitions(tokens) -> None:
    feats = token_features(tokens)
    n = len(tokens)
    for i, f in enumerate(feats):
        for d in (-2, -1, 1, 2):
            j = i + d
            want = tokens[j].lower() if 0 <= j < n else ("<s>" if j < 0 else "</s>")
            assert f"lw[{d:+d}]={want}" in f
        near = {c for j in range(max(0, i - 3), min(n, i + 4)) if j != i for c in keyword_classes(tokens[j])}
        assert {x[5:] for x in f if x.startswith("kwin=")} == near
        assert {x[3:] for x in f if x.startswith("kw=")} == set(keyword_classes(tokens[i]))
        prev = set(keyword_classes(tokens[i - 1])) if i else set()
        assert {x[7:] for x in f if x.startswith("kw[-1]=")} == prev
        assert ("after_period" in f) == (i > 0 and tokens[i - 1] == ".")
        assert len(f) == len(set(f))
