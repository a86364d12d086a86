"""A text rendering of a building map for terminals: halls, doors, room labels, pose, route, goal.

`render_map` returns a `RenderedMap`: `lines` (plain text, exactly `height` lines of `width`
characters) and `styles`, a parallel grid holding one style-class character per cell, so that the CLI
prints plain text and the Textual UI colours it without this module knowing about Textual or Rich.

Style legend (`STYLES`): ` ` none, `h` hall, `d` door, `r` room mark, `l` room label, `p` pose,
`t` route, `g` goal, `x` highlighted node.

Drawing: halls with box-drawing lines (`─ │ ┌ ┬ ┼ ...`; non-axis halls with `/` and `\\`); a door as
a double stub on the hall pointing at its room (`╨` room above, `╥` below, `╞` right, `╡` left;
a diagonal doorway takes the stub of its vertical part, never a bare `o`); room numbers beside their doors where they fit without touching another
label (else a `·` room mark); the pose as an arrow (`> ^ < v`, `↗ ↖ ↙ ↘` between the axes, taken
on screen); the route over the halls in heavy lines (`━ ┃ ╋ ╱ ╲ ...`); the goal as `◆`, with its
room label always shown.

What part of the floor is drawn is a `Viewport`: None (the default) fits the whole floor, x and y
scaled independently to fill the box (a schematic, not to scale); a `Viewport(scale, center)` draws
at `scale` metres per character cell, across and down alike (so the floor is drawn twice as tall
as it is, which gives the doors along a north-south hall a row each), the world point `center`
in the middle, and crops whatever lies outside. `view_around` makes the viewport that shows some
nodes, `auto_view` the UI's default (the whole floor when it is legible at that size, else the
route), `zoomed` / `panned` step a viewport. A diagonal hall is drawn cell by cell: straight runs in
`─`/`│`, every step between rows and columns a `/` or `\\`, so it stays connected at any scale; a
label that does not fit (beside another, or cut by the edge of the view) is left out.
The static layer (halls, doors, labels) is computed once per (graph, size, viewport) and cached
(the last few per graph); a render copies it and overlays route, pose, goal and highlights.
"""

from __future__ import annotations

import math
import statistics
import weakref
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from types import MappingProxyType

import networkx as nx

from wayframe.corpus.world.floor import HALL_KINDS
from wayframe.schema.errors import WayframeError
from wayframe.schema.pose import Pose

STYLES: Mapping[str, str] = MappingProxyType(
    {
        " ": "none",
        "h": "hall",
        "d": "door",
        "r": "room",
        "l": "label",
        "p": "pose",
        "t": "route",
        "g": "goal",
        "x": "highlight",
    }
)
"""Style-class character -> style name (the UI maps names to colours)."""

MIN_WIDTH, MIN_HEIGHT = 20, 8
MAX_WIDTH, MAX_HEIGHT = 1000, 1000
"""No terminal is larger; a typo such as `--width 1000000` is refused instead of filling memory."""
CELL_ASPECT = 2.0
"""A terminal cell is about twice as tall as it is wide; used to pick arrows and line characters."""
GOAL_MARK = "◆"
ROOM_MARK = "·"
ARROWS = (">", "↗", "^", "↖", "<", "↙", "v", "↘")
"""Pose arrows for screen directions 0, 45, ..., 315 degrees."""
MIN_SCALE, MAX_SCALE = 0.1, 1000.0
"""Metres per cell a viewport may have: closer than 10 cm per cell shows nothing more."""
ZOOM = 1.5
"""One zoom step multiplies or divides the scale by this."""
VIEW_MARGIN = 3.0
"""Metres kept around the nodes `view_around` shows (a room label beside a door fits)."""
_CACHED_VIEWS = 16

# arms (N, E, S, W) -> box character
_BOX = {
    frozenset(): "•",
    frozenset("E"): "─",
    frozenset("W"): "─",
    frozenset("EW"): "─",
    frozenset("N"): "│",
    frozenset("S"): "│",
    frozenset("NS"): "│",
    frozenset("ES"): "┌",
    frozenset("SW"): "┐",
    frozenset("NE"): "└",
    frozenset("NW"): "┘",
    frozenset("NES"): "├",
    frozenset("NSW"): "┤",
    frozenset("ESW"): "┬",
    frozenset("NEW"): "┴",
    frozenset("NESW"): "┼",
}
_HEAVY = str.maketrans("─│┌┐└┘├┤┬┴┼/\\•", "━┃┏┓┗┛┣┫┳┻╋╱╲●")
_DOOR_BY_DIR = {"N": "╨", "S": "╥", "E": "╞", "W": "╡"}


