"""The title bar: the workspace, the annotator, the model, whether the last edit is saved, and the keys
that open help and the command palette."""

from __future__ import annotations

from dataclasses import dataclass

from rich.style import Style
from rich.text import Text

from wayframe.annotate.theme import palette
from wayframe.annotate.widgets.quiet import QuietStatic


@dataclass(frozen=True, slots=True)
class Title:
    workspace: str
    annotator: str
    model: str
    saved: str  # `saved ✓ #12` once the journal has it, `saving…` until then, `not saved: <reason> (N edits kept)`


def saved_variable(saved: str) -> str:
    """The theme variable the saved state is drawn in."""
    if saved.startswith("not saved"):
        return "title-unsaved"
    return "title-saved" if saved.startswith("saved") else "title-saving"


class TitleBar(QuietStatic):
    """Its screen calls `show_title` (attributes down)."""

    heading: Title | None = None

    def show_title(self, title: Title) -> None:
        self.heading = title
        self.refresh_view()

    def refresh_view(self) -> None:
        """Redraw the last title in the active theme's colours."""
        if self.heading is None:
            return
        colours = palette(self.app.theme_variables)
        t = self.heading
        text = Text(no_wrap=True, overflow="ellipsis")
        text.append(" wayframe annotate ", Style(bold=True, reverse=True))
        text.append(f" {t.workspace} · {t.annotator} · model: {t.model} · ")
        text.append(t.saved, colours.style(saved_variable(t.saved), bold=True))
        text.append("   ? help · ctrl+p commands", Style(dim=True))
        self.show(text)
