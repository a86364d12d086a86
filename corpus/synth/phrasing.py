"""The language of the synthetic corpus: how a giver says one action frame, and what else they say.

`segment_text` writes the words of one segment (the text that describes one frame) and
`non_action` writes text outside every segment (greetings, room descriptions, sign-offs);
`finish` applies a giver's spelling and punctuation habits to a piece, and `assemble` joins the
pieces into one instruction, returning the character span of every segment so that the caller can
align segments to tokens.

Every choice among phrasings goes through a `Chooser`: with probability `paraphrase` it draws
from all phrasings, weighted by the giver's habits; otherwise it takes the first (canonical) one.
The phenomena a piece uses are recorded in a `collections.Counter` so that their rates can be
reported and tested. Templates are plain strings with `{slots}`; the first option of every list
is the canonical one.
"""

from __future__ import annotations

import re
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from wayframe.corpus.synth.givers import KEYWORD_TYPOS, Style
from wayframe.schema.frames import Frame

# ---- choosing ------------------------------------------------------------------------------------


class Chooser:
    """Seeded choices for one instruction, shaped by the giver's habits and the `paraphrase` knob."""

    def __init__(self, rng: np.random.Generator, style: Style, paraphrase: float, superlatives: float = 0.0) -> None:
        self.rng = rng
        self.style = style
        self.paraphrase = paraphrase
        self.superlatives = superlatives
        self.seen: Counter[str] = Counter()
        """Phenomena recorded by the choices themselves (superlatives)."""

    def chance(self, p: float) -> bool:
        return bool(self.rng.random() < p)

    def pick(self, family: str, options: Sequence[str]) -> str:
        """One of `options`: canonical (the first) or, with probability `paraphrase`, a habitual one."""
        if len(options) == 1 or not self.chance(self.paraphrase):
            return options[0]
        w = self.style.habits(family, len(options))
        return options[int(self.rng.choice(len(options), p=w))]

    def ordinal(self, k: str) -> str:
        """`second` or `2nd` (the giver's digit habit) for k in 1, 2, 3; `last` variants for Z."""
        if k in ("1", "Z") and self.superlatives and self.chance(self.superlatives):
            self.seen["superlative"] += 1
            if k == "Z":
                return self.pick("sup.Z", ("farthest", "furthest", "far", "final", "very last", "far end"))
            return self.pick("sup.1", ("closest", "nearest", "very next", "immediate", "next"))
        if k == "Z":
            return self.pick("ord.Z", ("last", "last", "final", "very last"))
        if self.chance(self.style.digits):
            return {"1": "1st", "2": "2nd", "3": "3rd"}[k]
        if k == "1":
            return self.pick("ord.1", ("first", "first", "next", "very first", "closest"))
        return {"2": "second", "3": "third"}[k]


# ---- vocabulary ----------------------------------------------------------------------------------

SIDE = {"L": "left", "R": "right"}
OTHER = {"L": "R", "R": "L"}
COUNT = {"1": "one", "2": "two", "3": "three"}
BEFORE = {"2": ("one", "the first"), "3": ("two", "the first two")}

E_VERBS = (
    "enter",
    "go into",
    "take",
    "walk into",
    "go in",
    "head into",
    "step into",
    "go through",
    "turn into",
    "open",
)
AFTER_VERBS = ("enter it", "go in", "go inside", "walk in", "go through it", "step inside", "head in")
"""Verbs that close a door segment which named the door without saying to go in. Goal descriptions
("that's the one", "that is your room") are not among them: they stay outside (`GOAL_TAILS`)."""
DOOR_NOUNS = ("door", "room", "door", "office", "doorway", "classroom")
PLURAL = {
    "door": "doors",
    "room": "rooms",
    "office": "offices",
    "doorway": "doorways",
    "classroom": "classrooms",
    "hallway": "hallways",
    "hall": "halls",
    "corridor": "corridors",
    "turn": "turns",
}
HALL_NOUNS = ("hallway", "hall", "corridor", "hallway")
JUNCTIONS = ("intersection", "hallway", "junction", "corner")
TURN_AND_GO = (
    "and head down the {h}",
    "and continue down the {h}",
    "and walk along the {h}",
    "and follow the {h}",
    "and go straight down the {h}",
    "and travel down the {h}",
)
"""What follows a hall turn in the same clause: the hall word closes the turn's segment."""
TURN_VERBS = ("hang a {s}", "swing {s}", "take a {s}", "make a {s}", "go {s}", "cut {s}", "hook a {s}", "turn {s}")
"""Turn verbs that also lead through doors: "hang a right through the 2nd doorway"."""
RELATIVE_DOORS: dict[str, tuple[str, ...]] = {
    "2": (
        "not the first {n} {sp}, the next one",
        "{v} the {n} after the next one {sp}",
        "don't take the first {n} {sp}, {v} the next one",
        "ignore the first {n} {sp} and {v} the next one",
        "pass the first {n} {sp}, then it's one more {n} past that, {a}",
        "ignore the first pair of {ns} and {v} the next one {sp}",
        "{v} the {n} {sp}, not the first one but the one after",
    ),
    "3": (
        "not the first two {ns} {sp}, the next one",
        "ignore the first two {ns} {sp} and {v} the next one",
        "{v} the {n} after the next two {sp}",
        "skip the first two {ns} {sp}, {v} the one after",
        "go past two {ns} {sp}, then one more {n} past that, {a}",
    ),
}
"""Relative and negated counting of doors: the count is of what the text passes, on that side."""
RELATIVE_HALLS: dict[str, tuple[str, ...]] = {
    "2": (
        "not this {h}, the next one, turn {s}",
        "not the first {s}, the next one",
        "don't take the first {s}, take the next one",
        "skip the first {h} {sp} and turn {s} at the next one",
        "turn {s} at the {h} after the next one",
        "ignore the first {s} and take the one after",
    ),
    "3": (
        "not the first two {s}s, the next one",
        "skip two {hs} {sp} and turn {s} at the next one",
        "turn {s} at the {h} after the next two",
        "ignore the first two {hs} {sp}, take the one after",
    ),
}
"""Relative and negated counting of halls ("not this hall, the next" = the second)."""


