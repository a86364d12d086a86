"""Per-annotator progress from the journals: each status counted, today, seconds per instruction."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta
from pathlib import Path

from tests.helpers.datasets import make_dataset, write_dataset
from wayframe.corpus.annotation.progress import format_progress, workspace_progress
from wayframe.corpus.annotation.workspace import Workspace


def test_progress_counts_every_status_per_annotator(tmp_path: Path) -> None:
    ds = make_dataset(6, gold=False)
    ws = write_dataset(tmp_path / "ws", ds)
    (ws / "journals").mkdir()
    segs = {a.instruction_id: a.segments for a in ds.annotations}
    yesterday = datetime.now(UTC) - timedelta(days=2)
    old = Workspace.open(ws, "bob", clock=lambda: yesterday)
    old.save_annotation("i0005", segs["i0005"], seconds=30)
    old.close(compact_now=False)
    alice = Workspace.open(ws, "alice")
    alice.save_annotation("i0000", segs["i0000"], seconds=10)
    alice.save_annotation("i0001", segs["i0001"], seconds=20)
    alice.save_annotation("i0002", segs["i0002"], seconds=60)
    alice.save_annotation("i0003", (), status="skipped")
    alice.save_annotation("i0004", (), status="flagged", note="odd")
    alice.save_draft("i0005", ((0, 2, None),), 1, False)
    alice.reject("i0003", "not a route")  # replaces the skip
    alice.close(compact_now=False)
    bob = Workspace.open(ws, "bob")
    bob.save_annotation("i0000", segs["i0000"], seconds=40)
    bob.close(compact_now=False)
    rows = {r.annotator: r for r in workspace_progress(ws)}
    a, b = rows["alice"], rows["bob"]
    assert a.counts() == (3, 1, 0, 1, 1) and a.today == 3
    assert a.mean_seconds == 30 and a.median_seconds == 20
    assert b.counts() == (2, 0, 0, 0, 0) and b.today == 1 and b.mean_seconds == 35
    text = format_progress(rows.values(), 6)
    assert text.splitlines()[1].split() == ["alice", "3", "1", "0", "1", "1", "3", "30.0", "20.0"]
    assert text.endswith("(6 instructions in the workspace)")