@dataclass(frozen=True)
class RenderedMap:
    """A rendered map: `lines` of text and `styles` (same shape, one STYLES character per cell).

    `cells` maps each node id to its (row, column) on screen, for the UI (clicks, cursors).
    """

    lines: tuple[str, ...]
    styles: tuple[str, ...]
    cells: Mapping[str, tuple[int, int]] = field(repr=False, compare=False, default_factory=dict)

    @property
    def width(self) -> int:
        return len(self.lines[0]) if self.lines else 0

    @property
    def height(self) -> int:
        return len(self.lines)

    @property
    def text(self) -> str:
        return "\n".join(self.lines)

    def style_at(self, row: int, col: int) -> str:
        """The style name of one cell."""
        return STYLES[self.styles[row][col]]

    def runs(self, row: int) -> Iterator[tuple[str, str]]:
        """(text, style name) runs of one line, for colouring it in a UI."""
        line, style = self.lines[row], self.styles[row]
        start = 0
        for i in range(1, len(line) + 1):
            if i == len(line) or style[i] != style[start]:
                yield line[start:i], STYLES[style[start]]
                start = i


@dataclass
class _Layer:
    """The static drawing of one (graph, size): character and style grids plus geometry lookups."""

    chars: list[list[str]]
    styles: list[list[str]]
    cells: dict[str, tuple[int, int]]
    edge_cells: dict[tuple[str, str], list[tuple[int, int]]]
    label_cells: dict[str, list[tuple[int, int]]]
    labels: dict[str, str]
    doors: dict[str, tuple[int, int]]  # room -> the cell of its door
    sx: float
    sy: float


@dataclass(frozen=True)
class Viewport:
    """Draw at `scale` metres per cell (a column and a row alike), the world point `center` (x, y)
    in the middle of the box; what lies outside is cropped."""

    scale: float
    center: tuple[float, float]


_LayerKey = tuple[int, int, int, int, Viewport | None]
_CACHE: weakref.WeakKeyDictionary[nx.Graph, dict[_LayerKey, _Layer]] = weakref.WeakKeyDictionary()


