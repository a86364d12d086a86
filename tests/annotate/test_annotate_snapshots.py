"""Snapshots (pytest-textual-snapshot) of the annotation screen, the help screen and each verdict
state, on the tiny hand-made workspace with the stand-in model: fixed size, fixed clocks, no random.
The SVGs live in tests/snapshots/__snapshots__/; regenerate with `pytest --snapshot-update` and
check them by eye."""

from __future__ import annotations

from datetime import date
from pathlib import Path

from tests.helpers.workspace import StandInModel, make_tiny_workspace, settle
from wayframe.annotate.app import AnnotateApp
from wayframe.corpus.annotation.workspace import Workspace


def make_app(tmp_path: Path) -> AnnotateApp:
    ws = Workspace.open(make_tiny_workspace(tmp_path / "ws"), "ana")
    return AnnotateApp(
        ws,
        model_loader=lambda say: (StandInModel(), "stand-in"),
        monotonic=lambda: 100.0,
        today=lambda: date(2026, 1, 5),
    )


SEEN: dict[str, object] = {}


def keys(*presses: str):
    """A run_before that lets the model answer, presses the keys, and waits for the workers again;
    it keeps the verdict on screen in SEEN (the app has exited once snap_compare returns)."""

    async def run(pilot) -> None:
        await settle(pilot)
        if presses:
            await pilot.press(*presses)
        await settle(pilot)
        await pilot.wait_for_scheduled_animations()
        await pilot.pause(0.2)
        SEEN["verdict"] = pilot.app.annotation_screen.map_view.verdict

    return run


def test_main_screen_120x36_suggestion_reaches_goal(snap_compare, tmp_path: Path) -> None:
    app = make_app(tmp_path)
    assert snap_compare(app, terminal_size=(120, 36), run_before=keys())
    assert SEEN["verdict"].kind == "ok"


def test_main_screen_100x30_with_selection(snap_compare, tmp_path: Path) -> None:
    app = make_app(tmp_path)
    assert snap_compare(app, terminal_size=(100, 30), run_before=keys("right", "shift+right", "shift+right"))


def test_help_screen(snap_compare, tmp_path: Path) -> None:
    assert snap_compare(make_app(tmp_path), terminal_size=(120, 36), run_before=keys("question_mark"))


def test_help_screen_frame_guidelines(snap_compare, tmp_path: Path) -> None:
    assert snap_compare(make_app(tmp_path), terminal_size=(120, 36), run_before=keys("question_mark", "end"))


def test_verdict_reaches_another_room(snap_compare, tmp_path: Path) -> None:
    app = make_app(tmp_path)
    assert snap_compare(app, terminal_size=(120, 36), run_before=keys("2"))
    assert SEEN["verdict"].text.startswith("reaches room 101 instead of room 102")


def test_verdict_impossible_frame(snap_compare, tmp_path: Path) -> None:
    app = make_app(tmp_path)
    assert snap_compare(app, terminal_size=(120, 36), run_before=keys("f", "e", "d", "l", "3"))
    assert SEEN["verdict"].text.startswith("frame 1 (EDL3) is impossible here: only two doors on the left")


def test_verdict_without_goal(snap_compare, tmp_path: Path) -> None:
    app = make_app(tmp_path)
    assert snap_compare(app, terminal_size=(120, 36), run_before=keys("g", "t", "3", "enter"))
    assert SEEN["verdict"].kind == "nogoal"


def test_frame_entry_dialog(snap_compare, tmp_path: Path) -> None:
    app = make_app(tmp_path)
    assert snap_compare(app, terminal_size=(120, 36), run_before=keys("X", "m", "e", "x"))


def test_main_screen_80x24_stays_usable(snap_compare, tmp_path: Path) -> None:
    """The compact layout: a narrower queue, the map still there with its doors drawn as doors."""
    app = make_app(tmp_path)
    assert snap_compare(app, terminal_size=(80, 24), run_before=keys("right", "shift+right"))
    assert SEEN["verdict"].kind == "ok"


def test_main_screen_80x24_map_hidden(snap_compare, tmp_path: Path) -> None:
    """M hides the map: the suggestions take its room."""
    assert snap_compare(make_app(tmp_path), terminal_size=(80, 24), run_before=keys("M"))


def test_main_screen_no_color(snap_compare, tmp_path: Path, monkeypatch) -> None:
    """NO_COLOR (Textual draws in monochrome): segments are marked in the text, the cursor is in
    reverse video, the route is drawn in heavy lines, the goal as a diamond."""
    monkeypatch.setenv("NO_COLOR", "1")
    app = make_app(tmp_path)
    assert app.no_color
    assert snap_compare(app, terminal_size=(120, 36), run_before=keys("X", "a", "m", *"edl2"))


def test_neighbouring_segments_with_one_frame_are_told_apart(snap_compare, tmp_path: Path) -> None:
    """Two segments side by side with the same frame: boundary marks and alternating shade."""
    app = make_app(tmp_path)
    assert snap_compare(app, terminal_size=(120, 36), run_before=keys("right", "right", "right", "s"))
