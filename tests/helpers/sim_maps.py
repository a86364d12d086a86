"""Small hand-drawn and generated maps for the simulator tests (map convention: docs/architecture.md)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping

import networkx as nx


def make_map(
    coords: Mapping[str, tuple[float, float]],
    halls: Iterable[str],
    rooms: Mapping[str, tuple[str, float, float]] = {},
    name: str = "test",
) -> nx.Graph:
    """A map from hallway points, hall chains ("A-B-C") and rooms (room -> (door, x, y)).

    Kinds are inferred: a node with a doorway is a door, a hallway point with one hall edge is an
    end, any other hallway point a junction.
    """
    g = nx.Graph(name=name)
    for n, (x, y) in coords.items():
        g.add_node(n, kind="junction", x=float(x), y=float(y), label="", area="A")
    for chain in halls:
        parts = chain.split("-")
        for u, v in zip(parts, parts[1:]):
            assert u in coords and v in coords, (u, v)
            g.add_edge(u, v, kind="hall")
    for room, (door, x, y) in rooms.items():
        g.add_node(room, kind="room", x=float(x), y=float(y), label=room, area="A")
        g.add_edge(door, room, kind="doorway")
    for n in coords:
        if any(g.nodes[m]["kind"] == "room" for m in g.neighbors(n)):
            g.nodes[n]["kind"] = "door"
        elif g.degree(n) == 1:
            g.nodes[n]["kind"] = "end"
    return g


def transformed(g: nx.Graph, *, rotate: float = 0.0, mirror: bool = False) -> nx.Graph:
    """A copy of `g` mirrored (x -> -x) and then rotated by `rotate` degrees about the origin."""
    c, s = math.cos(math.radians(rotate)), math.sin(math.radians(rotate))
    h = g.copy()
    for _node, a in h.nodes(data=True):
        x, y = (-a["x"] if mirror else a["x"]), a["y"]
        a["x"], a["y"] = c * x - s * y, s * x + c * y
    return h


def polar(x: float, y: float, length: float, degrees: float) -> tuple[float, float]:
    """The point `length` metres from (x, y) in direction `degrees`."""
    r = math.radians(degrees)
    return (x + length * math.cos(r), y + length * math.sin(r))
