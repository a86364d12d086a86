"""The floor-plan text format (docs/maps.md): parse a plan into a map graph, write a map back as a plan.

A plan is line-oriented: one statement per line, `#` starts a comment. Each line is parsed on its
own with a small pyparsing grammar chosen by its first word, so every syntax problem in the file is
reported at once with its line and column; the plan is then built into a graph in the convention of
`corpus.world.floor` and checked with its validator, each map problem reported at the line that made
the node or edge.

    map building2             # the map id
    spacing 4                 # metres between doors on one side (default 3)
    starts J1 J2              # start nodes for the synthesizer
    area W                    # what follows is in area (wing) W
    point X1 0 30             # a hallway point at x=0, y=30 (metres; x east, y north)
    point J1 from X1 24 east  # 24 m from X1, heading east (or degrees counter-clockwise from east)
    hall X1 J1                # a straight hall (more points: a hall with bends)
      left @4 101..105        # doors on the left walking X1 -> J1: first at 4 m, then every 4 m
      right @6 151 152 @20 153{door D9}
      start 100               # room 100 beyond X1, the hall's first point (X1 becomes a door)

`parse_plan(text, source) -> nx.Graph` (ValidationError with every problem), `read_plan(path)`,
`plan_text(graph) -> str` (any valid map; importing it gives the same graph, positions to the mm).
"""

from __future__ import annotations

import math
import os
import re
from collections import Counter, defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import networkx as nx
import pyparsing as pp

from wayframe.corpus.world.floor import HALL_KINDS, validate_map
from wayframe.schema.errors import Problem, ValidationError, WayframeError

DEFAULT_SPACING = 3.0
"""Metres between neighbouring doors on one side of a hall, unless `spacing` says otherwise."""
DEFAULT_OFFSET = 2.5
"""Metres from a door to its room node, unless `offset` says otherwise."""
DEFAULT_AREA = "A"
"""The area of what comes before any `area` line."""
DECIMALS = 3
"""Positions are kept to the millimetre (as `floor.POSITION_DECIMALS`)."""
HEADINGS = {
    "east": 0.0,
    "north-east": 45.0,
    "north": 90.0,
    "north-west": 135.0,
    "west": 180.0,
    "south-west": 225.0,
    "south": 270.0,
    "south-east": 315.0,
}
POINT_KINDS = ("junction", "end", "door")

# ---------------------------------------------------------------- grammar (one statement per line)

_NUMBER = pp.common.fnumber.copy().set_name("a number")
_NAME = pp.Word(pp.alphanums + "_-.:'/+").set_name("a name")


class _Quoted(str):
    """A label written in quotes: taken as it stands (never a range)."""


_QUOTED = pp.QuotedString('"', esc_char="\\").set_parse_action(lambda t: _Quoted(t[0]))
_LABEL = (_QUOTED | pp.Word(pp.printables, exclude_chars='{}@,#"')).set_name("a room label")
_HEADING = (pp.one_of(list(HEADINGS)) | _NUMBER).set_name("a heading (degrees or east/north/...)")


def _kw(word: str) -> pp.Keyword:
    return pp.Keyword(word, ident_chars=pp.alphanums + "_-")


_OPT = pp.Group(
    (_kw("door-area") + _NAME)
    | (_kw("door") + _NAME)
    | (_kw("room") + _NAME)
    | (_kw("area") + _NAME)
    | (_kw("at") + _NUMBER + _NUMBER)
    | (_kw("offset") + _NUMBER)
    | _kw("again")
).set_name("an option (door ID, room ID, area A, door-area A, at X Y, offset N, again)")
_OPTS = pp.Group(pp.Suppress("{") - _OPT + pp.ZeroOrMore(pp.Suppress(",") - _OPT) - pp.Suppress("}"))("opts")
_ITEM = pp.Group(pp.Opt(pp.Suppress("@") + _NUMBER("at")) + _LABEL("label") + pp.Opt(_OPTS))

