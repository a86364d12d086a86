"""The suggestions panel: the model's k best analyses with their frames, where each ends and its
score margin; the one applied to the instruction is marked."""

from __future__ import annotations

from typing import Any

from rich.style import Style
from rich.text import Text

from wayframe.annotate.quiet import QuietStatic
from wayframe.annotate.suggest import Suggestion
from wayframe.annotate.widgets.instruction_view import frame_colour


def short_place(graph: Any, node: str | None) -> str:
    """`102` for a room, `hall J2` for a hallway node."""
    if node is None:
        return "nowhere"
    attrs = graph.nodes[node]
    return str(attrs.get("label") or node) if attrs.get("kind") == "room" else f"hall {node}"


def outcome(graph: Any, s: Suggestion, goal: str | None) -> tuple[str, Style]:
    if s.failed_at is not None:
        return f"impossible at {s.failed_at + 1}", Style(color="#ff5f5f")
    where = short_place(graph, s.destination)
    if s.reaches(goal):
        return f"→ {where} ✓", Style(color="#00ff87")
    return f"→ {where}", Style(color="#ffaf00")


def render_suggestions(
    graph: Any, suggestions: tuple[Suggestion, ...], applied: int | None, status: str, goal: str | None = None
) -> Text:
    text = Text()
    if status:
        text.append(status + "\n", Style(color="#8a8a8a"))
    if suggestions:
        text.append("#  frames → end · margin\n", Style(color="#6c6c6c"))
    for s in suggestions:
        mine = applied == s.rank
        text.append(f"{'▶' if mine else ' '}{s.rank} ", Style(bold=True, reverse=mine))
        if not s.segments:
            text.append("(no action)", Style(dim=True))
        for seg in s.segments:
            text.append(f"{seg.frame}", Style(color=frame_colour(seg.frame), bold=True))
            text.append(f" {seg.start + 1}-{seg.end} ", Style(color="#6c6c6c"))
        where, style = outcome(graph, s, goal)
        text.append(where, style)
        margin = "∞" if s.margin == float("inf") else f"{abs(s.margin):.1f}"
        text.append(f"  {'' if s.rank == 1 else '-'}{margin}\n", Style(color="#8a8a8a"))
    return text


class SuggestionsView(QuietStatic):
    """The app sets `graph`, `suggestions`, `applied`, `status` and calls `refresh_view`."""

    def __init__(self, **kwargs: object) -> None:
        super().__init__("", **kwargs)  # type: ignore[arg-type]
        self.graph: Any = None
        self.suggestions: tuple[Suggestion, ...] = ()
        self.applied: int | None = None
        self.status = ""
        self.goal: str | None = None

    def refresh_view(self) -> None:
        self.show(render_suggestions(self.graph, self.suggestions, self.applied, self.status, self.goal))
