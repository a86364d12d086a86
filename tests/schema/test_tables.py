import pyarrow as pa
import pytest

from wayframe.schema.tables import (
    ANNOTATIONS,
    INSTRUCTIONS,
    MAP_NODES,
    SCHEMA_KEY,
    TABLES,
    VERSION_KEY,
    schema_for,
    table_name_of,
    version_of,
)
from wayframe.schema.validate import (
    check_annotations,
    check_instructions,
    check_layout,
    check_map_edges,
    check_map_nodes,
)


def instructions(**overrides: list) -> pa.Table:
    cols = {
        "id": ["i1", "i2"],
        "text": ["go left", "enter"],
        "tokens": [["go", "left"], ["enter"]],
        "token_starts": [[0, 3], [0]],
        "token_ends": [[2, 7], [5]],
        "giver": ["g", "g"],
        "route": ["r", "r"],
        "map_id": ["m", "m"],
        "start_node": ["J1", "J1"],
        "start_heading": [0.0, 90.0],
        "goal": ["R1", None],
        "area": ["A", "A"],
    }
    cols.update(overrides)
    return pa.Table.from_pydict(cols, schema=pa.schema([f.with_nullable(True) for f in INSTRUCTIONS]))


def segs(*triples: tuple[int, int, str]) -> list[dict]:
    return [{"start": s, "end": e, "frame": f} for s, e, f in triples]


def annotations(rows: list[tuple]) -> pa.Table:
    names = ["instruction_id", "annotator", "segments", "created", "gold", "status", "note"]
    cols = {n: [r[k] for r in rows] for k, n in enumerate(names)}
    cols["created"] = [0] * len(rows)
    return pa.Table.from_pydict(cols, schema=pa.schema([f.with_nullable(True) for f in ANNOTATIONS]))


def test_every_schema_carries_name_and_version() -> None:
    for name in TABLES:
        s = schema_for(name)
        assert table_name_of(s) == name and version_of(s) == "1"
        assert s.metadata[SCHEMA_KEY] == name.encode() and s.metadata[VERSION_KEY] == b"1"
    assert INSTRUCTIONS.field("goal").nullable and not INSTRUCTIONS.field("id").nullable
    assert ANNOTATIONS.field("created").type == pa.timestamp("ms", tz="UTC")
    with pytest.raises(KeyError, match="unknown table"):
        schema_for("nope")


def test_layout_reports_every_problem() -> None:
    s = pa.schema([("map_id", pa.string()), ("id", pa.int64()), ("x", pa.float64())])
    problems = [str(p) for p in check_layout(s, "map_nodes", "n.parquet")]
    assert problems[0] == "n.parquet: no wayframe.schema_version in the Parquet metadata (not written by Wayframe?)"
    assert "n.parquet, field id: has type int64, expected string" in problems
    missing = {p.split(",")[1].split(":")[0].strip() for p in problems if "missing" in p}
    assert missing == {"field kind", "field y", "field label", "field area"}
    assert check_layout(schema_for("map_nodes"), "map_nodes", "n") == []
    assert check_layout(MAP_NODES, "map_nodes", "n")[0].message.startswith("no wayframe.schema_version")


def test_clean_tables_have_no_problems() -> None:
    assert check_instructions(instructions()) == []
    table = annotations([("i1", "ann", segs((0, 2, "GHL1")), None, True, "done", "")])
    assert check_annotations(table, token_counts={"i1": 2, "i2": 1}) == []


def test_instruction_rows_report_every_problem() -> None:
    table = instructions(
        id=["i1", "i1"],
        tokens=[["go", "lift"], ["enter", "x"]],
        token_ends=[[2, 7], [5]],
        start_heading=[float("nan"), 90.0],
        giver=[None, "g"],
    )
    problems = [str(p) for p in check_instructions(table, "instructions.parquet")]
    assert problems == [
        "instructions.parquet row 0 (id i1), field giver: is missing (null)",
        "instructions.parquet row 1 (id i1), field id: duplicate id (first at row 0)",
        "instructions.parquet row 0 (id i1), field tokens: token 1 offsets 3..7 do not match the text ('left' != 'lift')",
        "instructions.parquet row 1 (id i1), field tokens: 2 tokens but 1 token_starts and 1 token_ends",
        "instructions.parquet row 0 (id i1), field start_heading: nan is not a finite number of degrees",
    ]