GRAMMARS: dict[str, pp.ParserElement] = {
    "map": _NAME("name"),
    "starts": pp.OneOrMore(_NAME)("names"),
    "area": _NAME("name"),
    "spacing": _NUMBER("value"),
    "offset": _NUMBER("value"),
    "point": _NAME("name")
    + ((_kw("from") + _NAME("base") + _NUMBER("length") + _HEADING("heading")) | (_NUMBER("x") + _NUMBER("y")))
    + pp.Opt(pp.one_of(list(POINT_KINDS))("kind")),
    "hall": _NAME("a") + pp.OneOrMore(_NAME)("rest"),
    "left": pp.Opt(_kw("area") + _NAME("area"))
    + pp.Opt(_kw("every") + _NUMBER("every"))
    + pp.OneOrMore(_ITEM)("items"),
    "end": _LABEL("label") + pp.Opt(_OPTS),
}
GRAMMARS["right"] = GRAMMARS["left"]
GRAMMARS["start"] = GRAMMARS["end"]
for _grammar in GRAMMARS.values():
    _grammar.ignore(pp.python_style_comment)
HALL_LINES = frozenset({"left", "right", "end", "start"})
"""Statements that belong to the hall above them."""

_RANGE = re.compile(r"^(?P<prefix>\D*)(?P<a>\d+)\.\.(?P=prefix)?(?P<b>\d+)(?:/(?P<step>\d+))?$")


# ---------------------------------------------------------------- parsed statements


@dataclass
class _Point:
    line: int
    name: str
    area: str
    kind: str | None
    xy: tuple[float, float] | None = None
    base: str | None = None
    length: float = 0.0
    heading: float = 0.0


@dataclass
class _Door:
    line: int
    label: str
    side: str  # L, R, or E (room beyond the hall's last point) / B (beyond its first)
    at: float | None  # metres along the hall (None for E/B)
    area: str  # the room's area
    door_area: str
    offset: float
    door_id: str | None = None
    room_id: str | None = None
    room_at: tuple[float, float] | None = None
    again: bool = False


@dataclass
class _Hall:
    line: int
    points: list[str]
    area: str
    doors: list[_Door] = field(default_factory=list)
    cursor: dict[str, float] = field(default_factory=dict)


@dataclass
class _Plan:
    name: str | None = None
    starts: list[tuple[int, str]] = field(default_factory=list)
    points: dict[str, _Point] = field(default_factory=dict)
    halls: list[_Hall] = field(default_factory=list)


def _expand(label: str) -> list[str] | None:
    """`101..105` -> 101 102 ... 105 (`/2` for every other number; descending works); None if no range."""
    m = _RANGE.match(label)
    if not m:
        return None
    a, b, step = int(m["a"]), int(m["b"]), int(m["step"] or 1)
    width = len(m["a"]) if m["a"].startswith("0") else 0
    sign = 1 if b >= a else -1
    return [f"{m['prefix']}{n:0{width}d}" for n in range(a, b + sign, sign * step)]


def _statements(text: str, source: str, problems: list[Problem]) -> _Plan:
    """Parse every line; collect syntax problems and the statements of the lines that parse."""
    plan = _Plan()
    area = DEFAULT_AREA
    spacing, offset = DEFAULT_SPACING, DEFAULT_OFFSET
    hall: _Hall | None = None

    def add(line: int, message: str) -> None:
        problems.append(Problem(f"{source}:{line}", message))

    for number, raw in enumerate(text.splitlines(), start=1):
        body = raw.split("#", 1)[0].strip() if '"' not in raw else raw.strip()
        if not body or body.startswith("#"):
            continue
        word, _, rest = body.partition(" ")
        grammar = GRAMMARS.get(word)
        if grammar is None:
            add(number, f"unknown statement {word!r} (expected one of {', '.join(GRAMMARS)})")
            continue
        try:
            r = grammar.parse_string(rest, parse_all=True)
        except pp.ParseBaseException as err:
            col = err.column + len(word) + (len(raw) - len(raw.lstrip())) + 1
            found = f", found {err.line[err.column - 1 :].split()[0]!r}" if err.line[err.column - 1 :].strip() else ""
            expected = err.msg.removeprefix("Expected ").split(", found")[0]
            add(number, f"{word}: expected {expected}{found} (column {col})")
            if word == "hall":  # its door lines are still checked, against a hall that is not built
                hall = _Hall(number, [], area)
            continue
        if word in HALL_LINES:
            if hall is None:
                add(number, f"{word}: belongs to a hall; put it under a 'hall' line")
                continue
            _hall_line(word, r, hall, number, spacing, offset, add)
            continue
        hall = None
        if word == "map":
            if plan.name is not None:
                add(number, "a second 'map' line (one map per plan)")
            plan.name = r["name"]
        elif word == "starts":
            plan.starts.extend((number, n) for n in r["names"])
        elif word == "area":
            area = r["name"]
        elif word in ("spacing", "offset"):
            value = float(r["value"])
            if not value > 0:
                add(number, f"{word} must be more than 0 m, not {value:g}")
            elif word == "spacing":
                spacing = value
            else:
                offset = value
        elif word == "point":
            name = r["name"]
            if name in plan.points:
                add(number, f"point {name!r} is already defined at line {plan.points[name].line}")
                continue
            p = _Point(number, name, area, r.get("kind"))
            if "base" in r:
                heading = r["heading"]
                p.base, p.length = r["base"], float(r["length"])
                p.heading = HEADINGS[heading] if isinstance(heading, str) else float(heading)
                if not p.length > 0:
                    add(number, f"point {name!r}: length must be more than 0 m, not {p.length:g}")
            else:
                p.xy = (float(r["x"]), float(r["y"]))
            plan.points[name] = p
        elif word == "hall":
            hall = _Hall(number, [r["a"], *r["rest"]], area)
            plan.halls.append(hall)
    return plan


