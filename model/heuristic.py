"""`heuristic`: rule-based segmentation and labeling (the paper's baseline), no learning.

1. Split the instruction into clauses at `.`, `,`, `;`, `!`, `?`, `then`, `and`, `after`, `once`.
2. Read each clause's cues with the keyword lists of `model.features.KEYWORDS`: door words (door,
   room, office, enter, into) or hall words (hall, corridor, turn, intersection); the side (left,
   right; straight/ahead); the ordinal (first/1st/next, second/2nd, third/3rd, last); "end".
3. A clause with a door cue is `E D`; else a clause with a side is `G H`. The side is L/R when
   given, else S (`EDSZ`: the door at the end, `GHSZ`: walk to the end). The ordinal is the one
   named; "last", "end" or "final" give Z; none gives 1.
4. A clause that sets the scene but names no side and no door ("go to the end of the hall",
   "pass two doors") is merged with the next clause that does, so "go to the end of the hall and
   turn left" is one `GHLZ` segment. A lone clause with "end" and a hall word is `GHSZ`; other
   clauses without an action cue are outside every segment (`O`).

A segment spans its clause(s) without the leading joiner and the trailing punctuation.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from model.analysis import Analysis
from model.features import KEYWORDS
from schema.frames import Frame
from schema.pose import Pose
from schema.segments import Segment

if TYPE_CHECKING:
    import networkx as nx

    from corpus.dataset import Example
    from corpus.simulator import Simulator

RULES_VERSION = 1
SPLIT_WORDS = frozenset({".", ",", ";", "!", "?", "then", "and", "after", "once", "next"})
"""Clause boundaries (`next` only when it does not qualify a door or hall: see `_is_boundary`)."""
PUNCTUATION = frozenset({".", ",", ";", "!", "?", ":", "-"})
DOOR_WORDS = frozenset(w for w, v in KEYWORDS["ent"].items() if v == "door") | {"enter", "into"}
HALL_WORDS = frozenset(w for w, v in KEYWORDS["ent"].items() if v == "hall") | {"turn"}
ORDINALS = {w: v for w, v in KEYWORDS["ord"].items() if w not in {"one", "two", "three", "end"}}
STRAIGHT_WORDS = frozenset({"straight", "ahead", "front", "facing"})
END_WORDS = frozenset({"end", "last", "final"})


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

    @property
    def has_action(self) -> bool:
        return self.door or self.side is not None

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
        ws = words[a:b]
        side = next(({"left": "L", "right": "R"}[w] for w in ws if w in ("left", "right")), None)
        ordinal = next((ORDINALS[w] for w in ws if w in ORDINALS), None)
        out.append(_Clause(
            start=a, end=b,
            door=any(w in DOOR_WORDS for w in ws),
            hall=any(w in HALL_WORDS for w in ws),
            side=side,
            straight=any(w in STRAIGHT_WORDS for w in ws),
            ordinal=ordinal,
            at_end=any(w in END_WORDS for w in ws),
        ))
    return out


def _frame(cl: list[_Clause]) -> Frame | None:
    door = any(c.door for c in cl)
    side = next((c.side for c in reversed(cl) if c.side), None)
    at_end = any(c.at_end for c in cl)
    ordinal = next((c.ordinal for c in reversed(cl) if c.ordinal), None)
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
    def train(cls, examples: Sequence[Example] = (), maps: Mapping[str, nx.Graph] | None = None, *,
              seed: int = 0, epochs: int | None = None) -> Heuristic:
        """Nothing to learn: the same rules whatever the data."""
        return cls()

    def segments(self, tokens: Sequence[str]) -> tuple[Segment, ...]:
        words = [t.lower() for t in tokens]
        clauses = _clauses(words)
        segments: list[Segment] = []
        pending: list[_Clause] = []
        for i, c in enumerate(clauses):
            if c.sets_scene:
                following = clauses[i + 1] if i + 1 < len(clauses) else None
                if following is not None and following.has_action:
                    pending.append(c)
                    continue
            group = pending + [c]
            pending = []
            frame = _frame(group)
            if frame is not None:
                segments.append(Segment(group[0].start, group[-1].end, frame))
        return tuple(segments)

    def predict(self, tokens: Sequence[str], start: Pose, sim: Simulator, k: int = 1) -> list[Analysis]:
        return [Analysis(self.segments(tokens), 0.0)]

    def to_arrays(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        return {}, {"rules_version": RULES_VERSION}

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> Heuristic:
        if meta.get("rules_version") != RULES_VERSION:
            raise ValueError(f"heuristic rules version {meta.get('rules_version')!r}, this is {RULES_VERSION}")
        return cls()
