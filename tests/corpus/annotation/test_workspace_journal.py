"""Workspace journals: fsynced appends, torn tails, one writer per annotator, views, compaction."""

from __future__ import annotations

import os
from datetime import UTC, datetime, timedelta
from pathlib import Path

import pytest

from tests.helpers.workspace import make_tiny_workspace
from wayframe.corpus.annotation.workspace import (
    Journal,
    check_annotator,
    compact,
    create_workspace,
    journal_path,
    read_journal,
    view_of,
)
from wayframe.corpus.store import read_table
from wayframe.schema.errors import WayframeError


def ticking(start: datetime = datetime(2026, 1, 5, 9, 0, tzinfo=UTC)):
    t = [start]

    def clock() -> datetime:
        t[0] += timedelta(seconds=1)
        return t[0]

    return clock


def test_append_is_on_disk_before_return_and_read_back(tmp_path: Path) -> None:
    path = tmp_path / "journals" / "ann.jsonl"
    with Journal(path, clock=ticking()) as j:
        j.append("open", "t1")
        j.append("draft", "t1", spans=[[0, 3, None]], cursor=2, suggested=False)
        # another reader sees both lines while the journal is still open
        assert [e.kind for e in read_journal(path)] == ["open", "draft"]
    entries = read_journal(path)
    assert [e.seq for e in entries] == [1, 2]
    assert entries[1].data == {"spans": [[0, 3, None]], "cursor": 2, "suggested": False}


def test_torn_last_line_is_dropped_and_appending_continues(tmp_path: Path) -> None:
    path = tmp_path / "j.jsonl"
    with Journal(path, clock=ticking()) as j:
        j.append("open", "t1")
    with open(path, "ab") as f:
        f.write(b'{"v":1,"seq":2,"time":"2026-01-05T09:00:09.000Z","kind":"dra')  # killed mid-write
    assert len(read_journal(path)) == 1
    with Journal(path, clock=ticking()) as j:
        assert j.entries[-1].seq == 1
        j.append("open", "t2")
    assert [(e.seq, e.instruction) for e in read_journal(path)] == [(1, "t1"), (2, "t2")]


def test_bad_line_in_the_middle_names_file_and_line(tmp_path: Path) -> None:
    path = tmp_path / "j.jsonl"
    path.write_text(
        '{"v":1,"seq":1,"time":"2026-01-05T09:00:00Z","kind":"open","id":"t1"}\nnot json\n'
        '{"v":1,"seq":3,"time":"2026-01-05T09:00:00Z","kind":"open","id":"t1"}\n'
    )
    with pytest.raises(WayframeError, match=r"j\.jsonl, line 2: not a JSON object"):
        read_journal(path)
    path.write_text('{"v":1,"seq":1,"time":"2026-01-05T09:00:00Z","kind":"nap","id":"t1"}\n')
    with pytest.raises(WayframeError, match="line 1: field kind 'nap'"):
        read_journal(path)


def test_one_process_per_annotator_journal(tmp_path: Path) -> None:
    path = tmp_path / "j.jsonl"
    with Journal(path):
        with pytest.raises(WayframeError, match="already has the workspace open"):
            Journal(path)
    Journal(path).close()  # released on close


def test_annotator_names_are_checked() -> None:
    assert check_annotator("ana-1") == "ana-1"
    with pytest.raises(WayframeError, match="annotator '../x'"):
        check_annotator("../x")


def test_view_keeps_latest_record_and_drafts_newer_than_it(tmp_path: Path) -> None:
    path = tmp_path / "j.jsonl"
    with Journal(path, clock=ticking()) as j:
        j.append("open", "t1")
        j.append("draft", "t1", spans=[[0, 2, "EDL2"]], cursor=0, suggested=True)
        j.append("annotation", "t1", status="done", segments=[[0, 7, "EDL2"]], note="", seconds=4.0, source="edited")
        j.append("open", "t2")
        j.append("draft", "t2", spans=[[1, 3, None]], cursor=1, suggested=False)
        j.append("order", order="uncertainty")
    v = view_of(read_journal(path))
    assert v.position == "t2" and v.order == "uncertainty"
    assert set(v.records) == {"t1"} and str(v.records["t1"].segments[0].frame) == "EDL2"
    assert set(v.drafts) == {"t2"} and v.drafts["t2"].spans == ((1, 3, None),)


