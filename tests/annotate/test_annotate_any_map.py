"""Annotating on any map, driven with Textual's Pilot: a workspace made from the second building's
corpus with the shipped model (trained on building 1) suggesting on building 2's map, the map pane's
view, zoom and pan keys; and a workspace holding instructions on two maps, through import (`--map`),
the UI, compaction, validation and export."""

from __future__ import annotations

import asyncio
import functools
import json
from datetime import date
from pathlib import Path

import pytest

from tests.helpers.workspace import make_tiny_workspace, settle
from wayframe.annotate.app import AnnotateApp
from wayframe.annotate.suggest import load_suggestion_model
from wayframe.cli import main
from wayframe.corpus.annotation.workspace import Workspace
from wayframe.corpus.store import read_table
from wayframe.corpus.world.render import render_map

ROOT = Path(__file__).parents[2]
BUILDING2 = ROOT / "corpus" / "data" / "building2"
BUILDING2_MAP = ROOT / "corpus" / "data" / "building2_map.json"
SIZE = (120, 36)


def run_async(fn):
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        return asyncio.run(fn(*args, **kwargs))

    return wrapper


def open_app(ws: Workspace, **kw) -> AnnotateApp:
    return AnnotateApp(
        ws,
        model_loader=lambda say: load_suggestion_model(None, say),  # the shipped fs-backend, trained on building 1
        monotonic=lambda: 100.0,
        today=lambda: date(2026, 1, 5),
        **kw,
    )


async def accept(pilot, app: AnnotateApp) -> None:
    """Enter accepts; a verdict that misses the goal asks for a second enter."""
    iid = app.session.current.id
    await pilot.press("enter")
    await settle(pilot)
    if app.session.current.id == iid:
        await pilot.press("enter")
        await settle(pilot)
    assert app.session.current.id != iid


def pane_text(app: AnnotateApp) -> str:
    view = app.annotation_screen.map_view
    return "\n".join("".join(text for text, _ in line) for line in view._lines)


@run_async
async def test_building2_suggestion_verdict_goal_picker_and_view(tmp_path: Path) -> None:
    Workspace.open(tmp_path / "ws", "ana", create_from=str(BUILDING2)).close(compact_now=False)
    assert {p.name for p in (tmp_path / "ws" / "maps").iterdir()} == {"building2.json"}
    new = tmp_path / "new.jsonl"  # one instruction on building 2 still without a goal
    new.write_text(
        json.dumps({"id": "b2-new", "text": "take the second door on the left", "map": "building2", "start": "J6@0"})
    )
    assert main(["corpus", "import", str(new), "--into", str(tmp_path / "ws")]) == 0
    ws = Workspace.open(tmp_path / "ws", "ana")
    app = open_app(ws)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        se, screen = app.session, app.annotation_screen
        mv = screen.map_view
        assert se.current.id == "s0001" and se.current.map_id == "building2"
        assert mv.graph is ws.dataset.maps["building2"] and mv.graph.graph["name"] == "building2"
        # the model trained on building 1 suggests on building 2's map, and its best one is pre-applied;
        # each suggestion's end is where its frames lead on building 2
        assert se.suggestions and se.editor.suggested
        sim = ws.simulator("building2")
        for s in se.suggestions:
            result = sim.follow(se.current.start, [seg.frame for seg in s.segments])
            assert (s.destination, s.failed_at) == (result.destination, result.failed_at)
        for _ in range(30):  # the first instruction with a suggestion that reaches its goal
            if any(s.reaches(se.current.goal) for s in se.suggestions):
                break
            await pilot.press("n")
            await settle(pilot)
        best = next(s for s in se.suggestions if s.reaches(se.current.goal))
        await pilot.press(str(best.rank))
        await settle(pilot)
        iid, room = se.current.id, mv.graph.nodes[se.current.goal]["label"]
        assert mv.verdict.kind == "ok" and mv.verdict.text == f"reaches the goal, room {room}"
        # 170 m of floor in the pane is not legible: the pane shows the route, start and goal
        assert mv.view is not None and mv.view.scale < 3.0
        w, h = mv._floor_size()
        drawn = render_map(mv.graph, width=w, height=h, view=mv.view)
        assert {se.current.start.node, se.current.goal} | set(mv.verdict.route) <= set(drawn.cells)
        assert "◆" in pane_text(app) and room in pane_text(app) and "m per cell" in mv.border_subtitle

        scale = mv.view.scale
        await pilot.press("plus")
        assert mv.view.scale == pytest.approx(scale / 1.5)
        centre = mv.view.center
        await pilot.press("ctrl+right")
        assert mv.view.center[0] > centre[0]
        await pilot.press("0")
        assert mv.view.scale == pytest.approx(scale)
        for _ in range(6):
            await pilot.press("minus")
        assert mv.view is None and mv.border_subtitle == ""  # zoomed out to the whole floor

        await pilot.press("enter")  # accept the suggestion
        await settle(pilot)
        assert se.current.id != iid
        assert mv.view is not None  # another instruction: back to the view of its route
        record = ws.record(iid)
        assert record.status == "done"
        assert [(s.start, s.end, str(s.frame)) for s in record.segments] == [
            (s.start, s.end, str(s.frame)) for s in best.segments
        ]

        # the goal picker offers building 2's rooms and previews them on its map
        await pilot.press("g")
        await pilot.pause()
        await pilot.press(*"b2-new", "enter")
        await settle(pilot)
        assert se.current.id == "b2-new" and mv.goal is None
        await pilot.press("G", "4", "3", "2")
        await pilot.pause()
        assert mv.highlight == "R432" and "432" in pane_text(app)  # previewed on building 2's map
        await pilot.press("enter")
        await settle(pilot)
        assert mv.goal == "R432" and "room 432" in mv.verdict.text
        await pilot.press("q")
    ws.close(compact_now=False)
    rows = read_table(tmp_path / "ws" / "annotations.parquet", "annotations").to_pylist()
    assert any(r["instruction_id"] == iid and r["annotator"] == "ana" for r in rows)
    goals = dict(
        zip(
            *read_table(tmp_path / "ws" / "instructions.parquet", "instructions")
            .select(["id", "goal"])
            .to_pydict()
            .values()
        )
    )
    assert goals["b2-new"] == "R432"  # compaction keeps the goal picked on building 2