def side_phrase(ch: Chooser, side: str) -> str:
    s = SIDE[side]
    return ch.pick(
        "sidep",
        (
            f"on the {s}",
            f"on your {s}",
            f"to the {s}",
            f"on the {s} side",
            f"on your {s} hand side",
            f"to your {s}",
            f"on the {s}-hand side",
        ),
    )


def side_adj(ch: Chooser, side: str) -> str:
    s = SIDE[side]
    return ch.pick("sidea", (s, f"{s}-hand", f"{s} hand", f"{s} side"))


# ---- one segment ---------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Omit:
    """Slots a giver leaves unsaid because the map resolves them (the caller checks that it does)."""

    entity: bool = False
    """Say "the second right" for a door: the hall reading is impossible here."""
    side: bool = False
    """Say "the second door": the other side has no second door."""
    ordinal: bool = False
    """Say "the door on the left": it is the only one, so first and last are the same door."""


@dataclass(frozen=True, slots=True)
class Language:
    """Rates of the real-language phenomena (issue 10), each a probability per opportunity; the
    corpus knobs of the same names (`SynthesisConfig`) set them. All 0 = the older, tidier language."""

    door_turns: float = 0.0
    """A door said with a turn verb: "hang a right through the 2nd doorway" (per L/R door segment)."""
    relative_counting: float = 0.0
    """Relative and negated counting: "not this hall, the next", "the door after the next one"
    (per segment that counts to 2 or 3)."""
    corrections: float = 0.0
    """A side or ordinal corrected in place, or a restart: "turn left, sorry, right" (per segment)."""
    terse: float = 0.0
    """Elliptical instructions, every segment bare: "2nd door left", "first right then third door
    right" (per instruction, times the giver's `terse`)."""
    side_landmarks: float = 0.0
    """Landmark clauses with side words that are not actions: "with the windows to your right"
    (per segment: inside its approach, or before it outside every segment)."""
    superlatives: float = 0.0
    """Other words for ordinals and ends: "closest", "nearest", "very next", "farthest", "far",
    "very end" (per ordinal word)."""
    abbreviations: float = 0.0
    """Side words abbreviated: "L", "rt", "RHS" (per side word, times the giver's `abbrev`)."""
    openings: float = 0.0
    """An opening that leaves the start room: "exit the room and turn left." (per instruction)."""
    closings: float = 0.0
    """A closing stop or wait clause: "... and stop", "wait there" (per instruction)."""
    turn_and_go: float = 0.0
    """A hall turn that goes on down the hall in the same clause: "turn left and walk down the
    hallway", one segment that ends on the hall word (per G segment)."""


@dataclass(frozen=True, slots=True)
class SegmentContext:
    """Where a segment stands in its instruction, and what the giver may do in it."""

    index: int
    count: int
    previous: Frame | None
    omit: Omit
    period_inside: bool
    verbosity: float
    room: str | None = None
    lang: Language = Language()
    terse: bool = False
    after_opening: bool = False
    """An opening without a closing mark comes just before: the segment opens with "and" / "then"."""


@dataclass(frozen=True, slots=True)
class Target:
    """The words that name the action, and whether they start with a verb (how they join a clause)."""

    text: str
    verb: bool
    enters: bool = True
    """False for a door named without saying to go in ("it's the second door"): a tail may add it."""


_ARTICLE = re.compile(r"\ba (?=[aeiou])")


def _fill(template: str, **slots: str) -> str:
    return _ARTICLE.sub("an ", template.format(**slots))