def _hall_line(word: str, r: pp.ParseResults, hall: _Hall, line: int, spacing: float, offset: float, add) -> None:
    """One `left`/`right`/`end`/`start` line into `hall`'s doors."""

    def door(label: str, side: str, at: float | None, opts: Iterable[pp.ParseResults], area: str) -> _Door:
        d = _Door(line, label, side, at, area, hall.area, offset)
        for opt in opts:
            key = opt[0]
            if key == "door":
                d.door_id = opt[1]
            elif key == "room":
                d.room_id = opt[1]
            elif key == "area":
                d.area = opt[1]
            elif key == "door-area":
                d.door_area = opt[1]
            elif key == "at":
                d.room_at = (float(opt[1]), float(opt[2]))
            elif key == "offset":
                d.offset = float(opt[1])
            else:
                d.again = True
        return d

    if word in ("end", "start"):
        side = "E" if word == "end" else "B"
        d = door(r["label"], side, None, r.get("opts", []), hall.area)
        if d.door_id is not None:
            add(line, f"{word} {d.label}: the door of a room at a hall's {word} is the hall's point; no 'door' option")
        if any(x.side == side for x in hall.doors):
            add(line, f"{word}: the hall already has a room at its {word}")
        hall.doors.append(d)
        return
    side = "L" if word == "left" else "R"
    every = float(r["every"]) if "every" in r else spacing
    if not every > 0:
        add(line, f"{word}: every must be more than 0 m, not {every:g}")
        return
    area = r.get("area", hall.area)
    t = hall.cursor.get(side)
    for item in r["items"]:
        label = item["label"]
        labels = (None if isinstance(label, _Quoted) else _expand(label)) or [label]
        if len(labels) > 1 and "opts" in item:
            add(line, f"{word} {item['label']}: options apply to one door, not to a range")
        for k, label in enumerate(labels):
            if k == 0 and "at" in item:
                t = float(item["at"])
            elif t is None:
                t = every if side == "L" else 1.5 * every
            else:
                t += every
            hall.doors.append(door(label, side, t, item.get("opts", []) if len(labels) == 1 else [], area))
    hall.cursor[side] = t  # type: ignore[assignment]


# ---------------------------------------------------------------- building the graph


def _round(v: float) -> float:
    return round(v, DECIMALS) + 0.0  # +0.0 turns -0.0 into 0.0


def _resolve_points(plan: _Plan, source: str, add) -> dict[str, tuple[float, float]]:
    """Coordinates of every point, following `from` chains (unknown bases and cycles reported)."""
    xy: dict[str, tuple[float, float]] = {}

    def resolve(name: str, trail: tuple[str, ...]) -> tuple[float, float] | None:
        if name in xy:
            return xy[name]
        p = plan.points[name]
        if p.xy is not None:
            xy[name] = (_round(p.xy[0]), _round(p.xy[1]))
            return xy[name]
        assert p.base is not None
        if p.base not in plan.points:
            add(p.line, f"point {name!r}: 'from {p.base}' names no point of the plan")
            return None
        if p.base in trail:
            add(p.line, f"point {name!r}: positions defined in a circle ({' -> '.join((*trail, p.base))})")
            return None
        base = resolve(p.base, (*trail, name))
        if base is None:
            return None
        r = math.radians(p.heading)
        xy[name] = (_round(base[0] + p.length * math.cos(r)), _round(base[1] + p.length * math.sin(r)))
        return xy[name]

    for name in plan.points:
        resolve(name, (name,))
    return xy


