"""The frame dialog: type a frame slot by slot (`edl2`), each key checked as it is typed."""

from __future__ import annotations

from rich.style import Style
from rich.text import Text
from textual import events
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical
from textual.screen import ModalScreen
from textual.widgets import Static

from wayframe.annotate.state import FrameEntry
from wayframe.annotate.theme import palette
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
        colours = palette(self.app.theme_variables)
        t = Text()
        for k in range(len(SLOTS)):
            filled = e.slots[k] if k < len(e.slots) else "_"
            style = Style(bold=True, reverse=k == len(e.slots))
            t.append(f" {filled} ", style)
            t.append(" ")
        t.append("\n")
        if len(e.slots) < 4:
            slot = SLOTS[len(e.slots)]
            options = ", ".join(f"{f} ({FILLER_MEANING[f]})" for f in e.allowed())
            t.append(f"{slot}: {options}\n", colours.style("entry-options"))
        comps = e.completions()
        t.append("matches: ", Style(dim=True))
        for f in comps:
            t.append(f"{f} ", colours.frame(f, bold=True))
        if e.frame is not None:
            t.append(f"\n{e.frame} = {e.frame.describe()}   enter to set", colours.style("entry-complete"))
        if self.message:
            t.append(f"\n{self.message}", colours.style("entry-refused", bold=True))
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
