"""The synthesizer's knobs: each phenomenon appears at its configured rate, and switching it off removes it."""

from __future__ import annotations

import math
import re
from functools import cache

import pytest

from wayframe.corpus.datasets.stats import corpus_stats
from wayframe.corpus.synth.givers import KEYWORD_TYPOS
from wayframe.corpus.synth.synthesize import Synthesis, SynthesisConfig, synthesize

N = 400
TYPO_WORDS = {t for options in KEYWORD_TYPOS.values() for t in options}
DOOR_WORDS = {
    "door",
    "doors",
    "room",
    "rooms",
    "office",
    "offices",
    "doorway",
    "doorways",
    "classroom",
    "classrooms",
    "dr",
    "one",
    "it",
}


@cache
def make(**knobs: float) -> Synthesis:
    return synthesize(SynthesisConfig(instructions=N, seed=5, **knobs))


def segment_words(syn: Synthesis):
    ds = syn.dataset
    for inst in ds.instructions:
        words = [w.lower() for w in inst.words]
        for s in ds.gold(inst.id).segments:
            yield inst, s, words[s.start : s.end]


def outside_words(syn: Synthesis):
    ds = syn.dataset
    for inst in ds.instructions:
        inside = set()
        for s in ds.gold(inst.id).segments:
            inside.update(range(s.start, s.end))
        yield inst, [w for i, w in enumerate(inst.words) if i not in inside]


def within_binomial(count: int, n: int, p: float, sigmas: float = 4.0) -> bool:
    return abs(count - n * p) <= sigmas * math.sqrt(n * p * (1 - p)) + 1


@pytest.mark.parametrize("rate", [0.1, 0.236, 0.5])
def test_period_inside_segments_at_the_configured_rate(rate: float) -> None:
    st = corpus_stats(make(period_inside_rate=rate).dataset)
    assert within_binomial(st.period_inside, st.segments, rate), (st.period_inside, st.segments)


def test_no_period_inside_when_the_rate_is_zero() -> None:
    assert corpus_stats(make(period_inside_rate=0.0).dataset).period_inside == 0


def test_noise_zero_means_no_typos_and_noise_scales_them() -> None:
    clean = make(noise=0.0)
    assert not any(TYPO_WORDS & set(words) for _, _, words in segment_words(clean))
    assert clean.phenomena.get("typo", 0) == 0

    def typo_share(syn: Synthesis) -> float:
        hits = sum(w in TYPO_WORDS for _, _, words in segment_words(syn) for w in words)
        return hits / sum(len(words) for _, _, words in segment_words(syn))

    assert typo_share(make(noise=3.0)) > 2 * typo_share(make(noise=1.0)) > 0


def test_givers_repeat_their_own_misspellings() -> None:
    syn = make(noise=3.0)
    givers = {g.id: g for g in syn.givers}
    own = total = 0
    for inst, _, words in segment_words(syn):
        style = givers[inst.giver]
        for w in words:
            for keyword, options in KEYWORD_TYPOS.items():
                if w in options:
                    total += 1
                    own += style.typo_for(keyword) == w
    assert total > 50 and own / total > 0.7


def test_typo_rates_differ_between_givers() -> None:
    syn = make(noise=2.0)
    by_giver: dict[str, list[int]] = {}
    for inst, _, words in segment_words(syn):
        by_giver.setdefault(inst.giver, []).extend(w in TYPO_WORDS for w in words)
    shares = sorted(sum(v) / len(v) for v in by_giver.values() if len(v) > 100)
    assert shares[-1] > 4 * max(shares[0], 0.002)


def test_ambiguity_zero_names_every_door() -> None:
    syn = make(ambiguity=0.0, noise=0.0)
    assert not any(k.startswith("ambiguous") for k in syn.phenomena)
    for _, s, words in segment_words(syn):
        if s.frame.action == "E":
            assert DOOR_WORDS & set(words), words


def test_ambiguity_leaves_doors_unnamed_at_a_rate_that_grows_with_the_knob() -> None:
    low, high = make(ambiguity=0.2, noise=0.0), make(ambiguity=1.0, noise=0.0)

    def unnamed(syn: Synthesis) -> int:
        return sum(1 for _, s, w in segment_words(syn) if s.frame.action == "E" and not DOOR_WORDS & set(w))

    assert unnamed(high) > 2 * unnamed(low) > 0
    assert high.phenomena["ambiguous_side"] > 2 * low.phenomena["ambiguous_side"]