def test_token_offsets_out_of_text_and_overlapping() -> None:
    table = instructions(
        text=["go left", "enter"], tokens=[["go", "o"], ["enter"]], token_starts=[[0, 1], [0]], token_ends=[[2, 2], [9]]
    )
    problems = [p.message for p in check_instructions(table)]
    assert problems == [
        "token 1 offsets 1..2 overlap or precede the token before",
        "token 0 offsets 0..9 are outside the text (length 5)",
    ]


def test_annotation_rows_report_every_problem() -> None:
    rows = [
        ("i1", "ann", segs((0, 1, "GHL1"), (1, 2, "EDS1")), None, True, "done", ""),  # bad frame
        ("i1", "ann", segs((0, 1, "GHL1")), None, False, "done", ""),  # duplicate (instruction, annotator)
        ("i1", "bob", segs((0, 1, "GHL1")), None, True, "done", ""),  # second gold
        ("i9", "ann", [], None, False, "done", ""),  # unknown instruction
        ("i2", "ann", segs((0, 3, "EDL1")), None, False, "", ""),  # past the end, empty status
        ("i1", "cat", segs((1, 2, "EDL1"), (0, 1, "EDL2")), None, False, "done", ""),  # unsorted
        ("i1", "dan", segs((0, 2, "EDL1"), (1, 2, "EDL2")), None, False, "done", ""),  # overlapping
        ("i1", "eve", segs((1, 1, "EDL1")), None, False, "done", ""),  # empty
    ]
    problems = [str(p) for p in check_annotations(annotations(rows), "annotations.parquet", {"i1": 2, "i2": 1})]
    assert problems == [
        "annotations.parquet row 0 (instruction i1), field segments[1].frame: 'EDS1' is not a valid frame",
        "annotations.parquet row 1 (instruction i1), field annotator: second annotation by 'ann' for this instruction (first at row 0)",
        "annotations.parquet row 2 (instruction i1), field gold: a second gold annotation for this instruction (first at row 0)",
        "annotations.parquet row 3 (instruction i9), field instruction_id: no instruction with id 'i9'",
        "annotations.parquet row 4 (instruction i2), field status: is empty (use one of 'done', 'flagged', 'skipped', 'suggested')",
        "annotations.parquet row 4 (instruction i2), field segments[0]: tokens 0..3 run past the instruction's 1 tokens",
        "annotations.parquet row 5 (instruction i1), field segments[1]: tokens 0..1 overlap or come before the previous segment (ending at 2)",
        "annotations.parquet row 6 (instruction i1), field segments[1]: tokens 1..2 overlap or come before the previous segment (ending at 2)",
        "annotations.parquet row 7 (instruction i1), field segments[0]: tokens 1..1 are empty or negative",
    ]


def test_null_values_in_annotations_are_reported() -> None:
    rows = [(None, "ann", [], None, False, "done", ""), ("i1", None, None, None, None, "done", "")]
    problems = [str(p) for p in check_annotations(annotations(rows), "a")]
    assert "a row 0, field instruction_id: is missing (null)" in problems
    assert "a row 1 (instruction i1), field annotator: is missing (null)" in problems
    assert "a row 1 (instruction i1), field segments: is missing (null)" in problems
    assert "a row 1 (instruction i1), field gold: is missing (null)" in problems


def test_map_tables() -> None:
    nodes = pa.table(
        {
            "map_id": ["m", "m", "m"],
            "id": ["a", "a", "b"],
            "kind": ["junction", "corridor", "room"],
            "x": [0.0, 1.0, float("inf")],
            "y": [0.0, 0.0, 0.0],
            "label": ["", "", "1"],
            "area": ["A", "A", "A"],
        }
    )
    problems = [str(p) for p in check_map_nodes(nodes, "nodes.parquet")]
    assert problems == [
        "nodes.parquet row 1 (node a), field kind: 'corridor' is not one of door, end, junction, room",
        "nodes.parquet row 1 (node a), field id: duplicate node id in map 'm' (first at row 0)",
        "nodes.parquet row 2 (node b), field x: inf is not a finite coordinate",
    ]
    edges = pa.table({"map_id": ["m"], "source": ["a"], "target": ["zz"], "kind": ["road"]})
    problems = [str(p) for p in check_map_edges(edges, "edges.parquet", {("m", "a"), ("m", "b")})]
    assert problems == [
        "edges.parquet row 0, field kind: 'road' is not one of doorway, hall",
        "edges.parquet row 0, field target: no node 'zz' in map 'm'",
    ]
