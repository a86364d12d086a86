"""Learning that lasts: the workspace keeps its suggestion model (WS/model/online.npz, the safe model
format) after each accepted annotation and on quit, and reopening starts from it; a retrain from
the workspace's gold is swapped in when done."""

from __future__ import annotations

import asyncio
import functools
import json
from datetime import date
from functools import cache
from pathlib import Path

import numpy as np

from tests.helpers.datasets import make_dataset
from tests.helpers.workspace import make_tiny_workspace, settle
from wayframe.annotate.app import AnnotateApp
from wayframe.annotate.online_model import INFO_FILE, MODEL_FILE, Learned, OnlineModelStore
from wayframe.corpus.annotation.workspace import Workspace
from wayframe.model.io.modelfile import model_bytes

SIZE = (120, 36)


def run_async(fn):
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        return asyncio.run(fn(*args, **kwargs))

    return wrapper


@cache
def base_bytes() -> bytes:
    """A small fs-backend model (trained on a generated set), as a model file."""
    from wayframe.model.systems.registry import train_system

    ds = make_dataset(12)
    return model_bytes(train_system("fs-backend", ds.examples(), ds.maps, epochs=2))


def loader(tmp_path: Path):
    path = tmp_path / "base.npz"
    path.write_bytes(base_bytes())

    def load(say):
        from wayframe.model.io.modelfile import load_model

        return load_model(path), "base"

    return load


def open_app(folder: Path, tmp_path: Path) -> tuple[Workspace, AnnotateApp]:
    ws = Workspace.open(folder, "ana")
    return ws, AnnotateApp(ws, model_loader=loader(tmp_path), monotonic=lambda: 100.0, today=lambda: date(2026, 1, 5))


def weights(app: AnnotateApp) -> dict[str, np.ndarray]:
    return app.session.suggester.model.to_arrays()[0]


@run_async
async def test_reopened_workspace_suggests_with_everything_learned(tmp_path: Path) -> None:
    folder = make_tiny_workspace(tmp_path / "ws")
    ws, app = open_app(folder, tmp_path)
    app.KEEP_EVERY = 2  # written after every second accept (10 by default)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        first = {k: v.copy() for k, v in weights(app).items()}
        for _ in range(2):  # accept t1 and t2 as they are (again when warned about the goal)
            iid = app.session.current.id
            await pilot.press("enter")
            if app.session.current.id == iid:
                await pilot.press("enter")
            await settle(pilot)
        assert app.session.suggester.learned == 2
        assert (folder / MODEL_FILE).is_file()  # written after the second accept, before quitting
        assert json.loads((folder / INFO_FILE).read_text())["accepted"] == 2
        learned = {k: v.copy() for k, v in weights(app).items()}
        assert any(not np.array_equal(first[k], learned[k]) for k in first)  # it did learn
        t3 = app.session.by_id["t3"]
        suggester = app.session.suggester
        in_session = suggester.model.predict([t.text for t in t3.tokens], t3.start, ws.simulator("tiny"), 3)
        await pilot.press("q")
    ws.close(compact_now=False)
    info = json.loads((folder / INFO_FILE).read_text())
    assert info == {"base": "base", "accepted": 2, "retrained_on": None}

    ws2, app2 = open_app(folder, tmp_path)
    async with app2.run_test(size=SIZE) as pilot:
        await settle(pilot)
        assert app2.annotation_screen.model_name == "workspace model, from base"
        assert all(np.array_equal(learned[k], v) for k, v in weights(app2).items())
        again = app2.session.suggester.model.predict([t.text for t in t3.tokens], t3.start, ws2.simulator("tiny"), 3)
        assert again == in_session
        assert app2.annotation_screen.learned_text() == "learned from 2 accepted"
        assert app2.annotation_screen.suggestions_view.status == "learned from 2 accepted"  # shown from the start
        app2.annotation_screen.action_retrain()  # on the workspace's gold: the two accepted
        await settle(pilot)
        assert app2.session.suggester.retrained_on == 2 and app2.session.suggester.learned == 0
        assert app2.annotation_screen.learned_text() == "learned from 0 accepted · retrained on 2 gold"
    ws2.close(compact_now=False)
    assert json.loads((folder / INFO_FILE).read_text())["retrained_on"] == 2


@run_async
async def test_a_damaged_workspace_model_falls_back_to_the_bundled_one(tmp_path: Path) -> None:
    folder = make_tiny_workspace(tmp_path / "ws")
    (folder / MODEL_FILE).parent.mkdir()
    (folder / MODEL_FILE).write_bytes(b"not a model")
    ws, app = open_app(folder, tmp_path)
    async with app.run_test(size=SIZE) as pilot:
        await settle(pilot)
        assert app.annotation_screen.model_name == "base" and app.session.suggester is not None
    ws.close(compact_now=False)


def test_store_round_trip_keeps_what_it_learned_from(tmp_path: Path) -> None:
    from wayframe.model.io.modelfile import load_model

    (tmp_path / "base.npz").write_bytes(base_bytes())
    model = load_model(tmp_path / "base.npz")
    store = OnlineModelStore(tmp_path / "ws")
    store.save(store.freeze(model), Learned("base", 37, 120))
    again, learned = store.load()
    assert (
        learned == Learned("base", 37, 120) and learned.describe() == "learned from 37 accepted · retrained on 120 gold"
    )
    assert all(np.array_equal(a, b) for a, b in zip(model.to_arrays()[0].values(), again.to_arrays()[0].values()))
