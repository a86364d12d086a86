"""The annotation UI when the workspace cannot be written (a full disk, a read-only folder): it keeps
running, the title bar says `not saved: <reason>`, the edits stay in memory in order, and they reach
the journal, in order, once writing works again (the next edit, the retry timer, or quit)."""

from __future__ import annotations

import asyncio
import errno
import functools
import os
import stat
from datetime import date
from pathlib import Path
from typing import Any

import pytest
from textual.color import Color

from tests.helpers.workspace import make_tiny_workspace, settle
from wayframe.annotate.app import AnnotateApp
from wayframe.annotate.screens.annotation import AnnotationScreen
from wayframe.annotate.theme import COLOURS
from wayframe.annotate.widgets.title_bar import TitleBar
from wayframe.commands.annotate import unsaved_error
from wayframe.corpus.annotation import workspace as workspace_module
from wayframe.corpus.annotation.workspace import Journal, Workspace, journal_path, read_journal

SIZE = (120, 36)
FULL = OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def run_async(fn):
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        return asyncio.run(fn(*args, **kwargs))

    return wrapper


def open_app(ws: Workspace) -> AnnotateApp:
    return AnnotateApp(ws, monotonic=lambda: 100.0, today=lambda: date(2026, 1, 5))


def spans(app: AnnotateApp) -> list[list[Any]]:
    assert app.session.editor is not None
    return [[s.start, s.end, None if s.frame is None else str(s.frame)] for s in app.session.editor.spans]


def title(app: AnnotateApp) -> str:
    return str(app.annotation_screen.query_one(TitleBar).render())


def saved_colour(app: AnnotateApp) -> Color | None:
    """The colour the saved state is drawn in."""
    bar = app.annotation_screen.query_one(TitleBar)
    assert bar.heading is not None
    text = bar._shown
    start = str(text).index(bar.heading.saved)
    styles = [s.style for s in text.spans if s.start == start]
    assert styles and styles[0].color is not None
    return Color.from_rich_color(styles[0].color)


def fail_writes(monkeypatch: pytest.MonkeyPatch, app: AnnotateApp, error: OSError) -> Journal:
    """Make every write of the app's journal raise `error`; the journal, to restore it."""
    journal = app.session.journal.journal

    def failing(*args: Any, **kwargs: Any) -> Any:
        raise error

    monkeypatch.setattr(journal, "append", failing)
    return journal


def drafts_on_disk(folder: Path) -> list[list[list[Any]]]:
    return [e.data["spans"] for e in read_journal(journal_path(folder, "ana")) if e.kind == "draft"]


async def edit_by_hand(pilot: Any, app: AnnotateApp, typed: list[tuple[str, ...]]) -> list[list[list[Any]]]:
    """Press each group of keys (each one edit or more); the spans after every draft the editor made."""
    seen: list[list[list[Any]]] = []
    for keys in typed:
        before = app.session.editor.generation
        await pilot.press(*keys)
        await pilot.pause()
        if app.session.editor.generation != before:
            seen.append(spans(app))
    return seen


