"""Keys typed in a burst are applied in order, in every entry (frame, flag note, jump, filter, goal):
whole commands typed with no pause through Pilot, and as a burst of Key messages posted to the app
at once (all queued before the first is handled, as a fast typist's keys arrive)."""

from __future__ import annotations

import asyncio
import functools
from datetime import date
from pathlib import Path

from textual import events

from tests.helpers.workspace import StandInModel, make_tiny_workspace, settle
from wayframe.annotate.app import AnnotateApp
from wayframe.corpus.annotation.workspace import Workspace

SIZE = (120, 36)


def run_async(fn):
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        return asyncio.run(fn(*args, **kwargs))

    return wrapper


def open_app(tmp_path: Path, model: bool = True) -> tuple[Workspace, AnnotateApp]:
    ws = Workspace.open(make_tiny_workspace(tmp_path / "ws"), "ana")
    loader = (lambda say: (StandInModel(), "stand-in")) if model else None
    return ws, AnnotateApp(ws, model_loader=loader, monotonic=lambda: 100.0, today=lambda: date(2026, 1, 5))


def burst(app: AnnotateApp, keys: list[str]) -> None:
    """Post every key to the app before any is handled."""
    for key in keys:
        char = key if len(key) == 1 else {"space": " "}.get(key)
        event = events.Key(key, char)
        event.set_sender(app)
        app.post_message(event)


def spans(app: AnnotateApp) -> list[tuple[int, int, str | None]]:
    return [(s.start, s.end, None if s.frame is None else str(s.frame)) for s in app.session.editor.spans]


@run_async
async def test_frame_typed_in_a_burst_is_set_whole_without_enter(tmp_path: Path) -> None:
    ws, app = open_app(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        assert spans(app) == [(0, 7, "EDL2")]
        burst(app, list("fedl1"))  # f opens the frame entry; edl1 is the whole frame
        await settle(pilot)
        assert spans(app) == [(0, 7, "EDL1")] and app.annotation_screen.entry is None
        await pilot.press(*"fedl")  # no ordinal yet: the entry waits for it
        assert app.annotation_screen.entry is not None and spans(app) == [(0, 7, "EDL1")]
        await pilot.press("3")
        assert spans(app) == [(0, 7, "EDL3")]
        await pilot.press(*"feds", "z")  # s completes EDSZ; the z typed after it goes nowhere
        assert spans(app) == [(0, 7, "EDSZ")] and app.session.editor.cursor == 0
        burst(app, ["X", "m", *"edr1", "l"])  # make a segment, its frame, then move on: in order
        await settle(pilot)
        assert spans(app) == [(0, 1, "EDR1")] and app.session.editor.cursor == 1
    ws.close(compact_now=False)


@run_async
async def test_flag_jump_filter_and_goal_take_a_burst_in_order(tmp_path: Path) -> None:
    ws, app = open_app(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        burst(app, ["F", *"door", "space", *"hidden", "enter"])  # flag t1 with a note, go on
        await settle(pilot)
        assert ws.record("t1").status == "flagged" and ws.record("t1").note == "door hidden"
        assert app.session.current.id == "t2"
        burst(app, ["g", *"t3", "enter", "G", *"102", "enter"])  # jump to t3, pick its goal
        await settle(pilot)
        assert app.session.current.id == "t3" and ws.goal_of(app.session.current) == "R102"
        burst(app, ["slash", *"flag:yes", "enter", "n"])  # filter, then next in the filtered queue
        await settle(pilot)
        assert app.annotation_screen.queue.shown_ids == ["t1"] and app.session.current.id == "t1"
        burst(app, ["slash", *["backspace"] * 8, "enter"])  # clear the filter: the cursor stays
        await settle(pilot)
        assert len(app.annotation_screen.queue.shown_ids) == 3 and app.session.current.id == "t1"
    ws.close(compact_now=False)


@run_async
async def test_a_fast_double_enter_does_not_accept_an_instruction_not_yet_seen(tmp_path: Path) -> None:
    ws, app = open_app(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        burst(app, ["enter", "enter"])  # the second lands before t2 and its suggestion are painted
        await settle(pilot)
        assert ws.status("t1") == "done" and ws.status("t2") != "done"
        assert app.session.current.id == "t2" and "not on screen yet" in app.session.message
        await pilot.press("enter")  # now it has been seen: the usual warning (t2's best misses its goal)
        assert "does not reach the goal" in app.session.message
        await pilot.press("enter")
        await settle(pilot)
        assert ws.status("t2") == "done", app.session.message
    ws.close(compact_now=False)


@run_async
async def test_marker_follows_undo_redo_and_undo_stops_at_the_suggestion(tmp_path: Path) -> None:
    ws, app = open_app(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        se = app.session
        assert se.applied_rank() == 1
        await pilot.press("2")
        assert se.applied_rank() == 2
        await pilot.press("u")  # back to the pre-applied best: the marker is on 1 again
        assert se.applied_rank() == 1 and app.annotation_screen.suggestions_view.applied == 1
        await pilot.press("ctrl+r")
        assert se.applied_rank() == 2
        await pilot.press("u", "u")  # past the pre-applied suggestion: it stays, with a reason
        assert spans(app) == [(s.start, s.end, str(s.frame)) for s in se.suggestions[0].segments]
        assert "X clears it" in se.message
    ws.close(compact_now=False)


@run_async
async def test_uncertainty_order_starts_at_the_most_uncertain_and_next_follows_it(tmp_path: Path) -> None:
    ws, app = open_app(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        assert app.session.current.id == "t1"
        await pilot.press("n", "n")  # t3: the last in corpus order
        await pilot.press("o")
        await settle(pilot)
        order = [r.id for r in app.annotation_screen.queue.rows]
        margins = app.session.margins
        assert [margins[i] for i in order] == sorted(margins.values())
        assert app.session.current.id == order[0], (order, margins)  # the most uncertain, not where we were
        await pilot.press("enter")
        if "does not reach the goal" in app.session.message:
            await pilot.press("enter")  # accept anyway
        await settle(pilot)
        assert app.session.current.id == order[1]  # accept goes on in this order
        await pilot.press("N")
        await settle(pilot)
        assert app.session.current.id == order[2]
    ws.close(compact_now=False)


@run_async
async def test_boundary_and_segment_keys_in_a_burst(tmp_path: Path) -> None:
    ws, app = open_app(tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        assert spans(app) == [(0, 7, "EDL2")]
        burst(app, ["l", "l", "left_parenthesis", "end", "h", "right_parenthesis", "home", "greater_than_sign"])
        await settle(pilot)
        assert spans(app) == [(2, 6, "EDL2")] and app.session.editor.cursor == 2  # `>`: to the segment
        burst(app, ["home", "a", "m", *"gh", "s"])  # select the phrase, make it GHSZ (no enter)
        await settle(pilot)
        assert spans(app) == [(0, 7, "GHSZ")]  # no cue after "enter": the phrase is the whole text
    ws.close(compact_now=False)
