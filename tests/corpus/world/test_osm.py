"""OpenStreetMap indoor GeoJSON: the hand-written example floor imports, simulates, and bad data is reported."""

from __future__ import annotations

import json
import math
from pathlib import Path

import networkx as nx
import pytest

from wayframe.corpus.world.osm import levels_of, read_osm
from wayframe.corpus.world.simulator import Simulator
from wayframe.schema.errors import ValidationError, WayframeError
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose

EXAMPLE = Path(__file__).parents[3] / "corpus" / "data" / "examples" / "osm_floor.geojson"


@pytest.fixture(scope="module")
def floor() -> nx.Graph:
    return read_osm(EXAMPLE, level="1").graph


def _west_end(g: nx.Graph) -> str:
    return min((n for n, k in g.nodes(data="kind") if k == "end"), key=lambda n: g.nodes[n]["x"])


def test_example_floor_imports(floor: nx.Graph) -> None:
    rooms = sorted(d["label"] for _, d in floor.nodes(data=True) if d["kind"] == "room")
    assert rooms == ["101", "102", "103", "104", "105", "106", "107"]  # 108 has no door, 001 is on level 0
    assert {d["area"] for _, d in floor.nodes(data=True)} == {"West", "East"}
    assert floor.nodes["R101"]["area"] == "West" and floor.nodes["R107"]["area"] == "East"
    kinds = [k for _, k in floor.nodes(data="kind")]
    assert kinds.count("junction") == 2 and kinds.count("end") == 2  # T at x=20, corner at x=40; two dead ends
    # the projection keeps distances: the main corridor is 40 m from its west end to the corner
    west = floor.nodes[_west_end(floor)]
    corner = max((n for n, k in floor.nodes(data="kind") if k == "junction"), key=lambda n: floor.nodes[n]["x"])
    assert math.dist((west["x"], west["y"]), (floor.nodes[corner]["x"], floor.nodes[corner]["y"])) == pytest.approx(
        40.0, abs=0.01
    )
    # a door on a room wall 1.5 m off the corridor way is snapped onto the way
    assert floor.nodes["D101"]["y"] == pytest.approx(west["y"], abs=0.002)


def test_example_floor_simulates(floor: nx.Graph) -> None:
    sim = Simulator(floor)
    start = Pose(_west_end(floor), 0.0)

    def goes(frames: str) -> str | None:
        result = sim.follow(start, [Frame.parse(f) for f in frames.split()])
        return floor.nodes[result.destination]["label"] if result.ok else None

    assert goes("EDL2") == "102"
    assert goes("EDR1") == "103"
    assert goes("GHL1 EDR1") == "105"
    assert goes("GHL1 EDSZ") == "106"  # the corridor ends in room 106's door
    assert goes("EDRZ") == "104"
    # the diagonal way turns 37 degrees off the main corridor: not straight on, so a walk east ends at the corner
    corner = max((n for n, k in floor.nodes(data="kind") if k == "junction"), key=lambda n: floor.nodes[n]["x"])
    assert sim.follow(start, [Frame.parse("GHSZ")]).poses[-1].node == corner
    (diagonal,) = [n for n in floor[corner] if floor.nodes[n]["x"] > floor.nodes[corner]["x"]]
    a, b = floor.nodes[corner], floor.nodes[diagonal]
    heading = math.degrees(math.atan2(b["y"] - a["y"], b["x"] - a["x"]))
    assert heading == pytest.approx(36.87, abs=0.1)
    result = sim.follow(Pose(corner, heading), [Frame.parse("EDL1")])
    assert result.ok and floor.nodes[result.destination]["label"] == "107"


def test_ignored_features_are_counted() -> None:
    notes = read_osm(EXAMPLE, level="1").ignored
    text = "; ".join(notes)
    for expected in (
        "1 door=no points",
        "1 doors more than 3 m from every corridor",
        "1 rooms with no door on a corridor",
        "1 corridor areas",
        "2 features on another level",
    ):
        assert expected in text, text


def test_tags_nested_as_osmtogeojson_writes_them(tmp_path: Path, floor: nx.Graph) -> None:
    data = json.loads(EXAMPLE.read_text())
    for f in data["features"]:
        f["properties"] = {"id": f["id"], "tags": f["properties"]}
    path = tmp_path / "nested.geojson"
    path.write_text(json.dumps(data))
    g = read_osm(path, level="1", name="osm_floor").graph
    assert nx.utils.graphs_equal(g, floor)


def test_levels() -> None:
    assert levels_of("1") == {1.0}
    assert levels_of("0;1") == {0.0, 1.0}
    assert levels_of("-2--1") == {-2.0, -1.0}
    assert levels_of("0-2") == {0.0, 1.0, 2.0}
    with pytest.raises(WayframeError, match=r"several levels \(0, 1, 2\); choose one with --level"):
        read_osm(EXAMPLE)
    with pytest.raises(WayframeError, match="no corridor ways"):
        read_osm(EXAMPLE, level="0")
    with pytest.raises(WayframeError, match=r"no feature on level 7 \(levels: 0, 1, 2\)"):
        read_osm(EXAMPLE, level="7")


def test_problems_are_listed(tmp_path: Path) -> None:
    data = json.loads(EXAMPLE.read_text())
    for f in data["features"]:
        if f["properties"].get("ref") == "103":
            del f["properties"]["ref"]
        if f["properties"].get("ref") == "104":
            f["properties"]["ref"] = "102"
    path = tmp_path / "bad.geojson"
    path.write_text(json.dumps(data))
    with pytest.raises(ValidationError) as err:
        read_osm(path, level="1")
    messages = [str(p) for p in err.value.problems]
    assert any("features[6] (way/13): indoor=room without ref" in m for m in messages), messages
    assert sum("room ref '102' is used by 2 rooms" in m for m in messages) == 2