def door_target(frame: Frame, omit: Omit, ch: Chooser, seen: Counter[str], lang: Language = Language()) -> Target:
    """How the giver names an `E` frame: "take the second door on the left", "it's the 2nd right"."""
    k, side = frame.ordinal, frame.side
    v = ch.pick("everb", E_VERBS)
    after = ch.pick("after", AFTER_VERBS)
    noun = ch.pick("dnoun", DOOR_NOUNS)
    nouns = PLURAL[noun]
    if side == "S":
        seen["end_phrase"] += 1
        t = ch.pick(
            "e.S",
            (
                "{v} the {n} at the end of the hall",
                "{v} the {n} straight ahead",
                "go to the end of the hall and {v} the {n} in front of you",
                "you will eventually see a {n} facing you, {a}",
                "the one you want is the {n} right in front of you at the end",
                "walk until you hit the {n} at the end, {a}",
                "{v} the {n} facing you",
                "go all the way to the end, the {n} is straight ahead",
                "{v} the {n} at the end of the corridor",
                "at the end of the hall there is a {n}, {a}",
            ),
        )
        return Target(_fill(t, v=v, n=noun, a=after), t.startswith(("{v}", "go", "walk")), _enters(t))
    if omit.entity:
        seen["ambiguous_entity"] += 1
        o = ch.ordinal(k)
        t = ch.pick(
            "e.noentity",
            (
                "take the {o} {s}",
                "it's the {o} {s}",
                "go into the {o} {s}",
                "{v} at the {o} {s}",
                "your room is the {o} {s}",
            ),
        )
        return Target(_fill(t, o=o, s=SIDE[side], v=v), not t.startswith(("it's", "your")), _enters(t))
    if omit.side:
        seen["ambiguous_side"] += 1
        o = ch.ordinal(k)
        options = ["{v} the {o} {n}", "it's the {o} {n}", "{v} the {o} {n} you come to"]
        if k in ("2", "3"):
            options.append("pass {b} {ns} and {v} the next one")
        if k == "1":
            options.append("{v} the first {n} you see")
        t = ch.pick(f"e.noside{k}", options)
        b = BEFORE[k][0] if k in BEFORE else ""
        return Target(
            _fill(t, v=v, o=o, n=noun, ns=PLURAL[noun] if k != "2" else noun, b=b), not t.startswith("it's"), _enters(t)
        )
    sp = side_phrase(ch, side)
    if lang.door_turns and ch.chance(lang.door_turns):
        seen["door_turn_verb"] += 1
        tv = ch.pick("turnverb", TURN_VERBS).format(s=SIDE[side])
        prep = ch.pick("turnprep", ("into", "through", "in through", "into", "at", "on", "in"))
        if omit.ordinal or (k == "1" and ch.chance(0.5)):
            t = ch.pick(
                "e.turn1",
                (
                    "{tv} {p} the {n}",
                    "{tv} {p} the open {n}",
                    "{tv} and {v} the {n}",
                    "{tv} and {v} the next {n}",
                ),
            )
        elif k == "Z":
            t = ch.pick(
                "e.turnZ", ("{tv} {p} the {o} {n}", "{tv} {p} the {n} at the end", "{tv} {p} the {n} at the very end")
            )
        else:
            t = ch.pick("e.turnk", ("{tv} {p} the {o} {n}", "{tv} {p} the {o} {n} you come to"))
        return Target(_fill(t, tv=tv, p=prep, n=noun, o=ch.ordinal(k), v=v), True)
    if omit.ordinal:
        seen["ambiguous_ordinal"] += 1
        t = ch.pick(
            "e.noord", ("{v} the {n} {sp}", "it's the {n} {sp}", "turn {s} into the {n}", "there's a {n} {sp}, {a}")
        )
        return Target(
            _fill(t, v=v, n=noun, sp=sp, s=SIDE[side], a=after), not t.startswith(("it's", "there's")), _enters(t)
        )
    o = ch.ordinal(k)
    sa = side_adj(ch, side)
    if k == "Z":
        seen["end_phrase"] += 1
        t = ch.pick(
            "e.Z",
            (
                "{v} the {o} {n} {sp}",
                "{v} the {n} at the end {sp}",
                "go all the way down and {v} the {o} {n} {sp}",
                "it's the {o} {n} {sp}",
                "all the way at the end, {v} the {n} {sp}",
                "{v} the {o} {sa} {n}",
                "at the very end of the hall, the {n} {sp}, {a}",
                "{v} the {n} {sp} at the very end",
            ),
        )
        return Target(_fill(t, v=v, o=o, n=noun, sp=sp, sa=sa, a=after), t.startswith(("{v}", "go")), _enters(t))
    if k in ("2", "3") and lang.relative_counting and ch.chance(lang.relative_counting):
        seen["relative_counting"] += 1
        t = ch.pick(f"e.rel{k}", RELATIVE_DOORS[k])
        text = _fill(t, v=v, n=noun, ns=nouns, sp=sp, a=after)
        return Target(text, t.startswith(("{v}", "ignore", "pass", "go", "skip")), "{v}" in t or "{a}" in t)
    options = [
        "{v} the {o} {n} {sp}",
        "{v} the {o} {sa} {n}",
        "it's the {o} {n} {sp}",
        "the {n} you want is the {o} one {sp}",
        "{v} the {o} one {sp}",
        "turn {s} into the {o} {n}",
        "{o} {n} {sp}, {a}",
    ]
    kinds = ["plain"] * 7
    if k == "1":
        options += ["you will see a {n} {sp}, {a}", "there's a {n} {sp}, {a}"]
        kinds += ["see", "see"]
    else:
        b_num, b_the = BEFORE[k]
        pn = noun if k == "2" else nouns
        options += [
            f"pass {b_num} {pn} {{sp}} and {{v}} the next one",
            f"skip {b_the} {pn} {{sp}} and {{v}} the {{o}}",
            f"go past {b_num} {pn} {{sp}}, {{v}} the {{o}} one",
            "{v} the one after the " + ("first" if k == "2" else "second") + " {n} {sp}",
            "{v} the {n} {sp} after the " + ("first" if k == "2" else "second") + " one",
            "{v} the {o} one down {sp}",
            "it's " + COUNT[k] + " {ns} down {sp}",
        ]
        kinds += ["pass", "pass", "pass", "after", "after", "down", "down"]
    i = _pick_index(ch, f"e.{k}", options)
    if kinds[i] != "plain":
        seen[f"counting_{kinds[i]}"] += 1
    t = options[i]
    text = _fill(t, v=v, o=o, n=noun, ns=nouns, sp=sp, sa=sa, s=SIDE[side], a=after)
    return Target(text, t.startswith(("{v}", "turn", "pass", "skip", "go")), _enters(t))


def _enters(template: str) -> bool:
    """Whether a door template already says to go in (an entering verb, or the after-verb slot)."""
    return "{v}" in template or "{a}" in template or template.startswith(("take", "go into", "turn"))