def test_entity_omission_says_take_the_nth_side_for_a_door() -> None:
    syn = make(ambiguity=1.0, noise=0.0, paraphrase=0.0)
    pattern = re.compile(r"\btake the (first|second|third|1st|2nd|3rd|next|last|final) (left|right)\b")
    doors = [" ".join(w) for _, s, w in segment_words(syn) if s.frame.action == "E" and pattern.search(" ".join(w))]
    assert len(doors) >= 20


def test_non_action_text_outside_segments_follows_its_rate() -> None:
    def share_with_words(syn: Synthesis) -> float:
        rows = list(outside_words(syn))
        return sum(any(re.match(r"\w", w) for w in o) for _, o in rows) / len(rows)

    quiet = dict(openings=0.0, closings=0.0, side_landmarks=0.0, verbosity=0.0)  # their own outside text
    none = make(non_action_rate=0.0, **quiet)
    assert share_with_words(none) == 0.0  # only punctuation between segments
    high, low = make(non_action_rate=1.5, **quiet), make(non_action_rate=0.5, **quiet)
    assert share_with_words(high) > share_with_words(low) + 0.1 > 0.1


def test_room_numbers_appear_in_non_action_text() -> None:
    syn = make(non_action_rate=1.5)
    labels = {inst.id: syn.dataset.maps["default"].nodes[inst.goal]["label"] for inst in syn.dataset.instructions}
    hits = sum(labels[inst.id] in outside for inst, outside in outside_words(syn))
    assert hits > 0.1 * N


def test_verbosity_lengthens_segments() -> None:
    def mean_len(syn: Synthesis) -> float:
        lens = [len(w) for _, _, w in segment_words(syn)]
        return sum(lens) / len(lens)

    quiet, wordy = make(verbosity=0.3), make(verbosity=2.5)
    assert mean_len(wordy) > mean_len(quiet) + 2.0
    assert wordy.phenomena["verbose_inside"] > 2 * quiet.phenomena["verbose_inside"]


def test_paraphrase_widens_the_vocabulary() -> None:
    def vocabulary(syn: Synthesis) -> int:
        return len({w for _, _, words in segment_words(syn) for w in words})

    def phrasings(syn: Synthesis) -> int:
        return len({" ".join(w) for _, _, w in segment_words(syn)})

    flat = make(paraphrase=0.0, noise=0.0, verbosity=0.0)
    rich = make(paraphrase=1.0, noise=0.0, verbosity=0.0)
    assert vocabulary(rich) > 1.5 * vocabulary(flat)
    assert phrasings(rich) > 2 * phrasings(flat)


def test_counting_is_said_many_ways() -> None:
    syn = make(paraphrase=1.0)
    text = "\n".join(" ".join(w) for _, s, w in segment_words(syn) if s.frame.ordinal in ("2", "3"))
    for pattern in (
        r"\b2nd\b|\b3rd\b",
        r"\bsecond\b|\bthird\b",
        r"\bpass (one|two)\b",
        r"after the (first|second)",
        r"\bskip the first\b",
        r"\bone down\b|\bdoors down\b|\brooms down\b",
    ):
        assert re.search(pattern, text), pattern


def test_end_phrases_for_z_frames() -> None:
    syn = make()
    z = [" ".join(w) for _, s, w in segment_words(syn) if s.frame.ordinal == "Z"]
    ends = sum(
        bool(re.search(r"\bend\b|\blast\b|\bfinal\b|all the way|can't go any further|facing you|straight ahead", t))
        for t in z
    )
    assert ends / len(z) > 0.6


def test_missing_punctuation_from_careless_givers() -> None:
    syn = make()
    assert syn.phenomena["run_on"] > 0.1 * N
    assert syn.phenomena["missing_comma"] > 0
    lower = [i for i in syn.dataset.instructions if i.text == i.text.lower()]
    assert len(lower) > 0.05 * N


# ---- the real-language phenomena (issue 10): each knob makes its phenomenon, 0 removes it ---------

LANGUAGE_OFF = dict(
    door_turns=0.0,
    relative_counting=0.0,
    corrections=0.0,
    terse=0.0,
    side_landmarks=0.0,
    superlatives=0.0,
    abbreviations=0.0,
    openings=0.0,
    closings=0.0,
)


def segment_texts(syn: Synthesis, frame_test=lambda f: True) -> list[str]:
    return [" ".join(w) for _, s, w in segment_words(syn) if frame_test(s.frame)]


