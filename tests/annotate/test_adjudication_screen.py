"""The adjudication screen driven with Pilot: versions side by side with their verdicts and
differences, take a version, edit one, reject with a reason; what lands in the journal."""

from __future__ import annotations

from pathlib import Path

from tests.annotate.test_annotate_app import run_async
from tests.helpers.review import disputed_workspace, review_app
from tests.helpers.workspace import settle
from wayframe.annotate.review import Review
from wayframe.annotate.screens.adjudication import AdjudicationScreen, open_adjudication
from wayframe.corpus.annotation.adjudicate import adjudicate_workspace, read_queue
from wayframe.corpus.annotation.workspace import read_journal
from wayframe.corpus.datasets.dataset import load_dataset

SIZE = (120, 36)


def test_versions_differences_and_verdicts(tmp_path: Path) -> None:
    ws = disputed_workspace(tmp_path / "ws")
    app = review_app(ws)
    review = Review(app.ws)
    assert review.ids == ["t1", "t2"] and "disagree" in review.reasons["t1"]
    v = review.versions("t1")
    assert [(x.annotator, x.frames, x.verdict.kind) for x in v] == [
        ("alice", "EDL2", "ok"),
        ("bob", "EDL1", "elsewhere"),
    ]
    assert "room 101" in v[1].verdict.text
    assert review.differing("t1") == frozenset(range(7))  # every token has another frame
    assert review.differing("t2") == frozenset(range(6))  # bob starts 5 tokens earlier: I- where alice has B-
    app.ws.close(compact_now=False)


@run_async
async def test_take_a_version_then_adjudication_makes_it_gold(tmp_path: Path) -> None:
    ws = disputed_workspace(tmp_path / "ws")
    app = review_app(ws)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        open_adjudication(app, Review(app.ws))
        await pilot.pause()
        screen = app.screen
        assert isinstance(screen, AdjudicationScreen) and screen.current == "t1"
        await pilot.press("1", "n", "2")  # typed in one burst: t1 takes alice, t2 takes bob
        await pilot.pause()
        assert screen.current == "t2"
        assert app.ws.record("t1").segments[0].frame.__str__() == "EDL2"
        assert app.ws.record("t2").segments[0].start == 0
        await pilot.press("9")  # no ninth version: refused, nothing written
        await pilot.pause()
        assert "no version 9" in screen.message
        await pilot.press("escape")
        await pilot.pause()
        assert app.screen is app.annotation_screen
    app.ws.close()
    result, queue = adjudicate_workspace(ws, rule="unanimous")
    assert read_queue(queue) == []
    gold = load_dataset(ws)
    assert gold.gold("t1").annotator == "adjudicator" and str(gold.gold("t1").segments[0].frame) == "EDL2"
    assert gold.gold("t2").segments == gold.annotation("t2", "bob").segments


@run_async
async def test_reject_with_a_reason_typed_without_pauses(tmp_path: Path) -> None:
    ws = disputed_workspace(tmp_path / "ws")
    app = review_app(ws)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        open_adjudication(app, Review(app.ws))
        await pilot.pause()
        await pilot.press("R", *"two routes", "enter")
        await pilot.pause()
        screen = app.screen
        assert isinstance(screen, AdjudicationScreen)
        assert "rejected t1: two routes" in screen.message
        await pilot.press("R", "enter")  # an empty reason is refused
        await pilot.pause()
        assert "needs a reason" in screen.message
        await pilot.press("escape", "n")
        await pilot.pause()
        assert screen.current == "t2"
    app.ws.close()
    entries = [e for e in read_journal(ws / "journals" / "adjudicator.jsonl") if e.kind == "reject"]
    assert [(e.instruction, e.data["reason"]) for e in entries] == [("t1", "two routes")]
    result, queue = adjudicate_workspace(ws, rule="unanimous")
    assert result.rejected == ("t1",) and [e["id"] for e in read_queue(queue)] == ["t2"]


@run_async
async def test_edit_opens_the_version_in_the_annotation_screen(tmp_path: Path) -> None:
    ws = disputed_workspace(tmp_path / "ws")
    app = review_app(ws)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        open_adjudication(app, Review(app.ws))
        await pilot.pause()
        await pilot.press("down", "e")
        await pilot.pause()
        assert app.screen is app.annotation_screen
        assert app.session.current.id == "t1"
        assert [(s.start, s.end, str(s.frame)) for s in app.session.editor.spans] == [(0, 7, "EDL1")]  # bob's
    app.ws.close(compact_now=False)


@run_async
async def test_the_adjudication_queue_opens_on_the_adjudication_screen(tmp_path: Path) -> None:
    ws = disputed_workspace(tmp_path / "ws")
    from wayframe.annotate.app import AnnotateApp
    from wayframe.corpus.annotation.workspace import Workspace

    opened = Workspace.open(ws, "adjudicator")
    review = Review(opened)
    app = AnnotateApp(opened, only=review.ids, review=review)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        assert isinstance(app.screen, AdjudicationScreen) and app.screen.current == "t1"
        titles = [c.title for c in app.get_system_commands(app.screen)]
        assert {"Adjudicate", "Annotator progress", "Export dataset version"} <= set(titles)
    opened.close(compact_now=False)


@run_async
async def test_export_from_the_palette_runs_in_a_worker(tmp_path: Path, monkeypatch) -> None:
    from wayframe.annotate.review_commands import export_in_background

    monkeypatch.setenv("WAYFRAME_EXPORTS", str(tmp_path / "exports"))
    ws = disputed_workspace(tmp_path / "ws")
    app = review_app(ws)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        worker = export_in_background(app)
        await worker.wait()
        await settle(pilot)
        assert app.last_export.spec == "ws@v1" and (tmp_path / "exports" / "ws" / "v1" / "manifest.json").is_file()
        export_in_background(app)
        await settle(pilot)
        assert not app.last_export.created  # nothing changed: no second version
    app.ws.close(compact_now=False)
