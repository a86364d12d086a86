"""Segment features: the prefix-sum scores equal the sum of each segment's own feature weights."""

from __future__ import annotations

import numpy as np
import pytest

from wayframe.model.features.segments import (
    FIXED,
    LENGTH_BUCKETS,
    SegmentLayout,
    length_bucket,
    segment_feature_ids,
    segment_inputs,
    segment_scores,
)
from wayframe.model.features.tokens import Vocabulary, token_features

WORDS = "Take the second door on the left . Then turn right at the end of the hall".split()


def setup(train_words, words):
    vocab = Vocabulary.fit([token_features(train_words)])
    layout = SegmentLayout.of(vocab)
    return vocab, layout, segment_inputs(vocab.encode(token_features(words)), layout)


def names(vocab, layout, ids):
    all_names = layout.names(vocab)
    assert len(all_names) == layout.size
    return sorted(all_names[i] for i in ids)


def test_families_of_one_segment():
    vocab, layout, inputs = setup(WORDS, WORDS)
    got = names(vocab, layout, segment_feature_ids(inputs, 0, 9))  # "Take ... left . Then"
    assert "first:lw=take" in got and "last:lw=then" in got and "first:kw=verb:take" in got
    assert "before:<start>" in got and "after:lw=turn" in got
    assert "len:9-11" in got and "seg-bias" in got
    assert "has:ord:2" in got and "has:ent:door" in got and "has:dir:left" in got
    assert "period-inside" in got
    # the period as the last token is not inside
    got = names(vocab, layout, segment_feature_ids(inputs, 0, 8))
    assert "period-inside" not in got and "last:lw=." in got and "len:7-8" in got and "has:dir:right" not in got
    got = names(vocab, layout, segment_feature_ids(inputs, 9, 17))
    assert "before:lw=then" in got and "after:<end>" in got and "first:lw=turn" in got


def test_length_buckets_cover_every_length():
    assert [length_bucket(d) for d in (1, 2, 5, 6, 7, 31, 500)] == [0, 1, 4, 4, 5, 10, 10]
    assert len(LENGTH_BUCKETS) == 11 and len(set(FIXED)) == len(FIXED)
    with pytest.raises(ValueError):
        length_bucket(0)


@pytest.mark.parametrize("seed", range(6))
def test_prefix_sum_scores_equal_feature_sums(seed):
    rng = np.random.default_rng(seed)
    words = list(rng.choice(WORDS, size=int(rng.integers(1, 14))))
    vocab, layout, inputs = setup(WORDS, words)
    weights = rng.normal(size=(layout.size, 3))
    dmax = int(rng.integers(1, 10))
    scores = segment_scores(inputs, weights, dmax)
    n = len(words)
    assert scores.shape == (n, dmax, 3)
    for q in range(n):
        for d in range(1, dmax + 1):
            if q + d > n:
                assert np.all(scores[q, d - 1] == -np.inf)
            else:
                want = weights[segment_feature_ids(inputs, q, q + d)].sum(axis=0)
                np.testing.assert_allclose(scores[q, d - 1], want, atol=1e-9)


def test_unknown_words_are_dropped():
    vocab, layout, inputs = setup(["go", "left"], ["zebra", "left"])
    got = names(vocab, layout, segment_feature_ids(inputs, 0, 2))
    assert not any("zebra" in g for g in got) and "last:lw=left" in got and "has:dir:left" in got


ROUTE_WORDS = (
    "Hi , exit the room and turn left . Walk past the kitchen then take the third door on your right "
    "until the end of the hall , go straight and stop at the second opening on the left"
).split()


@pytest.mark.parametrize("seed", range(20))
def test_the_integer_weight_kernel_gives_the_same_floats(seed):
    """`integral=True` (training's raw weights) adds in another order: on integer weights every
    score is the same float as the reference kernel's, -inf past the end included; the feature
    sums pin both to the definition."""
    rng = np.random.default_rng(100 + seed)
    words = list(rng.choice(ROUTE_WORDS, size=int(rng.integers(1, 30))))
    vocab, layout, inputs = setup(ROUTE_WORDS, words)
    weights = rng.integers(-50, 51, size=(layout.size, int(rng.integers(1, 20)))).astype(float)
    dmax = int(rng.integers(1, 35))
    fast = segment_scores(inputs, weights, dmax, integral=True)
    assert fast.tobytes() == segment_scores(inputs, weights, dmax).tobytes()
    for q in range(len(words)):
        for d in range(1, min(dmax, len(words) - q) + 1):
            assert np.array_equal(fast[q, d - 1], weights[segment_feature_ids(inputs, q, q + d)].sum(axis=0))