def render_map(
    graph: nx.Graph,
    *,
    width: int = 100,
    height: int = 40,
    pose: Pose | None = None,
    route: Sequence[str] = (),
    goal: str | None = None,
    highlight: Iterable[str] = (),
    view: Viewport | None = None,
) -> RenderedMap:
    """Draw `graph` in a `width` x `height` character box with the pose arrow, the route (node ids
    walked, in order), the goal marker and highlighted nodes on top; `view` picks the part of the
    floor (None: all of it, fitted). Unknown node ids are an error; what `view` crops is not drawn."""
    if width < MIN_WIDTH or height < MIN_HEIGHT:
        raise WayframeError(f"map rendering needs at least {MIN_WIDTH}x{MIN_HEIGHT} characters, got {width}x{height}")
    if width > MAX_WIDTH or height > MAX_HEIGHT:
        raise WayframeError(f"map rendering takes at most {MAX_WIDTH}x{MAX_HEIGHT} characters, got {width}x{height}")
    if view is not None and not (MIN_SCALE <= view.scale <= MAX_SCALE):
        raise WayframeError(f"map scale must be {MIN_SCALE} to {MAX_SCALE:g} metres per column, got {view.scale:g}")
    layer = _static_layer(graph, width, height, view)
    for node in (*route, *highlight, *((pose.node,) if pose else ()), *((goal,) if goal else ())):
        if node not in layer.cells:
            raise WayframeError(f"map {graph.graph.get('name', '?')!r}: no node {node!r}")
    chars = [row[:] for row in layer.chars]
    styles = [row[:] for row in layer.styles]

    def inside(cell: tuple[int, int]) -> bool:
        return 0 <= cell[0] < height and 0 <= cell[1] < width

    def put(cell: tuple[int, int], ch: str | None, style: str) -> None:
        r, c = cell
        if ch is not None:
            chars[r][c] = ch
        styles[r][c] = style

    for node in highlight:
        if inside(layer.cells[node]):
            put(layer.cells[node], None, "x")
    for a, b in zip(route, route[1:]):
        if a == b:
            continue
        cells = layer.edge_cells.get((a, b))
        if cells is None:
            cells = _line(layer.cells[a], layer.cells[b])
        for (r, c), glyph in zip(cells, _glyphs(layer.cells[a], cells, layer.cells[b])):
            if inside((r, c)) and styles[r][c] not in ("l", "r"):
                put((r, c), (glyph if chars[r][c] == " " else chars[r][c]).translate(_HEAVY), "t")
    for node in route:
        r, c = layer.cells[node]
        if inside((r, c)) and styles[r][c] in ("h", "d", "x"):
            put((r, c), chars[r][c].translate(_HEAVY), "t")
    if goal is not None and inside(layer.cells[goal]):
        label = layer.label_cells.get(goal) or _force_label(layer, goal, chars, styles)
        for cell in label:
            put(cell, None, "g")
        mark = _beside(layer.cells[goal], label, chars, styles)
        if mark is not None:
            put(mark, GOAL_MARK, "g")
    if pose is not None:
        cell = layer.cells[pose.node]
        if graph.nodes[pose.node].get("kind") == "room" and inside(cell):
            door = next((m for m in graph[pose.node] if graph.nodes[m].get("kind") == "door"), None)
            cells = layer.edge_cells.get((door, pose.node), []) if door is not None else []
            between = [(r, c) for r, c in cells if inside((r, c)) and styles[r][c] not in ("l", "g")]
            if between:
                cell = between[len(between) // 2]
            else:
                beside = _beside(cell, layer.label_cells.get(pose.node, []), chars, styles)
                cell = beside if beside is not None else layer.cells[door] if door else cell
        if inside(cell):
            put(cell, _arrow(pose.heading, layer.sx, layer.sy), "p")
    return RenderedMap(
        tuple("".join(row) for row in chars),
        tuple("".join(row) for row in styles),
        MappingProxyType({n: cell for n, cell in layer.cells.items() if inside(cell)}),
    )


# ---------------------------------------------------------------- viewports


def floor_bounds(graph: nx.Graph) -> tuple[float, float, float, float]:
    """(x0, y0, x1, y1): the bounding box of every node, in metres."""
    xs = [float(x) for _, x in graph.nodes(data="x")]
    ys = [float(y) for _, y in graph.nodes(data="y")]
    if not xs:
        raise WayframeError(f"map {graph.graph.get('name', '?')!r} has no nodes to draw")
    return min(xs), min(ys), max(xs), max(ys)


def fit_scale(box: tuple[float, float, float, float], width: int, height: int) -> float:
    """Metres per cell at which `box` (x0, y0, x1, y1) just fits `width` x `height`."""
    x0, y0, x1, y1 = box
    return max((x1 - x0) / max(width - 1, 1), (y1 - y0) / max(height - 1, 1), MIN_SCALE)


def legible_scale(graph: nx.Graph) -> float:
    """The coarsest scale at which neighbouring hallway points (the median hall edge: doors along a
    hall) are still a cell apart; a floor drawn coarser than this runs its doors together."""
    lengths = [
        math.dist((graph.nodes[u]["x"], graph.nodes[u]["y"]), (graph.nodes[v]["x"], graph.nodes[v]["y"]))
        for u, v, kind in graph.edges(data="kind")
        if kind == "hall"
    ]
    return max(statistics.median(lengths), MIN_SCALE) if lengths else MAX_SCALE


def clamped(graph: nx.Graph, view: Viewport, width: int, height: int) -> Viewport:
    """`view` moved as little as needed to stay over the floor: on an axis where the floor fits
    the view it is centred, on the others no empty space beyond the floor's edge is shown."""
    x0, y0, x1, y1 = floor_bounds(graph)
    scale = min(max(view.scale, MIN_SCALE), MAX_SCALE)
    centre = []
    for lo, hi, c, half in (
        (x0, x1, view.center[0], (width - 1) / 2 * scale),
        (y0, y1, view.center[1], (height - 1) / 2 * scale),
    ):
        centre.append((lo + hi) / 2 if hi - lo <= 2 * half else min(max(c, lo + half), hi - half))
    return Viewport(scale, (centre[0], centre[1]))


def view_around(
    graph: nx.Graph, nodes: Iterable[str], width: int, height: int, *, scale: float | None = None
) -> Viewport:
    """The viewport centred on `nodes` (ids on `graph`), at `scale` or else the closest scale that
    shows them all with `VIEW_MARGIN` metres around, no closer than `legible_scale`; clamped."""
    points = [(float(graph.nodes[n]["x"]), float(graph.nodes[n]["y"])) for n in nodes if n in graph]
    if not points:
        x0, y0, x1, y1 = floor_bounds(graph)
        points = [((x0 + x1) / 2, (y0 + y1) / 2)]
    xs, ys = [p[0] for p in points], [p[1] for p in points]
    box = (min(xs) - VIEW_MARGIN, min(ys) - VIEW_MARGIN, max(xs) + VIEW_MARGIN, max(ys) + VIEW_MARGIN)
    if scale is None:
        scale = max(fit_scale(box, width, height), legible_scale(graph))
    centre = ((box[0] + box[2]) / 2, (box[1] + box[3]) / 2)
    return clamped(graph, Viewport(scale, centre), width, height)


def whole_floor_legible(graph: nx.Graph, width: int, height: int) -> bool:
    """Whether the whole floor, fitted to `width` x `height`, keeps neighbouring doors apart: a
    column spans at most `legible_scale`, a row (twice as tall on screen) at most twice that."""
    x0, y0, x1, y1 = floor_bounds(graph)
    legible = legible_scale(graph)
    return (x1 - x0) / max(width - 1, 1) <= legible and (y1 - y0) / max(height - 1, 1) <= legible * CELL_ASPECT


def auto_view(graph: nx.Graph, nodes: Iterable[str], width: int, height: int) -> Viewport | None:
    """The UI's default: None (the whole floor, fitted) when it is legible at this size or when
    showing `nodes` (route, start, goal) takes most of it anyway, else the viewport around them."""
    if whole_floor_legible(graph, width, height):
        return None
    view = view_around(graph, nodes, width, height)
    return None if view.scale >= fit_scale(floor_bounds(graph), width, height) else view


def zoomed(graph: nx.Graph, view: Viewport | None, steps: int, width: int, height: int) -> Viewport | None:
    """`view` zoomed in (`steps` > 0) or out by `ZOOM` per step; zooming out until the whole floor
    fits gives None (the fitted floor). From None, zooming in starts at the floor's centre."""
    whole = fit_scale(floor_bounds(graph), width, height)
    if view is None:
        x0, y0, x1, y1 = floor_bounds(graph)
        view = Viewport(whole, ((x0 + x1) / 2, (y0 + y1) / 2))
    scale = min(max(view.scale / ZOOM**steps, MIN_SCALE), MAX_SCALE)
    if scale >= whole * (1 - 1e-9):
        return None
    return clamped(graph, Viewport(scale, view.center), width, height)


def panned(graph: nx.Graph, view: Viewport | None, dx: int, dy: int, width: int, height: int) -> Viewport | None:
    """`view` moved a quarter of its width per `dx` (east positive) and of its height per `dy`
    (north positive); None (the fitted floor) has nothing to pan and stays None."""
    if view is None:
        return None
    step_x = (width - 1) / 4 * view.scale
    step_y = (height - 1) / 4 * view.scale
    moved = Viewport(view.scale, (view.center[0] + dx * step_x, view.center[1] + dy * step_y))
    return clamped(graph, moved, width, height)


# ---------------------------------------------------------------- the static layer


def _static_layer(graph: nx.Graph, width: int, height: int, view: Viewport | None) -> _Layer:
    key = (width, height, graph.number_of_nodes(), graph.number_of_edges(), view)
    per_graph = _CACHE.setdefault(graph, {})
    layer = per_graph.get(key)
    if layer is None:
        layer = per_graph[key] = _build_layer(graph, width, height, view)
        while len(per_graph) > _CACHED_VIEWS:  # zooming and panning make new layers: keep the newest
            del per_graph[next(iter(per_graph))]
    return layer


def _build_layer(graph: nx.Graph, width: int, height: int, view: Viewport | None) -> _Layer:
    if graph.number_of_nodes() == 0:
        raise WayframeError(f"map {graph.graph.get('name', '?')!r} has no nodes to draw")
    try:
        xy = {n: (float(d["x"]), float(d["y"])) for n, d in graph.nodes(data=True)}
    except (KeyError, TypeError, ValueError):
        raise WayframeError(f"map {graph.graph.get('name', '?')!r}: a node lacks numeric coordinates") from None
    if view is None:
        xs, ys = [p[0] for p in xy.values()], [p[1] for p in xy.values()]
        x0, y1 = min(xs), max(ys)
        sx = (width - 1) / max(max(xs) - x0, 1e-9)
        sy = (height - 1) / max(y1 - min(ys), 1e-9)
        cells = {n: (round((y1 - y) * sy), round((x - x0) * sx)) for n, (x, y) in xy.items()}
    else:
        sx = sy = 1 / view.scale
        (cx, cy), mid_r, mid_c = view.center, (height - 1) / 2, (width - 1) / 2
        cells = {n: (round(mid_r - (y - cy) * sy), round(mid_c + (x - cx) * sx)) for n, (x, y) in xy.items()}

    def inside(cell: tuple[int, int]) -> bool:
        return 0 <= cell[0] < height and 0 <= cell[1] < width

    def beyond(a: tuple[int, int], b: tuple[int, int]) -> bool:
        """Both ends past the same edge of the box: nothing between them is drawn."""
        return (
            (a[0] < 0 and b[0] < 0)
            or (a[0] >= height and b[0] >= height)
            or (a[1] < 0 and b[1] < 0)
            or (a[1] >= width and b[1] >= width)
        )

    chars = [[" "] * width for _ in range(height)]
    styles = [[" "] * width for _ in range(height)]
    kind = {n: graph.nodes[n].get("kind") for n in graph}
    edge_cells: dict[tuple[str, str], list[tuple[int, int]]] = {}

    # hall lines
    for u, v, ekind in graph.edges(data="kind"):
        if beyond(cells[u], cells[v]):
            edge_cells[(u, v)] = edge_cells[(v, u)] = []
            continue
        inner = _line(cells[u], cells[v])
        edge_cells[(u, v)] = inner
        edge_cells[(v, u)] = inner[::-1]
        if ekind != "hall":
            continue
        for (r, c), ch in zip(inner, _glyphs(cells[u], inner, cells[v])):
            if inside((r, c)):
                chars[r][c], styles[r][c] = _merge(chars[r][c], ch), "h"

    # hallway points: junction shapes and doors (drawn after lines so they win their cell)
    for n in graph:
        if kind[n] not in HALL_KINDS or not inside(cells[n]):
            continue
        r, c = cells[n]
        arms = set()
        room_dir = None
        for m in graph[n]:
            arm = _arm(cells[n], cells[m], sx, sy)
            if kind[m] == "room":
                room_dir = arm or _world_side(graph, n, m)  # the room in the door's cell: by the floor
            elif arm:
                arms.add(arm[0] if len(arm) == 2 else arm)  # a diagonal arm counts by its vertical part
        if kind[n] == "door" and room_dir is not None:
            # a diagonal doorway (a small view) takes the door of its vertical part, never a bare `o`
            chars[r][c] = _DOOR_BY_DIR.get(room_dir) or _DOOR_BY_DIR.get(room_dir[:1], "o")
            styles[r][c] = "d"
        else:
            chars[r][c] = _BOX[frozenset(a for a in arms if a in "NESW")]
            styles[r][c] = "h"

    # room labels where they fit, else a room mark
    labels = {n: str(graph.nodes[n].get("label", "")) for n in graph if kind[n] == "room"}
    label_cells: dict[str, list[tuple[int, int]]] = {}
    doors: dict[str, tuple[int, int]] = {}
    for n, text in labels.items():
        door = next((m for m in graph[n] if kind[m] == "door"), None)
        if door is not None:
            doors[n] = cells[door]
        if not inside(cells[n]):
            label_cells[n] = []
            continue
        placed = _place_label(chars, text, cells[n], doors.get(n))
        if placed:
            for (r, c), ch in zip(placed, text):
                chars[r][c], styles[r][c] = ch, "l"
            label_cells[n] = placed
        else:
            r, c = cells[n]
            if chars[r][c] == " ":
                chars[r][c], styles[r][c] = ROOM_MARK, "r"
            label_cells[n] = []
    return _Layer(chars, styles, cells, edge_cells, label_cells, labels, doors, sx, sy)


def _line(a: tuple[int, int], b: tuple[int, int]) -> list[tuple[int, int]]:
    """Cells strictly between `a` and `b` (Bresenham)."""
    (r0, c0), (r1, c1) = a, b
    dr, dc = abs(r1 - r0), abs(c1 - c0)
    sr, sc = (1 if r1 > r0 else -1), (1 if c1 > c0 else -1)
    err = dc - dr
    out = []
    r, c = r0, c0
    while (r, c) != (r1, c1):
        e2 = 2 * err
        if e2 > -dr:
            err -= dr
            c += sc
        if e2 < dc:
            err += dc
            r += sr
        out.append((r, c))
    return out[:-1]


def _glyphs(a: tuple[int, int], inner: Sequence[tuple[int, int]], b: tuple[int, int]) -> list[str]:
    """The line character of each cell of `inner` (the cells between `a` and `b`): the segment's
    own character (`_segment_char`) along a straight or a near-45-degree line; on a line that is
    steeper or shallower, `─`/`│` on its straight runs and `/`/`\\` on each cell where it steps
    sideways, so the line never breaks into separate dashes."""
    ch = _segment_char(a, b)
    if ch in "/\\" or a[0] == b[0] or a[1] == b[1]:
        return [ch] * len(inner)
    slash = "/" if (b[0] < a[0]) == (b[1] > a[1]) else "\\"
    path = [a, *inner, b]
    out = []
    for p, c, n in zip(path, path[1:], path[2:]):
        if p[0] == c[0] == n[0]:
            out.append("─")
        elif p[1] == c[1] == n[1]:
            out.append("│")
        else:
            out.append(slash)
    return out


def _segment_char(a: tuple[int, int], b: tuple[int, int]) -> str:
    """The line character for a straight segment between two cells."""
    dr, dc = b[0] - a[0], b[1] - a[1]
    if dr == 0:
        return "─"
    if dc == 0:
        return "│"
    slope = abs(dr) * CELL_ASPECT / abs(dc)
    if slope < 0.4:
        return "─"
    if slope > 2.5:
        return "│"
    return "/" if (dr < 0) == (dc > 0) else "\\"


def _merge(old: str, new: str) -> str:
    """Two hall lines crossing in one cell."""
    if old in (" ", new):
        return new
    if {old, new} == {"─", "│"}:
        return "┼"
    return old


def _world_side(graph: nx.Graph, door: str, room: str) -> str:
    """N, S, E or W: which way `room` lies from `door` on the floor (y grows north)."""
    dx = float(graph.nodes[room]["x"]) - float(graph.nodes[door]["x"])
    dy = float(graph.nodes[room]["y"]) - float(graph.nodes[door]["y"])
    if abs(dy) >= abs(dx):
        return "N" if dy > 0 else "S"
    return "E" if dx > 0 else "W"


def _arm(a: tuple[int, int], b: tuple[int, int], sx: float, sy: float) -> str:
    """Compass direction on screen from cell a to cell b: N, NE, E, ... (8 directions)."""
    dr, dc = b[0] - a[0], b[1] - a[1]
    if dr == 0 and dc == 0:
        return ""
    angle = math.degrees(math.atan2(-dr * CELL_ASPECT, dc)) % 360.0
    return ("E", "NE", "N", "NW", "W", "SW", "S", "SE")[round(angle / 45.0) % 8]


def _arrow(heading: float, sx: float, sy: float) -> str:
    """The pose arrow for a world heading, chosen by the direction it has on screen."""
    h = math.radians(heading)
    angle = math.degrees(math.atan2(math.sin(h) * sy * CELL_ASPECT, math.cos(h) * sx)) % 360.0
    return ARROWS[round(angle / 45.0) % 8]


def _label_candidates(text: str, room: tuple[int, int], door: tuple[int, int] | None) -> list[tuple[int, int]]:
    """(row, first column) positions for a label near its room, best first."""
    r, c = room
    n = len(text)
    if door is None or abs(room[0] - door[0]) * CELL_ASPECT >= abs(room[1] - door[1]):
        # room above or below its door: centre the label on the room, then shift, then step rows
        away = -1 if door is None or room[0] <= door[0] else 1
        starts = [c - (n - 1) // 2, c - (n - 1) // 2 - 1, c - (n - 1) // 2 + 1, c - n + 1, c]
        rows = [r, r - away, r + away]
    else:
        # room beside its door: the label runs away from the hall
        east = room[1] > door[1]
        starts = [c, c - 1, c + 1, c - n + 1] if east else [c - n + 1, c - n + 2, c - n, c]
        rows = [r, r - 1, r + 1]
    return [(row, start) for row in rows for start in starts]


def _place_label(
    chars: list[list[str]], text: str, room: tuple[int, int], door: tuple[int, int] | None
) -> list[tuple[int, int]] | None:
    """Cells for `text` near `room`: blank (or the room's own mark), inside the box and not
    touching another label."""
    height, width = len(chars), len(chars[0])
    for row, start in _label_candidates(text, room, door):
        if not (0 <= row < height and 0 <= start and start + len(text) <= width):
            continue
        span = range(start, start + len(text))
        if any(chars[row][c] != " " and not ((row, c) == room and chars[row][c] == ROOM_MARK) for c in span):
            continue
        if any(0 <= c < width and chars[row][c] not in " ─│┌┐└┘├┤┬┴┼/\\╨╥╞╡o•" for c in (start - 1, start + len(text))):
            continue
        return [(row, c) for c in span]
    return None


def _beside(
    cell: tuple[int, int], label: list[tuple[int, int]], chars: list[list[str]], styles: list[list[str]]
) -> tuple[int, int] | None:
    """Where the marker of a node goes: its own cell when that is free (blank, a room mark or a
    hallway point), else a blank cell just before or after its label; None when all are taken,
    so a marker never hides another room's label."""
    r, c = cell
    if cell not in label and (chars[r][c] == " " or styles[r][c] not in ("l", "g")):
        return cell
    if not label:
        return None
    row, width = label[0][0], len(chars[0])

    def blank(rc: tuple[int, int]) -> bool:
        return 0 <= rc[0] < len(chars) and 0 <= rc[1] < width and chars[rc[0]][rc[1]] == " "

    def alone(rc: tuple[int, int], away: int) -> bool:
        """Blank, and not touching another room's label on its far side (it would read as that one's)."""
        beyond = (rc[0], rc[1] + away)
        return blank(rc) and (not 0 <= beyond[1] < width or styles[beyond[0]][beyond[1]] not in ("l", "g"))

    before, after = (row, label[0][1] - 1), (row, label[-1][1] + 1)
    for rc, away in ((before, -1), (after, 1)):
        if alone(rc, away):
            return rc
    for rc in ((row - 1, label[0][1]), (row + 1, label[0][1])):  # above or below its label
        if blank(rc):
            return rc
    return None


def _force_label(layer: _Layer, node: str, chars: list[list[str]], styles: list[list[str]]) -> list[tuple[int, int]]:
    """Write the label of `node` (a room whose label did not fit the static layer) into this render:
    beside its room if there is room, else in the nearest blank stretch within a few cells; never
    over anything already drawn. Returns its cells (empty when there is no space at all)."""
    text = layer.labels.get(node, "")
    if not text:
        return []
    cells = _place_label(chars, text, layer.cells[node], layer.doors.get(node))
    if cells is None:
        height, width = len(chars), len(chars[0])
        r0, c0 = layer.cells[node]
        spans = [
            (abs(r - r0) * CELL_ASPECT + abs(start + len(text) // 2 - c0), r, start)
            for r in range(max(r0 - 2, 0), min(r0 + 3, height))
            for start in range(max(c0 - 8, 0), min(c0 + 8, width - len(text)) + 1)
            if all(chars[r][c] == " " for c in range(start, start + len(text)))
            and all(styles[r][c] not in ("l", "g") for c in (start - 1, start + len(text)) if 0 <= c < width)
        ]
        if not spans:
            return []
        _, r, start = min(spans)
        cells = [(r, c) for c in range(start, start + len(text))]
    for (r, c), ch in zip(cells, text):
        chars[r][c] = ch
        styles[r][c] = "l"
    return cells
