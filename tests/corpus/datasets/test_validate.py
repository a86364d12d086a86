import json
from datetime import UTC, datetime
from pathlib import Path

import networkx as nx
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from tests.helpers.datasets import seg
from wayframe.corpus.datasets.dataset import Annotation, Dataset, Instruction, save_dataset
from wayframe.corpus.datasets.tokenizer import Token
from wayframe.corpus.datasets.validate import follow_problems, validate_dataset, validate_path
from wayframe.corpus.world.floor import map_to_json
from wayframe.schema.pose import Pose

T0 = datetime(2026, 3, 1, 9, 0, tzinfo=UTC)


def hall_map() -> nx.Graph:
    """J0 -- D1 -- D2 -- E1 along x, rooms 101/102 to the north (left heading east), then a T at E1."""
    g = nx.Graph(name="hall")
    for node, kind, x, y, label in [
        ("J0", "end", 0, 0, ""),
        ("D1", "door", 2, 0, ""),
        ("D2", "door", 4, 0, ""),
        ("E1", "junction", 8, 0, ""),
        ("N1", "end", 8, 4, ""),
        ("S1", "end", 8, -4, ""),
        ("R1", "room", 2, 2, "101"),
        ("R2", "room", 4, 2, "102"),
    ]:
        g.add_node(node, kind=kind, x=float(x), y=float(y), label=label, area="A")
    for u, v in [("J0", "D1"), ("D1", "D2"), ("D2", "E1"), ("E1", "N1"), ("E1", "S1")]:
        g.add_edge(u, v, kind="hall")
    for u, v in [("D1", "R1"), ("D2", "R2")]:
        g.add_edge(u, v, kind="doorway")
    return g


def inst(iid: str, text: str, goal: str | None, start: str = "J0") -> Instruction:
    return Instruction.from_text(
        iid, text, giver="g", route="r", map_id="hall", start=Pose(start, 0), goal=goal, area="A"
    )


def dataset() -> Dataset:
    return Dataset(
        (inst("i1", "second door on the left", "R2"), inst("i2", "turn left at the end", "E1")),
        (
            Annotation("i1", "ann", (seg(0, 5, "EDL2"),), T0, True),
            Annotation("i2", "ann", (seg(0, 5, "GHLZ"),), T0, True),
        ),
        {"hall": hall_map()},
    )


def test_clean_dataset_has_no_problems(tmp_path: Path) -> None:
    ds = dataset()
    assert validate_dataset(ds) == []
    save_dataset(ds, tmp_path / "ds")
    assert validate_path(tmp_path / "ds") == []
    assert validate_path(tmp_path / "ds" / "instructions.parquet") == []
    assert validate_path(tmp_path / "ds" / "annotations.parquet") == []
    assert validate_path(tmp_path / "ds" / "maps" / "hall.json") == []


def test_every_non_followable_gold_is_reported() -> None:
    ds = Dataset(
        (
            inst("i1", "second door on the left", "R2"),
            inst("i2", "turn left at the end", "N1"),
            inst("i3", "the third door on the left", "R2"),
            inst("i4", "go", None),
        ),
        (
            Annotation("i1", "ann", (seg(0, 5, "EDL1"),), T0, True),  # reaches another room
            Annotation("i1", "bob", (seg(0, 5, "EDL3"),), T0, False),  # not gold: not checked
            Annotation("i2", "ann", (seg(0, 5, "GHRZ"),), T0, True),  # stops at the T, not at the hall's end
            Annotation("i3", "ann", (seg(0, 6, "EDL3"),), T0, True),  # infeasible
            Annotation("i4", "ann", (seg(0, 1, "GHLZ"),), T0, True),  # no goal to check against
        ),
        {"hall": hall_map()},
    )
    problems = [str(p) for p in follow_problems(ds, "a.parquet")]
    assert len(problems) == 4
    assert problems[0] == (
        "a.parquet row 0 (instruction i1), field segments: gold frames EDL1 from J0@0 reach R1 (room 101), not the goal R2 (room 102)"
    )
    assert (
        problems[1]
        == "a.parquet row 2 (instruction i2), field segments: gold frames GHRZ from J0@0 reach E1, not the goal N1"
    )
    assert problems[2].startswith(
        "a.parquet row 3 (instruction i3), field segments: gold frames EDL3 are not follow-able: frame 1 (EDL3) from J0@0"
    )
    assert (
        problems[3]
        == "a.parquet row 4 (instruction i4), field segments: gold annotation, but the instruction has no goal to verify it against"
    )
    assert validate_dataset(ds, follow=False) == []


