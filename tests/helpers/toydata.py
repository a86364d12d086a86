"""A small hand-drawn floor and template instructions with gold segments, for the model tests
(before and besides the bundled corpus); tests/model/systems/test_toydata.py checks the toy data itself."""

from __future__ import annotations

import random
from datetime import UTC, datetime
from functools import lru_cache

import networkx as nx

from tests.helpers.sim_maps import make_map
from wayframe.corpus.datasets.dataset import Annotation, Dataset, Example, Instruction
from wayframe.corpus.world.simulator import Simulator
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose
from wayframe.schema.segments import Segment

START = Pose("S", 0.0)

_PHRASES = {
    "ord": {"1": ["first", "1st", "next"], "2": ["second", "2nd"], "3": ["third", "3rd"]},
    "side": {"L": ["left"], "R": ["right"]},
}


@lru_cache(maxsize=1)
def toy_map() -> nx.Graph:
    """East-west main hall S..E with doors on both sides, a side hall north at J1 and south at J2."""
    coords = {
        "S": (0, 0),
        "A1": (4, 0),
        "A2": (6, 0),
        "A3": (9, 0),
        "A4": (11, 0),
        "A5": (14, 0),
        "J1": (20, 0),
        "A6": (24, 0),
        "A7": (26, 0),
        "J2": (30, 0),
        "A8": (34, 0),
        "E": (40, 0),
        "N1": (20, 5),
        "N2": (20, 8),
        "N3": (20, 15),
        "M1": (30, -5),
        "M2": (30, -10),
    }
    rooms = {
        "101": ("A1", 4, 2.5),
        "102": ("A2", 6, -2.5),
        "103": ("A3", 9, 2.5),
        "104": ("A4", 11, -2.5),
        "105": ("A5", 14, 2.5),
        "106": ("A6", 24, -2.5),
        "107": ("A7", 26, 2.5),
        "108": ("A8", 34, 2.5),
        "109": ("N1", 17.5, 5),
        "110": ("N2", 22.5, 8),
        "111": ("N3", 20, 17.5),
        "112": ("M1", 32.5, -5),
    }
    halls = ["S-A1-A2-A3-A4-A5-J1-A6-A7-J2-A8-E", "J1-N1-N2-N3", "J2-M1-M2"]
    return make_map(coords, halls, rooms, name="toy")


def describe(frame: Frame, rng: random.Random) -> list[str]:
    """One English phrase for a frame, as tokens."""
    side = rng.choice(_PHRASES["side"].get(frame.side, ["left"]))
    if frame.entity == "D":
        if frame.side == "S":
            return rng.choice(
                [["enter", "the", "door", "at", "the", "end"], ["go", "into", "the", "room", "straight", "ahead"]]
            )
        if frame.ordinal == "Z":
            return rng.choice(
                [
                    ["take", "the", "last", "door", "on", "the", side],
                    ["enter", "the", "last", "room", "on", "your", side],
                ]
            )
        nth = rng.choice(_PHRASES["ord"][frame.ordinal])
        return rng.choice(
            [
                ["take", "the", nth, "door", "on", "the", side],
                ["enter", "the", nth, "room", "on", "your", side],
                ["it", "is", "the", nth, "door", "on", "the", side],
            ]
        )
    if frame.side == "S":
        return ["walk", "to", "the", "end", "of", "the", "hall"]
    if frame.ordinal == "Z":
        return rng.choice(
            [["go", "to", "the", "end", "of", "the", "hall", "and", "turn", side], ["at", "the", "end", "turn", side]]
        )
    nth = rng.choice(_PHRASES["ord"][frame.ordinal])
    return rng.choice([["turn", side, "at", "the", nth, "hallway"], ["take", "the", nth, "hall", "on", "the", side]])


def toy_examples(n: int = 60, seed: int = 0) -> list[Example]:
    """`n` instructions of one or two frames, each feasible from START, with gold segments."""
    rng = random.Random(seed)
    sim = Simulator(toy_map())
    out: list[Example] = []
    while len(out) < n:
        pose, frames = START, []
        for _ in range(rng.choice([1, 2, 2])):
            options = sorted(sim.successors(pose).items(), key=lambda kv: str(kv[0]))
            if not options:
                break
            frame, pose = rng.choice(options)
            frames.append(frame)
        tokens: list[str] = []
        segments = []
        if rng.random() < 0.4:
            tokens += ["head", "straight", "down", "the", "hall"] + rng.choice([[","], ["and"], ["."]])
        for i, frame in enumerate(frames):
            if i:
                tokens += rng.choice([["then"], [",", "then"], ["and"], ["."]])
            phrase = describe(frame, rng)
            segments.append(Segment(len(tokens), len(tokens) + len(phrase), frame))
            tokens += phrase
        if rng.random() < 0.3:
            tokens += [".", "you", "are", "there"]
        text = " ".join(tokens)
        inst = Instruction.from_text(
            f"toy{len(out):03d}", text, giver="g1", route="r", map_id="toy", start=START, goal=pose.node, area="A"
        )
        assert [t.text for t in inst.tokens] == tokens
        out.append(Example(inst, tuple(segments)))
    return out


def toy_dataset(n: int = 60, seed: int = 0) -> Dataset:
    """`toy_examples(n, seed)` as a dataset on the toy map, every annotation gold."""
    examples = toy_examples(n, seed=seed)
    created = datetime(2026, 1, 1, tzinfo=UTC)
    return Dataset(
        tuple(e.instruction for e in examples),
        tuple(Annotation(e.instruction.id, "gold", e.segments, created, True) for e in examples),
        {"toy": toy_map()},
    )


def two_building_dataset(n: int = 30) -> Dataset:
    """Two buildings: `toy_dataset(n)` on map `toy` and `n` other instructions (seed 1, ids `b2-…`)
    on `toy2`, a copy of the toy map under its own id: for the building partition."""
    from dataclasses import replace

    first = toy_dataset(n)
    second = toy_dataset(n, seed=1)
    graph = nx.Graph(toy_map())
    graph.graph["name"] = "toy2"
    rename = {i.id: f"b2-{i.id}" for i in second.instructions}
    return Dataset(
        first.instructions + tuple(replace(i, id=rename[i.id], map_id="toy2") for i in second.instructions),
        first.annotations + tuple(replace(a, instruction_id=rename[a.instruction_id]) for a in second.annotations),
        {"toy": toy_map(), "toy2": graph},
    )
