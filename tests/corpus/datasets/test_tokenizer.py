import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wayframe.corpus.datasets.tokenizer import Token, token_texts, tokenize


@pytest.mark.parametrize(
    "text, expected",
    [
        ("Go left.Then stop", ["Go", "left", ".", "Then", "stop"]),
        ("turn right,then left", ["turn", "right", ",", "then", "left"]),
        ("take the 2nd door", ["take", "the", "2nd", "door"]),
        ("the 3rd or 1st or 10th", ["the", "3rd", "or", "1st", "or", "10th"]),
        ("the right-hand door", ["the", "right", "-", "hand", "door"]),
        ("left-hand side", ["left", "-", "hand", "side"]),
        ("don't stop", ["don't", "stop"]),
        ("you're there", ["you're", "there"]),
        ("the room's door", ["the", "room's", "door"]),
        ("you\u2019re at room\u2019s end", ["you\u2019re", "at", "room\u2019s", "end"]),
        ("room 214 then 214B", ["room", "214", "then", "214B"]),
        ("walk 2.5 metres", ["walk", "2.5", "metres"]),
        ("doors 1,2 and 3", ["doors", "1", ",", "2", "and", "3"]),
        ("at 214.Then left", ["at", "214", ".", "Then", "left"]),
        ("(past the lab) go", ["(", "past", "the", "lab", ")", "go"]),
        ("you can't miss it!!!", ["you", "can't", "miss", "it", "!!!"]),
        ("and then... left", ["and", "then", "...", "left"]),
        ("really?!", ["really", "?", "!"]),
        ("tkae the secnod rihgt", ["tkae", "the", "secnod", "rihgt"]),
        ("GO  LEFT\tthen\nright", ["GO", "LEFT", "then", "right"]),
        ("'quoted' word", ["'", "quoted", "'", "word"]),
        ("rooms' doors", ["rooms", "'", "doors"]),
        ("", []),
        ("   ", []),
    ],
)
def test_messy_text(text: str, expected: list[str]) -> None:
    assert list(token_texts(text)) == expected
    assert [t.text for t in tokenize(text)] == expected


def test_offsets_point_into_the_raw_text() -> None:
    text = "Go left.Then  the 2nd door"
    tokens = tokenize(text)
    assert tokens[:4] == (Token("Go", 0, 2), Token("left", 3, 7), Token(".", 7, 8), Token("Then", 8, 12))
    assert tokens[-2] == Token("2nd", 18, 21)
    assert all(text[t.start : t.end] == t.text for t in tokens)


def test_token_is_frozen() -> None:
    t = Token("a", 0, 1)
    with pytest.raises(AttributeError):
        t.text = "b"  # type: ignore[misc]


_alphabet = st.sampled_from(list("abcXYZ019 .,;:!?'\u2019-()_\"\t\né\u00a0/") + ["2nd", "don't", "  "])


def test_a_messy_instruction_gives_exactly_these_tokens() -> None:
    text = "Turn right-hand,go to the 2nd door.You're there!!"
    expected = [
        ("Turn", 0), ("right", 5), ("-", 10), ("hand", 11), (",", 15), ("go", 16), ("to", 19), ("the", 22),
        ("2nd", 26), ("door", 30), (".", 34), ("You're", 35), ("there", 42), ("!!", 47),
    ]  # fmt: skip
    assert tokenize(text) == tuple(Token(w, s, s + len(w)) for w, s in expected)


@settings(max_examples=200, deadline=None)
@given(st.lists(_alphabet, max_size=20).map("".join), st.lists(_alphabet, max_size=20).map("".join))
def test_whitespace_separates_tokenization(left: str, right: str) -> None:
    """Text on either side of a space is tokenized on its own: no state carries across, nothing merges."""
    shifted = tuple(Token(t.text, t.start + len(left) + 1, t.end + len(left) + 1) for t in tokenize(right))
    assert tokenize(left + " " + right) == tokenize(left) + shifted


@settings(max_examples=300, deadline=None)
@given(st.lists(_alphabet, max_size=40).map("".join) | st.text(max_size=60))
def test_tokens_cover_every_non_space_character_in_order(text: str) -> None:
    tokens = tokenize(text)
    covered = [False] * len(text)
    previous_end = 0
    for t in tokens:
        assert previous_end <= t.start < t.end <= len(text)
        assert text[t.start : t.end] == t.text
        assert not any(c.isspace() for c in t.text)
        for k in range(t.start, t.end):
            covered[k] = True
        previous_end = t.end
    for k, c in enumerate(text):
        assert covered[k] or c.isspace(), f"character {c!r} at {k} dropped"
