"""The bundled default floor (SPEC §2), built deterministically from a compact description.

`python -m corpus.default_floor` rewrites `corpus/data/default_map.json`; a test checks that the
committed file equals `map_to_json(build_default_floor())` byte for byte.

The floor is about 80 x 50 m with four wings for the start-position partition, by quadrant around
the central cross junction at (40, 25): A north-west, B north-east, C south-east, D south-west (a
node on the boundary belongs to the northern / eastern wing). Rooms are numbered by wing (A 101..,
B 201.., C 301.., D 401..) in the order the description lists halls, then along each hall.

Geometry chosen with the simulator rules (SPEC §3) in mind:
- doors are nodes on the hallway, 3 m apart on each side; the two sides are staggered by 1.5 m
  so that no two doors share a position; each room sits 2.5 m off its door, perpendicular to the
  hall (doorway turns 90 degrees: clearly left or right);
- a hall that ends in a door continues into its room straight ahead (`EDSZ`);
- the diagonal connector runs 9 m east and 12 m north (a 3-4-5 triangle: 15 m long, 53.13
  degrees), so doors every 1.5 m along it land on millimetre coordinates exactly in line; it meets
  east-west halls at T-junctions only, so every turn onto or off it is 53 or 127 degrees: clear of
  both the 30-degree continuation limit and the 45-degree side limit, never ambiguous.
"""

from __future__ import annotations

import math
from collections import defaultdict
from dataclasses import dataclass

import networkx as nx

DOOR_STEP = 3.0
"""Metres between neighbouring doors on one side of a hall."""
ROOM_OFFSET = 2.5
"""Metres from a door to its room node."""
CENTRE = (40.0, 25.0)
AREA_NUMBER = {"A": 1, "B": 2, "C": 3, "D": 4}


@dataclass(frozen=True)
class Point:
    """A named hallway point: `junction`, `end` (dead end) or `door` (a hall ending in a room)."""

    name: str
    x: float
    y: float
    kind: str = "junction"


@dataclass(frozen=True)
class Hall:
    """A straight hall from point `a` to point `b` with doors along it.

    `left`/`right` (seen walking from a to b): (distance of the first door from a, number of doors);
    further doors follow every DOOR_STEP metres.
    """

    a: str
    b: str
    left: tuple[float, int] = (0.0, 0)
    right: tuple[float, int] = (0.0, 0)


POINTS: tuple[Point, ...] = (
    # west hall, x = 4
    Point("J1", 4, 44),  # L corner, north-west
    Point("J2", 4, 25),  # T: spine meets the west hall
    Point("J3", 4, 5),  # L corner, south-west
    # spine, y = 25
    Point("J4", 16, 25),  # T, hall north
    Point("J5", 28, 25),  # T, short hall north ending in a room
    Point("J6", 40, 25),  # cross: spine x central hall
    Point("J7", 52, 25),  # T, diagonal connector north-east
    Point("J8", 64, 25),  # T, hall south
    Point("X1", 77, 25, "door"),  # spine ends in a room
    # wing A
    Point("J9", 16, 44),  # T on the north hall
    Point("X2", 28, 36, "door"),  # short hall ends in a room
    Point("J10", 40, 44),  # L corner: north hall meets the central hall
    # wing B
    Point("J15", 61, 37),  # T: top of the diagonal
    Point("E1", 44, 37, "end"),  # dead end
    Point("J16", 70, 37),  # T, hall north
    Point("J17", 78, 37),  # L corner
    Point("J18", 78, 46),  # L corner
    Point("J19", 70, 46),  # T
    Point("X3", 50, 46, "door"),  # B north hall ends in a room
    # wing C
    Point("J11", 40, 5),  # T: central hall meets the south hall
    Point("J13", 64, 5),  # T
    Point("J20", 76, 5),  # L corner
    Point("E2", 76, 15, "end"),  # dead end
    # wing D
    Point("J12", 22, 5),  # T
    Point("J14", 22, 13),  # cross
    Point("E3", 22, 21, "end"),  # dead end
    Point("E4", 13, 13, "end"),  # dead end
    Point("X4", 31, 13, "door"),  # cross hall ends in a room
)

HALLS: tuple[Hall, ...] = (
    # wing A (north-west)
    Hall("J2", "J4", left=(3, 3), right=(4.5, 2)),
    Hall("J4", "J5", left=(3, 3), right=(4.5, 2)),
    Hall("J5", "J6", left=(4.5, 2), right=(3, 3)),
    Hall("J2", "J1", left=(3, 5), right=(7.5, 2)),  # west hall north: outer rooms on the left
    Hall("J1", "J9", left=(3, 3), right=(4.5, 2)),
    Hall("J9", "J10", left=(3, 7), right=(4.5, 2)),  # many doors on the outer (north) side
    Hall("J4", "J9", left=(4.5, 4), right=(6, 4)),
    Hall("J5", "X2", left=(4.5, 2), right=(3, 3)),
    # wing B (north-east)
    Hall("J6", "J10", left=(3, 5), right=(4.5, 3)),
    Hall("J6", "J7", left=(3, 3), right=(4.5, 2)),
    Hall("J7", "J15", left=(4.5, 2), right=(6, 2)),  # the diagonal connector
    Hall("E1", "J15", left=(3, 4), right=(4.5, 3)),
    Hall("J15", "J16", left=(3, 2), right=(4.5, 1)),
    Hall("J16", "J17", right=(2.5, 2)),
    Hall("J17", "J18", left=(3, 2)),
    Hall("J18", "J19", right=(2.5, 2)),
    Hall("J19", "X3", left=(4.5, 1), right=(3, 6)),  # outer (north) side: many doors
    Hall("J16", "J19", left=(4.5, 1), right=(3, 1)),
    Hall("J8", "X1", left=(3, 3), right=(4.5, 3)),
    # wing C (south-east)
    Hall("J7", "J8", right=(3, 3)),  # spine: rooms south only here
    Hall("J8", "J13", left=(3, 5), right=(4.5, 5)),
    Hall("J11", "J13", left=(4.5, 2), right=(3, 7)),
    Hall("J13", "J20", left=(3, 2), right=(4.5, 2)),
    Hall("J20", "E2", left=(3, 2), right=(4.5, 1)),
    # wing D (south-west)
    Hall("J3", "J2", left=(3, 5), right=(4.5, 4)),
    Hall("J3", "J12", left=(4.5, 2), right=(3, 5)),
    Hall("J12", "J11", left=(3, 4), right=(4.5, 2)),
    Hall("J6", "J11", left=(3, 5), right=(4.5, 5)),
    Hall("J12", "J14"),
    Hall("J14", "E3", left=(4.5, 1), right=(6, 1)),
    Hall("E4", "J14", left=(3, 2), right=(4.5, 1)),
    Hall("J14", "X4", left=(3, 2), right=(4.5, 1)),
)

