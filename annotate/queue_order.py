"""The order of the annotation queue, and where the next unfinished instruction is in it."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from typing import Any

ORDERS: tuple[str, ...] = ("corpus", "uncertainty")
FINISHED: tuple[str, ...] = ("done", "flagged", "skipped")
"""Statuses that take an instruction out of the work still to do."""


def ordered(
    instructions: Sequence[Any], order: str, margins: Mapping[str, float], status: Callable[[str], str]
) -> list[Any]:
    """`instructions` (in corpus order) as the queue shows them: as they are, or by uncertainty
    (unfinished first, smallest margin first; unknown margins last, then corpus order)."""
    items = list(instructions)
    if order == "uncertainty" and margins:
        pos = {inst.id: n for n, inst in enumerate(items)}

        def key(inst: Any) -> tuple[int, float, int]:
            done = status(inst.id) in FINISHED
            return (int(done), margins.get(inst.id, float("inf")), pos[inst.id])

        items.sort(key=key)
    return items


def next_unfinished(ids: Sequence[str], after: str | None, status: Callable[[str], str]) -> str | None:
    """The first unfinished id of `ids` after `after` (wrapping round; `after` itself never), or None."""
    ids = list(ids)
    if after in ids:
        k = ids.index(after)
        ids = ids[k + 1 :] + ids[: k + 1]
    return next((i for i in ids if status(i) not in FINISHED and i != after), None)
