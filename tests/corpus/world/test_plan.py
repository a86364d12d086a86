"""The floor-plan text format: the bundled floor and generated floors round-trip, every problem has its line."""

from __future__ import annotations

import math
import random

import networkx as nx
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wayframe.corpus.world.floor import default_map, validate_map
from wayframe.corpus.world.plan import parse_plan, plan_text
from wayframe.corpus.world.simulator import Simulator
from wayframe.schema.errors import ValidationError
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose


def assert_same_map(g: nx.Graph, h: nx.Graph, tol: float = 2e-3) -> None:
    assert set(g.nodes) == set(h.nodes)
    assert {frozenset(e) for e in g.edges} == {frozenset(e) for e in h.edges}
    for u, v, kind in g.edges(data="kind"):
        assert h.edges[u, v]["kind"] == kind, (u, v)
    for n, d in g.nodes(data=True):
        e = h.nodes[n]
        assert (e["kind"], e["label"], e["area"]) == (d["kind"], d["label"], d["area"]), n
        assert math.dist((d["x"], d["y"]), (e["x"], e["y"])) <= tol, n
    assert h.graph == g.graph


def test_bundled_floor_round_trips_through_a_plan() -> None:
    g = default_map()
    text = plan_text(g)
    h = parse_plan(text, "default.plan")
    assert_same_map(g, h)
    assert plan_text(h) == text  # writing is stable
    # short: one line per point, hall and door side, not per door
    assert len(text.splitlines()) < g.number_of_nodes() / 2
    assert "hall J7 J15" in text and "left 101..103" in text


def _random_floor(seed: int) -> nx.Graph:
    """A connected floor: halls grown from a point at assorted angles, doors on both sides at
    random places, rooms at assorted offsets and angles, some at hall ends, some with two doors,
    ids and labels not following the D/R naming, areas mixed."""
    rng = random.Random(seed)
    g = nx.Graph(name=f"gen{seed}")
    areas = ["N", "S", "wing-3"][: rng.randint(1, 3)]
    points = [(0.0, 0.0)]
    g.add_node("P0", kind="junction", x=0.0, y=0.0, label="", area=rng.choice(areas))
    segs: list[tuple[str, str]] = []
    for i in range(1, rng.randint(2, 7)):
        base = rng.randrange(len(points))
        for _ in range(20):
            heading = rng.choice([0, 30, 45, 60, 90, 120, 135, 180, 200, 270, 300, 333])
            length = rng.choice([8.0, 12.5, 17.0, 24.0])
            bx, by = points[base]
            p = (
                round(bx + length * math.cos(math.radians(heading)), 3),
                round(by + length * math.sin(math.radians(heading)), 3),
            )
            if all(math.dist(p, q) > 4 for q in points):
                break
        else:
            continue
        points.append(p)
        g.add_node(f"P{i}", kind="junction", x=p[0], y=p[1], label="", area=rng.choice(areas))
        segs.append((f"P{base}", f"P{i}"))
    labels = iter(rng.sample(range(1, 999), 400))
    rooms: list[str] = []
    for a, b in segs:
        ax, ay, bx, by = g.nodes[a]["x"], g.nodes[a]["y"], g.nodes[b]["x"], g.nodes[b]["y"]
        length = math.hypot(bx - ax, by - ay)
        ts = sorted(rng.sample([k * 1.25 for k in range(1, int(length / 1.25))], rng.randint(0, 4)))
        prev = a
        for t in ts:
            ux, uy = (bx - ax) / length, (by - ay) / length
            x, y = round(ax + ux * t, 3), round(ay + uy * t, 3)
            label = str(next(labels))
            door = rng.choice([f"D{label}", f"door{label}", f"x{len(g)}"])
            g.add_node(door, kind="door", x=x, y=y, label="", area=rng.choice(areas))
            g.add_edge(prev, door, kind="hall")
            prev = door
            if rooms and rng.random() < 0.1:  # a second door into an earlier room
                g.add_edge(door, rng.choice(rooms), kind="doorway")
                continue
            side = rng.choice([1, -1])
            off = rng.choice([2.5, 2.5, 3.0, 1.75])
            turn = rng.choice([90, 90, 70, 110])
            h = math.atan2(uy, ux) + side * math.radians(turn)
            room = rng.choice([f"R{label}", f"room-{label}"])
            g.add_node(
                room,
                kind="room",
                x=round(x + off * math.cos(h), 3),
                y=round(y + off * math.sin(h), 3),
                label=label,
                area=rng.choice(areas),
            )
            g.add_edge(door, room, kind="doorway")
            rooms.append(room)
        g.add_edge(prev, b, kind="hall")
    for n in list(g.nodes):  # hall ends: a dead end, or a door with its room straight on
        if g.nodes[n]["kind"] == "junction" and g.degree(n) == 1:
            if rng.random() < 0.5:
                g.nodes[n]["kind"] = "end"
            else:
                (m,) = g[n]
                dx, dy = g.nodes[n]["x"] - g.nodes[m]["x"], g.nodes[n]["y"] - g.nodes[m]["y"]
                d = math.hypot(dx, dy)
                label = str(next(labels))
                g.nodes[n]["kind"] = "door"
                g.add_node(
                    f"R{label}",
                    kind="room",
                    x=round(g.nodes[n]["x"] + 2.5 * dx / d, 3),
                    y=round(g.nodes[n]["y"] + 2.5 * dy / d, 3),
                    label=label,
                    area=rng.choice(areas),
                )
                g.add_edge(n, f"R{label}", kind="doorway")
    if rng.random() < 0.5:
        g.graph["start_nodes"] = [n for n in g if g.nodes[n]["kind"] != "room"][:3]
    return g


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(st.integers(0, 10**6))
def test_generated_floors_round_trip(seed: int) -> None:
    g = _random_floor(seed)
    if validate_map(g):  # rooms of random floors may land on one another: not a map
        return
    text = plan_text(g)
    assert_same_map(g, parse_plan(text, "gen.plan"))


