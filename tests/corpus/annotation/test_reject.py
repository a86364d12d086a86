"""Reject: a journal entry with a reason, a `rejected` row after compaction, and adjudication that
settles the instruction without gold and drops it from the queue."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.corpus.annotation.test_adjudicate import reframe
from tests.helpers.datasets import make_dataset, write_dataset
from wayframe.corpus.annotation.adjudicate import adjudicate_workspace, read_queue
from wayframe.corpus.annotation.workspace import Workspace, compact, read_journal
from wayframe.corpus.datasets.dataset import load_dataset
from wayframe.corpus.store import read_table
from wayframe.schema.errors import WayframeError


def _two_annotators(tmp_path: Path) -> tuple[Path, dict]:
    ds = make_dataset(3, gold=False, seed=4)
    ws = write_dataset(tmp_path / "ws", ds)
    (ws / "journals").mkdir()
    truth = {a.instruction_id: a.segments for a in ds.annotations}
    for who in ("alice", "bob"):
        w = Workspace.open(ws, who)
        for iid, segs in truth.items():
            w.save_annotation(iid, reframe(segs) if (who, iid) == ("bob", "i0001") else segs)
        w.close()
    return ws, truth


def test_reject_is_journalled_with_its_reason_and_compacted_as_a_row(tmp_path: Path) -> None:
    ws, _ = _two_annotators(tmp_path)
    judge = Workspace.open(ws, "adjudicator")
    with pytest.raises(WayframeError, match="needs a reason"):
        judge.reject("i0001", "   ")
    record = judge.reject("i0001", "the text  describes two routes")
    assert (record.status, record.note, record.segments) == ("rejected", "the text describes two routes", ())
    assert judge.status("i0001") == "rejected"
    judge.close()
    entry = read_journal(ws / "journals" / "adjudicator.jsonl")[-1]
    assert (entry.kind, entry.data) == ("reject", {"reason": "the text describes two routes"})
    reopened = Workspace.open(ws, "adjudicator")
    assert reopened.record("i0001").status == "rejected"  # a reopened journal says the same
    reopened.close(compact_now=False)
    compact(ws)
    rows = [
        r for r in read_table(ws / "annotations.parquet", "annotations").to_pylist() if r["annotator"] == "adjudicator"
    ]
    assert [(r["instruction_id"], r["status"], r["note"], r["gold"]) for r in rows] == [
        ("i0001", "rejected", "the text describes two routes", False)
    ]
    load_dataset(ws)  # the dataset validator accepts the rejected row


def test_adjudication_settles_a_rejected_instruction_without_gold(tmp_path: Path) -> None:
    ws, _ = _two_annotators(tmp_path)
    result, queue = adjudicate_workspace(ws, rule="majority")
    assert [e["id"] for e in read_queue(queue)] == ["i0001"]
    judge = Workspace.open(ws, "adjudicator")
    judge.reject("i0001", "ambiguous start")
    judge.close()
    result, queue = adjudicate_workspace(ws, rule="majority")
    assert result.rejected == ("i0001",) and read_queue(queue) == []
    assert load_dataset(ws).gold("i0001") is None and load_dataset(ws).gold("i0000") is not None
