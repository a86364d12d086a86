"""What the annotator is typing into, inline on the annotation screen (no Textual here).

Every entry lives on the annotation screen itself instead of a dialog of its own: a key typed in
a burst right after the key that opens an entry (`f` then `edl3`) is handled by the same screen,
in order, so no key can arrive before its dialog exists. `Entry` is one open entry: a frame
(`state.FrameEntry`), a line of text (a flag note, an id to jump to, the queue filter) or a goal
room to pick (`RoomPicker`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

from wayframe.annotate.state import FrameEntry

EntryKind = Literal["frame", "flag", "jump", "filter", "goal"]


@dataclass(slots=True)
class LineEntry:
    """One line of text typed key by key (a flag note, an instruction id, the queue filter)."""

    text: str = ""

    def type(self, ch: str) -> None:
        self.text += ch

    def backspace(self) -> None:
        self.text = self.text[:-1]


@dataclass(slots=True)
class RoomPicker:
    """The goal room: type to narrow the rooms (by label or node), up/down to move, enter to pick."""

    rooms: list[tuple[str, str]]  # (node, label), in the order shown
    query: str = ""
    index: int = 0

    def matches(self) -> list[tuple[str, str]]:
        q = self.query.strip().lower()
        return [(n, lab) for n, lab in self.rooms if not q or q in lab.lower() or q in n.lower()]

    @property
    def highlighted(self) -> str | None:
        found = self.matches()
        return found[min(self.index, len(found) - 1)][0] if found else None

    def type(self, ch: str) -> None:
        self.query += ch
        self.index = 0

    def backspace(self) -> None:
        self.query = self.query[:-1]
        self.index = 0

    def move(self, delta: int) -> None:
        n = len(self.matches())
        self.index = (self.index + delta) % n if n else 0


@dataclass(slots=True)
class Entry:
    """The entry open on the annotation screen: its kind, what it says above the typing, and its state."""

    kind: EntryKind
    title: str
    line: LineEntry = field(default_factory=LineEntry)
    frame: FrameEntry | None = None
    rooms: RoomPicker | None = None
    target: str | None = None  # the instruction a flag note is for
    message: str = ""