def parse_plan(text: str, source: str = "<plan>", *, name: str | None = None) -> nx.Graph:
    """The map a plan describes; ValidationError listing every problem (`source:line: ...`).

    `name` is the map id when the plan has no `map` line (default: `source`'s file stem)."""
    problems: list[Problem] = []

    def add(line: int, message: str) -> None:
        problems.append(Problem(f"{source}:{line}", message))

    plan = _statements(text, source, problems)
    xy = _resolve_points(plan, source, add)
    graph = nx.Graph(name=plan.name or name or Path(source).stem or "plan")
    lines: dict[str, int] = {}  # node -> the line that made it
    edge_lines: dict[frozenset[str], int] = {}

    def new_node(node: str, line: int, **attrs: object) -> bool:
        if node in lines:
            add(line, f"node id {node!r} is already used at line {lines[node]}")
            return False
        graph.add_node(node, **attrs)
        lines[node] = line
        return True

    def new_edge(u: str, v: str, kind: str, line: int) -> None:
        key = frozenset((u, v))
        if key in edge_lines:
            add(line, f"{u} and {v} are already joined at line {edge_lines[key]}")
            return
        graph.add_edge(u, v, kind=kind)
        edge_lines[key] = line

    # hall degrees and end rooms decide the kinds of points not given one
    hall_degree: Counter[str] = Counter()
    end_room: set[str] = set()
    usable: list[_Hall] = []
    for hall in plan.halls:
        ok = True
        for name in hall.points:
            if name not in plan.points:
                add(hall.line, f"hall: {name!r} names no point of the plan")
                ok = False
        if not ok:
            continue
        for u, v in zip(hall.points, hall.points[1:]):
            if u == v:
                add(hall.line, f"hall: {u!r} follows itself")
                ok = False
            elif u in xy and v in xy and xy[u] == xy[v]:
                add(hall.line, f"hall: {u!r} and {v!r} are at the same position")
                ok = False
        if not ok or any(p not in xy for p in hall.points):
            continue
        usable.append(hall)
        for u, v in zip(hall.points, hall.points[1:]):
            hall_degree[u] += 1
            hall_degree[v] += 1
        for d in hall.doors:
            if d.side in "EB":
                end_room.add(hall.points[-1] if d.side == "E" else hall.points[0])
    for name, point in plan.points.items():
        if name not in xy:
            continue
        kind = point.kind or ("door" if name in end_room else "end" if hall_degree[name] == 1 else "junction")
        new_node(name, point.line, kind=kind, x=xy[name][0], y=xy[name][1], label="", area=point.area)

    rooms: dict[str, str] = {}  # label -> room node
    pending_again: list[tuple[_Door, str]] = []

    def add_room(d: _Door, door: str, x: float, y: float) -> None:
        if d.again:
            pending_again.append((d, door))
            return
        room = d.room_id or f"R{d.label}"
        if d.label in rooms:
            add(d.line, f"room {d.label!r} already has a door at line {lines[rooms[d.label]]}; "
                "for a second door into it write {again}")  # fmt: skip
            return
        if d.room_at is not None:
            x, y = d.room_at
        if new_node(room, d.line, kind="room", x=_round(x), y=_round(y), label=d.label, area=d.area):
            rooms[d.label] = room
            new_edge(door, room, "doorway", d.line)

    for hall in usable:
        pts = [xy[p] for p in hall.points]
        cum = [0.0]
        for (x0, y0), (x1, y1) in zip(pts, pts[1:]):
            cum.append(cum[-1] + math.hypot(x1 - x0, y1 - y0))
        total = cum[-1]
        along: list[tuple[float, str, int]] = [(c, p, hall.line) for c, p in zip(cum, hall.points)]
        # doors are made in walk order along the hall (so node order follows the hall, not the lines)
        for d in sorted(hall.doors, key=lambda d: (d.at if d.at is not None else math.inf, d.line)):
            if d.side in "EB":
                at_point = hall.points[-1] if d.side == "E" else hall.points[0]
                (ax, ay), (bx, by) = (pts[-2], pts[-1]) if d.side == "E" else (pts[1], pts[0])
                length = math.hypot(bx - ax, by - ay)
                ux, uy = (bx - ax) / length, (by - ay) / length
                px, py = xy[at_point]
                add_room(d, at_point, px + d.offset * ux, py + d.offset * uy)
                continue
            assert d.at is not None
            side = "left" if d.side == "L" else "right"
            if not 0.0 < d.at < total:
                add(d.line, f"{side} door {d.label} at {d.at:g} m is off the {total:g} m hall "
                    f"{'-'.join(hall.points)}")  # fmt: skip
                continue
            seg = max(i for i in range(len(pts) - 1) if cum[i] <= d.at)
            if any(abs(d.at - c) < 10**-DECIMALS for c in cum):
                add(d.line, f"{side} door {d.label} at {d.at:g} m is at a point of the hall")
                continue
            (ax, ay), (bx, by) = pts[seg], pts[seg + 1]
            length = cum[seg + 1] - cum[seg]
            ux, uy = (bx - ax) / length, (by - ay) / length
            s = d.at - cum[seg]
            x, y = _round(ax + ux * s), _round(ay + uy * s)
            nx_, ny_ = (-uy, ux) if d.side == "L" else (uy, -ux)
            door = d.door_id or f"D{d.label}"
            if not new_node(door, d.line, kind="door", x=x, y=y, label="", area=d.door_area):
                continue
            along.append((d.at, door, d.line))
            add_room(d, door, x + d.offset * nx_, y + d.offset * ny_)
        along.sort(key=lambda item: item[0])
        for (t0, u, line0), (t1, v, line1) in zip(along, along[1:]):
            if abs(t1 - t0) < 10**-DECIMALS:
                add(
                    max(line0, line1),
                    f"{u} and {v} are at the same place ({t0:g} m) along hall {'-'.join(hall.points)}",
                )
                continue
            new_edge(u, v, "hall", max(line0, line1) if u in lines and v in lines else hall.line)

    for d, door in pending_again:
        room = d.room_id or rooms.get(d.label)
        if room is None or room not in graph:
            add(d.line, f"door {door} {{again}}: no room labelled {d.label!r} has a door of its own")
            continue
        if graph.nodes[room].get("label") != d.label:
            add(d.line, f"door {door}: room {room!r} is labelled {graph.nodes[room].get('label')!r}, not {d.label!r}")
            continue
        new_edge(door, room, "doorway", d.line)

    if plan.starts:
        for line, node in plan.starts:
            if node not in graph:
                add(line, f"starts: {node!r} is no node of the plan")
        graph.graph["start_nodes"] = [n for _, n in plan.starts]
    if not problems:
        for problem in validate_map(graph):
            add(_line_of(problem.where, lines, edge_lines) or 1, str(problem))
    if problems:
        problems.sort(key=lambda p: int(p.where.rsplit(":", 1)[1]))
        raise ValidationError(problems, "invalid plan")
    return graph


