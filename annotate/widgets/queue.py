"""The queue panel: every instruction of the workspace with its status, a filter, and progress
(`312 / 840 done`, done today, mean seconds per instruction). Clicking a row posts `Picked` up.

The list draws only the rows on screen, straight into Strips: with 840 instructions a generic
option list re-measures every row on each change, which cost hundreds of milliseconds per move.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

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

from wayframe.annotate.session import Progress
from wayframe.annotate.theme import Palette, palette
from wayframe.annotate.widgets.quiet import QuietStatic

STATUS_MARK: dict[str, str] = {
    "to do": "·",
    "suggested": "○",
    "in progress": "◐",
    "done": "✓",
    "flagged": "⚑",
    "skipped": "↷",
}
"""Each status's mark; its colour is the theme variable `status-<status>` (`status-to-do`...)."""
STATUS_WORDS = {"todo": "to do", "to-do": "to do", "progress": "in progress", "draft": "in progress"}


def status_variable(status: str) -> str:
    return f"status-{status.replace(' ', '-')}" if status in STATUS_MARK else "status-unknown"


@dataclass(frozen=True, slots=True)
class RowStyles:
    """The queue row styles of one theme (resolved once per drawing, not per row)."""

    marks: dict[str, Style]
    id: Style
    text: Style
    current: Style

    @classmethod
    def of(cls, colours: Palette) -> RowStyles:
        marks = {status: colours.style(status_variable(status), bold=True) for status in (*STATUS_MARK, "?")}
        return cls(
            marks,
            colours.style("queue-id", bold=True),
            colours.style("queue-text"),
            Style(bgcolor=colours["queue-current-background"]),
        )


@dataclass(frozen=True, slots=True)
class Row:
    """One instruction of the queue; `frames`, `annotators` and `flagged` are what the filter reads
    (the frames and annotators of every annotation of it, this annotator's included)."""

    id: str
    text: str
    status: str
    frames: frozenset[str] = frozenset()
    annotators: frozenset[str] = frozenset()
    flagged: bool = False


FILTER_FIELDS = ("status", "frame", "flag", "annotator")
_YES = {"yes": True, "y": True, "true": True, "1": True, "no": False, "n": False, "false": False, "0": False}


def matches(row: Row, text: str) -> bool:
    """Whether `row` passes the filter `text`: words that must all match, each a field test
    (`status:todo`, `frame:EDL2` or a frame prefix `frame:ED`, `flag:yes`, `annotator:alice`), a
    bare status (`done`, `todo`, `flagged`, `skipped`, `suggested`, `progress`) or a piece of the
    id or text."""
    for word in text.lower().split():
        field, sep, value = word.partition(":")
        if sep and field in FILTER_FIELDS:
            if not _field_matches(row, field, value):
                return False
            continue
        status = STATUS_WORDS.get(word, word)
        if status in STATUS_MARK:
            if row.status != status:
                return False
        elif word not in row.id.lower() and word not in row.text.lower():
            return False
    return True


def _field_matches(row: Row, field: str, value: str) -> bool:
    if field == "status":
        return row.status == STATUS_WORDS.get(value, value)
    if field == "frame":
        return any(f.lower().startswith(value) for f in row.frames)
    if field == "flag":
        return row.flagged == _YES.get(value, True)
    return any(a.lower() == value for a in row.annotators)


def row_strip(row: Row, width: int, current: bool, styles: RowStyles) -> Strip:
    mark = STATUS_MARK.get(row.status, "?")
    extra = styles.current if current else Style()
    strip = Strip(
        [
            Segment(f"{mark} ", styles.marks[row.status if row.status in STATUS_MARK else "?"] + extra),
            Segment(f"{row.id} ", styles.id + extra),
            Segment(" ".join(row.text.split()), styles.text + extra),
        ]
    )
    if strip.cell_length > width:
        return strip.crop(0, max(0, width - 1)) + Strip([Segment("…", styles.text + extra)])
    return strip.extend_cell_length(width, extra)


