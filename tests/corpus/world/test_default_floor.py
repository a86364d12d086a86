"""The bundled default floor meets SPEC §2 and issue 2 item 5, and is regenerated exactly by its code."""

from __future__ import annotations

import hashlib
import math
import os
import subprocess
import sys
from collections import Counter
from itertools import combinations

import networkx as nx
import pytest

from wayframe.corpus.world.default_floor import build_default_floor
from wayframe.corpus.world.floor import DEFAULT_MAP_PATH, default_map, hall_nodes, map_to_json, room_nodes, validate_map
from wayframe.corpus.world.geometry import direction, turn
from wayframe.corpus.world.simulator import Simulator
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose

AXES = (0.0, 90.0, 180.0, 270.0)


@pytest.fixture(scope="module")
def g() -> nx.Graph:
    return default_map()


@pytest.fixture(scope="module")
def sim(g: nx.Graph) -> Simulator:
    return Simulator(g)


def _dir(g: nx.Graph, u: str, v: str) -> float:
    a, b = g.nodes[u], g.nodes[v]
    return direction(a["x"], a["y"], b["x"], b["y"])


def _hall_dirs(g: nx.Graph, n: str) -> list[float]:
    return [_dir(g, n, m) for m in g[n] if g.edges[n, m]["kind"] == "hall"]


def _shape(g: nx.Graph, n: str) -> str:
    """Junction shape from the geometry of its hall edges."""
    dirs = _hall_dirs(g, n)
    straight = sum(1 for a, b in combinations(dirs, 2) if abs(abs(turn(a, b)) - 180.0) < 1e-6)
    if len(dirs) == 4 and straight == 2:
        return "cross"
    if len(dirs) == 3 and straight == 1:
        return "T"
    if len(dirs) == 2 and straight == 0:
        return "L"
    return f"other({len(dirs)})"


def test_committed_file_is_what_the_code_builds() -> None:
    assert DEFAULT_MAP_PATH.read_text(encoding="utf-8") == map_to_json(build_default_floor())


@pytest.mark.parametrize("hash_seed", ["0", "4242"])
def test_a_fresh_process_builds_the_committed_file(hash_seed: str) -> None:
    """Whatever the string-hash seed (set and dict order of names), a new interpreter builds the same bytes."""
    code = (
        "import hashlib, sys\n"
        "from wayframe.corpus.world.default_floor import build_default_floor\n"
        "from wayframe.corpus.world.floor import map_to_json\n"
        "sys.stdout.write(hashlib.sha256(map_to_json(build_default_floor()).encode()).hexdigest())\n"
    )
    env = dict(os.environ, PYTHONHASHSEED=hash_seed)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    assert out == hashlib.sha256(DEFAULT_MAP_PATH.read_bytes()).hexdigest()


def test_valid(g: nx.Graph) -> None:
    assert validate_map(g) == []
    assert g.graph["name"] == "default"


def test_rooms_numbered_by_wing(g: nx.Graph) -> None:
    rooms = room_nodes(g)
    assert len(rooms) >= 60
    labels = [g.nodes[r]["label"] for r in rooms]
    assert len(set(labels)) == len(labels)
    for r in rooms:
        label, area = g.nodes[r]["label"], g.nodes[r]["area"]
        assert label.isdigit() and len(label) == 3
        assert label[0] == str("ABCD".index(area) + 1), (r, label, area)


def test_four_areas_cover_every_node(g: nx.Graph) -> None:
    areas = Counter(a for _, a in g.nodes(data="area"))
    assert set(areas) == {"A", "B", "C", "D"}
    rooms_per_area = Counter(g.nodes[r]["area"] for r in room_nodes(g))
    assert min(rooms_per_area.values()) >= 15


def test_positions_unique_and_floor_size(g: nx.Graph) -> None:
    positions = [(round(d["x"], 3), round(d["y"], 3)) for _, d in g.nodes(data=True)]
    assert len(set(positions)) == len(positions)
    xs, ys = [p[0] for p in positions], [p[1] for p in positions]
    assert 60 <= max(xs) - min(xs) <= 100 and 35 <= max(ys) - min(ys) <= 60


def test_junction_kinds(g: nx.Graph) -> None:
    shapes = Counter(_shape(g, n) for n in g if g.nodes[n]["kind"] == "junction")
    assert shapes["cross"] >= 2 and shapes["T"] >= 8 and shapes["L"] >= 4, shapes
    assert set(shapes) <= {"cross", "T", "L"}, shapes


