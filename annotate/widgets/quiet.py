"""A Static that repaints only when what it shows changed: a repaint costs Textual a few
milliseconds per line, and most refreshes after a keystroke leave most panels as they were."""

from __future__ import annotations

from rich.text import Text
from textual.widgets import Static


class QuietStatic(Static):
    """`relayout`: whether a change may change the widget's height (a `height: auto` panel)."""

    relayout = False

    def show(self, content: Text | str) -> None:
        if getattr(self, "_shown", None) != content:
            self._shown = content
            self.update(content, layout=self.relayout)
