"""Context features past the +-3 window: nearest cues, the stretch after an exit word, clause scopes,
the entity named later, and the segment feature for a bare turn out of the start room."""

from __future__ import annotations

from wayframe.model.features.segments import FIXED, SegmentLayout, segment_feature_ids, segment_inputs
from wayframe.model.features.tokens import Vocabulary, token_features


def feats(text: str) -> list[set[str]]:
    return [set(f) for f in token_features(text.split())]


def test_after_exit_holds_until_a_side_or_ordinal() -> None:
    f = feats("Exit the room , turn left and walk to the first door on the right")
    words = "Exit the room , turn left and walk to the first door on the right".split()
    marked = [w for w, x in zip(words, f) if "after_exit" in x]
    assert marked == ["the", "room", ",", "turn", "left"]  # 'left' resets it for what follows
    assert not any("after_exit" in x for x in feats("turn left at the first hallway"))
    assert "after_exit" in feats("turn around and go down the hall")[2]  # "around": an opening turn


def test_nearest_cues_before_and_after_at_any_distance() -> None:
    f = feats("leave the bedroom and then slowly walk on for a while to the second door")
    assert "cue<=exit:exit" in f[1] and "cue<=ent:door" in f[3]  # 'bedroom' is the nearest cue before 'and'
    assert "cue>=ord:2" in f[3]  # eight tokens away, past the window
    assert "cue<=<s>" in f[0] and "cue>=</s>" in f[-1]


def test_scopes_run_to_the_end_of_their_clause() -> None:
    words = "ignoring the hallway on the left , then turn right".split()
    f = feats(" ".join(words))
    assert "scope=neg" in f[words.index("left")]
    assert not any(s.startswith("scope=") for s in f[words.index("right")])
    g = feats("with the windows to your right take the first left")
    assert "scope=land" in g[4] and "scope=land" in g[8]  # no joiner: the scope stays open


def test_entity_named_after_the_token() -> None:
    f = feats("take a right and wait in that doorway")
    assert "ent>=door" in f[2]
    assert "ent>=hall" in feats("turn right down the hallway")[1]
    assert "ent>=</s>" in feats("turn right")[1]


def test_fast_encoding_matches_with_context_features() -> None:
    texts = [
        "Exit the room , turn left . Take the 2nd door on the rt",
        "ignoring the hallway on the left , then turn right and wait in that doorway",
        "turn around , with the windows to your right , walk past the first door",
    ]
    vocab = Vocabulary.fit(token_features(t.split()) for t in texts)
    for t in texts + ["leave the office then the third hall on your left"]:
        a, b = vocab.encode(token_features(t.split())), vocab.encode_tokens(t.split())
        assert (a[0] == b[0]).all() and (a[1] == b[1]).all()


def test_bare_turn_after_exit_is_a_segment_feature() -> None:
    texts = [
        "exit the room , turn left",
        "turn left at the first hallway",
        "exit the room , turn left at the first hallway",
    ]
    vocab = Vocabulary.fit(token_features(t.split()) for t in texts)
    layout = SegmentLayout.of(vocab)
    row = FIXED.index("bare-after-exit")

    def active(text: str, q: int, r: int) -> bool:
        inputs = segment_inputs(vocab.encode_tokens(text.split()), layout)
        return row in set(segment_feature_ids(inputs, q, r).tolist())

    assert active(texts[0], 4, 6)  # "turn left" right after leaving: outside by the guidelines
    assert not active(texts[1], 0, 2)  # no exit before it
    assert not active(texts[2], 4, 10)  # "turn left at the first hallway": it says which hall
    names = layout.names(vocab)
    assert "first:after_exit" in names and "first:cue<=exit:exit" in names


def test_an_ordinal_reaches_every_word_of_its_clause_and_no_further() -> None:
    words = "take the third right and wait there".split()
    f = token_features(words)
    assert all("cl=ord:3" in f[i] for i in range(4))
    assert not any(x.startswith("cl=") for i in range(4, 7) for x in f[i])
    far = token_features("walk down the long hallway past the plants to the very last door".split())
    assert "cl=ord:Z" in far[0] and "cl=end:end" in far[0]  # eleven tokens before "last"