def test_references_to_map_are_checked() -> None:
    bad = Dataset(
        (
            inst("i1", "go", "R9", start="R1"),
            inst("i2", "go", None, start="Q"),
            Instruction.from_text(
                "i3", "go", giver="g", route="r", map_id="other", start=Pose("J0", 0), goal=None, area="A"
            ),
        ),
        (),
        {"hall": hall_map()},
    )
    problems = [str(p) for p in validate_dataset(bad, "ds")]
    assert problems == [
        "ds/instructions.parquet row 0 (id i1), field start_node: 'R1' is a room node; a start pose stands on a hallway",
        "ds/instructions.parquet row 0 (id i1), field goal: no node 'R9' in map 'hall'",
        "ds/instructions.parquet row 1 (id i2), field start_node: no node 'Q' in map 'hall'",
        "ds/instructions.parquet row 2 (id i3), field map_id: map 'other' is not in ds/maps",
    ]


def test_in_memory_rows_are_checked_like_stored_ones() -> None:
    broken = Instruction(
        "i1", "go left", (Token("go", 0, 2), Token("lift", 3, 7)), "g", "r", "hall", Pose("J0", 0), None, "A"
    )
    ds = Dataset(
        (broken, inst("i1", "again", None)),
        (Annotation("i1", "ann", (seg(0, 9, "EDL1"),), T0, False),),
        {"hall": hall_map()},
    )
    problems = [str(p) for p in validate_dataset(ds)]
    assert problems == [
        "instructions row 1 (id i1), field id: duplicate id (first at row 0)",
        "instructions row 0 (id i1), field tokens: token 1 offsets 3..7 do not match the text ('left' != 'lift')",
        "annotations row 0 (instruction i1), field segments[0]: tokens 0..9 run past the instruction's 1 tokens",
    ]


def test_folder_with_problems_in_every_file(tmp_path: Path) -> None:
    folder = tmp_path / "ds"
    save_dataset(dataset(), folder)
    # instructions: a token that does not match the text
    table = pq.read_table(folder / "instructions.parquet")
    tokens = table.column("tokens").to_pylist()
    tokens[1][0] = "trun"
    table = table.set_column(table.schema.get_field_index("tokens"), "tokens", pa.array(tokens, pa.list_(pa.string())))
    pq.write_table(table, folder / "instructions.parquet")
    # annotations: an invalid frame and a reference to a missing instruction
    table = pq.read_table(folder / "annotations.parquet")
    segs = table.column("segments").to_pylist()
    segs[0][0]["frame"] = "EDS1"
    ids = table.column("instruction_id").to_pylist()
    ids[1] = "i9"
    table = table.set_column(0, table.schema.field(0), pa.array(ids, pa.string()))
    table = table.set_column(2, table.schema.field(2), pa.array(segs, table.schema.field(2).type))
    pq.write_table(table, folder / "annotations.parquet")
    # map: a door without its room
    g = hall_map()
    g.remove_node("R2")
    (folder / "maps" / "hall.json").write_text(map_to_json(g))
    problems = [str(p) for p in validate_path(folder)]
    assert (
        f"{folder}/instructions.parquet row 1 (id i2), field tokens: token 0 offsets 0..4 do not match the text ('turn' != 'trun')"
        in problems
    )
    assert (
        f"{folder}/annotations.parquet row 0 (instruction i1), field segments[0].frame: 'EDS1' is not a valid frame"
        in problems
    )
    assert (
        f"{folder}/annotations.parquet row 1 (instruction i9), field instruction_id: no instruction with id 'i9'"
        in problems
    )
    assert any(p.startswith(f"{folder}/maps/hall.json") and "D2" in p for p in problems)
    assert len(problems) >= 4
    # single files report the same problems on their own
    single = [str(p) for p in validate_path(folder / "annotations.parquet")]
    assert len(single) == 2 and all("annotations.parquet row" in p for p in single)