def _pick_index(ch: Chooser, family: str, options: Sequence[str]) -> int:
    chosen = ch.pick(family, options)
    return list(options).index(chosen)


def hall_target(frame: Frame, omit: Omit, ch: Chooser, seen: Counter[str], lang: Language = Language()) -> Target:
    """How the giver names a `G` frame: "turn left", "take the 2nd right", "at the end, turn left"."""
    k, side = frame.ordinal, frame.side
    hn = ch.pick("hnoun", HALL_NOUNS)
    jn = ch.pick("junction", JUNCTIONS)
    if side == "S":
        seen["end_phrase"] += 1
        t = ch.pick(
            "g.S",
            (
                "go to the end of the hall",
                "walk all the way down the {h}",
                "go until the {h} ends",
                "walk to the end of the {h}",
                "continue straight to the end of the {h}",
                "follow the {h} straight to its end",
                "keep going until you reach the end of the {h}",
                "walk down to the very end of the {h}",
            ),
        )
        return Target(_fill(t, h=hn), True)
    s = SIDE[side]
    if omit.side:
        seen["ambiguous_side"] += 1
        if k == "Z":
            t = ch.pick(
                "g.nosideZ", ("follow the {h} around the corner", "go to the end and turn", "take the turn at the end")
            )
        else:
            t = ch.pick("g.noside", ("take the {o} turn", "turn at the {o} {h}", "take the {o} {h} you come to"))
        return Target(_fill(t, h=hn, o=ch.ordinal(k)), True)
    if k == "1":
        t = ch.pick(
            "g.1",
            (
                "turn {s}",
                "take a {s}",
                "make a {s}",
                "hang a {s}",
                "go {s}",
                "make a {s} turn",
                "take the first {s}",
                "turn {s} at the first {h}",
                "take the first {h} {sp}",
                "turn {s} into the first {h}",
                "at the first {j}, turn {s}",
                "turn {s} down the next {h}",
                "take the next {s}",
                "turn {s} again",
                "take another {s}",
                "make another {s}",
                "go {s} down the {h}",
                "turn {s} in the {h}",
                "take a {s} in the {h}",
                "turn {s} into that {h}",
            ),
        )
        text = _fill(t, s=s, h=hn, j=jn, sp=side_phrase(ch, side))
        if lang.turn_and_go and ch.chance(lang.turn_and_go):
            seen["turn_and_go"] += 1
            text += " " + ch.pick("turngo", TURN_AND_GO).format(h=ch.pick("hnoun", HALL_NOUNS))
        return Target(text, not t.startswith("at"))
    if omit.ordinal:  # the last hall on that side is the only one: "turn left" says it
        seen["ambiguous_ordinal"] += 1
        t = ch.pick(
            "g.noord",
            ("turn {s}", "take a {s}", "make a {s}", "hang a {s}", "go {s}", "make a {s} turn", "turn {s} at the {j}"),
        )
        return Target(_fill(t, s=s, j=jn), not t.startswith("at"))
    o = ch.ordinal(k)
    if k == "Z":
        seen["end_phrase"] += 1
        t = ch.pick(
            "g.Z",
            (
                "turn {s} at the end of the hall",
                "go to the end and turn {s}",
                "walk all the way down and make a {s}",
                "at the end of the {h}, take a {s}",
                "take the {o} {s}",
                "when you can't go any further, turn {s}",
                "go until the hall ends, then hang a {s}",
                "turn {s} at the very end",
                "at the end, turn {s}",
            ),
        )
        return Target(_fill(t, s=s, h=hn, o=o), not t.startswith(("at", "when")))
    if lang.relative_counting and ch.chance(lang.relative_counting):
        seen["relative_counting"] += 1
        t = ch.pick(f"g.rel{k}", RELATIVE_HALLS[k])
        return Target(_fill(t, s=s, h=hn, hs=PLURAL[hn], sp=side_phrase(ch, side)), not t.startswith(("not", "the")))
    b_num, b_the = BEFORE[k]
    ph = hn if k == "2" else PLURAL[hn]
    options = (
        "take the {o} {s}",
        "turn {s} at the {o} {h}",
        f"pass {b_num} {ph} {{sp}} and take the next one",
        f"skip {b_the} {s} and take the {{o}}",
        "make the {o} {s}",
        "take the {o} {h} {sp}",
        "at the {o} {j}, turn {s}",
        "turn {s} at the {h} after the " + ("first" if k == "2" else "second") + " one",
    )
    i = _pick_index(ch, f"g.{k}", options)
    if i in (2, 3):
        seen["counting_pass"] += 1
    elif i == 7:
        seen["counting_after"] += 1
    t = options[i]
    return Target(_fill(t, s=s, h=hn, o=o, j=jn, sp=side_phrase(ch, side)), not t.startswith("at"))


