"""What the systems an evaluation trains in one process share: token features and simulators.

An evaluation worker trains and tests several systems on overlapping folds of the same
instructions and maps. Inside `sharing()`:

- each instruction's `token_features` (a function of the words alone) are computed once per
  process and every later caller gets the same lists. Every caller only reads them
  (`Vocabulary.fit`, `Vocabulary.encode`, CRFsuite's trainer). Feature strings are interned (one
  copy of each distinct string); once the memo holds `MAX_TOKENS` tokens it keeps what it has and
  computes the rest afresh, so its memory is bounded;
- each map has one `Simulator`, whose own caches (pose tables, walks, successors) are pure
  functions of the map, so the backend systems' pose tables and every system's following of its
  predictions are worked out once per process instead of once per system and fold.

Neither changes a figure. Outside `sharing()` nothing is kept.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import TYPE_CHECKING

from wayframe.model.features.tokens import token_features

if TYPE_CHECKING:
    import networkx as nx

    from wayframe.corpus.world.simulator import Simulator

MAX_TOKENS = 200_000
"""Tokens (of all instructions) the memo holds at most: ~10 MB of lists at 45 features a token."""

_memo: dict[tuple[str, ...], list[list[str]]] = {}
_held = 0
_sharing = False
_simulators: dict[int, tuple[nx.Graph, Simulator]] = {}  # id(graph) -> (graph, its simulator)


@contextmanager
def sharing() -> Iterator[None]:
    """Within: `shared_token_features` memoises. The memo outlives the block (an evaluation worker
    keeps it for its next task); `clear()` empties it."""
    global _sharing
    before, _sharing = _sharing, True
    try:
        yield
    finally:
        _sharing = before


def shared_token_features(words: Sequence[str]) -> list[list[str]]:
    """`token_features(words)`; inside `sharing()` computed once per process for the same words and
    shared with every other caller (read-only)."""
    global _held
    if not _sharing:
        return token_features(list(words))
    key = tuple(words)
    found = _memo.get(key)
    if found is not None:
        return found
    if _held + len(key) > MAX_TOKENS:
        return token_features(list(key))
    feats = [[sys.intern(f) for f in token] for token in token_features(list(key))]
    _memo[key] = feats
    _held += len(key)
    return feats


def shared_simulator(graph: nx.Graph) -> Simulator:
    """A `Simulator` of `graph`; inside `sharing()` the same one for every caller with this graph
    object (kept with it, so its id cannot be reused while it is held)."""
    from wayframe.corpus.world.simulator import Simulator

    if not _sharing:
        return Simulator(graph)
    held = _simulators.get(id(graph))
    if held is None or held[0] is not graph:
        held = _simulators[id(graph)] = (graph, Simulator(graph))
    return held[1]


def clear() -> None:
    """Forget every memoised instruction and simulator (e.g. when a process moves on to another dataset)."""
    global _held
    _memo.clear()
    _simulators.clear()
    _held = 0
