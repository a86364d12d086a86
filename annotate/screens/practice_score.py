"""The practice score screen (practice mode; command palette: "Practice score"): each practised
instruction against its hidden gold (exact segments, same frames, same room) and the totals."""

from __future__ import annotations

from rich.table import Table
from rich.text import Text
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import VerticalScroll
from textual.screen import ModalScreen
from textual.widgets import Static

from wayframe.annotate.theme import palette
from wayframe.corpus.annotation.practice import PracticeReport


class PracticeScoreScreen(ModalScreen[None]):
    """The practice report; escape closes."""

    BINDINGS = [Binding("escape,q", "close", "close", id="practice.close")]
    CSS_PATH = "../review.tcss"

    def __init__(self, report: PracticeReport) -> None:
        super().__init__()
        self.report = report

    def compose(self) -> ComposeResult:
        with VerticalScroll(classes="dialog", id="practice-dialog"):
            yield Static("Practice against the gold (escape closes)", classes="dialog-title")
            yield Static(self.report.summary(), id="practice-summary")
            yield Static("", id="practice-table")

    def on_mount(self) -> None:
        colours = palette(self.app.theme_variables)
        hit, miss = colours.style("review-score-hit", bold=True), colours.style("review-score-miss", bold=True)
        table = Table(box=None, padding=(0, 1), expand=True, header_style="bold")
        for c in ("instruction", "segments", "frames", "room", "yours", "gold"):
            table.add_column(c, no_wrap=c in ("instruction", "segments", "frames", "room"))

        def mark(ok: bool) -> Text:
            return Text("✓" if ok else "✗", hit if ok else miss)

        for s in self.report.scores:
            table.add_row(s.instruction, mark(s.exact), mark(s.frames), mark(s.same_room), s.yours or "-", s.gold)
        self.query_one("#practice-table", Static).update(table if self.report.scores else "")

    def action_close(self) -> None:
        self.dismiss(None)