def test_generated_floors_are_mostly_valid() -> None:
    """The property above is not vacuous: most generated floors are maps, with varied features."""
    floors = [_random_floor(s) for s in range(60)]
    valid = [g for g in floors if not validate_map(g)]
    assert len(valid) >= 40
    assert any("{" in plan_text(g) for g in valid)  # options (ids, areas, room positions) exercised
    assert any("again" in plan_text(g) for g in valid)


EXAMPLE = """\
# a small floor
map tiny
spacing 4
starts W J
area west
point W 0 0
point J from W 20 east      # 20 m east of W
point N from J 12 60        # a hall at 60 degrees
point S from J 10 south
hall W J
  left 101..103             # at 4, 8, 12 m
  right @6 150 152{door side-door, area east}
  start 100                 # room 100 beyond W
area east
hall J N
  left @3 "Lab 7"
  end 201
hall J S
  right 202 @8 203 @9.5 203{door D203b, again}   # two doors into room 203
"""


def test_a_written_plan_builds_the_floor_it_says() -> None:
    g = parse_plan(EXAMPLE, "tiny.plan")
    assert g.graph == {"name": "tiny", "start_nodes": ["W", "J"]}
    assert g.nodes["W"]["kind"] == "door" and g.nodes["N"]["kind"] == "door" and g.nodes["S"]["kind"] == "end"
    assert (g.nodes["D102"]["x"], g.nodes["D102"]["y"]) == (8.0, 0.0)
    assert (g.nodes["R102"]["x"], g.nodes["R102"]["y"]) == (8.0, 2.5)
    assert (g.nodes["side-door"]["x"], g.nodes["R152"]["y"]) == (10.0, -2.5)
    assert g.nodes["R152"]["area"] == "east" and g.nodes["side-door"]["area"] == "west"
    assert g.nodes["RLab 7"]["label"] == "Lab 7" and g.nodes["RLab 7"]["area"] == "east"
    assert (g.nodes["R100"]["x"], g.nodes["R100"]["y"]) == (-2.5, 0.0)
    assert sorted(g["R203"]) == ["D203", "D203b"] and (g.nodes["D203b"]["x"], g.nodes["D203b"]["y"]) == (20.0, -9.5)
    sim = Simulator(g)
    assert sim.follow(Pose("J", 180.0), [Frame.parse("EDSZ")]).destination == "R100"
    assert sim.follow(Pose("W", 0.0), [Frame.parse("GHLZ"), Frame.parse("EDSZ")]).destination == "R201"


