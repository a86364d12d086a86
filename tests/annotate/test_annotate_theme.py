"""The annotation UI's colours come from its registered Textual theme: the app starts in it, and a
theme that sets one of the variables recolours the panels that draw their own text when switched to."""

from __future__ import annotations

import asyncio
from datetime import date
from pathlib import Path

from rich.color import Color
from textual.theme import Theme

from tests.helpers.workspace import StandInModel, make_tiny_workspace, settle
from wayframe.annotate.app import AnnotateApp
from wayframe.annotate.queue_order import next_unfinished, ordered
from wayframe.annotate.theme import COLOURS, WAYFRAME_THEME, Palette, frame_variable
from wayframe.corpus.annotation.workspace import Workspace
from wayframe.schema.frames import VALID_FRAMES


def test_every_frame_has_its_own_colour_variable() -> None:
    names = [frame_variable(f) for f in VALID_FRAMES]
    assert all(name in COLOURS for name in [*names, frame_variable(None)])
    assert len({COLOURS[name] for name in names}) == len(VALID_FRAMES)  # 18 frames, 18 colours


def test_palette_takes_a_themes_value_and_falls_back_on_unreadable_ones() -> None:
    colours = Palette({"verdict-ok": "#123456", "map-hall": "not a colour"})
    assert colours["verdict-ok"].triplet == (0x12, 0x34, 0x56)
    assert colours["map-hall"] == Color.parse(COLOURS["map-hall"])  # the default, not an error
    assert colours["queue-id"] == Color.parse(COLOURS["queue-id"])  # not set by the theme


def test_queue_order_by_uncertainty_and_the_next_unfinished_wraps() -> None:
    class Inst:
        def __init__(self, iid: str) -> None:
            self.id = iid

    status = {"a": "done", "b": "to do", "c": "to do", "d": "flagged"}.__getitem__
    items = [Inst(i) for i in "abcd"]
    by_margin = ordered(items, "uncertainty", {"a": 0.1, "b": 5.0, "c": 2.0}, status)
    assert [i.id for i in by_margin] == ["c", "b", "a", "d"]  # unfinished first, smallest margin first
    assert [i.id for i in ordered(items, "corpus", {"a": 0.1}, status)] == ["a", "b", "c", "d"]
    assert next_unfinished(["a", "b", "c", "d"], "c", status) == "b"  # wraps round past the finished
    assert next_unfinished(["a", "b", "d"], "b", status) is None  # never the instruction itself


def test_app_starts_in_its_theme_and_redraws_in_a_theme_that_overrides_a_colour(tmp_path: Path) -> None:
    async def run() -> None:
        ws = Workspace.open(make_tiny_workspace(tmp_path / "ws"), "ana")
        app = AnnotateApp(
            ws,
            model_loader=lambda say: (StandInModel(), "stand-in"),
            monotonic=lambda: 100.0,
            today=lambda: date(2026, 1, 5),
        )
        async with app.run_test(size=(120, 36)) as pilot:
            await settle(pilot)
            assert app.theme == WAYFRAME_THEME.name
            screen = app.annotation_screen
            assert screen.map_view.verdict is not None and screen.map_view.verdict.kind == "ok"

            def verdict_colour() -> tuple[int, int, int] | None:
                _, style = screen.map_view._lines[-1][0]
                return None if style.color is None else style.color.triplet

            def segment_colour() -> tuple[int, int, int] | None:
                text = screen.instruction_view._shown
                first = next(s for s in text.spans if s.start == 0)  # the first token, in its segment
                return first.style.color.triplet

            assert verdict_colour() == Color.parse(COLOURS["verdict-ok"]).triplet
            assert segment_colour() == Color.parse(COLOURS["frame-edl2"]).triplet  # t1 is suggested as EDL2
            app.register_theme(
                Theme(name="override", primary="#0178D4", variables={"verdict-ok": "#123456", "frame-edl2": "#654321"})
            )
            app.theme = "override"
            await pilot.pause()
            await pilot.pause()
            assert verdict_colour() == (0x12, 0x34, 0x56)
            assert segment_colour() == (0x65, 0x43, 0x21)
        ws.close(compact_now=False)

    asyncio.run(run())