FIRST_APPROACH = (
    "head straight",
    "go straight",
    "walk down the hall",
    "go down the hallway",
    "walk straight ahead",
    "start walking",
    "go forward",
    "walk down this corridor",
    "head down the hall",
    "keep going straight",
    "walk straight down the hallway",
    "from where you are, go straight",
    "just head straight through the hallway",
)
NEXT_APPROACH = (
    "go down that hall",
    "walk down this hallway",
    "head down that corridor",
    "go straight",
    "continue down the hall",
    "keep walking",
    "walk a bit",
    "go straight again",
    "head straight again",
    "follow that hallway",
)
CONNECTORS = ("then", "and", "and then", "after that", "next", "now", "from there", "once you're there,", "then")
OPENERS = ("first,", "first of all,", "to start,")
"""Openers that sequence the first action (inside its segment); discourse markers such as "ok so" are
non-action text (GREETINGS), outside every segment."""
PARTICIPIAL = (
    "ignoring the rooms to the left and right of you",
    "ignoring the doors on both sides",
    "passing a few offices",
    "past the water fountain",
    "past the elevators",
    "past the restrooms",
    "past the stairs",
    "for a little while",
    "for about thirty feet",
    "for a bit",
    "without turning",
    "past the vending machines",
    "along the windows",
    "which is north",
    "passing the lounge",
)
PARTICIPIAL_END = ("all the way down", "until you can't go any further", "to the very end", "until the hallway ends")
DOOR_LANDMARKS = (
    "right after the water fountain",
    "next to the stairs",
    "across from the elevators",
    "just past the restrooms",
    "before the exit sign",
    "by the bulletin board",
)
VERBOSE_SENTENCES = (
    "you'll pass a few doors on both sides",
    "don't turn yet",
    "there is a water fountain on the way",
    "keep going",
    "it's a long hallway",
    "you'll go past a lounge",
    "keep going straight for a while",
    "you will see a bulletin board",
    "don't go up the stairs",
)


def distractor(frame: Frame, ch: Chooser) -> str | None:
    """A clause naming entities the giver passes by: words of other frames inside this one's segment."""
    if frame.side == "S":
        return ch.pick(
            "dis.S",
            (
                "ignoring the doors on both sides",
                "ignoring the rooms to the left and right of you",
                "past all the doors on the left and right",
            ),
        )
    side, other = SIDE[frame.side], SIDE[OTHER[frame.side]]
    if frame.entity == "D":
        noun = ch.pick("dnoun", DOOR_NOUNS)
        options = [
            f"ignoring the {PLURAL[noun]} on the {other}",
            f"ignoring the first {noun} on your {other}",
            f"past the {noun} on the {other}",
        ]
        if frame.ordinal == "2":
            options += [f"ignoring the first {noun} on the {side}", f"past the first {noun} on the {side}"]
        if frame.ordinal == "3":
            options += [f"ignoring the first two {PLURAL[noun]} on the {side}"]
        if frame.ordinal == "Z":
            options += [f"past all the {PLURAL[noun]} on the {side}"]
    else:
        options = [f"ignoring the hallway on the {other}", "ignoring the doors", "past the rooms on both sides"]
        if frame.ordinal in ("2", "3"):
            options += [f"past the first hallway on the {side}", f"ignoring the first {side}"]
    return ch.pick(f"dis.{frame.entity}{frame.ordinal}", options)


def segment_text(frame: Frame, ctx: SegmentContext, ch: Chooser, seen: Counter[str]) -> str:
    """The words of one segment for `frame` (lower case, before the giver's spelling habits).

    A segment is: an optional connector, an optional approach ("walk down the hall") with optional
    clauses that describe no action ("ignoring the rooms to the left and right of you"), and the
    target phrase; with `ctx.period_inside` a sentence boundary splits it.
    """
    if ctx.terse:
        return terse_text(frame, ctx, ch, seen)
    lang = ctx.lang
    if frame.action == "G":
        target = hall_target(frame, ctx.omit, ch, seen, lang)
    else:
        target = door_target(frame, ctx.omit, ch, seen, lang)
    if lang.corrections and ch.chance(lang.corrections):
        target = correct(target, frame, ch, seen)
    far = frame.ordinal in ("2", "3", "Z") or frame.side == "S"
    v = ctx.verbosity
    door = frame.action == "E"
    base = (0.4 if ctx.index == 0 else 0.2) if door else (0.55 if ctx.index == 0 else 0.35)
    p_approach = min(0.95, base + (0.15 if door else 0.3) * far) * min(1.5, 0.6 + 0.4 * v)
    approach = None
    if ctx.period_inside or ch.chance(p_approach):
        approach = ch.pick(
            "approach0" if ctx.index == 0 else "approach1",
            FIRST_APPROACH if ctx.index == 0 or ctx.previous is None or ctx.previous.action == "E" else NEXT_APPROACH,
        )
    clauses: list[str] = []
    if approach is not None:
        p_part = min(0.9, (0.15 + 0.15 * far if door else 0.25 + 0.25 * far) * v)
        if ch.chance(p_part):
            pool = PARTICIPIAL + (PARTICIPIAL_END if frame.ordinal == "Z" else ())
            clauses.append(ch.pick("part", pool))
            seen["verbose_inside"] += 1
        if ch.chance(min(0.8, (0.1 if door else 0.18) * v * (1.6 if far else 1.0))):
            d = distractor(frame, ch)
            if d is not None:
                clauses.append(d)
                seen["distractor"] += 1
        if lang.side_landmarks and ch.chance(lang.side_landmarks):
            clauses.append(side_landmark(ch, "inside"))
            seen["side_landmark_inside"] += 1
    sentence_clause = None
    if ch.chance(min(0.6, (0.05 if door else 0.1) * v * (1.5 if far else 1.0))):
        sentence_clause = ch.pick("vsent", VERBOSE_SENTENCES)
        seen["verbose_inside"] += 1

    head = ""
    if ctx.index > 0 and ch.chance(0.75):
        head = ch.pick("conn", CONNECTORS) + " "
    elif ctx.index == 0 and ctx.after_opening:
        head = ch.pick("afteropening", ("and ", "then ", "and then ", "and ")) if ch.chance(0.8) else ""
    elif ctx.index == 0 and ch.chance(0.12):
        head = ch.pick("opener", OPENERS) + " "

    body = target.text
    if ctx.period_inside:
        seen["period_inside"] += 1
        first = approach + ("" if not clauses else " " + " ".join(clauses))  # type: ignore[operator]
        if sentence_clause is not None:
            first = f"{first}. {sentence_clause}"
            second = target.text
        elif frame.action == "E" and not target.enters and ch.chance(0.6):
            first = f"{first}, {target.text}" if ch.chance(0.4) else target.text
            second = ch.pick("after", AFTER_VERBS)
        else:
            second = target.text
        return f"{head}{first}. {second}"
    if approach is not None:
        lead = approach + ("" if not clauses else (" " if ch.chance(0.6) else ", ") + ", ".join(clauses))
        if sentence_clause is not None:
            lead = f"{lead}, {sentence_clause}"
        join = (
            ch.pick("join", (" and ", " then ", ", then ", ", ", " and then ", " until you can "))
            if target.verb
            else ", "
        )
        if join == " until you can ":
            join = " and "
        body = f"{lead}{join}{target.text}"
    elif sentence_clause is not None:
        if frame.action == "E":
            body = f"{target.text}, {ch.pick('landmark', DOOR_LANDMARKS)}"
        else:
            body = f"{sentence_clause}, {target.text}"
    if frame.action == "E" and not target.enters and ch.chance(0.4):
        body = f"{body}, {ch.pick('after', AFTER_VERBS)}"
    return head + body


