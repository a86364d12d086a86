"""Action frames (SPEC §1): four slots, 18 valid combinations, written as one string (`EDL2`)."""

from __future__ import annotations

from dataclasses import dataclass
from itertools import product

from wayframe.schema.errors import FrameError

SLOTS: tuple[str, ...] = ("action", "entity", "side", "ordinal")
ACTIONS: tuple[str, ...] = ("G", "E")
ENTITIES: tuple[str, ...] = ("H", "D")
SIDES: tuple[str, ...] = ("L", "R", "S")
ORDINALS: tuple[str, ...] = ("1", "2", "3", "Z")
FILLERS: dict[str, tuple[str, ...]] = {
    "action": ACTIONS,
    "entity": ENTITIES,
    "side": SIDES,
    "ordinal": ORDINALS,
}
FILLER_MEANING: dict[str, str] = {
    "G": "go to a side hall and face it",
    "E": "enter a door",
    "H": "hallway",
    "D": "door",
    "L": "left",
    "R": "right",
    "S": "straight ahead",
    "1": "first",
    "2": "second",
    "3": "third",
    "Z": "last / at the end",
}


def is_valid(action: str, entity: str, side: str, ordinal: str) -> bool:
    """G goes only with H, E only with D, S only with Z."""
    if action not in ACTIONS or entity not in ENTITIES or side not in SIDES or ordinal not in ORDINALS:
        return False
    if (action == "G") != (entity == "H"):
        return False
    if side == "S" and ordinal != "Z":
        return False
    return True


@dataclass(frozen=True, slots=True, order=True)
class Frame:
    """One action frame, e.g. `Frame("E", "D", "L", "2")` = enter the second door on the left."""

    action: str
    entity: str
    side: str
    ordinal: str

    def __post_init__(self) -> None:
        if not is_valid(self.action, self.entity, self.side, self.ordinal):
            raise FrameError(f"{self.action}{self.entity}{self.side}{self.ordinal!s}: not a valid frame")

    @classmethod
    def parse(cls, text: str) -> Frame:
        """`"EDL2"` (case-insensitive, surrounding space ignored) -> Frame; FrameError otherwise."""
        s = text.strip().upper()
        if len(s) != 4:
            raise FrameError(f"{text!r}: a frame is four letters (action, entity, side, ordinal), e.g. EDL2")
        frame = _BY_STRING.get(s)
        if frame is None:
            raise FrameError(f"{text!r}: not one of the 18 valid frames ({_why_invalid(s)})")
        return frame

    def slot(self, name: str) -> str:
        value: str = getattr(self, name)
        return value

    @property
    def index(self) -> int:
        """Position in VALID_FRAMES: a stable integer id for arrays."""
        return FRAME_INDEX[self]

    def __str__(self) -> str:
        return f"{self.action}{self.entity}{self.side}{self.ordinal}"

    def describe(self) -> str:
        """English gloss, e.g. 'enter the second door on the left'."""
        verb = "go to" if self.action == "G" else "enter"
        thing = "hall" if self.entity == "H" else "door"
        if self.side == "S":
            return f"{verb} the {thing} straight ahead at the end"
        side = "left" if self.side == "L" else "right"
        nth = {"1": "first", "2": "second", "3": "third", "Z": "last"}[self.ordinal]
        return f"{verb} the {nth} {thing} on the {side}"


def _why_invalid(s: str) -> str:
    a, e, side, o = tuple(s)
    if a not in ACTIONS:
        return f"action {a!r} must be G or E"
    if e not in ENTITIES:
        return f"entity {e!r} must be H or D"
    if side not in SIDES:
        return f"side {side!r} must be L, R or S"
    if o not in ORDINALS:
        return f"ordinal {o!r} must be 1, 2, 3 or Z"
    if (a == "G") != (e == "H"):
        return "G goes only with H and E only with D"
    return "S goes only with Z"


VALID_FRAMES: tuple[Frame, ...] = tuple(
    Frame(a, e, s, o) for a, e, s, o in product(ACTIONS, ENTITIES, SIDES, ORDINALS) if is_valid(a, e, s, o)
)
FRAME_INDEX: dict[Frame, int] = {f: i for i, f in enumerate(VALID_FRAMES)}
_BY_STRING: dict[str, Frame] = {str(f): f for f in VALID_FRAMES}
PAPER_FRAMES: tuple[Frame, ...] = tuple(f for f in VALID_FRAMES if str(f) not in {"GHL3", "GHR3", "GHSZ"})
"""The 15 frames of the paper's Table 1 (the other three are valid but unseen there)."""


def complete(prefix: str) -> tuple[Frame, ...]:
    """Valid frames whose string starts with `prefix` (case-insensitive): typed-frame completion."""
    p = prefix.strip().upper()
    return tuple(f for f in VALID_FRAMES if str(f).startswith(p))
