"""Text a user or a file supplied, made safe to print: one helper for every command that shows
ids, texts, messages or names, so that a newline cannot fake lines and an escape sequence cannot
reach the terminal."""

from __future__ import annotations

import unicodedata

_UNSAFE = frozenset({"Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp"})
"""Control, format (bidi overrides, zero-width), surrogate, private, unassigned, line/paragraph separators."""


def printable(text: object) -> str:
    """`text` (str() of it) with every control or invisible format character written as a Python
    escape (`\\n`, `\\x1b`, `\\u202e`); ordinary text, accents and scripts unchanged."""
    s = text if isinstance(text, str) else str(text)
    if s.isascii() and s.isprintable():
        return s
    return "".join(_escape(c) if unicodedata.category(c) in _UNSAFE else c for c in s)


def _escape(c: str) -> str:
    special = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}
    if c in special:
        return special[c]
    code = ord(c)
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}"