def correct(target: Target, frame: Frame, ch: Chooser, seen: Counter[str]) -> Target:
    """The target with a correction or a restart inside: "turn left, sorry, right", "take the
    second, no, the third door", "go down the - actually, take the first right". The retracted
    words stay in the segment (docs/guidelines.md §3)."""
    mark = ch.pick("corr", (", sorry, ", " - no, ", ", I mean ", ", no wait, ", ", actually, ", " sorry ", ", oops, "))
    words = target.text.split(" ")
    if frame.side in SIDE and SIDE[frame.side] in words and ch.chance(0.6):
        i = words.index(SIDE[frame.side])
        words[i] = SIDE[OTHER[frame.side]] + mark + words[i]
        seen["correction"] += 1
        return Target(" ".join(words), target.verb, target.enters)
    ordinals = {"first": "second", "second": "third", "third": "second", "2nd": "3rd", "3rd": "2nd", "1st": "2nd"}
    for i, w in enumerate(words):
        if w in ordinals and frame.ordinal in ("1", "2", "3"):
            words[i] = ordinals[w] + mark + w
            seen["correction"] += 1
            return Target(" ".join(words), target.verb, target.enters)
    seen["restart"] += 1
    start = ch.pick(
        "restart", ("go down the - ", "walk to the, uh, ", "take the - sorry, ", "turn - ok, ", "go to the, um, ")
    )
    return Target(start + target.text, True, target.enters)


SIDE_LANDMARKS = (
    "with the windows to your {x}",
    "keeping the wall on your {x}",
    "with the elevators on your {x}",
    "with the stairs to your {x}",
    "passing the water fountain on your {x}",
    "with the vending machines on the {x}",
    "keeping the windows on your {x} side",
    "with a glass wall to your immediate {x}",
)
"""Landmark clauses that hold side words but are not actions (the side is either)."""


def side_landmark(ch: Chooser, where: str) -> str:
    """ "with the windows to your right": inside an approach (`inside`) or before a segment (`outside`)."""
    x = SIDE[str(ch.rng.choice(["L", "R"]))]
    return ch.pick(f"sideland.{where}", SIDE_LANDMARKS).format(x=x)


TERSE_DOOR = ("{o} {n} {s}", "{o} {s} {n}", "{s} {o} {n}", "{o} {n} on {s}", "{o} {n} on the {s}", "{o} {s}")
TERSE_DOOR_ONLY = ("{n} on {s}", "{s} {n}", "{s} into {n}", "{s} through {n}")
TERSE_DOOR_S = ("door at end", "{n} straight ahead", "straight to end {n}", "end {n}", "{n} at the end")
TERSE_HALL = {
    "1": ("{s}", "first {s}", "{s} at first {h}", "1st {s}", "next {s}"),
    "2": ("{o} {s}", "{o} {h} {s}", "{s} at {o} {h}"),
    "3": ("{o} {s}", "{o} {h} {s}", "{s} at {o} {h}"),
    "Z": ("{s} at end", "{s} at the end", "end of hall {s}", "last {s}", "to end then {s}"),
}
TERSE_CONNECTORS = ("then", "then", "", "and", "then")


def terse_text(frame: Frame, ctx: SegmentContext, ch: Chooser, seen: Counter[str]) -> str:
    """An elliptical segment: "2nd door left", "first right", "L at end" (no verb, no approach)."""
    seen["terse"] += 1
    k, o = frame.ordinal, ch.ordinal(frame.ordinal)
    noun = ch.pick("tdnoun", ("door", "door", "room", "doorway", "dr"))
    if frame.action == "E" and frame.side == "S":
        t = ch.pick("t.S", TERSE_DOOR_S)
    elif frame.action == "E":
        t = ch.pick("t.D1" if ctx.omit.ordinal else "t.D", TERSE_DOOR_ONLY if ctx.omit.ordinal else TERSE_DOOR)
        if t == "{o} {s}":  # "2nd left" for a door: the map must rule out the hall
            t = "{o} {n} {s}"
    else:
        t = ch.pick(f"t.H{k}", TERSE_HALL[k])
    body = _fill(t, o=o, n=noun, s=SIDE.get(frame.side, ""), h=ch.pick("thall", ("hall", "hallway", "corridor")))
    if ctx.period_inside:
        seen["period_inside"] += 1
        body = f"{ch.pick('tapproach', ('straight', 'down the hall', 'go straight', 'all the way down'))}. {body}"
    if ctx.index > 0:
        conn = ch.pick("tconn", TERSE_CONNECTORS)
        if conn:
            body = f"{conn} {body}"
    return body


