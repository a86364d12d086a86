"""Whole annotation sessions driven with Textual's Pilot: accept, build from scratch, undo/redo,
quit, reopen, and find exactly what was done."""

from __future__ import annotations

import asyncio
import functools
from datetime import date
from pathlib import Path

import pytest

from tests.helpers.workspace import StandInModel, make_tiny_workspace, settle
from wayframe.annotate.app import AnnotateApp
from wayframe.corpus.annotation.workspace import Workspace, read_journal
from wayframe.corpus.store import read_table
from wayframe.schema.errors import WayframeError

SIZE = (120, 36)


def run_async(fn):
    """Run an async test body with asyncio (no pytest asyncio plugin needed)."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        return asyncio.run(fn(*args, **kwargs))

    return wrapper


def open_app(ws: Workspace, model: StandInModel | None = None, **kw) -> AnnotateApp:
    loader = (lambda say: (model, "stand-in")) if model is not None else None
    return AnnotateApp(ws, model_loader=loader, monotonic=lambda: 100.0, today=lambda: date(2026, 1, 5), **kw)


def spans(app: AnnotateApp) -> list[tuple[int, int, str | None]]:
    assert app.session.editor is not None
    return [(s.start, s.end, None if s.frame is None else str(s.frame)) for s in app.session.editor.spans]


@run_async
async def test_session_accept_build_undo_redo_quit_reopen(tmp_path: Path) -> None:
    folder = make_tiny_workspace(tmp_path / "ws")
    ws = Workspace.open(folder, "ana")
    model = StandInModel()
    app = open_app(ws, model)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        assert app.session.current.id == "t1"
        assert app.session.editor.suggested and spans(app) == [(0, 7, "EDL2")]
        assert app.annotation_screen.map_view.verdict.kind == "ok"
        await pilot.press("enter")  # accept the suggestion as it stands -> next unfinished
        await settle(pilot)
        assert model.learned == [("EDL2",)]  # learned online from the accepted annotation
        assert app.session.current.id == "t2"
        await pilot.press("u")  # undo stops at the pre-applied suggestion: it is where t2 starts
        assert spans(app) != [] and "X clears it" in app.session.message
        await pilot.press("X")  # start from scratch
        assert spans(app) == []
        await pilot.press(*["right"] * 5)  # to "take"
        await pilot.press(*["shift+right"] * 6)  # select "take the first door on the rigth"
        await pilot.press("m")  # make a segment; the frame entry opens
        await pilot.press("e", "d", "r", "1")  # e completes to ED; r, 1 fill side and ordinal: set at once
        await pilot.pause()
        assert spans(app) == [(5, 12, "EDR1")]
        assert app.annotation_screen.map_view.verdict.kind == "ok"
        await pilot.press("u")
        assert spans(app) == [(5, 12, None)]
        await pilot.press("u")
        assert spans(app) == []
        await pilot.press("ctrl+r", "ctrl+r")
        assert spans(app) == [(5, 12, "EDR1")]
        assert not app.session.editor.suggested
        await pilot.press("enter")
        await settle(pilot)
        assert app.session.current.id == "t3"
        await pilot.press("q")
    assert app.compacted_on_exit
    ws.close(compact_now=False)

    rows = {r["instruction_id"]: r for r in read_table(folder / "annotations.parquet", "annotations").to_pylist()}
    assert set(rows) == {"t1", "t2"}
    assert rows["t1"]["segments"] == [{"start": 0, "end": 7, "frame": "EDL2"}] and rows["t1"]["gold"]
    assert rows["t2"]["segments"] == [{"start": 5, "end": 12, "frame": "EDR1"}]
    assert all(r["annotator"] == "ana" and r["status"] == "done" for r in rows.values())

    again = Workspace.open(folder, "ana")
    assert again.record("t1").source == "suggestion" and again.record("t2").source == "edited"
    app2 = open_app(again, StandInModel())
    async with app2.run_test(size=SIZE) as pilot:
        await settle(pilot)
        assert app2.session.current.id == "t3"  # resumes where the annotator was
        assert "2 / 3 done" in str(app2.annotation_screen.queue.query_one("#progress").render())
        await pilot.press("p")
        assert app2.session.current.id == "t2" and spans(app2) == [(5, 12, "EDR1")]
    again.close()


@run_async
async def test_frame_entry_refuses_invalid_and_completes(tmp_path: Path) -> None:
    ws = Workspace.open(make_tiny_workspace(tmp_path / "ws"), "ana")
    app = open_app(ws)  # no model: annotate by hand
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        assert app.session.editor.spans == ()
        await pilot.press("f")
        assert "cursor is not on a segment" in app.session.message
        await pilot.press("m", "g")  # G completes to GH
        screen = app.annotation_screen
        assert screen.entry.frame.text == "GH"
        await pilot.press("d")  # D cannot follow GH... and H was completed already
        assert "refused" in screen.entry.message
        await pilot.press("enter")
        assert screen.entry.message == "GH is not a whole frame yet: type the side (L, R, S)"
        await pilot.press("s")  # S completes to Z: the frame is whole, and set without enter
        await pilot.pause()
        assert screen.entry is None
        assert spans(app) == [(0, 1, "GHSZ")]
        await pilot.press("exclamation_mark")  # cycle the action slot: G -> E (entity follows)
        assert spans(app) == [(0, 1, "EDSZ")]
        await pilot.press("enter")
        assert "does not reach the goal" in app.session.message  # a first enter warns...
        assert app.session.current.id == "t1"
    ws.close()


@run_async
async def test_alternatives_flag_skip_jump_and_goal_picking(tmp_path: Path) -> None:
    folder = make_tiny_workspace(tmp_path / "ws")
    ws = Workspace.open(folder, "ana")
    app = open_app(ws, StandInModel())
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        second = app.session.suggestions[1]
        await pilot.press("2")
        assert spans(app) == [(s.start, s.end, str(s.frame)) for s in second.segments]
        assert app.session.editor.suggested and app.session.applied == 2
        assert app.annotation_screen.map_view.verdict.kind == "elsewhere"
        await pilot.press("F")
        await pilot.press(*"wrong room")
        await pilot.press("enter")
        await settle(pilot)
        assert ws.record("t1").status == "flagged" and ws.record("t1").note == "wrong room"
        assert app.session.current.id == "t2"
        await pilot.press("S")
        assert ws.record("t2").status == "skipped"
        assert app.session.current.id == "t3"
        assert app.annotation_screen.map_view.verdict.kind in ("nogoal", "empty")
        await pilot.press("G")
        await pilot.press("1", "0", "1", "enter")  # type the room number, enter picks it
        await settle(pilot)
        assert ws.goal_of(app.session.current) == "R101"
        assert app.annotation_screen.map_view.verdict.kind in ("ok", "elsewhere", "empty")
        await pilot.press("g", *"t1", "enter")
        assert app.session.current.id == "t1"
        await pilot.press("g", *"zz", "enter")
        assert "no instruction with id 'zz'" in app.session.message
        await pilot.press("slash", *"flagged", "enter")
        assert app.annotation_screen.queue.shown_ids == ["t1"]
    ws.close()
    entries = read_journal(folder / "journals" / "ana.jsonl")
    assert [e.data["goal"] for e in entries if e.kind == "goal"] == ["R101"]


@run_async
async def test_stale_suggestion_never_overwrites_an_edit(tmp_path: Path) -> None:
    ws = Workspace.open(make_tiny_workspace(tmp_path / "ws"), "ana")
    app = open_app(ws, StandInModel())
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        await pilot.press("n")  # t2, suggestion pre-applied
        await settle(pilot)
        gen = app.session.editor.generation
        await pilot.press("X", "m")
        await pilot.press("escape")  # leave the new span without a frame
        suggestion = app.session.suggestions
        app.annotation_screen._suggestions_ready("t2", gen, suggestion)  # a late result tagged with an old generation
        assert spans(app) == [(0, 1, None)]
        app.annotation_screen._suggestions_ready(
            "t1", app.session.editor.generation, suggestion
        )  # for another instruction
        assert app.session.current.id == "t2" and spans(app) == [(0, 1, None)]
    ws.close()


@run_async
async def test_uncertainty_order_puts_smallest_margin_first(tmp_path: Path) -> None:
    ws = Workspace.open(make_tiny_workspace(tmp_path / "ws"), "ana")
    app = open_app(ws, StandInModel(), order="uncertainty")
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        margins = app.session.margins
        assert set(margins) == {"t1", "t2", "t3"}
        order = [r.id for r in app.annotation_screen.queue.rows]
        assert [margins[i] for i in order] == sorted(margins.values())
        await pilot.press("o")
        assert [r.id for r in app.annotation_screen.queue.rows] == ["t1", "t2", "t3"]
    ws.close()
    assert Workspace.open(ws.folder, "ana").view.order == "corpus"


def test_cli_compact_and_bad_model(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from wayframe.cli import main

    folder = make_tiny_workspace(tmp_path / "ws")
    assert main(["annotate", str(folder), "--compact"]) == 0
    assert "0 annotation rows written" in capsys.readouterr().out
    assert main(["annotate", str(folder), "--model", str(tmp_path / "nope.npz")]) == 2
    assert "no such model file" in capsys.readouterr().err
    assert main(["annotate", str(tmp_path / "nothing"), "--compact"]) == 2
    capsys.readouterr()
    assert main(["annotate", str(folder)]) == 2  # pytest's stdin is no terminal
    assert "needs an interactive terminal" in capsys.readouterr().err


@run_async
async def test_queue_file_restricts_and_orders_the_queue(tmp_path: Path) -> None:
    ws = Workspace.open(make_tiny_workspace(tmp_path / "ws"), "adjudicator")
    app = open_app(ws, StandInModel(), only=["t3", "t1"])
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        assert [r.id for r in app.annotation_screen.queue.rows] == ["t3", "t1"] and app.session.current.id == "t3"
        await pilot.press("n")
        assert app.session.current.id == "t1"
        assert "0 / 2 done" in str(app.annotation_screen.queue.query_one("#progress").render())
    ws.close()
    with pytest.raises(WayframeError, match="'zz' is not in the workspace"):
        open_app(Workspace.open(tmp_path / "ws", "other"), only=["zz"])


def test_read_queue_ids(tmp_path: Path) -> None:
    from wayframe.commands.annotate import read_queue_ids

    q = tmp_path / "queues" / "adjudication.jsonl"
    q.parent.mkdir()
    q.write_text('{"v": 1, "id": "t2", "reason": "x"}\n{"v": 1, "id": "t1"}\n')
    assert read_queue_ids("adjudication", str(tmp_path)) == ["t2", "t1"]
    q.write_text('{"v": 1, "id": "t2"}\n[1]\n')
    with pytest.raises(WayframeError, match="line 2: not a JSON object with an id"):
        read_queue_ids(str(q), str(tmp_path))
    with pytest.raises(WayframeError, match="no such file"):
        read_queue_ids("adjudication", str(tmp_path / "nowhere"))


@run_async
async def test_command_palette_runs_compaction(tmp_path: Path) -> None:
    folder = make_tiny_workspace(tmp_path / "ws")
    ws = Workspace.open(folder, "ana")
    app = open_app(ws, StandInModel())
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        await pilot.press("enter")  # accept t1
        await settle(pilot)
        await pilot.press("ctrl+p")
        await pilot.press(*"Compact journal")
        await pilot.pause(0.3)
        await pilot.press("enter")
        await settle(pilot)
        assert app.session.message.startswith("compacted: 1 annotation rows (1 from journals)")
        rows = read_table(folder / "annotations.parquet", "annotations").to_pylist()
        assert [(r["instruction_id"], r["annotator"]) for r in rows] == [("t1", "ana")]
    ws.close(compact_now=False)


@run_async
async def test_uncertainty_order_is_recomputed_after_learning(tmp_path: Path) -> None:
    ws = Workspace.open(make_tiny_workspace(tmp_path / "ws"), "ana")
    app = open_app(ws, StandInModel(), order="uncertainty")
    async with app.run_test(size=SIZE) as pilot:
        app.annotation_screen.RERANK_EVERY = 1
        await settle(pilot)
        before = dict(app.session.margins)
        await pilot.press("enter")  # accept: learn (the stand-in always changes) -> re-rank
        await settle(pilot)
        assert app.session.suggester.version == 1
        assert set(app.session.margins) == {"t2", "t3"}  # the finished t1 is no longer ranked
        assert all(app.session.suggester.cached(i) is not None for i in app.session.margins)  # with the new weights
        assert all(app.session.margins[i] == app.session.suggester.cached(i)[0].margin for i in app.session.margins)
        assert set(before) == {"t1", "t2", "t3"}
    ws.close()