def test_paths_that_are_not_wayframe_data(tmp_path: Path) -> None:
    assert [p.message for p in validate_path(tmp_path / "absent")] == ["no such file or folder"]
    (tmp_path / "notes.txt").write_text("x")
    assert "not a dataset folder" in validate_path(tmp_path / "notes.txt")[0].message
    assert "not a dataset folder" in validate_path(tmp_path)[0].message
    (tmp_path / "m.json").write_text(json.dumps({"nodes": [{"id": "a"}], "edges": []}))
    assert validate_path(tmp_path / "m.json")  # a map without kinds or coordinates has problems
    pq.write_table(pa.table({"a": [1]}), tmp_path / "t.parquet")
    assert "no wayframe.schema" in validate_path(tmp_path / "t.parquet")[0].message


@pytest.mark.parametrize("frame, ok", [("EDL2", True), ("EDLZ", True), ("EDL1", False), ("GHRZ", False)])
def test_followability_of_single_gold(frame: str, ok: bool) -> None:
    ds = Dataset(
        (inst("i1", "second door on the left", "R2"),),
        (Annotation("i1", "a", (seg(0, 5, frame),), T0, True),),
        {"hall": hall_map()},
    )
    assert (follow_problems(ds) == []) is ok


def test_row_problems_and_follow_problems_are_reported_together(tmp_path: Path) -> None:
    folder = tmp_path / "ds"
    ds = Dataset(
        (
            inst("i1", "second door on the left", "R2"),
            inst("i2", "turn left at the end", "E1"),
            inst("i3", "first door on the left", "R1"),
        ),
        (
            Annotation("i1", "ann", (seg(0, 5, "EDL2"),), T0, True),
            Annotation("i2", "ann", (seg(0, 5, "GHLZ"),), T0, True),
            Annotation("i3", "ann", (seg(0, 5, "EDL2"),), T0, True),
        ),
        {"hall": hall_map()},
    )
    save_dataset(ds, folder, verify=False)  # i3's gold reaches room 102, not 101
    table = pq.read_table(folder / "annotations.parquet")
    segs = table.column("segments").to_pylist()
    segs[0][0]["end"] = 99  # row 0: past the end of i1's tokens
    table = table.set_column(2, table.schema.field(2), pa.array(segs, table.schema.field(2).type))
    pq.write_table(table, folder / "annotations.parquet")
    problems = [str(p) for p in validate_path(folder)]
    assert problems == [
        f"{folder}/annotations.parquet row 0 (instruction i1), field segments[0]: tokens 0..99 run past the instruction's 5 tokens",
        f"{folder}/annotations.parquet row 2 (instruction i3), field segments: gold frames EDL2 from J0@0 reach R2 (room 102), not the goal R1 (room 101)",
    ]


def test_map_folder_tables_are_checked_on_their_own(tmp_path: Path) -> None:
    from wayframe.corpus.world.floor import save_map

    save_map(hall_map(), tmp_path / "hall")
    assert validate_path(tmp_path / "hall") == []
    assert validate_path(tmp_path / "hall" / "nodes.parquet") == []
    edges = pq.read_table(tmp_path / "hall" / "edges.parquet")
    targets = edges.column("target").to_pylist()
    targets[0] = "ZZ"
    edges = edges.set_column(edges.schema.get_field_index("target"), edges.schema.field("target"), pa.array(targets))
    pq.write_table(edges, tmp_path / "hall" / "edges.parquet")
    problems = [str(p) for p in validate_path(tmp_path / "hall" / "edges.parquet")]
    assert problems == [f"{tmp_path}/hall/edges.parquet row 0, field target: no node 'ZZ' in map 'hall'"]