# ---- text outside segments -----------------------------------------------------------------------

GREETINGS = (
    "hi!",
    "hello.",
    "sure.",
    "ok so",
    "okay,",
    "alright,",
    "well,",
    "so",
    "sure thing!",
    "hey.",
    "no problem.",
    "from where you're standing:",
    "to get to room {room}:",
    "here's how to get to {room}.",
    "room {room}? easy.",
    "directions to room {room}:",
)
INTERJECTIONS = (
    "it's a long hallway.",
    "there's a big window there.",
    "don't worry, it's not far.",
    "there are lots of doors here.",
    "the hall is kind of dark.",
    "you'll see a water fountain.",
)
SIGN_OFFS = (
    "you can't miss it.",
    "it's the office with the blue door.",
    "room {room} is right there.",
    "that's room {room}.",
    "good luck!",
    "hope this helps.",
    "it should say {room} on the door.",
    "if you reach the stairs you've gone too far.",
    "the room number is {room}.",
    "it has a poster on the door.",
    "it's the one with the red door.",
    "the door might be closed, just knock.",
    "you'll be at {room}.",
)


EXIT_VERBS = ("exit", "leave", "walk out of", "step out of", "go out of", "come out of", "exit", "leave")
START_ROOMS = (
    "the room",
    "the office",
    "this room",
    "the bedroom",
    "the bathroom",
    "the classroom",
    "the lab",
    "the kitchen",
    "the closet",
    "the library",
)
EXIT_TAILS = (
    "",
    "",
    " and turn left",
    " and turn right",
    ", turn left",
    ", turn right",
    " and veer left",
    " and make a right",
    " and take a left",
    ". turn right",
    ". turn left",
    " through the door",
    " and turn around",
    " into the hall",
)
OPENINGS_OTHER = (
    "once out, turn left.",
    "once out, turn right.",
    "turn around.",
    "turn left out of the room.",
    "make a right out of the bedroom.",
    "take a left out of the door,",
    "walk out of the room and turn right,",
    "once you are in the hallway, turn left.",
    "step out into the hall.",
    "go out the door and turn left.",
    "walk out the door.",
    "turn around and exit the room.",
)
"""Openings that leave the start room (outside every segment, docs/guidelines.md §2): the start
pose is where the walker stands once in the hall, so a bare turn after leaving is outside too."""
CLOSINGS_JOINED = (
    "and stop",
    "and stop there",
    "and wait there",
    "then stop",
    "and wait inside",
    "and stop in the doorway",
)
DOOR_CLOSINGS = (
    "and wait in the doorway",
    "and stop in the doorway",
    "and stop at the door",
    "and wait by the door",
    "and stand in the doorway",
    "and wait at the entrance",
)
"""Closing stop clauses that name the door the last segment left unsaid (outside every segment)."""
CLOSINGS = (
    "stop there.",
    "wait there.",
    "wait inside.",
    "stop once you are inside.",
    "stop in the doorway.",
    "wait by the door.",
    "stop.",
    "stand in the doorway and wait.",
)
"""Closing stop or wait clauses, after the last specifying word (outside every segment)."""
GOAL_TAILS = ("that's the one", "that's it", "that is your room", "that's your room", "that'll be your destination")
"""Goal descriptions said right after the last segment (outside it, like the room number)."""


def opening(ch: Chooser) -> str:
    """ "Exit the bedroom and turn left.": leaving the start room, with at most a bare turn."""
    if ch.chance(0.2):
        return ch.pick("opening.other", OPENINGS_OTHER)
    text = f"{ch.pick('exitverb', EXIT_VERBS)} {ch.pick('startroom', START_ROOMS)}{ch.pick('exittail', EXIT_TAILS)}"
    return text + ch.pick("exitmark", (".", ".", ",", ""))


STOP_VERBS = ("stop", "wait", "stand", "stop", "wait")
STOP_PLACES = (
    "in front of the {x}",
    "next to the {x}",
    "by the {x}",
    "at the {x}",
    "near the {x}",
    "just inside the {x}",
    "once you reach the {x}",
)
STOP_THINGS = (
    "door",
    "desk",
    "water fountain",
    "bulletin board",
    "windows",
    "chairs",
    "entrance",
    "doorway",
    "table",
    "sink",
    "plant",
)


def closing(ch: Chooser, hall: bool = False) -> str:
    """A closing stop or wait sentence: "Stop in front of the desk.", "wait there."; `hall` for a
    goal in a hallway."""
    if ch.chance(0.5):
        return ch.pick("closing.hall", hall_safe(CLOSINGS)) if hall else ch.pick("closing", CLOSINGS)
    places = hall_safe(STOP_PLACES) if hall else STOP_PLACES
    place = ch.pick("stopplace", places).format(x=ch.pick("stopthing", STOP_THINGS))
    return f"{ch.pick('stopverb', STOP_VERBS)} {place}."


TRAILING_LANDMARKS = (
    "past the kitchen area",
    "toward the windows",
    "towards the green chairs",
    "past the water fountain",
    "near the elevators",
    "by the bulletin board",
    "past the {x} side of the lounge",
    "with the windows on your {x}",
    "with the stairs to your {x}",
)
"""Landmarks said after the last specifying word of a segment: outside it (docs/guidelines.md §1)."""


