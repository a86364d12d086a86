"""Angle helpers for the simulator (SPEC §3): directions in degrees counter-clockwise from east.

All threshold comparisons go through `EPS_DEG`. Poses store headings rounded to 1e-6 degrees
(`schema.pose`), so a heading exactly on a threshold (30 or 45 degrees) may come back off by up to
5e-7 after a round trip through a Pose; an epsilon of 1e-6 absorbs that and the ~1e-12 noise of
trigonometry on rotated coordinates, and is far below any angle a map means.
"""

from __future__ import annotations

import math

EPS_DEG: float = 1e-6
"""Tolerance, in degrees, for every angle comparison (thresholds and ties)."""


def direction(x0: float, y0: float, x1: float, y1: float) -> float:
    """Direction from (x0, y0) to (x1, y1), in [0, 360)."""
    return math.degrees(math.atan2(y1 - y0, x1 - x0)) % 360.0


def turn(heading: float, toward: float) -> float:
    """Signed turn from `heading` to `toward` in [-180, 180): positive = counter-clockwise (left)."""
    return (toward - heading + 180.0) % 360.0 - 180.0


def within(heading: float, toward: float, limit: float) -> bool:
    """True when `toward` deviates at most `limit` degrees from `heading` (with EPS_DEG slack)."""
    return abs(turn(heading, toward)) <= limit + EPS_DEG


def side_of(heading: float, toward: float, min_turn: float = 45.0) -> str | None:
    """'L' or 'R' when `toward` turns at least `min_turn` degrees from `heading`, else None.

    Straight back (180 degrees) is on neither side: left and right are not defined there.
    """
    t = turn(heading, toward)
    if abs(t) < min_turn - EPS_DEG or abs(t) > 180.0 - EPS_DEG:
        return None
    return "L" if t > 0 else "R"