def _line_of(place: str, lines: dict[str, int], edge_lines: dict[frozenset[str], int]) -> int | None:
    """The plan line behind a validator place (`node 'X'`, `nodes A, B`, `edge 'u'-'v'`)."""
    if place.startswith("edge "):
        ids = re.findall(r"'([^']*)'", place)
        return edge_lines.get(frozenset(ids)) if len(ids) == 2 else None
    if place.startswith("node "):
        ids = re.findall(r"'([^']*)'", place)
        return lines.get(ids[0]) if ids else None
    if place.startswith("nodes "):
        found = [lines[n] for n in place[len("nodes ") :].split(", ") if n in lines]
        return min(found) if found else None
    return None


def read_plan(path: str | os.PathLike[str]) -> nx.Graph:
    """Parse the plan file at `path` (see `parse_plan`)."""
    from wayframe.corpus.limits import read_capped

    p = Path(path)
    try:
        text = read_capped(p, "plan file", "WAYFRAME_MAX_MAP_BYTES").decode("utf-8")
    except FileNotFoundError:
        raise WayframeError(f"{p}: no such plan file") from None
    except UnicodeDecodeError as err:
        raise WayframeError(f"{p}: not UTF-8 text ({err.reason} at byte {err.start})") from None
    except IsADirectoryError:
        raise WayframeError(f"{p}: is a folder, not a plan file") from None
    return parse_plan(text, str(p), name=p.stem)


# ---------------------------------------------------------------- writing a map as a plan


def _num(v: float) -> str:
    text = f"{v:.{DECIMALS}f}".rstrip("0").rstrip(".")
    return "0" if text in ("-0", "") else text


_PLAIN_LABEL = re.compile(r'^[^\s{}@,#"]+$')
_NAME_OK = re.compile(r"^[A-Za-z0-9_\-.:'/+]+$")
_KEYWORDS = frozenset({"area", "every", "from", *POINT_KINDS})