def test_dead_ends_and_rooms_at_hall_ends(g: nx.Graph) -> None:
    ends = [n for n in g if g.nodes[n]["kind"] == "end"]
    assert len(ends) >= 3
    assert all(len(_hall_dirs(g, n)) == 1 for n in ends)
    door_ends = []
    for n in g:
        if g.nodes[n]["kind"] == "door" and len(_hall_dirs(g, n)) == 1:
            (arrive,) = (_dir(g, m, n) for m in g[n] if g.edges[n, m]["kind"] == "hall")
            room = next(m for m in g[n] if g.nodes[m]["kind"] == "room")
            assert abs(turn(arrive, _dir(g, n, room))) < 1e-6  # straight ahead
            door_ends.append(n)
    assert len(door_ends) >= 3


def test_a_hall_that_is_not_axis_aligned(g: nx.Graph) -> None:
    diagonal = [
        (u, v)
        for u, v, k in g.edges(data="kind")
        if k == "hall" and min(abs(turn(_dir(g, u, v), a)) for a in AXES) > 20.0
    ]
    assert len(diagonal) >= 3  # a connector with doors along it


def test_geometry_never_ambiguous_for_the_simulator(g: nx.Graph) -> None:
    """Every turn between hall edges at a node, and every doorway off the hall, is either nearly
    straight or clearly a side turn: never between the 30-degree and 45-degree limits of SPEC §3."""
    for n in hall_nodes(g):
        outs = [_dir(g, n, m) for m in g[n]]
        for m in g[n]:
            if g.edges[n, m]["kind"] != "hall":
                continue
            arrive = _dir(g, m, n)
            for out in outs:
                t = abs(turn(arrive, out))
                assert t < 1e-6 or 50.0 <= t, (n, m, t)


def test_door_spacing(g: nx.Graph) -> None:
    for u, v, k in g.edges(data="kind"):
        if k == "hall":
            a, b = g.nodes[u], g.nodes[v]
            assert math.hypot(a["x"] - b["x"], a["y"] - b["y"]) >= 1.5 - 1e-9, (u, v)
    for door in (n for n in g if g.nodes[n]["kind"] == "door"):
        room = next(m for m in g[door] if g.nodes[m]["kind"] == "room")
        d, r = g.nodes[door], g.nodes[room]
        assert math.hypot(d["x"] - r["x"], d["y"] - r["y"]) == pytest.approx(2.5)


def test_start_nodes(g: nx.Graph) -> None:
    starts = g.graph["start_nodes"]
    assert 14 <= len(starts) <= 18 and len(set(starts)) == len(starts)
    assert set(starts) <= set(hall_nodes(g))
    per_area = Counter(g.nodes[n]["area"] for n in starts)
    assert set(per_area) == {"A", "B", "C", "D"} and min(per_area.values()) >= 3


def _feasible_from_starts(g: nx.Graph, sim: Simulator) -> Counter[str]:
    seen: Counter[str] = Counter()
    for n in g.graph["start_nodes"]:
        for h in range(0, 360, 15):
            seen.update(str(f) for f in sim.successors(Pose(n, h)))
    return seen


def test_every_frame_is_possible_from_the_start_nodes(g: nx.Graph, sim: Simulator) -> None:
    seen = _feasible_from_starts(g, sim)
    for frame in ("GHL2", "GHR2", "GHL3", "GHR3", "EDL3", "EDR3", "EDSZ", "GHLZ", "GHRZ", "GHSZ"):
        assert seen[frame] > 0, frame


def test_stretches_with_many_doors_on_one_side_and_few_on_the_other(g: nx.Graph, sim: Simulator) -> None:
    lopsided = 0
    for n in hall_nodes(g):
        for h in AXES:
            walk = sim.walk(Pose(n, h))
            if walk is None:
                continue
            sides = Counter(d.side for wn in walk.nodes for d in wn.doors)
            if max(sides["L"], sides["R"]) >= 6 and min(sides["L"], sides["R"]) <= 2:
                lopsided += 1
    assert lopsided >= 4


def test_every_room_can_be_entered(g: nx.Graph, sim: Simulator) -> None:
    entered = set()
    for n in hall_nodes(g):
        for h in range(0, 360, 30):
            for frame, pose in sim.successors(Pose(n, h)).items():
                if frame.action == "E":
                    entered.add(pose.node)
    assert entered == set(room_nodes(g))


def test_a_two_frame_route_from_a_start_node(g: nx.Graph, sim: Simulator) -> None:
    result = sim.follow(Pose("J2", 0), [Frame.parse("GHL2"), Frame.parse("EDR2")])
    assert result.ok and g.nodes[result.destination]["kind"] == "room"
