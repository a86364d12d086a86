"""The annotation-editing model: spans over tokens, a token cursor, an anchor, edits, undo/redo.

Pure Python (no Textual) so that every editing rule is tested on its own; the app only renders an
`Editor` and forwards keys to it. A `Span` may lack a frame while the annotator is still building it;
`Editor.segments()` turns the spans into `schema.segments.Segment`s once every span has one.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, replace
from typing import Literal

from wayframe.schema.errors import WayframeError
from wayframe.schema.frames import FILLERS, SLOTS, VALID_FRAMES, Frame
from wayframe.schema.segments import Segment


class EditRefused(WayframeError):
    """An edit that does not apply here (e.g. split with the cursor outside every segment)."""


@dataclass(frozen=True, slots=True, order=True)
class Span:
    """Tokens `start .. end-1`; `frame` is None until the annotator sets it."""

    start: int
    end: int
    frame: Frame | None = None

    def __post_init__(self) -> None:
        if not 0 <= self.start < self.end:
            raise ValueError(f"span [{self.start}, {self.end}) is empty or negative")

    def __contains__(self, index: object) -> bool:
        return isinstance(index, int) and self.start <= index < self.end


@dataclass(frozen=True, slots=True)
class Snapshot:
    """Everything undo restores. `suggested`: the spans are the model's suggestion, untouched."""

    spans: tuple[Span, ...] = ()
    cursor: int = 0
    anchor: int | None = None
    suggested: bool = False


def spans_from_segments(segments: tuple[Segment, ...] | list[Segment]) -> tuple[Span, ...]:
    return tuple(sorted(Span(s.start, s.end, s.frame) for s in segments))


# Cue words the cursor can jump between (`w`/`b`): the words that decide a frame's slots.
_WORD_CLASSES: dict[str, frozenset[str]] = {
    "ordinal": frozenset("first second third fourth 1st 2nd 3rd 4th last end final one two three next".split()),
    "side": frozenset("left right straight ahead opposite".split()),
    "entity": frozenset("door doors doorway hall halls hallway hallways corridor corridors room office".split()),
    "action": frozenset("enter go turn take walk head continue proceed make follow pass".split()),
}
_PUNCT = re.compile(r"^[.,;:!?]+$")


def word_class(text: str) -> str:
    """The cue class of a token (`ordinal`, `side`, `entity`, `action`, `punct`), or `""`."""
    word = text.lower()
    if _PUNCT.match(word):
        return "punct"
    for name, words in _WORD_CLASSES.items():
        if word in words:
            return name
    return ""


_CLAUSE_WORDS = frozenset("then and after once until when before".split())


def clause_stop(text: str) -> bool:
    """Where a phrase ends (before this token): punctuation, a connective (`then`, `and`...) or an
    action verb (`turn`, `enter`...), which is how instructions start their next step."""
    word = text.lower()
    return bool(_PUNCT.match(word)) or word in _CLAUSE_WORDS or word in _WORD_CLASSES["action"]


