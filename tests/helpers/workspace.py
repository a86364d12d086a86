"""A tiny hand-made workspace (map, instructions, no annotations yet) and a stand-in segmenter, shared by
the annotation UI and workspace tests."""

from __future__ import annotations

from pathlib import Path

import networkx as nx
import pyarrow as pa

from wayframe.corpus.datasets.tokenizer import tokenize
from wayframe.corpus.store import write_table
from wayframe.corpus.world.floor import save_map

TEXTS = {
    "t1": ("enter the second door on the left", "R102"),
    "t2": ("walk down the hall , take the first door on the rigth", "R103"),
    "t3": ("go into the first door on the left", None),
}


def tiny_map() -> nx.Graph:
    """A straight hall J0 -> E (east) with doors D1, D2 on the left (north), D3 on the right, and a
    side hall north at J2."""
    g = nx.Graph(name="tiny")
    hall = {"J0": (0, 0), "D1": (4, 0), "D2": (8, 0), "J2": (10, 0), "D3": (12, 0), "E": (16, 0), "N": (10, 6)}
    for n, (x, y) in hall.items():
        kind = "door" if n.startswith("D") else ("end" if n in ("J0", "E", "N") else "junction")
        g.add_node(n, kind=kind, x=float(x), y=float(y), label="", area="A")
    for u, v in [("J0", "D1"), ("D1", "D2"), ("D2", "J2"), ("J2", "D3"), ("D3", "E"), ("J2", "N")]:
        g.add_edge(u, v, kind="hall")
    for room, door, (x, y) in [("R101", "D1", (4, 3)), ("R102", "D2", (8, 3)), ("R103", "D3", (12, -3))]:
        g.add_node(room, kind="room", x=float(x), y=float(y), label=room[1:], area="A")
        g.add_edge(door, room, kind="doorway")
    return g


def instructions_table(texts: dict[str, tuple[str, str | None]] = TEXTS) -> pa.Table:
    rows = []
    for iid, (text, goal) in texts.items():
        toks = tokenize(text)
        rows.append(
            {
                "id": iid,
                "text": text,
                "tokens": [t.text for t in toks],
                "token_starts": [t.start for t in toks],
                "token_ends": [t.end for t in toks],
                "giver": "g1",
                "route": "r1",
                "map_id": "tiny",
                "start_node": "J0",
                "start_heading": 0.0,
                "goal": goal,
                "area": "A",
            }
        )
    from wayframe.schema.tables import INSTRUCTIONS

    return pa.Table.from_pylist(rows, schema=INSTRUCTIONS)


def make_tiny_workspace(folder: Path, texts: dict[str, tuple[str, str | None]] = TEXTS) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "maps").mkdir(exist_ok=True)
    save_map(tiny_map(), folder / "maps" / "tiny.json")
    write_table(instructions_table(texts), folder / "instructions.parquet", "instructions")
    from wayframe.schema.tables import ANNOTATIONS

    write_table(ANNOTATIONS.empty_table(), folder / "annotations.parquet", "annotations")
    return folder


class StandInModel:
    """A tiny deterministic segmenter for the UI tests (the real models are tested elsewhere):
    every analysis is one segment over all tokens, one per frame feasible from the start, scored by
    how many of the frame's English words appear in the text, plus what `learn` taught it."""

    def __init__(self) -> None:
        self.bias: dict[str, float] = {}
        self.learned: list[tuple[str, ...]] = []

    def predict(self, tokens, start, sim, k=1):
        from wayframe.model.decode.analysis import Analysis
        from wayframe.schema.segments import Segment

        words = {t.lower() for t in tokens}
        scored = []
        for frame in sorted(sim.successors(start), key=str):
            gloss = set(frame.describe().split())
            score = len(gloss & words) + self.bias.get(str(frame), 0.0)
            scored.append((score, str(frame), frame))
        scored.sort(key=lambda t: (-t[0], t[1]))
        return [Analysis((Segment(0, len(tokens), f),), float(s)) for s, _, f in scored[:k]]

    def learn(self, tokens, start, sim, gold) -> bool:
        self.learned.append(tuple(str(s.frame) for s in gold))
        for s in gold:
            self.bias[str(s.frame)] = self.bias.get(str(s.frame), 0.0) + 1.0
        return True


def stand_in_loader(say=None):
    return StandInModel(), "stand-in"


async def settle(pilot) -> None:
    """Let the app process its messages and every worker finish (a cancelled exclusive worker
    counts as finished; `WorkerManager.wait_for_complete` would raise for it)."""
    import asyncio

    await pilot.pause()
    while any(not w.is_finished for w in pilot.app.workers):
        await asyncio.sleep(0.005)
    await pilot.pause()