def test_every_problem_is_listed_with_its_line() -> None:
    text = "\n".join(
        [
            "map bad",  # 1
            "point A 0 0",  # 2
            "point B 20 0",  # 3
            "point B 3 3",  # 4: defined twice
            "point C from Q 10 east",  # 5: unknown base
            "point D 20 x",  # 6: syntax
            "hall A B",  # 7
            "  left 101..103 @30 104",  # 8: off the hall
            "  right 105{door Z, colour red}",  # 9: unknown option
            "middle 5",  # 10: unknown statement
            "hall A Z",  # 11: unknown point
            "starts A Nope",  # 12: unknown start
        ]
    )
    with pytest.raises(ValidationError) as err:
        parse_plan(text, "bad.plan")
    lines = [p.where for p in err.value.problems]
    assert lines == [f"bad.plan:{n}" for n in (4, 5, 6, 8, 9, 10, 11, 12)]
    messages = [p.message for p in err.value.problems]
    assert "already defined at line 3" in messages[0]
    assert "expected a number, found 'x' (column 12)" in messages[2]
    assert "104 at 30 m is off the 20 m hall A-B" in messages[3]
    assert "found 'colour'" in messages[4]


def test_map_problems_point_at_the_lines_that_made_them() -> None:
    text = "point A 0 0\npoint B 20 0 door\npoint C 40 0\npoint E 40 0\nhall A B\n  left 101\nhall B C\n"
    with pytest.raises(ValidationError) as err:
        parse_plan(text, "p.plan")
    found = {(p.where, p.message) for p in err.value.problems}
    assert ("p.plan:2", "node 'B': door without a doorway edge to a room") in found
    assert ("p.plan:3", "nodes C, E: share the position (40, 0)") in found
    assert any(w == "p.plan:4" and "disconnected" in m for w, m in found)


def test_a_door_into_a_room_with_a_door_needs_again() -> None:
    base = "point A 0 0\npoint B 20 0\nhall A B\n  left 101 102\n  right 101{door D9}\n"
    with pytest.raises(ValidationError, match=r"p.plan:5: room '101' already has a door at line 4"):
        parse_plan(base, "p.plan")
    g = parse_plan(base.replace("101{door D9}", "101{door D9, again}"), "p.plan")
    assert sorted(g["R101"]) == ["D101", "D9"]


def test_the_example_in_the_docs_builds_what_the_docs_say() -> None:
    from collections import Counter
    from pathlib import Path

    page = (Path(__file__).parents[3] / "docs" / "maps.md").read_text()
    block = page.split("### A complete example")[1].split("```text")[1].split("```")[0]
    g = parse_plan(block, "tiny.plan")
    assert g.number_of_nodes() == 23
    assert Counter(k for _, k in g.nodes(data="kind")) == {"door": 11, "room": 10, "junction": 1, "end": 1}
    sim = Simulator(g)
    assert sim.follow(Pose("J", 180.0), [Frame.parse("EDSZ")]).destination == "R100"
    assert sim.follow(Pose("W", 0.0), [Frame.parse("GHLZ"), Frame.parse("EDSZ")]).destination == "R201"
    assert sim.follow(Pose("W", 0.0), [Frame.parse("GHRZ"), Frame.parse("EDR2")]).destination == "R203"
