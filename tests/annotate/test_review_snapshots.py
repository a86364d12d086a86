"""Snapshots of the review screens (pytest-textual-snapshot) on the disputed tiny workspace: the
adjudication screen with two versions, their differences and verdicts. Regenerate with
`pytest --snapshot-update` and check them by eye."""

from __future__ import annotations

from pathlib import Path

from tests.helpers.review import disputed_workspace, review_app
from tests.helpers.workspace import settle
from wayframe.annotate.review import Review
from wayframe.annotate.screens.adjudication import AdjudicationScreen, open_adjudication

SEEN: dict[str, object] = {}


def adjudication(*presses: str):
    async def run(pilot) -> None:
        await settle(pilot)
        open_adjudication(pilot.app, Review(pilot.app.ws))
        await pilot.pause()
        if presses:
            await pilot.press(*presses)
        await pilot.pause(0.1)
        screen = pilot.app.screen
        assert isinstance(screen, AdjudicationScreen)
        SEEN["versions"] = [(v.annotator, v.frames, v.verdict.kind) for v in screen.versions]

    return run


def test_adjudication_screen_120x36(snap_compare, tmp_path: Path) -> None:
    app = review_app(disputed_workspace(tmp_path / "ws"))
    assert snap_compare(app, terminal_size=(120, 36), run_before=adjudication())
    assert SEEN["versions"] == [("alice", "EDL2", "ok"), ("bob", "EDL1", "elsewhere")]


def test_adjudication_screen_80x24_second_instruction(snap_compare, tmp_path: Path) -> None:
    app = review_app(disputed_workspace(tmp_path / "ws"))
    assert snap_compare(app, terminal_size=(80, 24), run_before=adjudication("n", "down"))
    assert SEEN["versions"] == [("alice", "EDR1", "ok"), ("bob", "EDR1", "ok")]


def test_adjudication_screen_no_color_keeps_differences_visible(snap_compare, tmp_path: Path, monkeypatch) -> None:
    """Without colour the differing tokens are still underlined and each segment starts with `|`
    and ends with its frame, so the versions can be told apart."""
    monkeypatch.setenv("NO_COLOR", "1")
    app = review_app(disputed_workspace(tmp_path / "ws"))
    assert snap_compare(app, terminal_size=(100, 30), run_before=adjudication("n"))
    assert SEEN["versions"] == [("alice", "EDR1", "ok"), ("bob", "EDR1", "ok")]


def test_differing_tokens_are_underlined_not_only_coloured(tmp_path: Path) -> None:
    from wayframe.annotate.screens.adjudication import version_text
    from wayframe.annotate.theme import COLOURS, Palette

    app = review_app(disputed_workspace(tmp_path / "ws"))
    review = Review(app.ws)
    versions = review.versions("t2")
    differing = review.differing("t2", versions)
    text = version_text(review, "t2", versions[1], differing, Palette(COLOURS))
    plain = text.plain
    assert plain.startswith("|walk") and plain.endswith("on the[EDR1] rigth")
    underlined = {plain[s.start : s.end] for s in text.spans if s.style.underline}
    assert underlined == {"walk", "down", "the", "hall", ",", "take"}  # bob's extra tokens, and B- vs I- at "take"
    app.ws.close(compact_now=False)