@run_async
async def test_full_disk_keeps_edits_in_memory_and_writes_them_in_order_on_the_next_edit(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = make_tiny_workspace(tmp_path / "ws")
    ws = Workspace.open(folder, "ana")
    app = open_app(ws)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        fail_writes(monkeypatch, app, FULL)
        edits = await edit_by_hand(pilot, app, [("m",), ("e", "d", "r", "1"), ("u",)])
        assert len(edits) == 3 and edits[1] == [[0, 1, "EDR1"]]
        assert app.is_running
        assert "not saved: No space left on device (3 edits kept)" in title(app)
        assert saved_colour(app) == Color.parse(COLOURS["title-unsaved"])
        assert app.session.unsaved() == 3
        assert drafts_on_disk(folder) == []  # nothing reached the disk
        assert ws.draft("t1") is not None and ws.status("t1") == "in progress"  # the UI has them all
        monkeypatch.undo()  # the disk has room again
        edits += await edit_by_hand(pilot, app, [("ctrl+r",)])
        assert app.session.unsaved() == 0
        assert drafts_on_disk(folder) == edits  # every edit, in order
        entries = read_journal(journal_path(folder, "ana"))
        assert [e.seq for e in entries] == list(range(1, len(entries) + 1))
        assert f"saved ✓ #{entries[-1].seq}" in title(app)
        assert saved_colour(app) == Color.parse(COLOURS["title-saved"])
        await pilot.press("q")
    assert app.compacted_on_exit and app.unsaved == 0
    ws.close(compact_now=False)
    again = Workspace.open(folder, "ana")
    assert again.draft("t1") is not None and [list(s) for s in again.draft("t1").spans] == edits[-1]
    again.close(compact_now=False)


@run_async
async def test_the_retry_timer_writes_kept_edits_without_another_edit(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(AnnotationScreen, "RETRY_SECONDS", 0.05)
    folder = make_tiny_workspace(tmp_path / "ws")
    ws = Workspace.open(folder, "ana")
    app = open_app(ws)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        journal = app.session.journal.journal
        real_append = journal.append
        fail_writes(monkeypatch, app, PermissionError(errno.EACCES, os.strerror(errno.EACCES)))
        edits = await edit_by_hand(pilot, app, [("m",), ("e", "d", "r", "1")])
        await pilot.pause(0.2)  # the timer retries and fails again: still running, still not saved
        assert app.is_running and "not saved: Permission denied (2 edits kept)" in title(app)
        monkeypatch.setattr(journal, "append", real_append)
        for _ in range(100):
            await pilot.pause(0.05)
            if "saved ✓" in title(app):
                break
        assert drafts_on_disk(folder) == edits and app.session.unsaved() == 0
        assert f"saved ✓ #{read_journal(journal_path(folder, 'ana'))[-1].seq}" in title(app)
    ws.close(compact_now=False)


@run_async
async def test_quit_with_unsaved_edits_tries_once_more_then_leaves_with_one_line(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    folder = make_tiny_workspace(tmp_path / "ws")
    ws = Workspace.open(folder, "ana")
    app = open_app(ws)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        fail_writes(monkeypatch, app, PermissionError(errno.EROFS, os.strerror(errno.EROFS)))
        # a read-only workspace folder too (it blocks compaction and the model's save when not root;
        # the journal's fd stays writable either way, hence the failing append above)
        folder.chmod(stat.S_IRUSR | stat.S_IXUSR)
        try:
            await edit_by_hand(pilot, app, [("m",), ("e", "d", "r", "1")])
            assert "not saved: Read-only file system (2 edits kept)" in title(app)
            await pilot.press("q")
            await pilot.pause()
        finally:
            folder.chmod(stat.S_IRWXU)
    assert app.unsaved == 2 and app.return_code == 2 and not app.compacted_on_exit
    message = str(unsaved_error(app))
    assert "\n" not in message
    assert message == (
        f"{journal_path(folder, 'ana')}: 2 edit(s) not saved (Read-only file system): the journal could not be written"
    )
    ws.close(compact_now=False)


@run_async
async def test_quit_writes_kept_edits_when_writing_works_again(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    folder = make_tiny_workspace(tmp_path / "ws")
    ws = Workspace.open(folder, "ana")
    app = open_app(ws)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        fail_writes(monkeypatch, app, FULL)
        edits = await edit_by_hand(pilot, app, [("m",), ("e", "d", "r", "1")])
        monkeypatch.undo()
        await pilot.press("q")  # before the timer has retried: quit writes them
    assert app.unsaved == 0 and app.compacted_on_exit
    assert drafts_on_disk(folder) == edits
    ws.close(compact_now=False)


def test_a_failed_journal_write_leaves_no_partial_line(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A write that stops half way (disk full) or an fsync that fails is cut off again, so the
    retried entry follows the last good line and the seq has no gap."""
    path = tmp_path / "j.jsonl"
    with Journal(path) as journal:
        journal.append("draft", "t1", spans=[[0, 1, None]], cursor=0, suggested=False)
        good = path.read_bytes()
        real_write, real_fsync = os.write, os.fsync

        def half_write(fd: int, data: bytes) -> int:
            real_write(fd, data[: len(data) // 2])
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

        monkeypatch.setattr(workspace_module.os, "write", half_write)
        with pytest.raises(OSError):
            journal.append("draft", "t1", spans=[[0, 2, None]], cursor=0, suggested=False)
        monkeypatch.setattr(workspace_module.os, "write", real_write)
        assert path.read_bytes() == good

        def failing_fsync(fd: int) -> None:
            raise OSError(errno.EIO, os.strerror(errno.EIO))

        monkeypatch.setattr(workspace_module.os, "fsync", failing_fsync)
        with pytest.raises(OSError):
            journal.append("draft", "t1", spans=[[0, 3, None]], cursor=0, suggested=False)
        monkeypatch.setattr(workspace_module.os, "fsync", real_fsync)
        assert path.read_bytes() == good and len(journal.entries) == 1
        journal.append("draft", "t1", spans=[[0, 4, None]], cursor=0, suggested=False)
    entries = read_journal(path)
    assert [e.seq for e in entries] == [1, 2] and entries[1].data["spans"] == [[0, 4, None]]


@run_async
async def test_a_model_save_that_fails_is_shown_and_the_journal_keeps_the_annotation(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from tests.annotate.test_annotate_online_model import loader

    folder = make_tiny_workspace(tmp_path / "ws")
    ws = Workspace.open(folder, "ana")
    app = AnnotateApp(ws, model_loader=loader(tmp_path), monotonic=lambda: 100.0, today=lambda: date(2026, 1, 5))
    app.KEEP_EVERY = 1

    def full(*args: Any, **kwargs: Any) -> None:
        raise FULL

    monkeypatch.setattr(app.store, "save", full)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        await pilot.press("enter")  # accept t1 (again when warned about the goal)
        if app.session.current.id == "t1":
            await pilot.press("enter")
        await settle(pilot)
        assert app.is_running and app.session.suggester.learned == 1
        status = app.annotation_screen.suggestions_view.status
        assert status == "suggestion model not saved: No space left on device"
        assert "saved ✓" in title(app)  # the journal has the annotation
        await pilot.press("q")  # the model's save fails again: said, and quitting goes on
    assert app.compacted_on_exit
    ws.close(compact_now=False)
    assert [e.kind for e in read_journal(journal_path(folder, "ana"))].count("annotation") == 1
