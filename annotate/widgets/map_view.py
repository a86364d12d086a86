"""The map panel: the floor drawn by `corpus.render.render_map`, coloured from its style grid,
with the start pose, the route of the current segments, the goal, and the verdict line.

What part of the floor it shows: by default `render.auto_view` (the whole floor when it is legible
in the panel, else the route with the start, the goal and a previewed goal room), recomputed as the
route changes; `zoom` and `pan` (keys of the screen) fix a viewport of the annotator's own until
`reset_view` or another instruction (another map or start) is shown."""

from __future__ import annotations

import textwrap
from dataclasses import dataclass
from typing import Any

from rich.cells import cell_len, set_cell_size
from rich.segment import Segment
from rich.style import Style
from textual.strip import Strip
from textual.widget import Widget

from wayframe.annotate.theme import Palette, palette
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose

_MAP_PLAIN = ("hall", "door", "room", "label")
_MAP_BOLD = ("pose", "route", "goal", "end")


def map_styles(colours: Palette) -> dict[str, Style]:
    """The renderer's style classes -> Rich styles in their theme colours (`map-hall`...), resolved
    once per drawing."""
    styles = {name: colours.style(f"map-{name}") for name in _MAP_PLAIN}
    styles.update({name: colours.style(f"map-{name}", bold=True) for name in _MAP_BOLD})
    styles["highlight"] = colours.style("map-highlight", bgcolor=colours["map-highlight-background"], bold=True)
    return styles


@dataclass(frozen=True, slots=True)
class Verdict:
    """What the current segments do on the map: `kind` is ok, elsewhere, impossible, nogoal, empty."""

    kind: str
    text: str
    route: tuple[str, ...]
    destination: str | None


def room_name(graph: Any, node: str | None) -> str:
    if node is None:
        return "nowhere"
    attrs = graph.nodes[node]
    if attrs.get("kind") == "room":
        return f"room {attrs.get('label') or node}"
    return f"the hall at {node}"


def verdict(
    graph: Any, sim: Any, start: Pose, frames: tuple[Frame, ...], goal: str | None, *, unframed: int = 0
) -> Verdict:
    """The verdict line: reaches the goal / reaches room 214 instead / frame 2 (EDL3) is impossible here: ..."""
    if not frames:
        extra = f" ({unframed} segment(s) still without a frame)" if unframed else ""
        goal_text = f"; the goal is {room_name(graph, goal)}" if goal else ""
        return Verdict("empty", f"no frames yet{extra}{goal_text}", (), None)
    result = sim.follow(start, list(frames))
    route = result.route if result.paths else ()
    pending = f" ({unframed} segment(s) without a frame are not followed)" if unframed else ""
    if result.failed_at is not None:
        k = result.failed_at
        reason = sim.why_infeasible(result.poses[-1] if result.poses else start, frames[k]) or result.reason
        text = f"frame {k + 1} ({frames[k]}) is impossible here: {reason}{pending}"
        return Verdict("impossible", text, tuple(route), None)
    dest = result.destination
    if goal is None:
        return Verdict(
            "nogoal",
            f"ends at {room_name(graph, dest)}; this instruction has no goal yet: press G to pick it{pending}",
            tuple(route),
            dest,
        )
    if dest == goal:
        return Verdict("ok", f"reaches the goal, {room_name(graph, goal)}{pending}", tuple(route), dest)
    return Verdict(
        "elsewhere",
        f"reaches {room_name(graph, dest)} instead of {room_name(graph, goal)}{pending}",
        tuple(route),
        dest,
    )


def verdict_style(kind: str, colours: Palette) -> Style:
    """The verdict line's style: its kind's theme colour (`verdict-ok`...), bold unless there is nothing to say."""
    return colours.style(f"verdict-{kind}", bold=True if kind != "empty" else None)


VERDICT_MARK = {"ok": "✓ ", "elsewhere": "✗ ", "impossible": "✗ ", "nogoal": "? ", "empty": "· "}


Run = tuple[str, Style]
WHOLE_FLOOR = "whole floor"
"""`MapView.chosen_view` when the annotator zoomed out to the whole floor (kept until reset)."""


def floor_runs(
    graph: Any,
    width: int,
    height: int,
    pose: Pose | None,
    route: tuple[str, ...],
    goal: str | None,
    highlight: str | None = None,
    *,
    styles: dict[str, Style],
    view: Any = None,
) -> list[list[Run]]:
    """The floor as (text, style) runs per line, coloured from the renderer's style grid by `styles`
    (see `map_styles`; the renderer knows nothing of Textual or Rich); `view` a `render.Viewport`
    (None: the whole floor)."""
    from wayframe.corpus.world.render import MIN_HEIGHT, MIN_WIDTH, render_map

    rendered = render_map(
        graph,
        view=view,
        width=max(MIN_WIDTH, width),
        height=max(MIN_HEIGHT, height),
        pose=pose,
        route=route,
        goal=goal,
        highlight=(highlight,) if highlight else (),
    )
    plain = Style()
    return [
        [(chunk, styles.get(style, plain)) for chunk, style in rendered.runs(row)] for row in range(rendered.height)
    ]