def trailing_landmark(ch: Chooser) -> str:
    x = SIDE[str(ch.rng.choice(["L", "R"]))]
    return ch.pick("trailing", TRAILING_LANDMARKS).format(x=x)


def non_action(where: str, ch: Chooser, room: str | None) -> str:
    """Text that describes no action: `where` is "start", "middle" or "end" of the instruction;
    `room` None for a hall goal (nothing then names or describes a room)."""
    pool = {"start": GREETINGS, "middle": INTERJECTIONS, "end": SIGN_OFFS}[where]
    if room is None:
        return ch.pick(f"na.{where}.hall", tuple(p for p in pool if not _ABOUT_A_ROOM.search(p)))
    return ch.pick(f"na.{where}", pool).format(room=room)


_ABOUT_A_ROOM = re.compile(r"room|door|office|inside")
"""Words of text that only fits a room goal (greetings, sign-offs, closings)."""


def hall_safe(options: Sequence[str]) -> tuple[str, ...]:
    """The options that fit a goal in a hallway (no room, door or "inside")."""
    return tuple(o for o in options if not _ABOUT_A_ROOM.search(o))


# ---- a giver's hand ------------------------------------------------------------------------------

_WORD = re.compile(r"[A-Za-z]+(?:'[a-z]+)?")
_TEXTING = {"you": "u", "your": "ur", "you're": "ur", "you'll": "u'll"}


_SIDE_WORD = re.compile(
    r"\b(left|right)((?:-| )hand)?( side)?\b(?! (?:in front|after|there|away|next|before|behind|here|now|at the end))"
)
ABBREVIATIONS = {"left": ("L", "lt", "l", "lft", "L"), "right": ("R", "rt", "r", "rgt", "R")}
"""Short forms of side words; "left side" / "left-hand side" may also become "LHS"."""


def abbreviate(text: str, rate: float, ch: Chooser, seen: Counter[str]) -> str:
    """Side words written short at `rate`: "L", "rt", "RHS" ("right" as in "right after" is kept)."""

    def short(m: re.Match[str]) -> str:
        if not ch.chance(rate):
            return m.group()
        seen["abbreviation"] += 1
        word = m.group(1)
        if m.group(3) and ch.chance(0.6):
            return "LHS" if word == "left" else "RHS"
        return ch.pick(f"abbr.{word}", ABBREVIATIONS[word]) + (m.group(3) or "")

    return _SIDE_WORD.sub(short, text)


def finish(text: str, style: Style, ch: Chooser, noise: float, seen: Counter[str], abbreviations: float = 0.0) -> str:
    """Apply the giver's hand to one piece: short side words, misspelt keywords, `u`/`ur`, dropped commas."""
    if abbreviations and style.abbrev:
        text = abbreviate(text, min(1.0, abbreviations * style.abbrev), ch, seen)
    rate = min(1.0, style.typo_rate * noise)

    def word(m: re.Match[str]) -> str:
        w = m.group()
        low = w.lower()
        if low in KEYWORD_TYPOS and ch.chance(rate):
            seen["typo"] += 1
            mine = style.typo_for(low)
            if mine is None or ch.chance(0.15):
                options = KEYWORD_TYPOS[low]
                mine = options[int(ch.rng.integers(len(options)))]
            return mine
        if low in _TEXTING and style.texting > 0 and ch.chance(style.texting):
            seen["texting"] += 1
            return _TEXTING[low]
        return w

    out = _WORD.sub(word, text)
    if ", " in out and style.punctuation < 1.0:
        parts = out.split(", ")
        pieces = [parts[0]]
        for p in parts[1:]:
            if ch.chance(style.punctuation):
                pieces.append(", " + p)
            else:
                seen["missing_comma"] += 1
                pieces.append(" " + p)
        out = "".join(pieces)
    return out


SEPARATORS = (". ", ", ", ". ", ", ", "; ", " - ", "! ")


def separator(ch: Chooser, style: Style, seen: Counter[str]) -> str:
    """What comes between two segments: a mark and a space, or only a space (a run-on)."""
    if not ch.chance(style.punctuation):
        seen["run_on"] += 1
        return " "
    return ch.pick("sep", SEPARATORS)


@dataclass(frozen=True, slots=True)
class Piece:
    """A run of instruction text: a segment (`segment` = its index) or text outside segments (None)."""

    text: str
    segment: int | None


def assemble(pieces: Sequence[Piece], seps: Sequence[str], end: str, style: Style) -> tuple[str, list[tuple[int, int]]]:
    """Join pieces with `seps` (one fewer than pieces) and the final mark `end`; capitalise sentence
    starts unless the giver writes in lower case. Returns the text and each segment's char span."""
    out: list[str] = []
    spans: dict[int, tuple[int, int]] = {}
    pos = 0
    for i, piece in enumerate(pieces):
        if i > 0:
            out.append(seps[i - 1])
            pos += len(seps[i - 1])
        if piece.segment is not None:
            spans[piece.segment] = (pos, pos + len(piece.text))
        out.append(piece.text)
        pos += len(piece.text)
    out.append(end)
    text = "".join(out)
    if not style.lowercase:
        text = _capitalise(text)
    return text, [spans[k] for k in sorted(spans)]


_SENTENCE_START = re.compile(r"(^|[.!?]\s+)([a-z])")


def _capitalise(text: str) -> str:
    """Upper-case the first letter of every sentence (length-preserving, so spans stay valid)."""
    return _SENTENCE_START.sub(lambda m: m.group(1) + m.group(2).upper(), text)