def test_compact_folds_journals_and_keeps_other_rows(tmp_path: Path) -> None:
    ws = make_tiny_workspace(tmp_path / "ws")
    with Journal(journal_path(ws, "ana"), clock=ticking()) as j:
        j.append("annotation", "t1", status="done", segments=[[0, 7, "EDL2"]], note="", seconds=3.0)
        j.append("annotation", "t2", status="flagged", segments=[], note="typo: rigth", seconds=9.0)
        j.append("goal", "t3", goal="R101")
        j.append("annotation", "t3", status="done", segments=[[0, 7, "EDL1"]], note="", seconds=2.0)
    with Journal(journal_path(ws, "bob"), clock=ticking(datetime(2026, 1, 6, tzinfo=UTC))) as j:
        j.append("annotation", "t1", status="done", segments=[[0, 7, "EDL2"]], note="", seconds=5.0)
        j.append("annotation", "t2", status="done", segments=[[6, 12, "EDL1"]], note="", seconds=5.0)  # wrong
    result = compact(ws)
    assert result.rows == 5 and result.goals == 1 and result.annotators == ("ana", "bob")
    rows = {
        (r["instruction_id"], r["annotator"]): r
        for r in read_table(ws / "annotations.parquet", "annotations").to_pylist()
    }
    assert rows[("t1", "ana")]["gold"] and not rows[("t1", "bob")]["gold"]  # agree: the earliest is gold
    assert rows[("t2", "ana")]["status"] == "flagged" and rows[("t2", "ana")]["note"] == "typo: rigth"
    assert not rows[("t2", "bob")]["gold"]  # EDL1 from J0 reaches R101, not the goal R103
    assert rows[("t3", "ana")]["gold"]  # reaches the goal picked on the map
    goals = dict(
        zip(*read_table(ws / "instructions.parquet", "instructions").select(["id", "goal"]).to_pydict().values())
    )
    assert goals["t3"] == "R101"
    # idempotent, and a later change by one annotator replaces only that annotator's row
    assert compact(ws).rows == 5
    with Journal(journal_path(ws, "bob"), clock=ticking(datetime(2026, 1, 7, tzinfo=UTC))) as j:
        j.append("annotation", "t1", status="done", segments=[[0, 6, "EDL1"]], note="", seconds=1.0)
    compact(ws)
    rows2 = {
        (r["instruction_id"], r["annotator"]): r
        for r in read_table(ws / "annotations.parquet", "annotations").to_pylist()
    }
    assert rows2[("t1", "ana")] == rows[("t1", "ana")]
    assert rows2[("t1", "bob")]["segments"] == [{"start": 0, "end": 6, "frame": "EDL1"}]
    assert not any(p.name.endswith(".tmp") for p in ws.iterdir())


def test_create_workspace_copies_a_dataset_folder_atomically(tmp_path: Path) -> None:
    src = make_tiny_workspace(tmp_path / "src")
    ws = create_workspace(tmp_path / "new", src)
    assert (ws / "instructions.parquet").read_bytes() == (src / "instructions.parquet").read_bytes()
    assert (ws / "maps" / "tiny.json").exists() and (ws / "journals").is_dir()
    with pytest.raises(WayframeError, match="already exists"):
        create_workspace(ws, src)
    with pytest.raises(WayframeError, match="no such dataset folder"):
        create_workspace(tmp_path / "other", tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(WayframeError, match="not a dataset folder"):
        create_workspace(tmp_path / "other", tmp_path / "empty")
    assert not (tmp_path / "other").exists()
    assert sorted(os.listdir(tmp_path)) == ["empty", "new", "src"]


def test_two_annotators_at_once_never_overwrite_each_other(tmp_path: Path) -> None:
    from wayframe.corpus.annotation.workspace import Workspace
    from wayframe.schema.frames import Frame
    from wayframe.schema.segments import Segment

    folder = make_tiny_workspace(tmp_path / "ws")
    ana = Workspace.open(folder, "ana")
    bob = Workspace.open(folder, "bob")  # both open at the same time, each with their own journal
    ana.save_annotation("t1", (Segment(0, 7, Frame.parse("EDL2")),), seconds=3)
    bob.save_annotation("t1", (Segment(0, 7, Frame.parse("EDL1")),), seconds=4)
    assert ana.compact().rows == 2  # ana's compaction already includes bob's row
    bob.save_annotation("t2", (Segment(5, 12, Frame.parse("EDR1")),), seconds=5)
    ana.close()  # compacts on close, while bob keeps working
    bob.close()
    rows = read_table(folder / "annotations.parquet", "annotations").to_pylist()
    got = {(r["instruction_id"], r["annotator"]): r["segments"][0]["frame"] for r in rows}
    assert got == {("t1", "ana"): "EDL2", ("t1", "bob"): "EDL1", ("t2", "bob"): "EDR1"}
    # t1: only ana's frames reach the goal (bob's EDL1 ends in room 101), so hers is gold
    gold = {(r["instruction_id"], r["annotator"]) for r in rows if r["gold"]}
    assert gold == {("t1", "ana"), ("t2", "bob")}
    reopened = Workspace.open(folder, "ana")
    assert reopened.status("t1") == "done" and reopened.status("t2") == "to do"
    reopened.close(compact_now=False)
