"""The progress screen (command palette: "Annotator progress"): per annotator of the workspace,
done / in progress / skipped / flagged / rejected, done today and seconds per instruction, read
from the journals when the screen opens (`corpus.annotation.progress`)."""

from __future__ import annotations

from typing import Any

from rich.table import Table
from textual.app import ComposeResult
from textual.binding import Binding
from textual.containers import Vertical
from textual.screen import ModalScreen
from textual.widgets import Static

from wayframe.annotate.theme import palette
from wayframe.corpus.annotation.progress import COLUMNS, AnnotatorProgress, workspace_progress


def progress_table(rows: tuple[AnnotatorProgress, ...], me: str, colours: Any) -> Table:
    table = Table(box=None, padding=(0, 1), expand=True, header_style="bold")
    table.add_column("annotator", no_wrap=True)
    for c in (*COLUMNS, "today", "s/instr"):
        table.add_column(c, justify="right")
    for r in rows:
        secs = f"{r.mean_seconds:.1f}" if r.mean_seconds is not None else "-"
        name_style = colours.style("review-annotator", bold=r.annotator == me)
        table.add_row(
            f"{r.annotator}{' (you)' if r.annotator == me else ''}",
            *(str(n) for n in r.counts()),
            str(r.today),
            secs,
            style=name_style,
        )
    return table


class ProgressScreen(ModalScreen[None]):
    """Every annotator's progress in the workspace; escape closes."""

    BINDINGS = [Binding("escape,q", "close", "close", id="progress.close")]
    CSS_PATH = "../review.tcss"

    def __init__(self, folder: Any, annotator: str, total: int) -> None:
        super().__init__()
        self.folder, self.annotator, self.total = folder, annotator, total
        self.rows: tuple[AnnotatorProgress, ...] = ()

    def compose(self) -> ComposeResult:
        with Vertical(classes="dialog", id="progress-dialog"):
            yield Static(f"Annotator progress · {self.total} instructions (escape closes)", classes="dialog-title")
            yield Static("", id="progress-table")

    def on_mount(self) -> None:
        self.rows = workspace_progress(self.folder)
        colours = palette(self.app.theme_variables)
        body = progress_table(self.rows, self.annotator, colours) if self.rows else "no annotator has a journal yet"
        self.query_one("#progress-table", Static).update(body)

    def action_close(self) -> None:
        self.dismiss(None)