class Editor:
    """The editable annotation of one instruction, with unlimited undo and redo.

    Cursor moves are not edits (undo skips them); every edit bumps `generation`, which the app uses
    to tag model requests so that a stale result never overwrites a newer edit.
    """

    def __init__(self, tokens: tuple[str, ...] | list[str], snapshot: Snapshot | None = None) -> None:
        self.tokens: tuple[str, ...] = tuple(tokens)
        self._now = snapshot or Snapshot()
        self._check(self._now.spans)
        self._undo: list[Snapshot] = []
        self._redo: list[Snapshot] = []
        self.generation = 0
        # An anchor set with `v` stays while the cursor moves; one made by extending (shift+arrow)
        # is dropped by the next plain move.
        self._anchor_is_sticky = False

    # -- reading -------------------------------------------------------------------------------
    @property
    def n(self) -> int:
        return len(self.tokens)

    @property
    def state(self) -> Snapshot:
        return self._now

    @property
    def spans(self) -> tuple[Span, ...]:
        return self._now.spans

    @property
    def cursor(self) -> int:
        return self._now.cursor

    @property
    def anchor(self) -> int | None:
        return self._now.anchor

    @property
    def suggested(self) -> bool:
        return self._now.suggested

    @property
    def can_undo(self) -> bool:
        return bool(self._undo)

    @property
    def can_redo(self) -> bool:
        return bool(self._redo)

    def selection(self) -> tuple[int, int]:
        """The selected tokens `[lo, hi)`: anchor..cursor inclusive, or just the cursor token."""
        a = self.cursor if self.anchor is None else self.anchor
        return min(a, self.cursor), max(a, self.cursor) + 1

    def span_index_at(self, index: int) -> int | None:
        for i, span in enumerate(self.spans):
            if index in span:
                return i
        return None

    def segments(self) -> tuple[Segment, ...]:
        """The spans as segments; EditRefused names the first span still without a frame."""
        out = []
        for i, span in enumerate(self.spans, 1):
            if span.frame is None:
                words = " ".join(self.tokens[span.start : span.end])
                raise EditRefused(f"segment {i} ({words!r}) has no frame yet: press f and type one")
            out.append(Segment(span.start, span.end, span.frame))
        return tuple(out)

    def frames_so_far(self) -> tuple[Frame, ...]:
        """Frames of the spans that have one, in text order (what the map can already follow)."""
        return tuple(s.frame for s in self.spans if s.frame is not None)

    # -- cursor (not undoable) -----------------------------------------------------------------
    def move(self, delta: int, *, extend: bool = False) -> None:
        self.move_to(self.cursor + delta, extend=extend)

    def move_to(self, index: int, *, extend: bool = False) -> None:
        if self.n == 0:
            return
        index = max(0, min(self.n - 1, index))
        anchor = self.anchor
        if extend and anchor is None:
            anchor = self.cursor
        elif not extend and anchor is not None and not self._anchor_is_sticky:
            anchor = None
        self._now = replace(self._now, cursor=index, anchor=anchor)

    def toggle_anchor(self) -> None:
        if self.anchor is None:
            self._anchor_is_sticky = True
            self._now = replace(self._now, anchor=self.cursor)
        else:
            self.clear_selection()

    def clear_selection(self) -> None:
        self._anchor_is_sticky = False
        self._now = replace(self._now, anchor=None)

    def next_cue(self, direction: int, *, extend: bool = False) -> None:
        """Jump to the next (1) or previous (-1) token that has a word class (see `word_class`)."""
        i = self.cursor + direction
        while 0 <= i < self.n:
            if word_class(self.tokens[i]):
                self.move_to(i, extend=extend)
                return
            i += direction
        self.move_to(self.n - 1 if direction > 0 else 0, extend=extend)

    def next_segment(self, direction: int) -> None:
        """Jump to the first token of the next (1) or previous (-1) span."""
        starts = [s.start for s in self.spans]
        targets = [s for s in starts if s > self.cursor] if direction > 0 else [s for s in starts if s < self.cursor]
        if targets:
            self.move_to(min(targets) if direction > 0 else max(targets))

    # -- edits (undoable) ----------------------------------------------------------------------
    def _commit(self, spans: tuple[Span, ...], *, cursor: int | None = None, suggested: bool = False) -> None:
        spans = tuple(sorted(spans))
        self._check(spans)
        new = Snapshot(spans, self.cursor if cursor is None else cursor, None, suggested)
        self._undo.append(self._now)
        self._redo.clear()
        self._now = new
        self._anchor_is_sticky = False
        self.generation += 1

    def _check(self, spans: tuple[Span, ...]) -> None:
        last = 0
        for span in spans:
            if span.start < last or span.end > self.n:
                raise ValueError(f"spans overlap or leave the {self.n} tokens: {spans}")
            last = span.end

    def _focus(self, what: str) -> int:
        i = self.span_index_at(self.cursor)
        if i is None:
            raise EditRefused(f"{what}: the cursor is not on a segment")
        return i

    def apply(self, spans: tuple[Span, ...] | list[Span], *, suggested: bool = False) -> None:
        """Replace every span at once (a model suggestion when `suggested`)."""
        self._commit(tuple(spans), suggested=suggested)

    def start_from(self, spans: tuple[Span, ...] | list[Span], *, suggested: bool = True) -> None:
        """Make `spans` where this instruction starts (the model's pre-applied suggestion): not an
        undoable edit, so undo stops there instead of emptying the instruction (`clear` empties it)."""
        spans = tuple(sorted(spans))
        self._check(spans)
        self._now = Snapshot(spans, self.cursor, None, suggested)
        self._anchor_is_sticky = False
        self.generation += 1

    def make_segment(self, frame: Frame | None = None) -> None:
        """The selection (or the cursor token) becomes one span; spans it overlaps are trimmed."""
        if self.n == 0:
            raise EditRefused("make a segment: this instruction has no tokens")
        lo, hi = self.selection()
        kept = _cut(self.spans, lo, hi)
        self._commit(kept + (Span(lo, hi, frame),), cursor=lo)

    def mark_outside(self) -> None:
        """The selected tokens (or the cursor token) describe no action: cut them out of every span."""
        lo, hi = self.selection()
        if self.n == 0 or not any(s.start < hi and lo < s.end for s in self.spans):
            raise EditRefused("mark as non-action: those tokens are already outside every segment")
        self._commit(_cut(self.spans, lo, hi))

    def delete_segment(self) -> None:
        i = self._focus("delete")
        self._commit(self.spans[:i] + self.spans[i + 1 :])

    def set_frame(self, frame: Frame) -> None:
        """Set the frame of the span under the cursor; with a selection, make it a span first."""
        if self.anchor is not None:
            self.make_segment(frame)
            return
        i = self._focus(f"set frame {frame}")
        spans = list(self.spans)
        spans[i] = replace(spans[i], frame=frame)
        self._commit(tuple(spans))

    def cycle_slot(self, slot: int, delta: int = 1) -> None:
        """Change one slot (0..3) of the frame under the cursor to the next filler that still gives
        a valid frame, adjusting the slots it constrains (G<->E flips H<->D; S forces Z)."""
        i = self._focus(f"change the {SLOTS[slot]}")
        span = self.spans[i]
        frame = span.frame or VALID_FRAMES[0]
        fillers = FILLERS[SLOTS[slot]]
        current = fillers.index(frame.slot(SLOTS[slot]))
        for step in range(1, len(fillers) + 1):
            value = fillers[(current + delta * step) % len(fillers)]
            candidate = _nearest_valid(frame, slot, value)
            if candidate is not None and candidate != frame:
                spans = list(self.spans)
                spans[i] = replace(span, frame=candidate)
                self._commit(tuple(spans))
                return
        raise EditRefused(f"no other {SLOTS[slot]} fits this frame")

    def split(self) -> None:
        """Split the span under the cursor before the cursor token; both halves keep the frame."""
        i = self._focus("split")
        span = self.spans[i]
        if self.cursor == span.start:
            raise EditRefused(
                "split: the cursor is on the segment's first token; move it to where the second part starts"
            )
        halves = (Span(span.start, self.cursor, span.frame), Span(self.cursor, span.end, span.frame))
        self._commit(self.spans[:i] + halves + self.spans[i + 1 :])

    def merge_next(self) -> None:
        """Merge the span under the cursor with the next span (tokens between them join it)."""
        i = self._focus("merge")
        if i + 1 >= len(self.spans):
            raise EditRefused("merge: there is no next segment")
        a, b = self.spans[i], self.spans[i + 1]
        merged = Span(a.start, b.end, a.frame if a.frame is not None else b.frame)
        self._commit(self.spans[:i] + (merged,) + self.spans[i + 2 :])

    def nudge(self, edge: Literal["start", "end"], delta: int) -> None:
        """Move one boundary of the span under the cursor by `delta` tokens. Against an adjacent
        span the shared boundary moves (the neighbour shrinks or grows); a span never empties."""
        i = self.span_index_at(self.cursor)
        if i is None:  # just outside a segment: the edge next to the cursor moves
            i = self._adjacent(edge)
        if i is None:
            raise EditRefused(f"move the {edge}: the cursor is not on a segment nor next to one")
        spans = list(self.spans)
        span = spans[i]
        if edge == "start":
            new = span.start + delta
            if new < 0 or new >= span.end:
                raise EditRefused("move the start: the segment would leave the text or become empty")
            prev = spans[i - 1] if i > 0 else None
            if prev is not None and new < prev.end:
                if prev.end == span.start and new > prev.start:
                    spans[i - 1] = replace(prev, end=new)
                else:
                    raise EditRefused("move the start: the previous segment is in the way")
            elif prev is not None and prev.end == span.start and delta > 0:
                spans[i - 1] = replace(prev, end=new)
            spans[i] = replace(span, start=new)
            cursor = max(self.cursor, new)
        else:
            new = span.end + delta
            if new > self.n or new <= span.start:
                raise EditRefused("move the end: the segment would leave the text or become empty")
            nxt = spans[i + 1] if i + 1 < len(spans) else None
            if nxt is not None and new > nxt.start:
                if nxt.start == span.end and new < nxt.end:
                    spans[i + 1] = replace(nxt, start=new)
                else:
                    raise EditRefused("move the end: the next segment is in the way")
            elif nxt is not None and nxt.start == span.end and delta < 0:
                spans[i + 1] = replace(nxt, start=new)
            spans[i] = replace(span, end=new)
            cursor = min(self.cursor, new - 1)
        self._commit(tuple(spans), cursor=cursor)

    def edge_to_cursor(self, edge: Literal["start", "end"]) -> None:
        """Move one boundary to the cursor in one key, however far it is: the start of the segment
        under the cursor (else of the next one) to the cursor token, or the end of the segment under
        the cursor (else of the previous one) to just after it. A neighbour in the way is trimmed."""
        c = self.cursor
        spans = list(self.spans)
        i = self.span_index_at(c)
        if edge == "start":
            if i is None:
                i = next((k for k, s in enumerate(spans) if s.start > c), None)
            if i is None:
                raise EditRefused("start to the cursor: no segment at or after the cursor")
            if spans[i].start == c:
                raise EditRefused("start to the cursor: the segment already starts here")
            if i > 0 and spans[i - 1].end > c:
                if spans[i - 1].start >= c:
                    raise EditRefused("start to the cursor: the previous segment would vanish")
                spans[i - 1] = replace(spans[i - 1], end=c)
            spans[i] = replace(spans[i], start=c)
        else:
            if i is None:
                i = next((k for k in range(len(spans) - 1, -1, -1) if spans[k].end <= c), None)
            if i is None:
                raise EditRefused("end to the cursor: no segment at or before the cursor")
            if spans[i].end == c + 1:
                raise EditRefused("end to the cursor: the segment already ends here")
            if i + 1 < len(spans) and spans[i + 1].start <= c:
                if spans[i + 1].end <= c + 1:
                    raise EditRefused("end to the cursor: the next segment would vanish")
                spans[i + 1] = replace(spans[i + 1], start=c + 1)
            spans[i] = replace(spans[i], end=c + 1)
        self._commit(tuple(spans))

    def _adjacent(self, edge: Literal["start", "end"]) -> int | None:
        """The span whose `edge` touches the cursor token from outside: the one starting right after
        the cursor (start), the one ending right before it (end); else the other side's one."""
        after = next((k for k, s in enumerate(self.spans) if s.start == self.cursor + 1), None)
        before = next((k for k, s in enumerate(self.spans) if s.end == self.cursor), None)
        return (
            (after if after is not None else before) if edge == "start" else (before if before is not None else after)
        )

    def select_phrase(self) -> None:
        """Select from the cursor up to (not into) the next clause stop (see `clause_stop`)."""
        self.clear_selection()
        end = self._phrase_end(self.cursor)
        self._anchor_is_sticky = True
        self._now = replace(self._now, anchor=self.cursor, cursor=end)

    def grow_phrase(self) -> None:
        """Grow the selection (or a phrase from the cursor) over the next phrase."""
        if self.anchor is None:
            self.select_phrase()
            return
        lo, hi = self.selection()
        if hi >= self.n:
            raise EditRefused("grow the selection: it already reaches the end")
        self._anchor_is_sticky = True
        self._now = replace(self._now, anchor=lo, cursor=self._phrase_end(hi))

    def _phrase_end(self, first: int) -> int:
        """The last token of the phrase starting at `first`: the token before the next clause stop
        after it (a phrase may start on a stop: `turn left ...`), or the last token."""
        i = first + 1
        while i < self.n and not clause_stop(self.tokens[i]):
            i += 1
        return max(first, i - 1)

    def clear(self) -> None:
        """Start from scratch: no spans."""
        if not self.spans:
            raise EditRefused("clear: there are no segments")
        self._commit(())

    def undo(self) -> None:
        if not self._undo:
            if self.suggested and self.spans:
                raise EditRefused("undo: this is where the instruction started (the model's suggestion); X clears it")
            raise EditRefused("undo: nothing to undo")
        self._redo.append(self._now)
        self._now = self._undo.pop()
        self.generation += 1

    def redo(self) -> None:
        if not self._redo:
            raise EditRefused("redo: nothing to redo")
        self._undo.append(self._now)
        self._now = self._redo.pop()
        self.generation += 1