def progress_text(progress: Progress, colours: Palette) -> Text:
    """Three lines that never wrap (a narrow panel cuts them with an ellipsis)."""
    p = progress
    t = Text(no_wrap=True, overflow="ellipsis")
    t.append(f"{p.done} / {p.total} done\n", colours.style("progress-done", bold=True))
    mean = "–" if p.mean_seconds is None else f"{p.mean_seconds:.1f}"
    t.append(f"today {p.done_today} · {mean} s/instr\n")
    t.append(f"order: {p.order}", colours.style("progress-order"))  # the filter shows in its own input
    return t


class QueueList(Widget):
    """The visible window of rows; the current row stays in view."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.rows: list[Row] = []
        self.current: int | None = None
        self.top = 0
        self._styles: tuple[Palette, RowStyles] | None = None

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
            return Strip.blank(width, self.rich_style)  # a style, never None: NO_COLOR filters every segment
        return row_strip(self.rows[i], width, i == self.current, self._row_styles())

    def _row_styles(self) -> RowStyles:
        colours = palette(self.app.theme_variables)
        if self._styles is None or self._styles[0] is not colours:
            self._styles = (colours, RowStyles.of(colours))
        return self._styles[1]

    def on_click(self, event: events.Click) -> None:
        i = self.top + event.y
        if 0 <= i < len(self.rows):
            self.post_message(QueuePanel.Picked(self.rows[i].id))


class QueuePanel(Vertical):
    """Its screen sets the rows with `set_rows`/`set_row`/`set_current`/`set_progress` (attributes
    down); the annotator's filter is `filter_text`, the rows it lets through `shown_ids`."""

    class Picked(Message):
        """The annotator chose an instruction in the queue (a click, or enter in the filter)."""

        def __init__(self, instruction_id: str) -> None:
            super().__init__()
            self.instruction_id = instruction_id

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.rows: list[Row] = []
        self._index: dict[str, int] = {}
        self.filter_text = ""
        self.current: str | None = None
        self._shown: list[Row] = []
        self._positions: dict[str, int] = {}
        self._progress: Progress | str = ""

    def compose(self) -> ComposeResult:
        yield QuietStatic("", id="progress")
        yield Input(placeholder="/ filter", id="filter")
        yield QueueList(id="queue-list")

    @property
    def shown_ids(self) -> list[str]:
        """The ids of the rows the filter lets through, in queue order."""
        return [r.id for r in self._shown]

    def set_rows(self, rows: list[Row]) -> None:
        self.rows = rows
        self._index = {r.id: i for i, r in enumerate(rows)}
        self._rebuild()

    def set_row(self, row: Row) -> None:
        index = self._index.get(row.id)
        if index is None or self.rows[index] == row:
            return
        self.rows[index] = row
        if self.filter_text:
            self._rebuild()
            return
        self._shown[index] = row  # unfiltered: the shown rows are the rows, in order
        self._show(changed=index)

    def set_filter(self, text: str) -> None:
        """Filter the rows by `text` (see `queue_filter`); the filter input shows it."""
        box = self.query_one("#filter", Input)
        if box.value != text:
            box.value = text
        if text.strip() == self.filter_text:
            return
        self.filter_text = text.strip()
        self._rebuild()

    def set_current(self, instruction_id: str | None) -> None:
        self.current = instruction_id
        self._show()

    def set_progress(self, progress: Progress | str) -> None:
        """The progress lines, or a note in their place (`ranking by uncertainty 25 / 300…`)."""
        self._progress = progress
        self.refresh_progress()

    def refresh_progress(self) -> None:
        """Redraw the progress lines in the active theme's colours."""
        p = self._progress
        text = p if isinstance(p, str) else progress_text(p, palette(self.app.theme_variables))
        self.query_one("#progress", QuietStatic).show(text)

    def _rebuild(self) -> None:
        text = self.filter_text
        self._shown = [r for r in self.rows if matches(r, text)] if text else list(self.rows)
        self._positions = {r.id: i for i, r in enumerate(self._shown)}
        self._show()

    def _show(self, changed: int | None = None) -> None:
        current = self._positions.get(self.current) if self.current is not None else None
        self.query_one(QueueList).show(self._shown, current, changed)

    def on_input_changed(self, event: Input.Changed) -> None:
        # the filter is typed through the annotation screen (`set_filter`), which also fills the
        # input: its Changed messages arrive later, with older values, and are not a new filter
        event.stop()