def building2_jsonl(tmp_path: Path, n: int = 3) -> Path:
    """The first `n` instructions of the building-2 corpus as JSONL, ids prefixed with b2-."""
    full = tmp_path / "b2-all.jsonl"
    assert main(["dataset", "convert", str(BUILDING2), "--to", "jsonl", "--out", str(full)]) == 0
    out = tmp_path / "b2.jsonl"
    lines = []
    for line in full.read_text().splitlines()[:n]:
        record = json.loads(line)
        record["id"] = "b2-" + record["id"]
        lines.append(json.dumps(record))
    out.write_text("\n".join(lines) + "\n")
    return out


def test_import_needs_the_map_and_adds_it(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    folder = make_tiny_workspace(tmp_path / "ws")
    jsonl = building2_jsonl(tmp_path)
    capsys.readouterr()
    assert main(["corpus", "import", str(jsonl), "--into", str(folder)]) == 2
    assert "map 'building2' is not in the workspace" in capsys.readouterr().err
    assert not (folder / "maps" / "building2.json").exists()
    assert main(["corpus", "import", str(jsonl), "--into", str(folder), "--map", str(BUILDING2_MAP)]) == 0
    assert sorted(p.name for p in (folder / "maps").iterdir()) == ["building2.json", "tiny.json"]
    ids = read_table(folder / "instructions.parquet", "instructions").column("map_id").to_pylist()
    assert ids.count("tiny") == 3 and ids.count("building2") == 3
    # a different map under a name the workspace holds is refused
    other = tmp_path / "tiny.json"
    assert main(["map", "import", str(plan_named_tiny(tmp_path)), "--out", str(other)]) == 0
    capsys.readouterr()
    assert main(["corpus", "import", str(jsonl), "--into", str(folder), "--map", str(other)]) == 2
    assert "is a different map of that name" in capsys.readouterr().err


def plan_named_tiny(tmp_path: Path) -> Path:
    plan = tmp_path / "tiny.plan"
    plan.write_text("map tiny\npoint A 0 0\npoint B 10 0\nhall A B\n  left 1\n")
    return plan


@run_async
async def test_two_map_workspace_ui_compaction_validate_export(tmp_path: Path) -> None:
    folder = make_tiny_workspace(tmp_path / "ws")
    assert (
        main(["corpus", "import", str(building2_jsonl(tmp_path)), "--into", str(folder), "--map", str(BUILDING2_MAP)])
        == 0
    )
    ws = Workspace.open(folder, "ana")
    assert set(ws.dataset.maps) == {"tiny", "building2"}
    app = open_app(ws)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        se, mv = app.session, app.annotation_screen.map_view
        assert se.current.id == "t1" and mv.graph.graph["name"] == "tiny"
        assert mv.view is None  # the tiny floor is legible whole
        tiny_drawing = pane_text(app)
        assert "102" in tiny_drawing
        await accept(pilot, app)  # t1 as the model suggests
        await pilot.press("g")
        await pilot.pause()
        await pilot.press(*"b2-s0001", "enter")
        await settle(pilot)
        assert se.current.id == "b2-s0001" and se.current.map_id == "building2"
        assert mv.graph.graph["name"] == "building2" and set(mv.verdict.route) <= set(mv.graph)
        goal_label = mv.graph.nodes[se.current.goal]["label"]
        drawing = pane_text(app)  # the map pane switched floors: building 2 around this route
        assert goal_label in drawing and "◆" in drawing and drawing != tiny_drawing
        assert mv.view is not None and {se.current.start.node, se.current.goal} <= set(
            render_map(mv.graph, width=mv._floor_size()[0], height=mv._floor_size()[1], view=mv.view).cells
        )
        await accept(pilot, app)
        await pilot.press("g")
        await pilot.pause()
        await pilot.press("t", "1", "enter")  # back to t1: the tiny floor again
        await settle(pilot)
        assert se.current.id == "t1" and mv.graph.graph["name"] == "tiny"
        await pilot.press("q")
    ws.close(compact_now=False)

    rows = read_table(folder / "annotations.parquet", "annotations").to_pylist()
    done = {r["instruction_id"] for r in rows if r["annotator"] == "ana"}
    assert {"t1", "b2-s0001"} <= done
    assert main(["corpus", "validate", str(folder)]) == 0
    exports = tmp_path / "exports"
    assert main(["dataset", "export", str(folder), "--exports", str(exports), "--name", "two"]) == 0
    version = exports / "two" / "v1"
    assert sorted(p.name for p in (version / "maps").iterdir()) == ["building2.json", "tiny.json"]
    assert main(["corpus", "validate", str(version)]) == 0