class MapView(Widget):
    """The floor of the open instruction, its route and the verdict line; its screen calls `show`
    (attributes down) and reads `verdict` back."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        self.graph: Any = None
        self.start: Pose | None = None
        self.goal: str | None = None
        self.highlight: str | None = None  # the room previewed as the goal, drawn highlighted
        self.verdict: Verdict | None = None
        self.chosen_view: Any = None  # a `render.Viewport` zoomed or panned to; None: the automatic view
        self.view: Any = None  # the viewport last drawn (None: the whole floor, fitted)
        self._lines: list[list[Run]] = []

    def show(
        self, graph: Any, start: Pose, goal: str | None, verdict: Verdict | None, highlight: str | None = None
    ) -> None:
        """Draw `graph` from `start` with `verdict`'s route, the goal and a highlighted room."""
        if graph is not self.graph or start != self.start:
            self.chosen_view = None  # another instruction: back to the view that fits its route
        self.graph, self.start, self.goal, self.verdict, self.highlight = graph, start, goal, verdict, highlight
        self.refresh_view()

    # -- the viewport -------------------------------------------------------------------------------
    def _floor_size(self) -> tuple[int, int]:
        from wayframe.corpus.world.render import MIN_HEIGHT, MIN_WIDTH

        width, height = self.content_size.width, self.content_size.height
        return max(MIN_WIDTH, width), max(MIN_HEIGHT, height - len(self._verdict_lines(width)))

    def _verdict_lines(self, width: int) -> list[str]:
        v = self.verdict
        return [] if v is None else textwrap.wrap(VERDICT_MARK[v.kind] + v.text, max(width, 1)) or [""]

    def _shown_nodes(self) -> list[str]:
        """What the automatic view fits: the route, the start, the goal and a previewed room."""
        nodes = list(self.verdict.route) if self.verdict else []
        nodes += [n for n in (self.start.node if self.start else None, self.goal, self.highlight) if n]
        return nodes

    def zoom(self, steps: int) -> None:
        """Zoom in (`steps` > 0) or out from what is shown; out to the whole floor ends zooming."""
        if self.graph is None:
            return
        from wayframe.corpus.world.render import ZOOM, fit_scale, floor_bounds, view_around, zoomed

        width, height = self._floor_size()
        if self.view is not None:
            self.chosen_view = zoomed(self.graph, self.view, steps, width, height) or WHOLE_FLOOR
        elif steps <= 0:
            self.chosen_view = WHOLE_FLOOR  # zoomed out to the whole floor on purpose: keep it
        else:  # from the whole floor, zoom in on the route
            nodes = self._shown_nodes()
            first = view_around(self.graph, nodes, width, height)
            whole = fit_scale(floor_bounds(self.graph), width, height)
            if first.scale >= whole:
                first = view_around(self.graph, nodes, width, height, scale=whole / ZOOM)
            self.chosen_view = zoomed(self.graph, first, steps - 1, width, height) if steps > 1 else first
        self.refresh_view()

    def pan(self, dx: int, dy: int) -> None:
        """Move the view a quarter of the panel east (`dx` 1), west, north (`dy` 1) or south."""
        if self.graph is None or self.view is None:
            return  # the whole floor is shown: nothing to pan to
        from wayframe.corpus.world.render import panned

        width, height = self._floor_size()
        self.chosen_view = panned(self.graph, self.view, dx, dy, width, height)
        self.refresh_view()

    def reset_view(self) -> None:
        """Back to the automatic view (the route, or the whole floor when it is legible)."""
        self.chosen_view = None
        self.refresh_view()

    def _current_view(self, width: int, height: int) -> Any:
        from wayframe.corpus.world.render import auto_view

        if self.chosen_view is WHOLE_FLOOR:
            return None
        if self.chosen_view is not None:
            return self.chosen_view
        return auto_view(self.graph, self._shown_nodes(), max(width, 1), max(height, 1))

    def on_resize(self) -> None:
        self.refresh_view()

    def refresh_view(self) -> None:
        """Redraw from what was last shown, at the panel's size, in the active theme's colours."""
        width, height = self.content_size.width, self.content_size.height
        if self.graph is None or width <= 0 or height <= 0:
            self._lines = []
            self.refresh()
            return
        colours = palette(self.app.theme_variables)
        v = self.verdict
        verdict_lines: list[list[Run]] = []
        if v is not None:
            style = verdict_style(v.kind, colours)
            verdict_lines = [[(chunk, style)] for chunk in self._verdict_lines(width)]
        self.view = self._current_view(*self._floor_size())
        self.border_subtitle = "" if self.view is None else f"{self.view.scale:.2g} m per cell · +/- zoom · 0 all"
        floor = floor_runs(
            self.graph,
            width,
            height - len(verdict_lines),
            self.start,
            v.route if v else (),
            self.goal,
            self.highlight,
            styles=map_styles(colours),
            view=self.view,
        )
        self._lines = floor[: max(0, height - len(verdict_lines))] + verdict_lines
        self.refresh()

    def render_line(self, y: int) -> Strip:
        """One Strip per line, built once (a Strip is costly to create; no crop/extend copies)."""
        width = self.content_size.width
        base = self.rich_style
        segments: list[Segment] = []
        used = 0
        for text, style in self._lines[y] if y < len(self._lines) else ():
            n = cell_len(text)
            if used + n > width:
                text = set_cell_size(text, width - used)
                n = width - used
            segments.append(Segment(text, base + style))
            used += n
            if used >= width:
                break
        if used < width:
            segments.append(Segment(" " * (width - used), base))
        return Strip(segments, width)
