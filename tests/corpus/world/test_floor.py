"""wayframe.corpus.world.floor: graph convention queries, validation of every problem kind, JSON and Parquet IO."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

import networkx as nx
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from wayframe.corpus.world.floor import (
    default_map,
    hall_nodes,
    load_map,
    map_to_json,
    room_by_label,
    room_nodes,
    save_map,
    validate_map,
)
from wayframe.schema.errors import ValidationError, WayframeError


def tiny() -> nx.Graph:
    """J0 --- D1 --- E2 along y = 0; room 101 north of D1."""
    g = nx.Graph(name="tiny")
    g.add_node("J0", kind="junction", x=0.0, y=0.0, label="", area="A")
    g.add_node("D1", kind="door", x=3.0, y=0.0, label="", area="A")
    g.add_node("E2", kind="end", x=6.0, y=0.0, label="", area="B")
    g.add_node("R1", kind="room", x=3.0, y=2.5, label="101", area="A")
    g.add_edge("J0", "D1", kind="hall")
    g.add_edge("D1", "E2", kind="hall")
    g.add_edge("D1", "R1", kind="doorway")
    return g


def test_tiny_map_is_valid_and_queries_work() -> None:
    g = tiny()
    assert validate_map(g) == []
    assert room_nodes(g) == ["R1"]
    assert hall_nodes(g) == ["J0", "D1", "E2"]
    assert room_by_label(g, "101") == "R1"
    with pytest.raises(WayframeError, match="no room labelled '999'"):
        room_by_label(g, "999")


def _disconnected(g: nx.Graph) -> None:
    g.add_node("J8", kind="junction", x=20.0, y=0.0, label="", area="A")
    g.add_node("E9", kind="end", x=25.0, y=0.0, label="", area="A")
    g.add_edge("J8", "E9", kind="hall")


def _second_doorway(g: nx.Graph) -> None:
    g.add_node("R2", kind="room", x=3.0, y=-2.5, label="102", area="A")
    g.add_edge("D1", "R2", kind="doorway")


def _room_off_hall(g: nx.Graph) -> None:
    g.add_node("R3", kind="room", x=6.0, y=2.5, label="103", area="B")
    g.add_edge("E2", "R3", kind="hall")


def _set(node: str, **attrs: object) -> Callable[[nx.Graph], None]:
    def mutate(g: nx.Graph) -> None:
        g.nodes[node].update(attrs)

    return mutate


def _drop(node: str, attr: str) -> Callable[[nx.Graph], None]:
    def mutate(g: nx.Graph) -> None:
        del g.nodes[node][attr]

    return mutate


def _edge_kind(u: str, v: str, kind: str) -> Callable[[nx.Graph], None]:
    def mutate(g: nx.Graph) -> None:
        g.edges[u, v]["kind"] = kind

    return mutate


def _doorway_between_halls(g: nx.Graph) -> None:
    g.edges["J0", "D1"]["kind"] = "doorway"


CASES = {
    "disconnected": (_disconnected, "nodes E9, J8", "disconnected from the rest of the map (2 node(s))"),
    "door without doorway": (lambda g: g.remove_edge("D1", "R1"), "node 'D1'", "door without a doorway edge"),
    "door with two doorways": (_second_doorway, "node 'D1'", "door with 2 doorway edges"),
    "room not off a door": (_room_off_hall, "edge 'E2'-'R3'", "hall edge touches room 'R3'"),
    "room without doorway": (_room_off_hall, "node 'R3'", "room not hanging off a door"),
    "duplicate position": (_set("E2", x=3.0, y=2.5), "nodes E2, R1", "share the position (3, 2.5)"),
    "missing coordinate": (_drop("E2", "y"), "node 'E2'", "missing coordinate 'y'"),
    "non-numeric coordinate": (_set("J0", x="west"), "node 'J0'", "coordinate 'x' is not a finite number: 'west'"),
    "nan coordinate": (_set("J0", x=float("nan")), "node 'J0'", "coordinate 'x' is not a finite number"),
    "unknown kind": (_set("E2", kind="stairs"), "node 'E2'", "unknown kind 'stairs'"),
    "missing kind": (_drop("E2", "kind"), "node 'E2'", "missing field 'kind'"),
    "unknown edge kind": (_edge_kind("J0", "D1", "ramp"), "edge 'J0'-'D1'", "unknown edge kind 'ramp'"),
    "hall edge to a room": (_edge_kind("D1", "R1", "hall"), "edge 'D1'-'R1'", "hall edge touches room 'R1'"),
    "doorway not door-room": (
        _doorway_between_halls,
        "edge 'J0'-'D1'",
        "doorway edge must join a door and a room, not junction and door",
    ),
    "room without label": (_set("R1", label=""), "node 'R1'", "room without a label"),
    "missing area": (_drop("D1", "area"), "node 'D1'", "missing field 'area'"),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_validation_reports_each_problem_kind(case: str) -> None:
    mutate, where, message = CASES[case]
    g = tiny()
    mutate(g)
    problems = validate_map(g, "m.json")
    assert any(p.where == f"m.json: {where}" and message in p.message for p in problems), problems


def test_validation_reports_every_problem_at_once() -> None:
    g = tiny()
    for case in ("disconnected", "door with two doorways", "missing coordinate", "unknown kind", "room without label"):
        CASES[case][0](g)
    messages = " | ".join(str(p) for p in validate_map(g))
    for case in ("disconnected", "door with two doorways", "missing coordinate", "unknown kind", "room without label"):
        assert CASES[case][2] in messages


def test_json_round_trip_is_exact_and_stable(tmp_path: Path) -> None:
    g = tiny()
    g.graph["start_nodes"] = ["J0"]
    path = save_map(g, tmp_path / "tiny.json")
    back = load_map(path)
    assert nx.utils.graphs_equal(g, back)
    assert back.graph == {"name": "tiny", "start_nodes": ["J0"]}
    assert dict(back.nodes["R1"]) == dict(g.nodes["R1"])
    assert map_to_json(back) == path.read_text(encoding="utf-8")
    data = json.loads(path.read_text(encoding="utf-8"))
    assert set(data) == {"directed", "multigraph", "graph", "nodes", "edges"}
    assert data["nodes"][0] == {"id": "J0", "kind": "junction", "x": 0.0, "y": 0.0, "label": "", "area": "A"}


def test_json_reads_integer_coordinates_and_older_links_key(tmp_path: Path) -> None:
    path = tmp_path / "old.json"
    data = json.loads(map_to_json(tiny()))
    data["links"] = data.pop("edges")
    data["nodes"][1]["x"] = 3
    path.write_text(json.dumps(data), encoding="utf-8")
    g = load_map(path)
    assert g.nodes["D1"]["x"] == 3.0 and isinstance(g.nodes["D1"]["x"], float)
    assert g.number_of_edges() == 3


def test_parquet_round_trip_is_exact(tmp_path: Path) -> None:
    g = default_map()
    folder = save_map(g, tmp_path / "floor")
    assert sorted(p.name for p in folder.iterdir()) == ["edges.parquet", "nodes.parquet"]
    back = load_map(folder)
    assert nx.utils.graphs_equal(g, back)
    assert back.graph == g.graph
    assert list(back.nodes) == list(g.nodes)
    # saving again replaces the folder in place
    save_map(back, folder)
    assert nx.utils.graphs_equal(g, load_map(folder))


@pytest.mark.parametrize(
    "text, expected",
    [
        ('{"nodes": [\n  {"id": "a"},\n  oops\n]}', "bad JSON at line 3, column 3"),
        ("[1, 2]", "expected a JSON object with 'nodes' and 'edges', got list"),
        ('{"edges": []}', "missing field 'nodes'"),
        ('{"nodes": {}, "edges": []}', "field 'nodes' must be a list, got dict"),
        ('{"directed": true, "nodes": [], "edges": []}', "'directed' is true"),
    ],
)
def test_malformed_json_gives_one_line_naming_the_file(tmp_path: Path, text: str, expected: str) -> None:
    path = tmp_path / "broken.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(WayframeError) as info:
        load_map(path)
    message = str(info.value)
    assert expected in message and str(path) in message and "\n" not in message


def test_structural_problems_name_the_entry(tmp_path: Path) -> None:
    data = json.loads(map_to_json(tiny()))
    del data["nodes"][2]["id"]
    data["nodes"].append({"id": "J0", "kind": "junction", "x": 9.0, "y": 9.0, "label": "", "area": "A"})
    data["edges"].append({"source": "J0", "target": "NOPE", "kind": "hall"})
    path = tmp_path / "m.json"
    path.write_text(json.dumps(data), encoding="utf-8")
    with pytest.raises(ValidationError) as info:
        load_map(path)
    problems = [str(p) for p in info.value.problems]
    assert f"{path}: nodes[2]: missing field 'id'" in problems
    assert any("nodes[4]" in p and "duplicate node id 'J0'" in p for p in problems)
    assert any("edges[3]" in p and "unknown node 'NOPE'" in p for p in problems)


def test_invalid_map_refused_on_load_unless_asked(tmp_path: Path) -> None:
    g = tiny()
    g.remove_edge("D1", "R1")
    path = tmp_path / "bad.json"
    path.write_text(map_to_json(g), encoding="utf-8")
    with pytest.raises(ValidationError) as info:
        load_map(path)
    assert len(info.value.problems) >= 3  # door without doorway, room without doorway, disconnected room
    assert "invalid map" in str(info.value) and str(path) in str(info.value)
    assert load_map(path, validate=False).number_of_nodes() == 4


def test_save_refuses_invalid_map_and_keeps_old_file(tmp_path: Path) -> None:
    path = save_map(tiny(), tmp_path / "m.json")
    before = path.read_bytes()
    g = tiny()
    g.nodes["E2"]["x"] = "far"
    with pytest.raises(ValidationError):
        save_map(g, path)
    with pytest.raises(ValidationError):
        save_map(g, tmp_path / "folder")
    assert path.read_bytes() == before
    assert not (tmp_path / "folder").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.json"]


def test_parquet_without_version_is_refused_naming_the_file(tmp_path: Path) -> None:
    folder = save_map(tiny(), tmp_path / "m")
    nodes = pq.read_table(folder / "nodes.parquet")
    pq.write_table(nodes.replace_schema_metadata(None), folder / "nodes.parquet")
    with pytest.raises(WayframeError) as info:
        load_map(folder)
    assert "nodes.parquet" in str(info.value) and "schema_version" in str(info.value)


def test_parquet_folder_missing_a_file(tmp_path: Path) -> None:
    folder = save_map(tiny(), tmp_path / "m")
    (folder / "edges.parquet").unlink()
    with pytest.raises(WayframeError, match="edges.parquet is missing"):
        load_map(folder)


def test_parquet_null_coordinate_is_reported_by_row(tmp_path: Path) -> None:
    folder = save_map(tiny(), tmp_path / "m")
    table = pq.read_table(folder / "nodes.parquet")
    xs = table.column("x").to_pylist()
    xs[1] = None
    loose = pa.schema([f.with_nullable(True) for f in table.schema], metadata=table.schema.metadata)
    pq.write_table(
        table.set_column(table.schema.get_field_index("x"), "x", pa.array(xs)).cast(loose), folder / "nodes.parquet"
    )
    with pytest.raises(ValidationError) as info:
        load_map(folder)
    assert any("node 'D1'" in str(p) and "missing coordinate 'x'" in str(p) for p in info.value.problems)


def test_save_refuses_to_replace_a_folder_with_other_files(tmp_path: Path) -> None:
    (tmp_path / "m").mkdir()
    (tmp_path / "m" / "notes.txt").write_text("keep me")
    with pytest.raises(WayframeError, match="holds other files"):
        save_map(tiny(), tmp_path / "m")
    assert (tmp_path / "m" / "notes.txt").read_text() == "keep me"


def test_missing_path(tmp_path: Path) -> None:
    with pytest.raises(WayframeError, match="no such map file or folder"):
        load_map(tmp_path / "nothing.json")


def test_default_map_is_cached_and_frozen() -> None:
    g = default_map()
    assert g is default_map()
    assert g.graph["name"] == "default"
    with pytest.raises(nx.NetworkXError):
        g.add_node("X")
