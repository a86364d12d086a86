"""Train/test partitions for cross-validation (SPEC §5): mixed, giver, start area; and building.

Each function gives one fold number per example, so every instruction is tested exactly once
per partition. `mixed` deals a seeded permutation round-robin (fold sizes differ by at most one).
`giver` and `start` keep every giver (resp. start area) inside one fold: groups are placed
largest first into the currently smallest fold (ties broken by a seeded order), which with as
many areas as folds puts each start area in its own fold. `building` (a dataset holding several
maps) tests on one map at a time, trained on the others: one fold per map, so `folds` must equal
the number of maps (with two maps, 2 folds: train on each building, test on the other).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING

import numpy as np

from wayframe.schema.errors import WayframeError

if TYPE_CHECKING:
    from wayframe.corpus.datasets.dataset import Example

PARTITIONS: tuple[str, ...] = ("mixed", "giver", "start", "building")
PAPER_PARTITIONS: tuple[str, ...] = ("mixed", "giver", "start")
"""The paper's three (one map), what `wayframe evaluate` runs by default."""


def _check(n: int, folds: int, kind: str) -> None:
    if folds < 2:
        raise WayframeError(f"{kind} partition: --folds {folds}: need at least 2 folds")
    if n < folds:
        raise WayframeError(f"{kind} partition: {n} instructions cannot fill {folds} folds")


def mixed_folds(n: int, folds: int = 4, seed: int = 0) -> np.ndarray:
    """Each of `n` instructions to a fold at random (seeded), balanced."""
    _check(n, folds, "mixed")
    order = np.random.default_rng(seed).permutation(n)
    out = np.empty(n, dtype=np.int64)
    out[order] = np.arange(n) % folds
    return out


def grouped_folds(keys: Sequence[str], folds: int = 4, seed: int = 0, *, kind: str = "grouped") -> np.ndarray:
    """Folds such that equal keys share one fold, balanced greedily by size."""
    _check(len(keys), folds, kind)
    groups = sorted(set(keys))
    if len(groups) < folds:
        raise WayframeError(
            f"{kind} partition: only {len(groups)} distinct value(s) ({', '.join(groups)}) "
            f"for {folds} folds; use --folds {len(groups)} or another partition"
        )
    sizes = {g: 0 for g in groups}
    for k in keys:
        sizes[k] += 1
    tiebreak = {g: int(r) for g, r in zip(groups, np.random.default_rng(seed).permutation(len(groups)))}
    fold_of: dict[str, int] = {}
    load = [0] * folds
    for g in sorted(groups, key=lambda g: (-sizes[g], tiebreak[g])):
        f = min(range(folds), key=lambda i: (load[i], i))
        fold_of[g] = f
        load[f] += sizes[g]
    return np.array([fold_of[k] for k in keys], dtype=np.int64)


def building_folds(map_ids: Sequence[str], folds: int) -> np.ndarray:
    """One fold per map (maps in sorted order): every instruction tested with a model that never saw its building."""
    buildings = sorted(set(map_ids))
    if len(buildings) < 2:
        raise WayframeError(
            f"building partition: the dataset has one map ({', '.join(buildings) or 'none'}); "
            "it needs instructions on at least two maps (combine datasets with --dataset A --dataset B)"
        )
    if folds != len(buildings):
        raise WayframeError(
            f"building partition: one fold per map, and the dataset has {len(buildings)} maps "
            f"({', '.join(buildings)}); use --folds {len(buildings)}"
        )
    fold_of = {b: k for k, b in enumerate(buildings)}
    return np.array([fold_of[m] for m in map_ids], dtype=np.int64)


def assign_folds(examples: Sequence[Example], kind: str, folds: int = 4, seed: int = 0) -> np.ndarray:
    """Fold number (0..folds-1) of each example under partition `kind`."""
    makers: dict[str, Callable[[], np.ndarray]] = {
        "mixed": lambda: mixed_folds(len(examples), folds, seed),
        "giver": lambda: grouped_folds([e.instruction.giver for e in examples], folds, seed, kind="giver"),
        "start": lambda: grouped_folds([e.instruction.area for e in examples], folds, seed, kind="start"),
        "building": lambda: building_folds([e.instruction.map_id for e in examples], folds),
    }
    if kind not in makers:
        raise WayframeError(f"partition {kind!r}: unknown; choose from {', '.join(PARTITIONS)}")
    return makers[kind]()