def _label(label: str) -> str:
    if _PLAIN_LABEL.match(label) and not _RANGE.match(label) and label not in _KEYWORDS:
        return label
    return '"' + label.replace("\\", "\\\\").replace('"', '\\"') + '"'


@dataclass
class _Chain:
    """A straight stretch of hall between two anchor points with the doors on it, in walk order."""

    nodes: list[str]


def _chains(graph: nx.Graph, pos: dict[str, tuple[float, float]]) -> tuple[list[_Chain], set[str]]:
    """Split the hall network into straight chains whose inner nodes are doors with 2 hall edges."""
    hall = nx.Graph()
    hall.add_nodes_from(n for n, k in graph.nodes(data="kind") if k in HALL_KINDS)
    hall.add_edges_from((u, v) for u, v, k in graph.edges(data="kind") if k == "hall")
    order = {n: i for i, n in enumerate(graph.nodes)}
    anchors = {n for n in hall if graph.nodes[n]["kind"] != "door" or hall.degree(n) != 2}
    seen: set[frozenset[str]] = set()
    chains: list[list[str]] = []

    def walk(a: str, b: str) -> list[str]:
        path = [a, b]
        while path[-1] not in anchors:  # an inner door: exactly one way on
            path.append(next(m for m in hall[path[-1]] if m != path[-2]))
        return path

    # anchor every loop made only of doors at its first node
    for comp in nx.connected_components(hall):
        if not comp & anchors and len(comp) > 1:
            anchors.add(min(comp, key=order.__getitem__))
    for a in sorted(anchors, key=order.__getitem__):
        for b in sorted(hall[a], key=order.__getitem__):
            if frozenset((a, b)) in seen:
                continue
            path = walk(a, b)
            seen.update(frozenset(e) for e in zip(path, path[1:]))
            chains.append(path)
    # straight pieces: split where a door leaves the line between the piece's ends
    pieces: list[list[str]] = []
    extra: set[str] = set()
    for path in chains:
        i = 0
        while i < len(path) - 1:
            j = i + 1
            while j + 1 < len(path) and _straight(path[i : j + 2], pos):
                j += 1
            pieces.append(path[i : j + 1])
            if j < len(path) - 1:
                extra.add(path[j])
            i = j
    for piece in pieces:  # walk order: the doors as they were made (graph order) where possible
        inner = [order[n] for n in piece[1:-1]]
        if inner[0] > inner[-1] if len(inner) > 1 else order[piece[0]] > order[piece[-1]]:
            piece.reverse()
    pieces.sort(key=lambda p: min(order[n] for n in (p[1:-1] or p)))
    return [_Chain(p) for p in pieces], extra


def _straight(path: Sequence[str], pos: dict[str, tuple[float, float]]) -> bool:
    """The inner nodes of `path` lie on the segment between its ends, in order (to 1 mm)."""
    (ax, ay), (bx, by) = pos[path[0]], pos[path[-1]]
    length = math.hypot(bx - ax, by - ay)
    if length < 1e-9:
        return False
    ux, uy = (bx - ax) / length, (by - ay) / length
    last = 0.0
    for n in path[1:-1]:
        x, y = pos[n]
        t = (x - ax) * ux + (y - ay) * uy
        off = -(x - ax) * uy + (y - ay) * ux
        if abs(off) > 5e-4 or not last + 1e-3 <= t <= length - 1e-3:
            return False
        last = t
    return True


