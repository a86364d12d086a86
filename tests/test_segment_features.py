"""Segment features: the prefix-sum scores equal the sum of each segment's own feature weights."""
from __future__ import annotations

import numpy as np
import pytest

from model.segment_features import (
    LENGTH_BUCKETS,
    encode_segments,
    fit_segment_vocabulary,
    length_bucket,
    segment_feature_ids,
    segment_feature_lists,
    segment_scores,
)

WORDS = "Take the second door on the left . Then turn right at the end of the hall".split()


def vocab_and_inputs(words):
    vocab = fit_segment_vocabulary([segment_feature_lists(words)])
    return vocab, encode_segments(segment_feature_lists(words), vocab)


def names(vocab, ids):
    return sorted(vocab.names[i] for i in ids)


def test_families_of_one_segment():
    vocab, inputs = vocab_and_inputs(WORDS)
    got = names(vocab, segment_feature_ids(inputs, 0, 9))  # "Take ... left . Then"
    assert "first:w=take" in got and "last:w=then" in got
    assert "before:w=<s>" in got and "after:w=turn" in got
    assert "len:9-11" in got and "seg-bias" in got
    assert "has:ord:2" in got and "has:ent:door" in got and "has:dir:left" in got
    assert "period-inside" in got
    # the period as the last token is not inside
    got = names(vocab, segment_feature_ids(inputs, 0, 8))
    assert "period-inside" not in got and "last:w=." in got and "len:7-8" in got and "has:dir:right" not in got


def test_length_buckets_cover_every_length():
    assert [length_bucket(d) for d in (1, 2, 5, 6, 7, 31, 500)] == [0, 1, 4, 4, 5, 10, 10]
    assert len(LENGTH_BUCKETS) == 11
    with pytest.raises(ValueError):
        length_bucket(0)


@pytest.mark.parametrize("seed", range(5))
def test_prefix_sum_scores_equal_feature_sums(seed):
    rng = np.random.default_rng(seed)
    words = list(rng.choice(WORDS, size=int(rng.integers(1, 14))))
    vocab, inputs = vocab_and_inputs(WORDS)
    inputs = encode_segments(segment_feature_lists(words), vocab)
    weights = rng.normal(size=(len(vocab), 3))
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
    vocab, _ = vocab_and_inputs(["go", "left"])
    inputs = encode_segments(segment_feature_lists(["zebra", "left"]), vocab)
    got = names(vocab, segment_feature_ids(inputs, 0, 2))
    assert not any("zebra" in g for g in got) and "last:w=left" in got
