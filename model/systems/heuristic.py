"""`heuristic`: rule-based segmentation and labeling (the paper's baseline), no learning.

1. Split the instruction into clauses at `.`, `,`, `;`, `!`, `?`, `then`, `and`, `after`, `once`.
2. Read each clause's cues with the keyword lists of `model.features.KEYWORDS` (a misspelt keyword
   of four or more letters, one edit away, counts: `letf`, `dorr`, `hlal`): door words (door, room,
   office, classroom) or hall words (hall, corridor, turn); the side (left, right); the ordinal
   (first/1st/next/closest, second/2nd, third/3rd, last/final); "end", "straight ahead"; an
   entering verb (enter, into, go in, take, step).
3. Clauses that only describe what to pass ("ignoring the doors on both sides", "past the
   elevators", "don't turn yet") are outside every segment, except that "pass two doors and take
   the next one" and "it's two doors down" count: the ordinal becomes the number passed plus one,
   or the number down.
4. A clause with a door cue is `E D` when it also enters, names a side or an ordinal, or says the
   door is at the end or straight ahead; else a clause with a side is `G H`. The side is L/R when
   given, else S (`EDSZ`: the door at the end, `GHSZ`: walk to the end). The ordinal is the one
   named; "last", "end" or "final" give Z; none gives 1.
5. A clause that sets the scene but names no side and no door ("go to the end of the hall") is
   merged with the next clause that does, so "go to the end of the hall and turn left" is one
   `GHLZ` segment. A lone clause with "end" and a hall word is `GHSZ`; other clauses without an
   action cue are outside every segment (`O`).

A segment spans its clause(s) without the leading joiner and the trailing punctuation.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING, Any

import numpy as np

from wayframe.model.decode.analysis import Analysis
from wayframe.model.features.tokens import KEYWORDS
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose
from wayframe.schema.segments import Segment

if TYPE_CHECKING:
    import networkx as nx

    from wayframe.corpus.datasets.dataset import Example
    from wayframe.corpus.world.simulator import Simulator

RULES_VERSION = 2
SPLIT_WORDS = frozenset({".", ",", ";", "!", "?", "then", "and", "after", "once", "next"})
"""Clause boundaries (`next` only when it does not qualify a door or hall: see `_is_boundary`)."""
PUNCTUATION = frozenset({".", ",", ";", "!", "?", ":", "-"})
DOOR_WORDS = frozenset(w for w, v in KEYWORDS["ent"].items() if v == "door") | {"classroom", "classrooms", "offices"}
HALL_WORDS = frozenset(w for w, v in KEYWORDS["ent"].items() if v == "hall") | {"turn", "turns"}
ENTER_WORDS = frozenset({"enter", "into", "in", "inside", "take", "through", "step", "open"})
ORDINALS = {w: v for w, v in KEYWORDS["ord"].items() if w not in {"one", "two", "three", "end"}} | {"closest": "1"}
COUNTS = {"one": 1, "two": 2, "three": 3}
STRAIGHT_WORDS = frozenset({"ahead", "front", "facing"})
END_WORDS = frozenset({"end", "last", "final"})
PASSING_WORDS = frozenset({"ignoring", "ignore", "past", "passing", "pass", "skip", "don't", "without", "both"})
SIDES = {"left": "L", "right": "R"}
_KNOWN = sorted(DOOR_WORDS | HALL_WORDS | set(SIDES) | set(ORDINALS) | END_WORDS | {"enter", "straight"})


@dataclass(frozen=True)
class _Clause:
    start: int
    end: int
    door: bool
    hall: bool
    side: str | None
    straight: bool
    ordinal: str | None
    at_end: bool
    enters: bool
    passing: bool
    passed: int  # entities counted as passed ("pass two doors"), 0 if none
    down: int  # "two doors down", 0 if none

    @property
    def has_action(self) -> bool:
        if self.passing:
            return False
        door_action = self.door and (
            self.enters
            or self.side is not None
            or self.ordinal is not None
            or self.at_end
            or self.straight
            or self.down > 0
        )
        return door_action or self.side is not None

    @property
    def sets_scene(self) -> bool:
        return not self.has_action and (self.ordinal is not None or self.at_end)


def _is_boundary(words: Sequence[str], i: int) -> bool:
    w = words[i]
    if w not in SPLIT_WORDS:
        return False
    if w == "next":  # "the next door" qualifies; "next, turn left" starts a clause
        return i + 1 < len(words) and words[i + 1] in PUNCTUATION
    return True


def _clauses(words: Sequence[str]) -> list[_Clause]:
    spans: list[tuple[int, int]] = []
    start = 0
    for i in range(len(words) + 1):
        if i == len(words) or _is_boundary(words, i):
            if start < i:
                spans.append((start, i))
            start = i + 1
    out = []
    for a, b in spans:
        ws = [_spelled(w) for w in words[a:b]]
        side = next((SIDES[w] for w in ws if w in SIDES), None)
        ordinal = next((ORDINALS[w] for w in ws if w in ORDINALS), None)
        passing = any(w in PASSING_WORDS for w in ws)
        counted = next((COUNTS[w] for w in ws if w in COUNTS), 0)
        if "two" in ws and ws[ws.index("two") - 1 : ws.index("two")] == ["first"]:
            counted = 2  # "skip the first two doors"
        is_door = any(w in DOOR_WORDS for w in ws)
        out.append(
            _Clause(
                start=a,
                end=b,
                door=is_door,
                hall=any(w in HALL_WORDS for w in ws),
                side=side,
                straight=any(w in STRAIGHT_WORDS for w in ws),
                ordinal=ordinal,
                at_end=any(w in END_WORDS for w in ws),
                enters=any(w in ENTER_WORDS for w in ws),
                passing=passing,
                passed=counted if passing else 0,
                down=counted if "down" in ws and is_door and not passing else 0,
            )
        )
    return out


@lru_cache(maxsize=4096)
def _spelled(word: str) -> str:
    """A keyword a word of 4+ letters misspells by one edit (insert, delete, substitute, swap), or the word."""
    if word in _KNOWN or len(word) < 4 or not word.isalpha():
        return word
    for known in _KNOWN:
        if len(known) >= 4 and abs(len(known) - len(word)) <= 1 and _one_edit(word, known):
            return known
    return word


def _one_edit(a: str, b: str) -> bool:
    if len(a) == len(b):
        diff = [i for i in range(len(a)) if a[i] != b[i]]
        return len(diff) == 1 or (
            len(diff) == 2 and diff[1] == diff[0] + 1 and a[diff[0]] == b[diff[1]] and a[diff[1]] == b[diff[0]]
        )
    short, long_ = (a, b) if len(a) < len(b) else (b, a)
    return any(long_[:i] + long_[i + 1 :] == short for i in range(len(long_)))


def _frame(cl: list[_Clause], passed: int = 0) -> Frame | None:
    door = any(c.door for c in cl)
    side = next((c.side for c in reversed(cl) if c.side), None)
    at_end = any(c.at_end for c in cl)
    ordinal = next((c.ordinal for c in reversed(cl) if c.ordinal), None)
    down = next((c.down for c in cl if c.down), 0)
    if down and ordinal is None:
        ordinal = str(min(down, 3))
    if passed and ordinal in (None, "1"):
        ordinal = str(min(passed + 1, 3))  # "pass two doors and take the next one"
    if door:
        if side is None:
            return Frame("E", "D", "S", "Z")
        return Frame("E", "D", side, "Z" if at_end or ordinal == "Z" else ordinal or "1")
    if side is not None:
        return Frame("G", "H", side, "Z" if at_end or ordinal == "Z" else ordinal or "1")
    if at_end and any(c.hall for c in cl):
        return Frame("G", "H", "S", "Z")
    return None


class Heuristic:
    """Keyword rules; one analysis (score 0), whatever `k` is."""

    system = "heuristic"

    @classmethod
    def train(
        cls,
        examples: Sequence[Example] = (),
        maps: Mapping[str, nx.Graph] | None = None,
        *,
        seed: int = 0,
    ) -> Heuristic:
        """Nothing to learn: the same rules whatever the data."""
        return cls()

    @property
    def params(self) -> dict[str, Any]:
        """No training settings."""
        return {}

    def segments(self, tokens: Sequence[str]) -> tuple[Segment, ...]:
        words = [t.lower() for t in tokens]
        clauses = _clauses(words)
        segments: list[Segment] = []
        pending: list[_Clause] = []
        passed: _Clause | None = None
        for i, c in enumerate(clauses):
            if c.passing:
                passed = c if c.passed else None
                continue
            if c.sets_scene:
                following = clauses[i + 1] if i + 1 < len(clauses) else None
                if following is not None and following.has_action:
                    pending.append(c)
                    continue
            group = pending + [c]
            pending = []
            if passed is not None and c.side is None and passed.side is not None:
                group = [passed] + group  # "pass one door on the left and take the next one"
            if c.has_action or (passed is not None and passed.door):
                frame = _frame(group, passed.passed if passed is not None else 0)
            else:  # no action named: only "walk to the end of the hall" (GHSZ) is one
                frame = Frame("G", "H", "S", "Z") if c.at_end and c.hall and not c.door else None
            passed = None
            if frame is not None:
                segments.append(Segment(group[0].start, group[-1].end, frame))
        return tuple(segments)

    def predict(self, tokens: Sequence[str], start: Pose, sim: Simulator, k: int = 1) -> list[Analysis]:
        if not 1 <= k <= 5:
            raise ValueError(f"k must be between 1 and 5, not {k}")
        return [Analysis(self.segments(tokens), 0.0)]

    def to_arrays(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        return {}, {"rules_version": RULES_VERSION}

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> Heuristic:
        if meta.get("rules_version") != RULES_VERSION:
            raise ValueError(f"heuristic rules version {meta.get('rules_version')!r}, this is {RULES_VERSION}")
        return cls()
