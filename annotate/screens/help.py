"""The help screen: every key with what it does, the frames with an example each, the guidelines."""

from __future__ import annotations

from rich.table import Table
from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import VerticalScroll
from textual.screen import ModalScreen
from textual.widgets import Static

from wayframe.annotate.guidelines import RULES, frame_rows
from wayframe.annotate.theme import palette
from wayframe.schema.frames import Frame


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
        key_style = palette(self.app.theme_variables).style("help-key", bold=True)
        table = Table(show_header=False, box=None, padding=(0, 1), expand=True)
        table.add_column(style=key_style, no_wrap=True)
        table.add_column()
        table.add_column(style=key_style, no_wrap=True)
        table.add_column()
        half = (len(self.keys) + 1) // 2
        left, right = self.keys[:half], self.keys[half:]
        for i, (k, d) in enumerate(left):
            k2, d2 = right[i] if i < len(right) else ("", "")
            table.add_row(k, d, k2, d2)
        return table

    def _frames_table(self) -> Table:
        colours = palette(self.app.theme_variables)
        table = Table(show_header=True, box=None, padding=(0, 1), expand=True, header_style="bold")
        table.add_column("frame", no_wrap=True)
        table.add_column("meaning")
        table.add_column("example")
        for frame, meaning, example in frame_rows():
            table.add_row(Text(frame, colours.frame(Frame.parse(frame), bold=True)), meaning, f"“{example}”")
        return table

    def action_close(self) -> None:
        self.dismiss(None)