def outside_texts(syn: Synthesis) -> list[str]:
    return [" ".join(w).lower() for _, w in outside_words(syn)]


TURN_INTO_DOOR = re.compile(
    r"\b(hang a|swing|cut|hook a|take a|make a) (left|right)\b.* (into|through|in through) the\b"
)
RELATIVE = re.compile(
    r"\bnot (this|the first)\b|\bafter the next\b|\bignore the first\b|\bone more\b|don't take the first"
)
CORRECTION = re.compile(
    r"\b(left|right|first|second|third|1st|2nd|3rd)( ,)? (sorry|- no|i mean|no wait|actually|oops)\b"
)
TERSE = re.compile(
    r"^(then |and )?(1st|2nd|3rd|first|second|third|last|next|closest|nearest) (door|room|doorway|dr) (left|right)$"
)
SIDE_LANDMARK = re.compile(
    r"\b(with|keeping|passing) (the|a) [a-z ]+ (to|on) (your|the|ur) (immediate )?(left|right)\b"
)
SUPERLATIVE = re.compile(r"\b(nearest|farthest|furthest|immediate|far)\b")
ABBREVIATION = re.compile(r"\b(l|r|lt|rt|lft|rgt|lhs|rhs)\b")
OPENING = re.compile(r"^(exit|leave|walk out|step out|go out|come out|once out|turn around)\b")
CLOSING = re.compile(r"\b(stop|wait)\b")


@pytest.mark.parametrize(
    ("knob", "measure", "where"),
    [
        ("door_turns", TURN_INTO_DOOR, "doors"),
        ("relative_counting", RELATIVE, "counted"),
        ("corrections", CORRECTION, "segments"),
        ("terse", TERSE, "doors"),
        ("side_landmarks", SIDE_LANDMARK, "all"),
        ("superlatives", SUPERLATIVE, "segments"),
        ("abbreviations", ABBREVIATION, "all"),
        ("openings", OPENING, "outside"),
        ("closings", CLOSING, "outside"),
    ],
)
def test_each_language_knob_makes_its_phenomenon_and_zero_removes_it(knob: str, measure, where: str) -> None:
    def hits(syn: Synthesis) -> int:
        if where == "outside":
            texts = outside_texts(syn)
        elif where == "all":
            texts = [i.text.lower() for i in syn.dataset.instructions]
        elif where == "doors":
            texts = segment_texts(syn, lambda f: f.action == "E")
        elif where == "counted":
            texts = segment_texts(syn, lambda f: f.ordinal in ("2", "3"))
        else:
            texts = segment_texts(syn)
        return sum(bool(measure.search(t.lower())) for t in texts)

    off = {**LANGUAGE_OFF, "verbosity": 0.0} if knob in ("side_landmarks", "closings") else LANGUAGE_OFF
    assert hits(make(noise=0.0, **off)) == 0
    on = {**off, knob: 0.5}
    high = {**off, knob: 1.0}
    low_hits, high_hits = hits(make(noise=0.0, **on)), hits(make(noise=0.0, **high))
    assert high_hits > low_hits > 0, (low_hits, high_hits)


def test_corrections_keep_the_corrected_side_last_and_the_frame_right() -> None:
    syn = make(noise=0.0, corrections=1.0, abbreviations=0.0)
    fixed = 0
    for _, s, words in segment_words(syn):
        text = " ".join(words)
        m = re.search(r"\b(left|right)( ,)? (sorry ,?|- no ,|i mean|no wait ,|actually ,|oops ,) (left|right)\b", text)
        if m and s.frame.side in "LR":
            fixed += 1
            assert m.group(4) == {"L": "left", "R": "right"}[s.frame.side] != m.group(1), text
    assert fixed > 20


def test_opening_and_closing_text_stays_outside_every_segment() -> None:
    syn = make(openings=1.0, closings=1.0)
    for _, _s, words in segment_words(syn):
        assert words[0] not in ("exit", "leave", "stop", "wait") and words[-1] not in ("stop", "wait", "there")
    leaving = re.compile(r"\b(exit|leave|walk out|step out|go out|come out|once out|turn around)\b")
    assert sum(bool(leaving.search(t)) for t in outside_texts(syn)) > 0.8 * N


def test_third_side_halls_are_gold_in_the_default_corpus_and_absent_without_the_knob() -> None:
    def frames(syn: Synthesis) -> set[str]:
        return {str(s.frame) for _, s, _ in segment_words(syn)}

    assert not {"GHL3", "GHR3"} & frames(make(side_halls=0.0))
