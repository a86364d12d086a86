"""The queue panel: every instruction of the workspace with its status, a filter, and progress
(`312 / 840 done`, done today, mean seconds per instruction). Picking a row posts `Picked` up."""
from __future__ import annotations

from dataclasses import dataclass

from rich.style import Style
from rich.text import Text
from textual.app import ComposeResult
from textual.containers import Vertical
from textual.message import Message
from textual.widgets import Input, OptionList, Static
from textual.widgets.option_list import Option

STATUS_MARK: dict[str, tuple[str, str]] = {
    "to do": ("·", "#8a8a8a"),
    "suggested": ("○", "#87afd7"),
    "in progress": ("◐", "#ffd75f"),
    "done": ("✓", "#00d787"),
    "flagged": ("⚑", "#ff5f5f"),
    "skipped": ("↷", "#af87ff"),
}
STATUS_WORDS = {"todo": "to do", "to-do": "to do", "progress": "in progress", "draft": "in progress"}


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


def prompt(row: Row) -> Text:
    mark, colour = STATUS_MARK.get(row.status, ("?", "#ffffff"))
    text = Text(no_wrap=True, overflow="ellipsis")
    text.append(f"{mark} ", Style(color=colour, bold=True))
    text.append(f"{row.id} ", Style(color="#d0d0d0", bold=True))
    text.append(row.text, Style(color="#9e9e9e"))
    return text


class QueuePanel(Vertical):
    """The app sets rows with `set_rows`/`set_row`/`set_current`/`set_progress` (attributes down)."""

    class Picked(Message):
        """The annotator chose an instruction in the queue (enter on a row)."""

        def __init__(self, instruction_id: str) -> None:
            super().__init__()
            self.instruction_id = instruction_id

    def __init__(self, **kwargs: object) -> None:
        super().__init__(**kwargs)  # type: ignore[arg-type]
        self.rows: list[Row] = []
        self.query = ""
        self.current: str | None = None

    def compose(self) -> ComposeResult:
        yield Static("", id="progress")
        yield Input(placeholder="/ filter", id="filter")
        yield OptionList(id="queue-list")

    @property
    def option_list(self) -> OptionList:
        return self.query_one("#queue-list", OptionList)

    def visible(self) -> list[Row]:
        return [r for r in self.rows if matches(r, self.query)] if self.query else list(self.rows)

    def set_rows(self, rows: list[Row]) -> None:
        self.rows = rows
        self._rebuild()

    def set_row(self, row: Row) -> None:
        for i, r in enumerate(self.rows):
            if r.id == row.id:
                self.rows[i] = row
                break
        if self.query and not matches(row, self.query):
            self._rebuild()
            return
        try:
            self.option_list.replace_option_prompt(row.id, prompt(row))
        except Exception:  # the row is filtered out: rebuild to show it again if it now matches
            self._rebuild()

    def set_filter(self, query: str) -> None:
        self.query = query.strip()
        self._rebuild()

    def set_current(self, instruction_id: str | None) -> None:
        self.current = instruction_id
        ol = self.option_list
        if instruction_id is None:
            return
        try:
            ol.highlighted = ol.get_option_index(instruction_id)
        except Exception:
            ol.highlighted = None

    def set_progress(self, text: Text | str) -> None:
        self.query_one("#progress", Static).update(text)

    def _rebuild(self) -> None:
        ol = self.option_list
        ol.clear_options()
        ol.add_options([Option(prompt(r), id=r.id) for r in self.visible()])
        self.set_current(self.current)

    def on_input_changed(self, event: Input.Changed) -> None:
        event.stop()
        self.set_filter(event.value)

    def on_input_submitted(self, event: Input.Submitted) -> None:
        event.stop()
        self.set_filter(event.value)
        if self.visible():
            self.post_message(self.Picked(self.visible()[0].id))

    def on_option_list_option_selected(self, event: OptionList.OptionSelected) -> None:
        event.stop()
        if event.option.id is not None:
            self.post_message(self.Picked(event.option.id))
