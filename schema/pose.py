"""A pose (SPEC §3): a map node and a heading in degrees counter-clockwise from east."""

from __future__ import annotations

import math
from dataclasses import dataclass

from wayframe.schema.errors import WayframeError


def normalize_heading(degrees: float) -> float:
    """Into [0, 360), rounded to 1e-6 so that poses reached by different routes compare equal.
    A heading that is not a finite number (nan, inf) is refused: it has no direction."""
    value = float(degrees)
    if not math.isfinite(value):
        raise WayframeError(f"heading {degrees!r} is not a finite number of degrees")
    h = round(value % 360.0, 6)
    return 0.0 if h >= 360.0 else h


@dataclass(frozen=True, slots=True)
class Pose:
    node: str
    heading: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "heading", normalize_heading(self.heading))

    @classmethod
    def parse(cls, text: str) -> Pose:
        """`"J3@90"` -> Pose("J3", 90.0)."""
        node, sep, heading = text.strip().rpartition("@")
        if not sep or not node:
            raise WayframeError(f"pose {text!r}: expected NODE@HEADING, e.g. J3@90")
        try:
            value = float(heading)
        except ValueError:
            raise WayframeError(f"pose {text!r}: heading {heading!r} is not a number of degrees") from None
        if not math.isfinite(value):
            raise WayframeError(f"pose {text!r}: heading {heading!r} is not a finite number of degrees")
        return cls(node, value)

    def __str__(self) -> str:
        h = self.heading
        return f"{self.node}@{int(h) if h == int(h) else h}"
