"""Split raw route-instruction text into tokens that keep their character offsets.

Deterministic and regex-based; every non-space character ends up in exactly one token, and
`text[t.start:t.end] == t.text`. Choices for messy text:

- punctuation always splits, so a missing space is harmless: `left.Then` -> `left . Then`;
- letters and digits together are one word: `2nd`, `3rd`, `10th`, `214B`, `B214`; typos stay as written;
  a combining accent stays with its letter (`cafe` + U+0301 is one word);
- apostrophes inside a word keep it whole: `don't`, `you're`, `room's` (also the curly `’`);
- a hyphen splits: `right-hand` -> `right - hand`, so the side word that decides the frame
  (`left`/`right`) is the same token however it is written (`right`, `right hand`, `right-hand`);
- a decimal number is one token (`2.5`); a comma between digits splits (`1,2` lists doors);
- a run of the same punctuation mark is one token (`!!!`, `...`, `--`); mixed marks split (`?!` -> `? !`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass

_MARKS = "\u0300-\u036f\u1ab0-\u1aff\u1dc0-\u1dff\u20d0-\u20ff\ufe20-\ufe2f"
"""Combining marks: `e` + U+0301 (decomposed text, as macOS and some editors write it) is one letter."""
_TOKEN = re.compile(
    rf"""
      \d+\.\d+(?![^\W_])                   # decimal number: 2.5 (not 2.5m: that splits)
    | [^\W_](?:[^\W_]|[{_MARKS}])*(?:['\u2019][^\W_](?:[^\W_]|[{_MARKS}])*)*   # word (+ combining marks)
    | (?P<mark>[^\w\s]|_)(?P=mark)*        # punctuation: a run of one mark
    """,
    re.VERBOSE,
)


@dataclass(frozen=True, slots=True)
class Token:
    """One token: its text and its character offsets `start .. end` (end exclusive) in the raw text."""

    text: str
    start: int
    end: int


def tokenize(text: str) -> tuple[Token, ...]:
    """Tokens of `text` in order, with character offsets into it."""
    return tuple(Token(m.group(), m.start(), m.end()) for m in _TOKEN.finditer(text))


def token_texts(text: str) -> tuple[str, ...]:
    """Only the token strings (what models see)."""
    return tuple(m.group() for m in _TOKEN.finditer(text))