def plan_text(graph: nx.Graph) -> str:
    """`graph` (a valid map) written as a plan; `parse_plan` of it gives the same graph.

    Kept: the map name, start nodes, every node id, kind, label and area, edges, positions (to the
    mm). Halls come out as straight pieces between junctions, ends and doors that are not simply on
    a straight stretch; doors by side and position; room numbers in ranges where they run on."""
    pos = {n: (float(d["x"]), float(d["y"])) for n, d in graph.nodes(data=True)}
    chains, extra = _chains(graph, pos)
    room_of = {}
    for u, v, k in graph.edges(data="kind"):
        if k == "doorway":
            door, room = (u, v) if graph.nodes[u]["kind"] == "door" else (v, u)
            room_of[door] = room
    anchors = {c.nodes[0] for c in chains} | {c.nodes[-1] for c in chains}

    # lines of each chain; the global spacing and offset are the commonest gaps and room distances
    gaps: Counter[float] = Counter()
    offsets: Counter[float] = Counter()
    chain_doors: list[list[tuple[str, str, float, float]]] = []  # (door, side, t, room distance)
    for chain in chains:
        (ax, ay), (bx, by) = pos[chain.nodes[0]], pos[chain.nodes[-1]]
        length = math.hypot(bx - ax, by - ay)
        ux, uy = (bx - ax) / length, (by - ay) / length
        doors = []
        for n in chain.nodes[1:-1]:
            x, y = pos[n]
            rx, ry = pos[room_of[n]]
            cross = ux * (ry - y) - uy * (rx - x)
            doors.append(
                (n, "L" if cross >= 0 else "R", _round((x - ax) * ux + (y - ay) * uy), math.hypot(rx - x, ry - y))
            )
            offsets[round(math.hypot(rx - x, ry - y), DECIMALS)] += 1
        for side in "LR":
            ts = [t for _, s, t, _ in doors if s == side]
            gaps.update(round(b - a, DECIMALS) for a, b in zip(ts, ts[1:]))
        chain_doors.append(doors)
    spacing = max(gaps, key=lambda g: (gaps[g], g)) if gaps else DEFAULT_SPACING
    offset = max(offsets, key=lambda o: (offsets[o], o)) if offsets else DEFAULT_OFFSET

    first_room: set[str] = set()  # rooms already written with a door
    door_of_room: dict[str, list[str]] = defaultdict(list)
    for door, room in room_of.items():
        door_of_room[room].append(door)

    def room_options(
        door: str, room: str, side: str, xy: tuple[float, float], side_area: str, hall_area: str
    ) -> list[str]:
        data = graph.nodes[room]
        opts = []
        if room in first_room:
            opts.append("again")
            if room != f"R{data['label']}":
                opts.append(f"room {room}")
        else:
            first_room.add(room)
            if room != f"R{data['label']}":
                opts.append(f"room {room}")
            if data["area"] != side_area:
                opts.append(f"area {data['area']}")
            rx, ry = pos[room]
            if abs(rx - xy[0]) > 5e-4 or abs(ry - xy[1]) > 5e-4:
                opts.append(f"at {_num(rx)} {_num(ry)}")
        if side in "LR":
            if door != f"D{data['label']}":
                opts.append(f"door {door}")
            if graph.nodes[door]["area"] != hall_area:
                opts.append(f"door-area {graph.nodes[door]['area']}")
        return opts

    def expected_room(door: str, ux: float, uy: float, side: str) -> tuple[float, float]:
        x, y = pos[door]
        nx_, ny_ = {"L": (-uy, ux), "R": (uy, -ux), "E": (ux, uy), "B": (-ux, -uy)}[side]
        return x + offset * nx_, y + offset * ny_

    def area_mode(nodes: Iterable[str], fallback: str) -> str:
        c = Counter(graph.nodes[n]["area"] for n in nodes)
        return max(sorted(c), key=lambda a: (c[a], a == fallback)) if c else fallback

    hall_blocks: dict[str, list[list[str]]] = defaultdict(list)
    end_doors: set[str] = set()  # door points whose room is written (at the end of one hall)
    for chain, doors in zip(chains, chain_doors):
        a, b = chain.nodes[0], chain.nodes[-1]
        (ax, ay), (bx, by) = pos[a], pos[b]
        length = math.hypot(bx - ax, by - ay)
        ux, uy = (bx - ax) / length, (by - ay) / length
        area = area_mode([d for d, *_ in doors], area_mode([a, b], DEFAULT_AREA))
        out = [f"hall {a} {b}"]
        for side, word in (("L", "left"), ("R", "right")):
            items = [(d, t) for d, s, t, _ in doors if s == side]
            if not items:
                continue
            side_area = area_mode([room_of[d] for d, _ in items], area)
            side_gaps = Counter(round(t1 - t0, DECIMALS) for (_, t0), (_, t1) in zip(items, items[1:]))
            every = max(side_gaps, key=lambda g: (side_gaps[g], g == spacing, g)) if side_gaps else spacing
            head = (
                [word]
                + ([f"area {side_area}"] if side_area != area else [])
                + ([f"every {_num(every)}"] if every != spacing else [])
            )
            tokens: list[tuple[str, str, str]] = []  # (position "@t " or "", label, options)
            t_prev: float | None = None
            for door, t in items:
                room = room_of[door]
                opts = room_options(door, room, side, expected_room(door, ux, uy, side), side_area, area)
                default_t = (every if side == "L" else 1.5 * every) if t_prev is None else t_prev + every
                at = "" if abs(t - default_t) < 5e-4 else f"@{_num(t)} "
                tokens.append((at, _label(graph.nodes[room]["label"]), "{" + ", ".join(opts) + "}" if opts else ""))
                t_prev = t
            out.append("  " + " ".join(head + _ranges(tokens)))
        for side, point in (("B", a), ("E", b)):
            if graph.nodes[point]["kind"] == "door" and point not in end_doors:
                end_doors.add(point)
                room = room_of[point]
                sx, sy = (ux, uy) if side == "E" else (-ux, -uy)
                opts = room_options(
                    point,
                    room,
                    side,
                    expected_room(
                        point, sx if side == "E" else ux, sy if side == "E" else uy, "E" if side == "E" else "B"
                    ),
                    area,
                    area,
                )
                word = "end" if side == "E" else "start"
                out.append(
                    f"  {word} {_label(graph.nodes[room]['label'])}" + ("{" + ", ".join(opts) + "}" if opts else "")
                )
        hall_blocks[area].append(out)

    hall_degree: Counter[str] = Counter()
    for chain in chains:
        hall_degree[chain.nodes[0]] += 1
        hall_degree[chain.nodes[-1]] += 1
    lines = [
        f"# Wayframe floor plan (docs/maps.md): map {graph.graph.get('name', '?')}, "
        f"{graph.number_of_nodes()} nodes, {sum(1 for _, k in graph.nodes(data='kind') if k == 'room')} rooms",
        f"map {graph.graph.get('name', 'plan')}",
    ]
    if spacing != DEFAULT_SPACING:
        lines.append(f"spacing {_num(spacing)}")
    if offset != DEFAULT_OFFSET:
        lines.append(f"offset {_num(offset)}")
    starts = graph.graph.get("start_nodes")
    if starts:
        lines.append("starts " + " ".join(starts))
    points_by_area: dict[str, list[str]] = defaultdict(list)
    for n in graph.nodes:
        if n in anchors:
            points_by_area[graph.nodes[n]["area"]].append(n)
    door_points = {c.nodes[i] for c in chains for i in (0, -1) if graph.nodes[c.nodes[i]]["kind"] == "door"}
    for area in sorted(set(points_by_area) | set(hall_blocks)):
        lines += ["", f"area {area}"]
        for n in points_by_area.get(area, []):
            kind = graph.nodes[n]["kind"]
            inferred = "door" if n in door_points else "end" if hall_degree[n] == 1 else "junction"
            x, y = pos[n]
            lines.append(f"point {n} {_num(x)} {_num(y)}" + (f" {kind}" if kind != inferred else ""))
        for hall in hall_blocks.get(area, []):
            lines += hall
    return "\n".join(lines) + "\n"