START_POINTS: tuple[str, ...] = (
    "J2",
    "J4",
    "J5",
    "J9",
    "J6",
    "J7",
    "J15",
    "J16",
    "J8",
    "J11",
    "J13",
    "J20",
    "J3",
    "J12",
    "J14",
    "E4",
)
"""Hallway points offered to the corpus synthesizer as start nodes (four per wing)."""


def area_of(x: float, y: float) -> str:
    """The wing of a position: quadrants around CENTRE (boundary -> north / east)."""
    north, east = y >= CENTRE[1], x >= CENTRE[0]
    return {(True, False): "A", (True, True): "B", (False, True): "C", (False, False): "D"}[(north, east)]


def _hall_doors(hall: Hall, points: dict[str, Point]) -> list[tuple[float, str]]:
    """(distance from a, side) of every door on `hall`, sorted along it."""
    a, b = points[hall.a], points[hall.b]
    length = math.hypot(b.x - a.x, b.y - a.y)
    doors: list[tuple[float, str]] = []
    for side, (first, count) in (("L", hall.left), ("R", hall.right)):
        for k in range(count):
            t = first + k * DOOR_STEP
            if not 2.0 <= t <= length - 2.0:
                raise ValueError(f"hall {hall.a}-{hall.b}: {side} door {k + 1} at {t} m is off the {length:.1f} m hall")
            doors.append((t, side))
    doors.sort()
    for (t0, _), (t1, _) in zip(doors, doors[1:]):
        if t1 - t0 < 1.5 - 1e-9:
            raise ValueError(f"hall {hall.a}-{hall.b}: doors at {t0} and {t1} m are too close")
    return doors


def build_default_floor() -> nx.Graph:
    """The default floor as a map graph (see the module docstring), identical on every call."""
    points = {p.name: p for p in POINTS}
    graph = nx.Graph(name="default")
    counters: dict[str, int] = defaultdict(int)

    def add_room(door: str, rx: float, ry: float, *, new_door: tuple[float, float] | None = None) -> str:
        """A room at (rx, ry) numbered in its wing, off `door` (created at `new_door` when given,
        named after the room: door D214 leads to room R214)."""
        area = area_of(rx, ry)
        counters[area] += 1
        label = f"{AREA_NUMBER[area]}{counters[area]:02d}"
        if new_door is not None:
            door = f"D{label}"
            graph.add_node(door, kind="door", x=new_door[0], y=new_door[1], label="", area=area_of(*new_door))
            graph.add_edge(prev, door, kind="hall")
        graph.add_node(f"R{label}", kind="room", x=rx, y=ry, label=label, area=area)
        graph.add_edge(door, f"R{label}", kind="doorway")
        return door

    for p in POINTS:
        graph.add_node(p.name, kind=p.kind, x=float(p.x), y=float(p.y), label="", area=area_of(p.x, p.y))

    for hall in HALLS:
        a, b = points[hall.a], points[hall.b]
        length = math.hypot(b.x - a.x, b.y - a.y)
        ux, uy = (b.x - a.x) / length, (b.y - a.y) / length
        prev = hall.a
        for t, side in _hall_doors(hall, points):
            x, y = round(a.x + ux * t, 3), round(a.y + uy * t, 3)
            # left of travel direction (ux, uy) is (-uy, ux)
            nx_, ny_ = (-uy, ux) if side == "L" else (uy, -ux)
            rx, ry = round(x + nx_ * ROOM_OFFSET, 3), round(y + ny_ * ROOM_OFFSET, 3)
            door = add_room("", rx, ry, new_door=(x, y))
            prev = door
        graph.add_edge(prev, hall.b, kind="hall")
        for end, sign in ((b, 1.0), (a, -1.0)):
            if end.kind == "door" and not any(graph.nodes[n]["kind"] == "room" for n in graph[end.name]):
                rx, ry = round(end.x + sign * ux * ROOM_OFFSET, 3), round(end.y + sign * uy * ROOM_OFFSET, 3)
                add_room(end.name, rx, ry)
    graph.graph["start_nodes"] = list(START_POINTS)
    return graph


def main() -> None:
    from wayframe.corpus.world.floor import DEFAULT_MAP_PATH, save_map

    path = save_map(build_default_floor(), DEFAULT_MAP_PATH)
    print(f"wrote {path}")


if __name__ == "__main__":
    main()
