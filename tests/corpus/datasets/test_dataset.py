import sys
from datetime import UTC, datetime, timedelta, timezone
from pathlib import Path

import networkx as nx
import pyarrow.parquet as pq
import pytest

import wayframe.corpus.datasets.dataset as dataset_module
from tests.helpers.datasets import seg
from wayframe.corpus.datasets import versions
from wayframe.corpus.datasets.dataset import (
    Annotation,
    Dataset,
    Example,
    Instruction,
    annotations_from_table,
    instructions_from_table,
    load_dataset,
    save_dataset,
)
from wayframe.corpus.datasets.tokenizer import Token
from wayframe.schema.errors import ValidationError, WayframeError
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose

T0 = datetime(2026, 3, 1, 9, 30, 15, 250000, tzinfo=UTC)


def hall_map() -> nx.Graph:
    """J0 -- D1 -- D2 -- D3 -- E1 along x; rooms 101, 102 north (left heading east), 103 south."""
    g = nx.Graph(name="hall")
    for node, kind, x, y, label in [
        ("J0", "end", 0, 0, ""),
        ("D1", "door", 2, 0, ""),
        ("D2", "door", 4, 0, ""),
        ("D3", "door", 6, 0, ""),
        ("E1", "end", 8, 0, ""),
        ("R1", "room", 2, 2, "101"),
        ("R2", "room", 4, 2, "102"),
        ("R3", "room", 6, -2, "103"),
    ]:
        g.add_node(node, kind=kind, x=float(x), y=float(y), label=label, area="A")
    for u, v in [("J0", "D1"), ("D1", "D2"), ("D2", "D3"), ("D3", "E1")]:
        g.add_edge(u, v, kind="hall")
    for u, v in [("D1", "R1"), ("D2", "R2"), ("D3", "R3")]:
        g.add_edge(u, v, kind="doorway")
    return g


def small_dataset() -> Dataset:
    start = Pose("J0", 0)
    i1 = Instruction.from_text(
        "i1", "Take the 2nd door on the left.", giver="g1", route="r1", map_id="hall", start=start, goal="R2", area="A"
    )
    i2 = Instruction.from_text(
        "i2",
        "go to the room on your right-hand side",
        giver="g2",
        route="r2",
        map_id="hall",
        start=start,
        goal="R3",
        area="A",
    )
    i0 = Instruction.from_text(
        "i0", "first door on the left", giver="g1", route="r3", map_id="hall", start=start, goal=None, area="A"
    )
    anns = (
        Annotation("i1", "ann", (seg(0, 6, "EDL2"),), T0, True),
        Annotation("i1", "bob", (seg(0, 6, "EDL1"),), T0 + timedelta(minutes=1), False, "flagged", "is it the 1st?"),
        Annotation("i1", "cat", (seg(1, 4, "EDLZ"),), T0, False, "suggested"),
        Annotation("i2", "bob", (seg(0, 9, "EDR1"),), T0, True),
        Annotation("i0", "ann", (), T0, False, "skipped"),
    )
    return Dataset((i1, i2, i0), anns, {"hall": hall_map()})


def test_round_trip_with_several_annotators(tmp_path: Path) -> None:
    ds = small_dataset()
    save_dataset(ds, tmp_path / "ds")
    assert sorted(p.name for p in (tmp_path / "ds").iterdir()) == [
        "annotations.parquet",
        "instructions.parquet",
        "maps",
    ]
    assert (tmp_path / "ds" / "maps" / "hall.json").exists()
    back = load_dataset(tmp_path / "ds")
    assert back.instructions == ds.instructions
    assert back.annotations == ds.annotations
    assert [a.annotator for a in back.annotations_for("i1")] == ["ann", "bob", "cat"]
    assert back.annotation("i1", "bob").note == "is it the 1st?"
    assert back.gold("i1").annotator == "ann"
    assert back.gold("i0") is None
    assert back.instruction("i0").goal is None
    assert back.content_hash() == ds.content_hash()
    assert nx.utils.graphs_equal(back.maps["hall"], ds.maps["hall"])


def test_times_are_utc_milliseconds() -> None:
    eastern = timezone(timedelta(hours=-5))
    a = Annotation("i1", "ann", (), datetime(2026, 3, 1, 4, 30, 15, 250999, tzinfo=eastern), False)
    assert a.created == T0
    with pytest.raises(ValueError, match="no time zone"):
        Annotation("i1", "ann", (), datetime(2026, 3, 1), False)


