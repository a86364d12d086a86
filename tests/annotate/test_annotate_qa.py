"""Acceptance-review regressions of the annotation UI (issue 5), each found by using the app in a
terminal: the goal dialog must leave the map it previews on visible, the first instruction's
seconds must not include the model's loading time, the progress lines must not wrap away, and a
refused `m` keeps its reason instead of opening the frame dialog."""

from __future__ import annotations

import asyncio
import functools
from datetime import date
from pathlib import Path

from tests.helpers.workspace import StandInModel, make_tiny_workspace, settle
from wayframe.annotate.app import AnnotateApp
from wayframe.corpus.annotation.workspace import Workspace


def run_async(fn):
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        return asyncio.run(fn(*args, **kwargs))

    return wrapper


def overlaps(a, b) -> bool:
    return a.x < b.right and b.x < a.right and a.y < b.bottom and b.y < a.bottom


@run_async
async def test_goal_dialog_leaves_the_map_visible_and_previews_on_it(tmp_path: Path) -> None:
    for size in ((120, 36), (100, 30)):
        ws = Workspace.open(make_tiny_workspace(tmp_path / f"ws{size[0]}"), "ana")
        app = AnnotateApp(ws, model_loader=None, monotonic=lambda: 100.0, today=lambda: date(2026, 1, 5))
        async with app.run_test(size=size) as pilot:
            await settle(pilot)
            await pilot.press("g", "t", "3", "enter")  # t3 has no goal
            await pilot.press("G")
            await pilot.pause()
            screen = app.annotation_screen
            assert screen.entry is not None and screen.entry.kind == "goal"
            dialog = screen.entry_bar.region
            assert not overlaps(dialog, app.annotation_screen.map_view.region), (
                size,
                dialog,
                app.annotation_screen.map_view.region,
            )
            await pilot.press("down")  # the second room is highlighted, the map shows it
            await pilot.pause()
            assert app.annotation_screen.map_view.highlight == "R102"
            await pilot.press("enter")
            await settle(pilot)
            assert ws.goal_of(app.session.current) == "R102" and app.annotation_screen.map_view.highlight is None
        ws.close(compact_now=False)


@run_async
async def test_seconds_count_from_when_the_model_is_ready_not_from_startup(tmp_path: Path) -> None:
    clock = [0.0]
    ws = Workspace.open(make_tiny_workspace(tmp_path / "ws"), "ana")

    class ColdModel(StandInModel):
        def predict(self, *args, **kwargs):
            if not self.warm:  # the first answer is slow (compiling, caches)
                clock[0] += 60.0
                self.warm = True
            return super().predict(*args, **kwargs)

    def slow_loader(say):
        clock[0] += 120.0  # loading (or, on a first run, training) the model takes two minutes
        model = ColdModel()
        model.warm = False
        return model, "stand-in"

    app = AnnotateApp(ws, model_loader=slow_loader, monotonic=lambda: clock[0], today=lambda: date(2026, 1, 5))
    async with app.run_test(size=(120, 36)) as pilot:
        await settle(pilot)
        assert app.session.current.id == "t1" and app.session.editor.suggested
        clock[0] += 7.0
        await pilot.press("enter")
        await settle(pilot)
        assert ws.record("t1").seconds == 7.0
        clock[0] += 4.0  # the next instruction counts from when it opened
        await pilot.press("S")
        assert ws.record("t2").seconds == 4.0
    ws.close(compact_now=False)


@run_async
async def test_seconds_keep_counting_when_the_annotator_worked_before_the_model_came(tmp_path: Path) -> None:
    clock = [0.0]
    ws = Workspace.open(make_tiny_workspace(tmp_path / "ws"), "ana")
    app = AnnotateApp(ws, model_loader=None, monotonic=lambda: clock[0], today=lambda: date(2026, 1, 5))
    async with app.run_test(size=(120, 36)) as pilot:
        await settle(pilot)
        clock[0] += 30.0
        await pilot.press("m", "e", "l", "1")  # an edit before any model answered (a whole frame is set)
        await pilot.pause()
        app._model_ready(StandInModel(), "stand-in")  # the model arrives late
        await settle(pilot)
        clock[0] += 5.0
        await pilot.press("S")
        assert ws.record("t1").seconds == 35.0
    ws.close(compact_now=False)


def progress_lines(app: AnnotateApp) -> list[str]:
    progress = app.annotation_screen.queue.query_one("#progress")
    strips = progress.render_lines(progress.region.reset_offset)
    return ["".join(seg.text for seg in strip).rstrip() for strip in strips]