_NUMBERED = re.compile(r"(\D*)(\d+)")


def _ranges(tokens: list[tuple[str, str, str]]) -> list[str]:
    """Door items `(at, label, options)` as text; runs of three or more labels counting by 1 or 2
    (same prefix and width, no options, no position after the first) become `a..b` or `a..b/2`."""
    out: list[str] = []
    i = 0
    while i < len(tokens):
        j, step = i, 0
        first = _NUMBERED.fullmatch(tokens[i][1])
        while first and not tokens[i][2] and j + 1 < len(tokens):
            at, label, opts = tokens[j + 1]
            m = _NUMBERED.fullmatch(label)
            if at or opts or not m or m[1] != first[1] or len(m[2]) != len(first[2]):
                break
            prev = _NUMBERED.fullmatch(tokens[j][1])
            assert prev is not None
            d = int(m[2]) - int(prev[2])
            if d not in (1, -1, 2, -2) or step not in (0, d):
                break
            step, j = d, j + 1
        if j - i >= 2:
            last = _NUMBERED.fullmatch(tokens[j][1])
            assert last is not None
            text = f"{tokens[i][1]}..{last[2]}" + ("/2" if abs(step) == 2 else "")
            if _expand(text) == [t[1] for t in tokens[i : j + 1]]:
                out.append(tokens[i][0] + text)
                i = j + 1
                continue
        at, label, opts = tokens[i]
        out.append(at + label + opts)
        i += 1
    return out


def write_plan(graph: nx.Graph, path: str | os.PathLike[str]) -> Path:
    """Write `graph` as a plan file, atomically."""
    from wayframe.corpus.store import atomic_write_text

    p = Path(path)
    atomic_write_text(p, plan_text(graph))
    return p


__all__ = ["DEFAULT_OFFSET", "DEFAULT_SPACING", "parse_plan", "plan_text", "read_plan", "write_plan"]
