"""The goal picker: choose the goal room of an instruction without one, previewed on the map."""

from __future__ import annotations

from collections.abc import Iterable

from textual import events
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical
from textual.message import Message
from textual.screen import ModalScreen
from textual.widgets import Input, OptionList, Static
from textual.widgets.option_list import Option


class GoalScreen(ModalScreen[str | None]):
    """Pick the goal room with the keyboard: type to filter, ↑↓ to move (the map shows it), enter."""

    BINDINGS = [Binding("escape", "cancel", "cancel", id="goal.cancel")]

    class Previewed(Message):
        """The highlighted room changed: the map should show it as the candidate goal."""

        def __init__(self, node: str | None) -> None:
            super().__init__()
            self.node = node

    def __init__(self, rooms: Iterable[tuple[str, str]]) -> None:
        super().__init__()
        self.rooms = list(rooms)  # (node, label)

    def compose(self) -> ComposeResult:
        with Vertical(id="goal-dialog", classes="dialog"):
            yield Static("Pick the goal room (type its number)", classes="dialog-title")
            yield Input(placeholder="room number…", id="goal-filter")
            yield OptionList(*self._options(""), id="goal-list")

    def _options(self, query: str) -> list[Option]:
        q = query.strip().lower()
        return [
            Option(f"room {label}  ({node})", id=node)
            for node, label in self.rooms
            if not q or q in label.lower() or q in node.lower()
        ]

    def on_mount(self) -> None:
        ol = self.query_one(OptionList)
        if ol.option_count:
            ol.highlighted = 0

    def on_input_changed(self, event: Input.Changed) -> None:
        event.stop()
        ol = self.query_one(OptionList)
        ol.clear_options()
        ol.add_options(self._options(event.value))
        ol.highlighted = 0 if ol.option_count else None
        self._preview()

    def on_key(self, event: events.Key) -> None:
        if event.key in ("up", "down"):
            event.stop()
            ol = self.query_one(OptionList)
            if ol.option_count:
                ol.action_cursor_down() if event.key == "down" else ol.action_cursor_up()

    def on_option_list_option_highlighted(self, event: OptionList.OptionHighlighted) -> None:
        event.stop()
        self._preview()

    def _preview(self) -> None:
        ol = self.query_one(OptionList)
        node = None if ol.highlighted is None else ol.get_option_at_index(ol.highlighted).id
        self.post_message(self.Previewed(node))

    def on_input_submitted(self, event: Input.Submitted) -> None:
        event.stop()
        ol = self.query_one(OptionList)
        if ol.highlighted is not None:
            self.dismiss(ol.get_option_at_index(ol.highlighted).id)

    def on_option_list_option_selected(self, event: OptionList.OptionSelected) -> None:
        event.stop()
        self.dismiss(event.option.id)

    def action_cancel(self) -> None:
        self.post_message(self.Previewed(None))
        self.dismiss(None)