@run_async
async def test_progress_keeps_three_whole_lines_with_a_filter_in_a_narrow_queue(tmp_path: Path) -> None:
    ws = Workspace.open(make_tiny_workspace(tmp_path / "ws"), "ana")
    app = AnnotateApp(ws, model_loader=None, monotonic=lambda: 100.0, today=lambda: date(2026, 1, 5))
    async with app.run_test(size=(100, 30)) as pilot:
        await settle(pilot)
        await pilot.press("slash", *"todo", "enter")
        await settle(pilot)
        lines = progress_lines(app)
        assert lines[0].startswith("0 / 3 done") and lines[1].startswith("today 0")
        assert lines[2] == "order: corpus", lines
        assert app.annotation_screen.queue.query_one("#filter").value == "todo"  # the filter shows where it is typed
        progress = app.annotation_screen.queue.query_one("#progress")
        width = progress.content_size.width
        assert width < len("order: corpus · filter: todo")  # the case that wrapped
        # wrapped, the text took four lines in the three-line panel and its end was cut off unseen
        assert progress.get_content_height(progress.content_size, app.size, width) == 3
    ws.close(compact_now=False)


@run_async
async def test_refused_make_keeps_its_reason_and_opens_no_dialog(tmp_path: Path) -> None:
    folder = make_tiny_workspace(
        tmp_path / "ws", {"e1": ("", "R101"), "t1": ("enter the second door on the left", "R102")}
    )
    ws = Workspace.open(folder, "ana")
    app = AnnotateApp(ws, model_loader=None, monotonic=lambda: 100.0, today=lambda: date(2026, 1, 5))
    async with app.run_test(size=(120, 36)) as pilot:
        await settle(pilot)
        assert app.session.current.id == "e1"
        await pilot.press("m")
        await pilot.pause()
        assert app.annotation_screen.entry is None
        assert "no tokens" in app.session.message
        await pilot.press("n", "v", "right", "f")  # a selection, then f: the entry names the selection
        await pilot.pause()
        assert app.annotation_screen.entry.title == "Frame for the selection"
        await pilot.press("e", "l", "2")
        await pilot.pause()
        assert [(s.start, s.end, str(s.frame)) for s in app.session.editor.spans] == [(0, 2, "EDL2")]
    ws.close(compact_now=False)


@run_async
async def test_reopening_resumes_with_the_cursor_where_it_was(tmp_path: Path) -> None:
    """Cursor moves are not edits (no draft), but a session killed after them resumes with the
    cursor there: they were lost before, the cursor came back at the last edit's position."""
    folder = make_tiny_workspace(tmp_path / "ws")
    ws = Workspace.open(folder, "ana")
    app = AnnotateApp(
        ws,
        model_loader=lambda say: (StandInModel(), "stand-in"),
        monotonic=lambda: 100.0,
        today=lambda: date(2026, 1, 5),
    )
    async with app.run_test(size=(120, 36)) as pilot:
        await settle(pilot)
        await pilot.press("right", "right", "right")  # untouched t1: only the cursor moves
        await pilot.press("n", "X", "right", "right", "m", "e", "l", "1")  # t2: an edit at token 2
        await pilot.pause()
        await pilot.press(*["right"] * 4)  # then only cursor moves, to token 6
        assert app.session.current.id == "t2" and app.session.editor.cursor == 6
        assert ws.status("t1") == "to do"  # cursor moves never turn an instruction into a draft
    ws.close(compact_now=False)  # as after a kill: nothing compacted, the journal is all there is

    again = Workspace.open(folder, "ana")
    assert again.view.position == "t2" and again.view.cursor == 6
    app2 = AnnotateApp(
        again,
        model_loader=lambda say: (StandInModel(), "stand-in"),
        monotonic=lambda: 100.0,
        today=lambda: date(2026, 1, 5),
    )
    async with app2.run_test(size=(120, 36)) as pilot:
        await settle(pilot)
        assert app2.session.current.id == "t2" and app2.session.editor.cursor == 6
        assert [(s.start, s.end, str(s.frame)) for s in app2.session.editor.spans] == [(2, 3, "EDL1")]
        await pilot.press("p")  # another instruction opens at its own cursor, not this one's
        assert app2.session.current.id == "t1" and app2.session.editor.cursor == 0
    again.close(compact_now=False)


def test_journal_view_cursor_follows_open_and_draft_entries(tmp_path: Path) -> None:
    from wayframe.corpus.annotation.workspace import read_journal, view_of

    ws = Workspace.open(make_tiny_workspace(tmp_path / "ws"), "ana")
    ws.open_instruction("t1")
    assert ws.view.cursor is None
    ws.open_instruction("t1", cursor=3)
    ws.open_instruction("t1", cursor=3)  # unchanged: nothing written
    assert ws.view.cursor == 3 and len(ws.journal.entries) == 2
    ws.save_draft("t1", ((0, 2, None),), 1, False)
    assert ws.view.cursor == 1
    ws.save_draft("t2", ((0, 1, None),), 0, False)  # a draft elsewhere leaves the open one's cursor
    assert ws.view.cursor == 1
    ws.open_instruction("t2")
    assert ws.view.position == "t2" and ws.view.cursor is None
    path = ws.journal.path
    ws.close(compact_now=False)
    reread = view_of(read_journal(path))
    assert (reread.position, reread.cursor) == ("t2", None)
    assert view_of(read_journal(path)[:4]).cursor == 1  # the fold and a fresh read agree
