"""Practice mode (hidden gold, no model, its own journal, scored per instruction and in total) and
the progress and practice-score screens, driven with Pilot."""

from __future__ import annotations

from datetime import date
from pathlib import Path

from tests.annotate.test_annotate_app import run_async
from tests.helpers.review import disputed_workspace, review_app
from tests.helpers.workspace import make_tiny_workspace, settle
from wayframe.annotate.app import AnnotateApp
from wayframe.annotate.practice import open_practice
from wayframe.annotate.screens.practice_score import PracticeScoreScreen
from wayframe.annotate.screens.progress import ProgressScreen
from wayframe.annotate.state import Span
from wayframe.corpus.annotation.adjudicate import adjudicate_workspace
from wayframe.corpus.annotation.practice import practice_path, practice_report
from wayframe.corpus.annotation.workspace import Workspace, compact, journal_path
from wayframe.corpus.store import read_table
from wayframe.schema.frames import Frame

SIZE = (120, 36)


def gold_workspace(tmp_path: Path) -> Path:
    """The tiny workspace with gold on t1 (EDL2) and t2 (EDR1), agreed by alice and bob."""
    ws = make_tiny_workspace(tmp_path / "ws")
    from tests.helpers.review import segs

    for who in ("alice", "bob"):
        w = Workspace.open(ws, who)
        w.save_annotation("t1", segs(((0, 7, "EDL2"),)))
        w.save_annotation("t2", segs(((5, 11, "EDR1"),)))
        w.close()
    adjudicate_workspace(ws)
    return ws


def test_practice_scores_against_the_hidden_gold(tmp_path: Path) -> None:
    from tests.helpers.review import segs

    ws = gold_workspace(tmp_path)
    p = open_practice(ws, "trainee")
    assert p.practice_ids() == ["t1", "t2"] and p.dataset.annotations == ()  # the gold is hidden
    seen = []
    p.on_scored = seen.append
    p.save_annotation("t1", segs(((0, 7, "EDL2"),)))  # exactly the gold
    p.save_annotation("t2", segs(((0, 11, "EDR1"),)))  # right frame, longer segment
    assert [(s.exact, s.frames, s.same_room) for s in seen] == [(True, True, True), (False, True, True)]
    p.save_annotation("t2", segs(((0, 11, "EDR2"),)))  # redone: another frame, another room
    assert (p.last_score.exact, p.last_score.frames, p.last_score.same_room) == (False, False, False)
    p.close()
    report = practice_report(ws, "trainee")
    assert [s.instruction for s in report.scores] == ["t1", "t2"] and report.total("exact") == 1
    assert report.summary().startswith("practice: 2 of 2 instructions; exact segments 1/2 (50%)")
    # kept apart: its own journal; compaction and the annotations table never see it
    assert practice_path(ws, "trainee").is_file() and not journal_path(ws, "trainee").exists()
    compact(ws)
    assert "trainee" not in read_table(ws / "annotations.parquet", "annotations").column("annotator").to_pylist()


@run_async
async def test_practice_in_the_ui_shows_no_gold_and_scores_an_accept(tmp_path: Path) -> None:
    ws = gold_workspace(tmp_path)
    p = open_practice(ws, "trainee")
    app = AnnotateApp(p, only=p.practice_ids(), monotonic=lambda: 100.0, today=lambda: date(2026, 1, 5))
    p.on_scored = lambda s: app.notify(s.describe())
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        assert app.session.current.id == "t1" and app.session.editor.spans == ()  # gold not pre-applied
        assert app.session.suggestions == ()
        app.session.edit(lambda ed: ed.apply((Span(0, 7, Frame.parse("EDL1")),)))
        await pilot.press("enter")
        await settle(pilot)
        assert p.last_score is not None and p.last_score.instruction == "t1" and not p.last_score.frames
        app.push_screen(PracticeScoreScreen(p.report()))
        await pilot.pause()
        screen = app.screen
        assert isinstance(screen, PracticeScoreScreen) and screen.report.n == 1
        assert "exact segments 0/1" in str(screen.query_one("#practice-summary").render())
        await pilot.press("escape")
        await pilot.pause()
        assert app.screen is app.annotation_screen
    p.close()


@run_async
async def test_progress_screen_lists_every_annotator(tmp_path: Path) -> None:
    ws = disputed_workspace(tmp_path / "ws")
    app = review_app(ws)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        app.ws.reject("t1", "unclear")
        app.push_screen(ProgressScreen(app.ws.folder, app.ws.annotator, len(app.ws.instructions)))
        await pilot.pause()
        screen = app.screen
        assert isinstance(screen, ProgressScreen)
        figures = {r.annotator: r.counts() for r in screen.rows}
        assert figures == {"adjudicator": (0, 0, 0, 0, 1), "alice": (2, 0, 0, 0, 0), "bob": (2, 0, 0, 0, 0)}
        await pilot.press("escape")
        await pilot.pause()
        assert app.screen is app.annotation_screen
    app.ws.close(compact_now=False)
