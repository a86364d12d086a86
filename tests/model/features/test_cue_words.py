"""Cue words stop depending on exact spellings: typos, numerals, abbreviations, superlatives; negation and
relative-counting cues in the window; `lacks:` segment features."""

from __future__ import annotations

import numpy as np
import pytest

from wayframe.model.features.segments import SegmentLayout, segment_feature_ids, segment_inputs, segment_scores
from wayframe.model.features.tokens import (
    FUZZY_CLASSES,
    KEYWORDS,
    NOT_TYPOS,
    Vocabulary,
    cue_word,
    keyword_classes,
    token_features,
)


@pytest.mark.parametrize(
    ("word", "classes"),
    [
        ("secnod", ["ord:2"]),
        ("Seocnd", ["ord:2"]),
        ("2nd", ["ord:2"]),
        ("two", ["num:2"]),
        ("2", ["num:2"]),
        ("three", ["num:3"]),
        ("thrid", ["ord:3"]),
        ("frist", ["ord:1"]),
        ("closest", ["ord:1"]),
        ("nearest", ["ord:1"]),
        ("farthest", ["ord:Z"]),
        ("rihgt", ["dir:right"]),
        ("lfet", ["dir:left"]),
        ("RHS", ["dir:right"]),
        ("rt", ["dir:right"]),
        ("L", ["dir:left"]),
        ("dor", ["ent:door"]),
        ("doorwya", ["ent:door"]),
        ("hallwya", ["ent:hall"]),
        ("corridoor", ["ent:hall"]),
    ],
)
def test_spellings_of_a_cue_share_its_classes(word: str, classes: list[str]) -> None:
    assert keyword_classes(word) == classes


@pytest.mark.parametrize("word", ["past", "wall", "light", "night", "poor", "text", "the", "hello", "4th"])
def test_common_words_near_a_cue_are_not_read_as_typos(word: str) -> None:
    assert not {c.split(":")[0] for c in keyword_classes(word)} & set(FUZZY_CLASSES)


def _edits(word: str) -> set[str]:
    """Every adjacent swap and every dropped letter of `word`."""
    swaps = {word[:i] + word[i + 1] + word[i] + word[i + 2 :] for i in range(len(word) - 1)}
    drops = {word[:i] + word[i + 1 :] for i in range(len(word))}
    return (swaps | drops) - {word}


def test_every_one_edit_typo_of_a_long_cue_word_keeps_its_class() -> None:
    """Damerau-Levenshtein distance 1 (swaps and drops here) from a side, ordinal, door or hall word of
    length >= 5 gives that word's class, unless the typo is itself a word the lexicon knows."""
    known = {w for words in KEYWORDS.values() for w in words} | NOT_TYPOS
    checked = 0
    for cls in FUZZY_CLASSES:
        for word, value in KEYWORDS[cls].items():
            if len(word) < 5 or not word.isalpha():
                continue
            for typo in _edits(word):
                if typo in known or len(typo) < 4:
                    continue
                classes = keyword_classes(typo)
                if classes:  # an ambiguous typo (one edit from two cue words of other classes) is no cue
                    assert f"{cls}:{value}" in classes, (word, typo, classes)
                    checked += 1
    assert checked > 150


def test_cue_lookup_is_cached_per_token_string() -> None:
    cue_word.cache_clear()
    for _ in range(3):
        cue_word("secnod")
    info = cue_word.cache_info()
    assert info.hits == 2 and info.misses == 1


def test_negation_and_relative_cues_reach_the_cue_word_in_the_window() -> None:
    words = "not the first door on the left , the one after the next".split()
    feats = token_features(words)
    assert "kwin=neg:not" in feats[words.index("first")] and "kwin=neg:not" in feats[words.index("door")]
    assert "kw=rel:after" in feats[words.index("after")]
    assert "kwin=rel:next" in feats[len(words) - 3]  # "one" sees "next"
    assert "kwin=ord:2" not in feats[0]


def test_encode_tokens_matches_encode_with_typos_and_abbreviations() -> None:
    train = [
        "take the secnod dor on the RHS".split(),
        "not the first hallwya , the next one , turn rt".split(),
        "hang a L through the 2nd doorway".split(),
    ]
    vocab = Vocabulary.fit(token_features(t) for t in train)
    for words in [*train, "go to the farthest rom on ur lfet and stop".split()]:
        a, b = vocab.encode(token_features(words)), vocab.encode_tokens(words)
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_lacks_features_mark_segments_without_a_side() -> None:
    words = "turn left and head down the hall".split()
    vocab = Vocabulary.fit([token_features(words)])
    layout = SegmentLayout.of(vocab)
    inputs = segment_inputs(vocab.encode(token_features(words)), layout)
    all_names = layout.names(vocab)

    def names(q: int, r: int) -> set[str]:
        return {all_names[i] for i in segment_feature_ids(inputs, q, r)}

    assert "lacks:dir" in names(2, 7) and "lacks:dir" not in names(0, 7)  # "and head down the hall"
    assert "lacks:dir" not in names(1, 2) and "lacks:dir" in names(2, 3)
    # the prefix-sum scores carry the same rows
    rng = np.random.default_rng(0)
    weights = rng.normal(size=(layout.size, 3))
    scores = segment_scores(inputs, weights, 8)
    for q, r in [(2, 7), (0, 7), (0, 2)]:
        ids = segment_feature_ids(inputs, q, r)
        assert np.allclose(scores[q, r - q - 1], weights[ids].sum(axis=0))


def test_cardinal_numbers_count_things_and_are_not_ordinals() -> None:
    """Real text uses "two"/"2" for counts ("past the two chairs", "2 brown chairs", "two doorways side by
    side"), almost never to pick the second one: they get their own class, so an ordinal slot is not
    filled by them unless the training data says so."""
    feats = token_features("walk past the two chairs and enter the 2nd door".split())
    assert "kw=num:2" in feats[3] and "kw=ord:2" not in feats[3]
    assert "kw=ord:2" in feats[8] and "kw=num:2" not in feats[8]