def _cut(spans: tuple[Span, ...], lo: int, hi: int) -> tuple[Span, ...]:
    """Spans with tokens `[lo, hi)` removed (a span straddling the range keeps both outer parts)."""
    out: list[Span] = []
    for s in spans:
        if s.end <= lo or s.start >= hi:
            out.append(s)
            continue
        if s.start < lo:
            out.append(Span(s.start, lo, s.frame))
        if s.end > hi:
            out.append(Span(hi, s.end, s.frame))
    return tuple(out)


def _nearest_valid(frame: Frame, slot: int, value: str) -> Frame | None:
    """`frame` with slot `slot` set to `value`, other slots adjusted minimally to stay valid."""
    parts = [frame.action, frame.entity, frame.side, frame.ordinal]
    parts[slot] = value
    best: tuple[int, Frame] | None = None
    for f in VALID_FRAMES:
        other = [f.action, f.entity, f.side, f.ordinal]
        if other[slot] != value:
            continue
        cost = sum(a != b for a, b in zip(parts, other))
        if best is None or cost < best[0]:
            best = (cost, f)
    return None if best is None else best[1]


class FrameEntry:
    """Typing a frame slot by slot: each key must fit the slots already typed (invalid combinations
    are refused), and a slot with a single possible filler is completed at once (`g` -> `GH`)."""

    def __init__(self, initial: str = "") -> None:
        self.slots: list[str] = []
        self._auto: list[int] = []
        for ch in initial:
            self.type(ch)

    @property
    def text(self) -> str:
        return "".join(self.slots)

    def allowed(self) -> tuple[str, ...]:
        """Fillers the next slot may take, given the slots typed so far."""
        k = len(self.slots)
        if k == 4:
            return ()
        prefix = self.text
        return tuple(dict.fromkeys(str(f)[k] for f in VALID_FRAMES if str(f).startswith(prefix)))

    def completions(self) -> tuple[Frame, ...]:
        return tuple(f for f in VALID_FRAMES if str(f).startswith(self.text))

    @property
    def frame(self) -> Frame | None:
        return Frame.parse(self.text) if len(self.slots) == 4 else None

    def type(self, ch: str) -> str | None:
        """Add one key; returns why it was refused, or None when accepted."""
        ch = ch.upper()
        if self._auto and self.slots[self._auto[0]] == ch:
            self._auto.pop(0)  # the annotator typed the letter we had already completed
            return None
        self._auto.clear()
        k = len(self.slots)
        if k == 4:
            return f"{self.text} is complete: press enter, or backspace to change it"
        allowed = self.allowed()
        if ch not in allowed:
            slot = SLOTS[k]
            return f"{ch!r} cannot be the {slot} after {self.text or 'nothing'}: one of {', '.join(allowed)}"
        self.slots.append(ch)
        while len(self.slots) < 4 and len(options := self.allowed()) == 1:
            self._auto.append(len(self.slots))
            self.slots.append(options[0])
        return None

    def backspace(self) -> None:
        self._auto.clear()
        if self.slots:
            self.slots.pop()

    @property
    def echo(self) -> tuple[str, ...]:
        """Letters completed for the annotator that they may still type (`s` completed `Z`): once
        the frame is set, those keys are theirs to type and must not reach the screen's bindings."""
        return tuple(self.slots[i] for i in self._auto)

    def incomplete(self) -> str:
        """Why the typed frame cannot be set yet (enter before the frame is whole)."""
        if not self.slots:
            return "type a frame first, e.g. edl2 (escape cancels)"
        slot = SLOTS[len(self.slots)]
        return f"{self.text} is not a whole frame yet: type the {slot} ({', '.join(self.allowed())})"

    def cycle(self, delta: int = 1) -> None:
        """Cycle the next slot's filler through the allowed ones (the slot-by-slot way)."""
        self._auto.clear()
        if len(self.slots) == 4:
            last = self.slots.pop()
            options = self.allowed()
            self.slots.append(options[(options.index(last) + delta) % len(options)])
            return
        options = self.allowed()
        self.slots.append(options[0 if delta > 0 else -1])
