"""Helpers for the segment model tests: random small maps, random-weight models, tiny training sets."""

from __future__ import annotations

import numpy as np

from tests.helpers.sim_maps import make_map
from wayframe.corpus.datasets.dataset import Example, Instruction
from wayframe.model.features.tokens import Vocabulary, token_features
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose
from wayframe.schema.segments import Segment

LEXICON = (
    "take",
    "the",
    "second",
    "door",
    "on",
    "left",
    ".",
    "turn",
    "right",
    "hall",
    "end",
    "then",
    "go",
    "first",
    "and",
    "room",
    "straight",
)


def random_floor(rng: np.random.Generator, name: str = "rand"):
    """A west-east hall H0..Hk with, at each later point, nothing, a room on one side, a side hall
    (sometimes with a room at its end) or both sides; sometimes a door straight ahead at the end."""
    k = int(rng.integers(3, 7))
    coords = {f"H{i}": (4.0 * i, 0.0) for i in range(k)}
    halls = ["-".join(f"H{i}" for i in range(k))]
    rooms: dict[str, tuple[str, float, float]] = {}
    for i in range(1, k):
        kind = int(rng.integers(0, 4))
        side = float(rng.choice([-1.0, 1.0]))
        if kind == 1:
            rooms[f"R{i}"] = (f"H{i}", 4.0 * i, 2.0 * side)
        elif kind in (2, 3):
            coords[f"S{i}"] = (4.0 * i, 5.0 * side)
            halls.append(f"H{i}-S{i}")
            if kind == 3:
                coords[f"T{i}"] = (4.0 * i, -5.0 * side)
                halls.append(f"H{i}-T{i}")
            elif rng.random() < 0.5:
                coords[f"S{i}"] = (4.0 * i, 5.0 * side)
                coords[f"U{i}"] = (4.0 * i, 9.0 * side)
                halls[-1] = f"H{i}-S{i}-U{i}"
                rooms[f"Q{i}"] = (f"S{i}", 4.0 * i + 2.0, 5.0 * side)
    if rng.random() < 0.5:
        coords[f"H{k}"] = (4.0 * k, 0.0)
        halls[0] += f"-H{k}"
        rooms["RZ"] = (f"H{k}", 4.0 * k + 2.0, 0.0)
    return make_map(coords, halls, rooms, name=name)


START = Pose("H0", 0.0)


def random_model(cls, rng: np.random.Generator, *, backend: bool = False, max_len: int = 6):
    model = cls._empty(Vocabulary.fit([token_features(list(LEXICON))]), max_len, backend, 5)
    model.state.w[:] = rng.normal(size=model.dim)
    return model


def enumerate_analyses(n: int, max_len: int, succ: np.ndarray | None):
    """Every segmentation of n tokens into O tokens and action segments (<= max_len) with every
    frame, feasible in sequence in the pose table `succ` (PoseGraph.succ) when given."""
    from wayframe.schema.frames import VALID_FRAMES

    out: list[tuple[Segment, ...]] = []

    def rec(q: int, pose: int, segs: list[Segment]) -> None:
        if q == n:
            out.append(tuple(segs))
            return
        rec(q + 1, pose, segs)  # token q is O
        for d in range(1, min(max_len, n - q) + 1):
            for f in VALID_FRAMES:
                nxt = pose if succ is None else int(succ[pose, f.index])
                if nxt < 0:
                    continue
                segs.append(Segment(q, q + d, f))
                rec(q + d, nxt, segs)
                segs.pop()

    rec(0, 0, [])
    return out


def example(
    text: str, spans: list[tuple[str, str]], *, start: Pose = START, map_id: str = "hand", ident: str = "x"
) -> Example:
    """An instruction whose segments are given as (text of the segment, frame) in order."""
    inst = Instruction.from_text(ident, text, giver="g1", route="r1", map_id=map_id, start=start, goal=None, area="A")
    words = [t.text for t in inst.tokens]
    segs = []
    pos = 0
    for piece, frame in spans:
        pw = piece.split()
        for i in range(pos, len(words) - len(pw) + 1):
            if [w.lower() for w in words[i : i + len(pw)]] == [w.lower() for w in pw]:
                segs.append(Segment(i, i + len(pw), Frame.parse(frame)))
                pos = i + len(pw)
                break
        else:
            raise AssertionError(f"{piece!r} not in {words!r} after token {pos}")
    return Example(inst, tuple(segs))


def hand_floor():
    """A west-east hall A..E: side halls at J (north, with a door K whose room is east; and south),
    doors on the left at D1 and D3, on the right at D2 and D4, and a door straight ahead at E.

                U
                |
                K--RK      R1            R3
                |          |             |
        A-------J----------D1-----D2-----D3-----D4-----E--RZ
        0       |5         10     15     20     25     30
                V                 R2            R4
    """
    coords = {
        "A": (0, 0),
        "J": (5, 0),
        "K": (5, 4),
        "U": (5, 8),
        "V": (5, -8),
        "D1": (10, 0),
        "D2": (15, 0),
        "D3": (20, 0),
        "D4": (25, 0),
        "E": (30, 0),
    }
    rooms = {
        "RK": ("K", 7, 4),
        "R1": ("D1", 10, 3),
        "R2": ("D2", 15, -3),
        "R3": ("D3", 20, 3),
        "R4": ("D4", 25, -3),
        "RZ": ("E", 32, 0),
    }
    return make_map(coords, ["A-J-D1-D2-D3-D4-E", "V-J-K-U"], rooms, name="hand")


HAND_EXAMPLES = [
    ("take the first door on the left", [("take the first door on the left", "EDL1")]),
    ("enter the second door on the left", [("enter the second door on the left", "EDL2")]),
    ("go into the first room on the right", [("go into the first room on the right", "EDR1")]),
    ("turn left at the first hallway", [("turn left at the first hallway", "GHL1")]),
    (
        "walk to the end of the hall and enter the door in front of you",
        [("walk to the end of the hall and enter the door in front of you", "EDSZ")],
    ),
    (
        "turn left into the hall. take the first door on the right",
        [("turn left into the hall .", "GHL1"), ("take the first door on the right", "EDR1")],
    ),
    (
        "go down the hall and take the last door on the left",
        [("go down the hall and take the last door on the left", "EDLZ")],
    ),
    (
        "please go straight, then enter the second door on the left",
        [("then enter the second door on the left", "EDL2")],
    ),
    ("turn right at the first hallway", [("turn right at the first hallway", "GHR1")]),
    ("take the second door on the right", [("take the second door on the right", "EDR2")]),
]


def hand_examples():
    return [example(text, spans, ident=f"h{i}", start=Pose("A", 0.0)) for i, (text, spans) in enumerate(HAND_EXAMPLES)]


HAND_START = Pose("A", 0.0)
