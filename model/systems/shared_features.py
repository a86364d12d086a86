"""Token feature strings shared by the systems an evaluation trains in one process.

An evaluation worker trains several systems on overlapping training folds of the same
instructions, and each system starts from `token_features` of every training instruction. The
features are a function of the words alone, so inside `sharing()` a process computes them once
per instruction and hands every later caller the same lists. Every caller only reads them
(`Vocabulary.fit`, `Vocabulary.encode`, CRFsuite's trainer), so sharing changes no figure.
Feature strings are interned (one copy of each distinct string); once the memo holds
`MAX_TOKENS` tokens it keeps what it has and computes the rest afresh, so its memory is bounded.
Outside `sharing()` nothing is kept.
"""

from __future__ import annotations

import sys
from collections.abc import Iterator, Sequence
from contextlib import contextmanager

from wayframe.model.features.tokens import token_features

MAX_TOKENS = 200_000
"""Tokens (of all instructions) the memo holds at most: ~10 MB of lists at 45 features a token."""

_memo: dict[tuple[str, ...], list[list[str]]] = {}
_held = 0
_sharing = False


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


def clear() -> None:
    """Forget every memoised instruction (e.g. when a process moves on to another dataset)."""
    global _held
    _memo.clear()
    _held = 0