def test_examples_in_id_order_with_gold_segments() -> None:
    ds = small_dataset()
    examples = ds.examples()
    assert [e.instruction.id for e in examples] == ["i1", "i2"]
    assert examples[0] == Example(ds.instruction("i1"), (seg(0, 6, "EDL2"),))
    assert examples[0].words == ("Take", "the", "2nd", "door", "on", "the", "left", ".")
    assert [str(f) for f in examples[1].frames] == ["EDR1"]


def test_editing_helpers_keep_one_gold() -> None:
    ds = small_dataset()
    switched = ds.with_gold("i1", "bob")
    assert switched.gold("i1").annotator == "bob"
    assert [a.gold for a in switched.annotations_for("i1")] == [False, True, False]
    assert ds.gold("i1").annotator == "ann"  # the original is untouched
    added = ds.with_annotation(Annotation("i2", "dan", (seg(0, 2, "EDR1"),), T0, False))
    assert [a.annotator for a in added.annotations_for("i2")] == ["bob", "dan"]
    replaced = ds.with_annotation(Annotation("i1", "cat", (), T0, False, "skipped"))
    assert replaced.annotation("i1", "cat").status == "skipped" and len(replaced.annotations) == len(ds.annotations)
    removed = ds.without_annotation("i1", "bob")
    assert [a.annotator for a in removed.annotations_for("i1")] == ["ann", "cat"]
    with pytest.raises(WayframeError, match="no annotation by 'zed'"):
        ds.with_gold("i1", "zed")
    with pytest.raises(WayframeError, match="no instruction with id 'nope'"):
        ds.instruction("nope")
    more = ds.with_instructions(
        [
            Instruction.from_text(
                "i3", "left", giver="g", route="r", map_id="hall", start=Pose("J0", 0), goal=None, area="A"
            )
        ]
    )
    assert [i.id for i in more.instructions] == ["i1", "i2", "i0", "i3"]


def test_content_hash_ignores_row_order_and_encoding(tmp_path: Path) -> None:
    ds = small_dataset()
    folder = tmp_path / "ds"
    save_dataset(ds, folder)
    original = ds.content_hash()
    # Rewrite both tables in another row order and another Parquet encoding.
    for name in ("instructions.parquet", "annotations.parquet"):
        table = pq.read_table(folder / name)
        table = table.take(list(reversed(range(table.num_rows))))
        pq.write_table(table, folder / name, compression="gzip", use_dictionary=False, row_group_size=1)
    back = load_dataset(folder)
    assert [i.id for i in back.instructions] == ["i0", "i2", "i1"]
    assert back.content_hash() == original
    shuffled = Dataset(tuple(reversed(ds.instructions)), tuple(reversed(ds.annotations)), dict(ds.maps))
    assert shuffled.content_hash() == original


def test_content_hash_changes_with_content() -> None:
    ds = small_dataset()
    base = ds.content_hash()
    noted = ds.with_annotation(Annotation("i1", "cat", (seg(1, 4, "EDLZ"),), T0, False, "suggested", "x"))
    assert noted.content_hash() != base
    moved = hall_map()
    moved.nodes["E1"]["x"] = 9.0
    assert ds.with_maps({"hall": moved}).content_hash() != base
    later = ds.with_annotation(
        Annotation("i1", "cat", (seg(1, 4, "EDLZ"),), T0 + timedelta(milliseconds=1), False, "suggested")
    )
    assert later.content_hash() != base
    assert len(base) == 64 and int(base, 16) >= 0


def test_save_refuses_bad_dataset_and_keeps_what_was_there(tmp_path: Path) -> None:
    folder = tmp_path / "ds"
    ds = small_dataset()
    save_dataset(ds, folder)
    before = {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}
    not_followable = ds.with_annotation(Annotation("i2", "bob", (seg(0, 9, "EDL1"),), T0, True))
    with pytest.raises(ValidationError) as err:
        save_dataset(not_followable, folder)
    assert (
        "annotations.parquet row 3 (instruction i2), field segments: gold frames EDL1 from J0@0 reach R1 (room 101), not the goal R3 (room 103)"
        in str(err.value)
    )
    out_of_range = ds.with_annotation(Annotation("i0", "ann", (seg(0, 40, "EDL1"),), T0, False))
    with pytest.raises(ValidationError, match="run past the instruction's 5 tokens"):
        save_dataset(out_of_range, folder)
    after = {p.relative_to(folder): p.read_bytes() for p in folder.rglob("*") if p.is_file()}
    assert after == before
    fresh = tmp_path / "fresh"
    with pytest.raises(ValidationError):
        save_dataset(not_followable, fresh)
    assert not fresh.exists()


