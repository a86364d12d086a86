"""The queue panel: every instruction of the workspace with its status, a filter, and progress
(`312 / 840 done`, done today, mean seconds per instruction). Clicking a row posts `Picked` up.

The list draws only the rows on screen, straight into Strips: with 840 instructions a generic
option list re-measures every row on each change, which cost hundreds of milliseconds per move.
"""

from __future__ import annotations

from dataclasses import dataclass

from rich.segment import Segment
from rich.style import Style
from rich.text import Text
from textual import events
from textual.app import ComposeResult
from textual.containers import Vertical
from textual.geometry import Region
from textual.message import Message
from textual.strip import Strip
from textual.widget import Widget
from textual.widgets import Input

from wayframe.annotate.quiet import QuietStatic

STATUS_MARK: dict[str, tuple[str, str]] = {
    "to do": ("·", "#8a8a8a"),
    "suggested": ("○", "#87afd7"),
    "in progress": ("◐", "#ffd75f"),
    "done": ("✓", "#00d787"),
    "flagged": ("⚑", "#ff5f5f"),
    "skipped": ("↷", "#af87ff"),
}
STATUS_WORDS = {"todo": "to do", "to-do": "to do", "progress": "in progress", "draft": "in progress"}
_ID = Style(color="#d0d0d0", bold=True)
_TEXT = Style(color="#9e9e9e")
_CURRENT = Style(bgcolor="#1f3a5f")


@dataclass(frozen=True, slots=True)
class Row:
    id: str
    text: str
    status: str


def matches(row: Row, query: str) -> bool:
    """A filter is a status (`done`, `todo`, `flagged`, `skipped`, `suggested`, `progress`) or a
    piece of the id or text; several words must all match."""
    for word in query.lower().split():
        status = STATUS_WORDS.get(word, word)
        if status in STATUS_MARK:
            if row.status != status:
                return False
        elif word not in row.id.lower() and word not in row.text.lower():
            return False
    return True


def row_strip(row: Row, width: int, current: bool) -> Strip:
    mark, colour = STATUS_MARK.get(row.status, ("?", "#ffffff"))
    extra = _CURRENT if current else Style()
    strip = Strip(
        [
            Segment(f"{mark} ", Style(color=colour, bold=True) + extra),
            Segment(f"{row.id} ", _ID + extra),
            Segment(" ".join(row.text.split()), _TEXT + extra),
        ]
    )
    if strip.cell_length > width:
        return strip.crop(0, max(0, width - 1)) + Strip([Segment("…", _TEXT + extra)])
    return strip.extend_cell_length(width, extra)


class QueueList(Widget):
    """The visible window of rows; the current row stays in view."""

    def __init__(self, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.rows: list[Row] = []
        self.current: int | None = None
        self.top = 0

    def show(self, rows: list[Row], current: int | None, changed: int | None = None) -> None:
        """Show `rows` with `current` in view; when only row `changed` (or the current row) moved,
        repaint just those lines."""
        same = rows is self.rows
        before, top = self.current, self.top
        self.rows, self.current = rows, current
        height = max(1, self.content_size.height)
        if current is not None:
            if current < self.top:
                self.top = current
            elif current >= self.top + height:
                self.top = current - height + 1
        self.top = max(0, min(self.top, max(0, len(rows) - height)))
        if same and self.top == top:
            width = self.content_size.width
            lines = {i - self.top for i in (before, current, changed) if i is not None}
            self.refresh(*(Region(0, y, width, 1) for y in lines if 0 <= y < height))
        else:
            self.refresh()

    def on_resize(self) -> None:
        self.show(self.rows, self.current)

    def render_line(self, y: int) -> Strip:
        width = self.content_size.width
        i = self.top + y
        if i >= len(self.rows):
            return Strip.blank(width)
        return row_strip(self.rows[i], width, i == self.current)

    def on_click(self, event: events.Click) -> None:
        i = self.top + event.y
        if 0 <= i < len(self.rows):
            self.post_message(QueuePanel.Picked(self.rows[i].id))


class QueuePanel(Vertical):
    """The app sets rows with `set_rows`/`set_row`/`set_current`/`set_progress` (attributes down)."""

    class Picked(Message):
        """The annotator chose an instruction in the queue (a click, or enter in the filter)."""

        def __init__(self, instruction_id: str) -> None:
            super().__init__()
            self.instruction_id = instruction_id

    def __init__(self, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.rows: list[Row] = []
        self._index: dict[str, int] = {}
        self.query = ""
        self.current: str | None = None
        self._visible: list[Row] = []
        self._positions: dict[str, int] = {}

    def compose(self) -> ComposeResult:
        yield QuietStatic("", id="progress")
        yield Input(placeholder="/ filter", id="filter")
        yield QueueList(id="queue-list")

    def visible(self) -> list[Row]:
        return self._visible

    def set_rows(self, rows: list[Row]) -> None:
        self.rows = rows
        self._index = {r.id: i for i, r in enumerate(rows)}
        self._rebuild()

    def set_row(self, row: Row) -> None:
        index = self._index.get(row.id)
        if index is None or self.rows[index] == row:
            return
        self.rows[index] = row
        if self.query:
            self._rebuild()
            return
        self._visible[index] = row  # unfiltered: the visible list is the rows, in order
        self._show(changed=index)

    def set_filter(self, query: str) -> None:
        self.query = query.strip()
        self._rebuild()

    def set_current(self, instruction_id: str | None) -> None:
        self.current = instruction_id
        self._show()

    def set_progress(self, text: Text | str) -> None:
        self.query_one("#progress", QuietStatic).show(text)

    def _rebuild(self) -> None:
        self._visible = [r for r in self.rows if matches(r, self.query)] if self.query else list(self.rows)
        self._positions = {r.id: i for i, r in enumerate(self._visible)}
        self._show()

    def _show(self, changed: int | None = None) -> None:
        current = self._positions.get(self.current) if self.current is not None else None
        self.query_one(QueueList).show(self._visible, current, changed)

    def on_input_changed(self, event: Input.Changed) -> None:
        event.stop()
        self.set_filter(event.value)

    def on_input_submitted(self, event: Input.Submitted) -> None:
        self.set_filter(event.value)
        if self._visible:
            self.post_message(self.Picked(self._visible[0].id))
