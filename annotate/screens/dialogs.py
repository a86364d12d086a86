"""Modal screens: typing a frame, a flag note, jumping by id, picking a goal room, and help."""

from __future__ import annotations

from collections.abc import Iterable

from rich.style import Style
from rich.table import Table
from rich.text import Text
from textual import events
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical, VerticalScroll
from textual.message import Message
from textual.screen import ModalScreen
from textual.widgets import Input, OptionList, Static
from textual.widgets.option_list import Option

from wayframe.annotate.guidelines import RULES, frame_rows
from wayframe.annotate.state import FrameEntry
from wayframe.annotate.widgets.instruction_view import frame_colour
from wayframe.schema.frames import FILLER_MEANING, SLOTS, Frame


class FrameScreen(ModalScreen[Frame | None]):
    """Type a frame (`edl2`): each key must fit, forced slots complete themselves; up/down cycles
    the next slot's fillers (slot by slot); enter sets it, escape cancels."""

    BINDINGS = [Binding("escape", "cancel", "cancel", id="frame.cancel")]

    def __init__(self, initial: str = "", title: str = "Set the frame") -> None:
        super().__init__()
        self.entry = FrameEntry(initial)
        self.title_text = title
        self.message = ""

    def compose(self) -> ComposeResult:
        with Vertical(id="frame-dialog", classes="dialog"):
            yield Static(self.title_text, classes="dialog-title")
            yield Static("", id="frame-body")

    def on_mount(self) -> None:
        self._show()

    def _show(self) -> None:
        e = self.entry
        t = Text()
        for k, slot in enumerate(SLOTS):
            filled = e.slots[k] if k < len(e.slots) else "_"
            style = Style(bold=True, reverse=k == len(e.slots))
            t.append(f" {filled} ", style)
            t.append(" ")
        t.append("\n")
        if len(e.slots) < 4:
            slot = SLOTS[len(e.slots)]
            options = ", ".join(f"{f} ({FILLER_MEANING[f]})" for f in e.allowed())
            t.append(f"{slot}: {options}\n", Style(color="#afafaf"))
        comps = e.completions()
        t.append("matches: ", Style(dim=True))
        for f in comps:
            t.append(f"{f} ", Style(color=frame_colour(f), bold=True))
        if e.frame is not None:
            t.append(f"\n{e.frame} = {e.frame.describe()}   enter to set", Style(color="#00ff87"))
        if self.message:
            t.append(f"\n{self.message}", Style(color="#ff5f5f", bold=True))
        t.append("\nkeys: letters/digits type · ↑↓ cycle the slot · backspace · enter · esc", Style(dim=True))
        self.query_one("#frame-body", Static).update(t)

    def on_key(self, event: events.Key) -> None:
        key = event.key
        if key == "escape":
            return
        event.stop()
        event.prevent_default()
        self.message = ""
        if key == "enter":
            if self.entry.frame is not None:
                self.dismiss(self.entry.frame)
                return
            self.message = f"{self.entry.text or 'nothing'} is not a whole frame yet"
        elif key == "backspace":
            self.entry.backspace()
        elif key in ("up", "down"):
            self.entry.cycle(1 if key == "down" else -1)
        elif event.character and event.character.isalnum():
            reason = self.entry.type(event.character)
            if reason:
                self.message = f"refused: {reason}"
                self.app.bell()
        self._show()

    def action_cancel(self) -> None:
        self.dismiss(None)


class PromptScreen(ModalScreen[str | None]):
    """One line of input (a flag note, an id to jump to); enter submits, escape cancels."""

    BINDINGS = [Binding("escape", "cancel", "cancel", id="prompt.cancel")]

    def __init__(self, title: str, placeholder: str = "", value: str = "") -> None:
        super().__init__()
        self.title_text = title
        self.placeholder = placeholder
        self.value = value

    def compose(self) -> ComposeResult:
        with Vertical(classes="dialog"):
            yield Static(self.title_text, classes="dialog-title")
            yield Input(value=self.value, placeholder=self.placeholder, id="prompt-input")
            yield Static("", id="prompt-error")

    def on_input_submitted(self, event: Input.Submitted) -> None:
        event.stop()
        self.dismiss(event.value)

    def action_cancel(self) -> None:
        self.dismiss(None)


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


class HelpScreen(ModalScreen[None]):
    """Every key (from the app's bindings) and the annotation guidelines with each frame."""

    BINDINGS = [
        Binding("escape,q,question_mark", "close", "close", id="help.close"),
    ]

    def __init__(self, keys: list[tuple[str, str]]) -> None:
        super().__init__()
        self.keys = keys

    def compose(self) -> ComposeResult:
        with VerticalScroll(id="help-dialog", classes="dialog"):
            yield Static("Keys (escape closes; ctrl+p opens the command palette)", classes="dialog-title")
            yield Static(self._keys_table())
            yield Static("Frames: action · entity · side · ordinal", classes="dialog-title")
            yield Static(self._frames_table())
            yield Static("Guidelines", classes="dialog-title")
            yield Static(Text("\n".join(f"• {r}" for r in RULES)))
            yield Static("Queue", classes="dialog-title")
            yield Static(
                Text(
                    "• / filters by status (done, todo, progress, suggested, flagged, skipped) and by words of the id or text.\n"
                    "• o switches the order: corpus, or uncertainty (smallest margin between the best two suggestions first).\n"
                    "• Every change is in journals/<you>.jsonl before the title bar says saved; q compacts into annotations.parquet."
                )
            )

    def _keys_table(self) -> Table:
        table = Table(show_header=False, box=None, padding=(0, 1), expand=True)
        table.add_column(style="bold #ffd75f", no_wrap=True)
        table.add_column()
        table.add_column(style="bold #ffd75f", no_wrap=True)
        table.add_column()
        half = (len(self.keys) + 1) // 2
        left, right = self.keys[:half], self.keys[half:]
        for i, (k, d) in enumerate(left):
            k2, d2 = right[i] if i < len(right) else ("", "")
            table.add_row(k, d, k2, d2)
        return table

    def _frames_table(self) -> Table:
        table = Table(show_header=True, box=None, padding=(0, 1), expand=True, header_style="bold")
        table.add_column("frame", no_wrap=True)
        table.add_column("meaning")
        table.add_column("example")
        for frame, meaning, example in frame_rows():
            table.add_row(
                Text(frame, Style(color=frame_colour(Frame.parse(frame)), bold=True)), meaning, f"“{example}”"
            )
        return table

    def action_close(self) -> None:
        self.dismiss(None)
