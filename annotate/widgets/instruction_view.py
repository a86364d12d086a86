"""The instruction panel: tokens wrapped, segments coloured by frame with the frame beside them,
the token cursor and the selection, and the raw text when it differs from the tokens."""

from __future__ import annotations

import os
from typing import Any

from rich.style import Style
from rich.text import Text

from wayframe.annotate.state import Editor, Span
from wayframe.annotate.theme import Palette, palette
from wayframe.annotate.widgets.quiet import QuietStatic


def boundary_marks() -> tuple[str, str]:
    """The marks that open and close a segment in the text: `⟦ ⟧` (Textual draws in UTF-8 as it
    does its borders), or `[ ]` when `WAYFRAME_ASCII` is set (a font without them)."""
    if os.environ.get("WAYFRAME_ASCII"):
        return "[", "]"
    return "⟦", "⟧"


def render_tokens(editor: Editor, colours: Palette, *, focused: bool = True) -> Text:
    """Tokens with their spans, the cursor (reverse video) and the selection (underlined).

    Each segment is marked in the text itself, `⟦take the first door⟧EDR1`, so where one ends and
    the next begins shows without colour (NO_COLOR) too; every other segment has a shaded
    background, which tells apart two neighbours with the same frame."""
    text = Text()
    opening, closing = boundary_marks()
    lo, hi = editor.selection() if editor.anchor is not None else (-1, -1)
    span_of: dict[int, tuple[int, Span]] = {}
    for k, each in enumerate(editor.spans):
        for i in range(each.start, each.end):
            span_of[i] = (k, each)
    suggested = editor.suggested
    plain = colours.style("token-plain")
    selected = Style(underline=True, bgcolor=colours["token-selection-background"])
    shade = Style(bgcolor=colours["segment-alternate-background"])
    for i, tok in enumerate(editor.tokens):
        k, span = span_of.get(i, (-1, None))
        style = Style()
        if span is not None:
            style += colours.frame(span.frame, bold=not suggested, italic=suggested)
            if k % 2:
                style += shade
        else:
            style += plain
        mark_style = colours.frame(span.frame, dim=suggested, bold=True) if span is not None else plain
        if span is not None and i == span.start:
            text.append(opening, mark_style + (shade if k % 2 else Style()))
        if lo <= i < hi:
            style += selected
        if i == editor.cursor and focused:
            style += Style(reverse=True)
        text.append(tok, style)
        if span is not None and i == span.end - 1:
            label = "????" if span.frame is None else str(span.frame)
            mark = "?" if suggested else ""
            text.append(closing, mark_style + (shade if k % 2 else Style()))
            text.append(f"{label}{mark}", mark_style)
        if i < len(editor.tokens) - 1:
            gap = span is not None and i + 1 < span.end and k % 2
            text.append(" ", shade if gap else Style())
    return text


_SENTENCE_MARKS = frozenset(".,;:!?")


def raw_differs(tokens: tuple[Any, ...]) -> bool:
    """Whether the raw text says something the spaced tokens hide: a sentence mark glued to the
    next word (`left.Then`, `left,then`) or a space before one (`left .`). Tokens carry character
    offsets (`corpus.tokenizer.Token`), so the check reads the giver's own spacing."""
    for a, b in zip(tokens, tokens[1:]):
        if a.end == b.start and a.text[-1] in _SENTENCE_MARKS and b.text[0].isalnum():
            return True
        if a.end < b.start and b.text[0] in _SENTENCE_MARKS:
            return True
    return False


class InstructionView(QuietStatic, can_focus=True):
    """Shows the open instruction's `Editor`; its screen calls `show_instruction` (attributes down)."""

    relayout = True  # height follows the instruction's length (up to half the screen)

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("", **kwargs)
        self.editor: Editor | None = None
        self.tokens: tuple[Any, ...] = ()  # the instruction's Tokens (text and character offsets)
        self.raw = ""
        self.info = ""
        self.message = ""

    def show_instruction(
        self, editor: Editor | None, *, tokens: tuple[Any, ...] = (), raw: str = "", info: str = "", message: str = ""
    ) -> None:
        """Show `editor` (None: nothing open), the raw text when it says more than the tokens, a line
        about the instruction (`info`) and the last refusal or notice (`message`)."""
        self.editor, self.tokens, self.raw, self.info, self.message = editor, tokens, raw, info, message
        self.refresh_view()

    def refresh_view(self) -> None:
        """Redraw from what was last shown, in the active theme's colours."""
        colours = palette(self.app.theme_variables)
        muted = colours.style("instruction-info")
        body = Text()
        editor = self.editor
        if editor is None:
            body.append("no instruction open", Style(dim=True))
        else:
            body.append_text(render_tokens(editor, colours))
            if raw_differs(self.tokens):
                body.append("\nraw: ", Style(dim=True))
                body.append(self.raw, colours.style("instruction-raw"))
            body.append("\n")
            body.append(_where(editor), muted)
        if self.info:
            body.append("\n" + self.info, muted)
        if self.message:
            body.append("\n" + self.message, colours.style("instruction-message", bold=True))
        self.show(body)


def _where(editor: Editor) -> str:
    """The cursor line: `token 3/7 'second' · in segment 1 (EDL2 = ...) · selected 2 token(s)`."""
    where = f"token {editor.cursor + 1}/{editor.n} {editor.tokens[editor.cursor]!r}" if editor.n else "no tokens"
    i = editor.span_index_at(editor.cursor)
    if i is not None:
        span = editor.spans[i]
        frame = "no frame" if span.frame is None else f"{span.frame} = {span.frame.describe()}"
        where += f" · in segment {i + 1} ({frame})"
    if editor.anchor is not None:
        a, b = editor.selection()
        where += f" · selected {b - a} token(s)"
    return where
