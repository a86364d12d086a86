"""The suggestions panel: the model's k best analyses with their frames, where each ends and its
score margin; the one applied to the instruction is marked."""

from __future__ import annotations

from typing import Any

from rich.style import Style
from rich.text import Text

from wayframe.annotate.suggest import Suggestion
from wayframe.annotate.theme import Palette, palette
from wayframe.annotate.widgets.quiet import QuietStatic


def short_place(graph: Any, node: str | None) -> str:
    """`102` for a room, `hall J2` for a hallway node."""
    if node is None:
        return "nowhere"
    attrs = graph.nodes[node]
    return str(attrs.get("label") or node) if attrs.get("kind") == "room" else f"hall {node}"


def outcome(graph: Any, s: Suggestion, goal: str | None, colours: Palette) -> tuple[str, Style]:
    if s.failed_at is not None:
        return f"impossible at {s.failed_at + 1}", colours.style("suggestion-impossible")
    where = short_place(graph, s.destination)
    if s.reaches(goal):
        return f"→ {where} ✓", colours.style("suggestion-reaches")
    return f"→ {where}", colours.style("suggestion-elsewhere")


def render_suggestions(
    graph: Any,
    suggestions: tuple[Suggestion, ...],
    applied: int | None,
    status: str,
    goal: str | None,
    colours: Palette,
) -> Text:
    faint, muted = colours.style("suggestion-faint"), colours.style("suggestion-margin")
    text = Text()
    if status:
        text.append(status + "\n", colours.style("suggestion-status"))
    if suggestions:
        text.append("#  frames → end · margin\n", faint)
    for s in suggestions:
        mine = applied == s.rank
        text.append(f"{'▶' if mine else ' '}{s.rank} ", Style(bold=True, reverse=mine))
        if not s.segments:
            text.append("(no action)", Style(dim=True))
        for seg in s.segments:
            text.append(f"{seg.frame}", colours.frame(seg.frame, bold=True))
            text.append(f" {seg.start + 1}-{seg.end} ", faint)
        where, style = outcome(graph, s, goal, colours)
        text.append(where, style)
        margin = "∞" if s.margin == float("inf") else f"{abs(s.margin):.1f}"
        text.append(f"  {'' if s.rank == 1 else '-'}{margin}\n", muted)
    return text


class SuggestionsView(QuietStatic):
    """The model's suggestions for the open instruction; its screen calls `show_suggestions` and
    `set_status` (attributes down)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("", **kwargs)
        self.graph: Any = None
        self.suggestions: tuple[Suggestion, ...] = ()
        self.applied: int | None = None
        self.goal: str | None = None
        self.status = ""  # the model's state above the list: loading, thinking, learned, failed

    def show_suggestions(
        self, graph: Any, suggestions: tuple[Suggestion, ...], applied: int | None, goal: str | None
    ) -> None:
        """Show `suggestions` on `graph` (`applied`: the rank applied to the instruction, if any)."""
        self.graph, self.suggestions, self.applied, self.goal = graph, suggestions, applied, goal
        self.refresh_view()

    def set_status(self, status: str) -> None:
        self.status = status
        self.refresh_view()

    def refresh_view(self) -> None:
        """Redraw from what was last shown, in the active theme's colours."""
        colours = palette(self.app.theme_variables)
        self.show(render_suggestions(self.graph, self.suggestions, self.applied, self.status, self.goal, colours))