def test_load_refuses_non_followable_gold(tmp_path: Path) -> None:
    folder = tmp_path / "ds"
    ds = small_dataset()
    bad = ds.with_annotation(Annotation("i1", "ann", (seg(0, 6, "EDL3"),), T0, True))
    save_dataset(bad, folder, verify=False)
    with pytest.raises(ValidationError) as err:
        load_dataset(folder)
    (problem,) = err.value.problems
    assert problem.where.endswith("annotations.parquet row 0 (instruction i1), field segments")
    assert "gold frames EDL3 are not follow-able: frame 1 (EDL3) from J0@0" in problem.message
    assert "\n" not in str(err.value)
    assert load_dataset(folder, verify=False).gold("i1").frames == (Frame.parse("EDL3"),)


def test_load_refuses_bad_version_naming_the_file(tmp_path: Path) -> None:
    folder = tmp_path / "ds"
    save_dataset(small_dataset(), folder)
    table = pq.read_table(folder / "annotations.parquet")
    pq.write_table(
        table.replace_schema_metadata({b"wayframe.schema": b"annotations", b"wayframe.schema_version": b"9"}),
        folder / "annotations.parquet",
    )
    with pytest.raises(ValidationError, match=r"annotations\.parquet: schema version '9' is unknown"):
        load_dataset(folder)


def test_load_reports_problems_of_both_tables(tmp_path: Path) -> None:
    folder = tmp_path / "ds"
    save_dataset(small_dataset(), folder)
    (folder / "instructions.parquet").write_bytes(b"garbage")
    table = pq.read_table(folder / "annotations.parquet")
    pq.write_table(table.replace_schema_metadata(None), folder / "annotations.parquet")
    with pytest.raises(ValidationError) as err:
        load_dataset(folder)
    wheres = [p.where for p in err.value.problems]
    assert wheres == [str(folder / "instructions.parquet"), str(folder / "annotations.parquet")]


def test_specs(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(dataset_module, "DEFAULT_FOLDER", tmp_path / "absent")
    with pytest.raises(WayframeError, match="bundled corpus is missing"):
        load_dataset(None)
    with pytest.raises(WayframeError, match="no such dataset folder"):
        load_dataset(tmp_path / "nope")
    (tmp_path / "file.txt").write_text("x")
    with pytest.raises(WayframeError, match="is a file"):
        load_dataset(tmp_path / "file.txt")
    monkeypatch.setenv("WAYFRAME_EXPORTS", str(tmp_path / "exports"))
    with pytest.raises(WayframeError, match="corpus@v1: no dataset named 'corpus'"):
        load_dataset("corpus@v1")


def test_version_spec_is_resolved_by_versions_module(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    save_dataset(small_dataset(), tmp_path / "v3")
    fake = type(sys)("wayframe.corpus.datasets.versions")
    fake.is_spec = versions.is_spec  # type: ignore[attr-defined]
    fake.resolve = lambda spec: tmp_path / "v3" if spec == "mine@v3" else None  # type: ignore[attr-defined]
    monkeypatch.setattr(dataset_module, "versions", fake)
    assert load_dataset("mine@v3").content_hash() == small_dataset().content_hash()
    fake.resolve = lambda spec: tmp_path / "v3" if spec == "mine@latest" else None  # type: ignore[attr-defined]
    assert load_dataset("mine@latest").content_hash() == small_dataset().content_hash()


def test_table_conversions_round_trip() -> None:
    ds = small_dataset()
    assert instructions_from_table(ds.instructions_table()) == ds.instructions
    assert annotations_from_table(ds.annotations_table()) == ds.annotations
    assert ds.instructions_table().column("token_starts").to_pylist()[0][:3] == [0, 5, 9]
    assert ds.instruction("i1").tokens[2] == Token("2nd", 9, 12)


def test_saving_over_a_dataset_leaves_exactly_the_new_one(tmp_path: Path) -> None:
    folder = tmp_path / "ds"
    ds = small_dataset()
    other = hall_map()
    other.graph["name"] = "annex"
    save_dataset(ds.with_maps({"annex": other}), folder)
    assert sorted(p.name for p in (folder / "maps").iterdir()) == ["annex.json", "hall.json"]
    save_dataset(ds, folder)
    assert sorted(p.name for p in (folder / "maps").iterdir()) == ["hall.json"]
    assert load_dataset(folder).content_hash() == ds.content_hash()
