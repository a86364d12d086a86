"""Adjudication: unanimous and majority rules, the adjudicator's word, the queue, gold on disk."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import pytest

from tests.helpers.datasets import make_dataset, write_dataset
from wayframe.corpus.annotation.adjudicate import adjudicate, adjudicate_workspace, read_queue
from wayframe.corpus.annotation.workspace import Workspace, compact
from wayframe.corpus.datasets.dataset import Dataset, load_dataset
from wayframe.corpus.store import read_table
from wayframe.schema.errors import WayframeError
from wayframe.schema.frames import Frame
from wayframe.schema.segments import Segment


def shorten(segs: tuple[Segment, ...]) -> tuple[Segment, ...]:
    last = segs[-1]
    return segs[:-1] + (Segment(last.start, last.end - 1, last.frame),)


def reframe(segs: tuple[Segment, ...]) -> tuple[Segment, ...]:
    last = segs[-1]
    other = Frame.parse("EDL1") if str(last.frame) != "EDL1" else Frame.parse("EDR1")
    return segs[:-1] + (Segment(last.start, last.end, other),)


def three_way() -> Dataset:
    """i0000: all agree; i0001: carol differs (2 of 3); i0002: all differ; i0003: only alice."""
    base = make_dataset(4, ("alice", "bob", "carol"), gold=False, seed=1)
    change = {("i0001", "carol"): shorten, ("i0002", "bob"): shorten, ("i0002", "carol"): reframe}
    anns = []
    for a in base.annotations:
        if a.instruction_id == "i0003" and a.annotator != "alice":
            continue
        edit = change.get((a.instruction_id, a.annotator))
        anns.append(replace(a, segments=edit(a.segments)) if edit else a)
    return Dataset(base.instructions, tuple(anns), base.maps)


def gold_of(table) -> dict[str, str]:  # type: ignore[no-untyped-def]
    rows = table.to_pylist()
    return {r["instruction_id"]: r["annotator"] for r in rows if r["gold"]}


def test_unanimous_and_majority_rules() -> None:
    ds = three_way()
    assert len({ds.annotation("i0002", w).segments for w in ("alice", "bob", "carol")}) == 3
    una = adjudicate(ds.instructions_table(), ds.annotations_table(), ds.maps, rule="unanimous")
    assert una.considered == 3  # i0003 has one annotator: left alone
    assert [(d.instruction_id, d.annotator, d.how, d.votes, d.of) for d in una.decisions] == [
        ("i0000", "alice", "unanimous", 3, 3)
    ]
    assert [d.instruction_id for d in una.disagreements] == ["i0001", "i0002"]
    assert gold_of(una.annotations) == {"i0000": "alice"}

    maj = adjudicate(ds.instructions_table(), ds.annotations_table(), ds.maps, rule="majority")
    assert [(d.instruction_id, d.annotator, d.how, d.votes) for d in maj.decisions] == [
        ("i0000", "alice", "unanimous", 3),
        ("i0001", "alice", "majority", 2),
    ]
    (left,) = maj.disagreements
    assert left.instruction_id == "i0002" and left.reason == "annotators disagree (no majority: 1 vs 1 vs 1)"
    line = left.queue_line
    assert line["v"] == 1 and line["id"] == "i0002" and line["rule"] == "majority" and len(line["candidates"]) == 3
    first = line["candidates"][0]
    assert set(first) == {"annotators", "segments", "frames", "destination", "reaches_goal"}
    alice = ds.annotation("i0002", "alice")
    cand = next(c for c in line["candidates"] if c["annotators"] == ["alice"])
    assert cand["segments"] == [[s.start, s.end, str(s.frame)] for s in alice.segments] and cand["reaches_goal"]


def test_a_stale_gold_is_cleared_when_annotators_now_disagree() -> None:
    ds = three_way()
    ds = ds.with_gold("i0002", "bob").with_gold("i0003", "alice")
    r = adjudicate(ds.instructions_table(), ds.annotations_table(), ds.maps, rule="majority")
    gold = gold_of(r.annotations)
    assert "i0002" not in gold and gold["i0003"] == "alice"  # single annotator: untouched
    assert r.changed == 3  # i0000 and i0001 gained gold, i0002 lost it


def test_agreement_that_misses_the_goal_is_queued() -> None:
    ds = make_dataset(2, ("alice", "bob"), gold=False, seed=2)
    inst = ds.instructions[0]
    wrong = replace(inst, goal="J2" if inst.goal != "J2" else "J4")
    ds = Dataset((wrong, replace(ds.instructions[1], goal=None)), ds.annotations, ds.maps)
    r = adjudicate(ds.instructions_table(), ds.annotations_table(), ds.maps)
    reasons = {d.instruction_id: d.reason for d in r.disagreements}
    assert reasons == {
        "i0000": "the agreed annotation does not reach the goal",
        "i0001": "the instruction has no goal yet (pick it on the map)",
    }
    assert not r.decisions


def test_the_adjudicator_settles_a_queued_instruction_in_a_workspace(tmp_path: Path) -> None:
    ds = make_dataset(3, gold=False, seed=4)
    ws = write_dataset(tmp_path / "ws", ds)
    (ws / "journals").mkdir()
    truth = {a.instruction_id: a.segments for a in ds.annotations}
    for who in ("alice", "bob"):
        w = Workspace.open(ws, who)
        for iid, segs in truth.items():
            if (who, iid) == ("bob", "i0001"):
                segs = reframe(segs)
            w.save_annotation(iid, segs)
        w.close()
    result, queue = adjudicate_workspace(ws, rule="majority")
    assert queue == ws / "queues" / "adjudication.jsonl"
    assert [e["id"] for e in read_queue(queue)] == ["i0001"]
    gold = gold_of(read_table(ws / "annotations.parquet", "annotations"))
    assert gold == {"i0000": "alice", "i0002": "alice"}

    judge = Workspace.open(ws, "adjudicator")
    judge.save_annotation("i0001", truth["i0001"])
    judge.close()
    result, queue = adjudicate_workspace(ws, rule="majority")
    assert [(d.instruction_id, d.how) for d in result.decisions if d.instruction_id == "i0001"] == [
        ("i0001", "adjudicator")
    ]
    assert read_queue(queue) == []
    compact(ws)  # the adjudicated gold survives a later compaction
    assert gold_of(read_table(ws / "annotations.parquet", "annotations"))["i0001"] == "adjudicator"
    assert load_dataset(ws).gold("i0001").segments == truth["i0001"]


def test_dry_run_writes_nothing(tmp_path: Path) -> None:
    ws = write_dataset(tmp_path / "ws", three_way())
    before = (ws / "annotations.parquet").read_bytes()
    result, queue = adjudicate_workspace(ws, rule="majority", dry_run=True)
    assert result.changed and (ws / "annotations.parquet").read_bytes() == before and not queue.exists()
    adjudicate_workspace(ws, rule="majority")
    assert (ws / "annotations.parquet").read_bytes() != before
    assert [json.loads(line)["id"] for line in queue.read_text().splitlines()] == ["i0002"]


def test_bad_rule_and_bad_queue() -> None:
    ds = three_way()
    with pytest.raises(WayframeError, match="rule 'most'"):
        adjudicate(ds.instructions_table(), ds.annotations_table(), ds.maps, rule="most")


def test_read_queue_names_a_bad_line(tmp_path: Path) -> None:
    q = tmp_path / "q.jsonl"
    q.write_text('{"v": 1, "id": "a", "reason": "x", "candidates": []}\n{"id": "b"}\n')
    with pytest.raises(WayframeError, match="q.jsonl line 2"):
        read_queue(q)


def test_flagged_annotations_do_not_vote() -> None:
    ds = three_way()
    carol = ds.annotation("i0001", "carol")
    ds = ds.with_annotation(replace(carol, status="flagged"))
    r = adjudicate(ds.instructions_table(), ds.annotations_table(), ds.maps, rule="unanimous")
    assert ("i0001", "alice", 2, 2) in [(d.instruction_id, d.annotator, d.votes, d.of) for d in r.decisions]
