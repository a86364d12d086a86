"""The instruction panel: tokens wrapped, segments coloured by frame with the frame beside them,
the token cursor and the selection, and the raw text when it differs from the tokens."""

from __future__ import annotations

from typing import Any

from rich.style import Style
from rich.text import Text

from wayframe.annotate.quiet import QuietStatic
from wayframe.annotate.state import Editor
from wayframe.schema.frames import Frame

FRAME_COLOURS: tuple[str, ...] = (
    "#5fafff",
    "#5fd7ff",
    "#87afff",
    "#00afaf",  # GHL1..GHLZ
    "#d787ff",
    "#af87ff",
    "#8787ff",
    "#d7afff",  # GHR1..GHRZ
    "#87d7af",  # GHSZ
    "#ffaf5f",
    "#ffd75f",
    "#ff875f",
    "#d7af00",  # EDL1..EDLZ
    "#87d75f",
    "#afd700",
    "#5fd75f",
    "#d7ff87",  # EDR1..EDRZ
    "#ff87af",  # EDSZ
)
UNFRAMED = "#ff5f5f"


def frame_colour(frame: Frame | None) -> str:
    return UNFRAMED if frame is None else FRAME_COLOURS[frame.index]


def render_tokens(editor: Editor, *, focused: bool = True) -> Text:
    """Tokens with their spans, the cursor (reverse video) and the selection (underlined)."""
    text = Text()
    lo, hi = editor.selection() if editor.anchor is not None else (-1, -1)
    span_of = {}
    for span in editor.spans:
        for i in range(span.start, span.end):
            span_of[i] = span
    suggested = editor.suggested
    for i, tok in enumerate(editor.tokens):
        span = span_of.get(i)
        style = Style()
        if span is not None:
            style += Style(color=frame_colour(span.frame), bold=not suggested, italic=suggested)
        else:
            style += Style(color="#9e9e9e")
        if lo <= i < hi:
            style += Style(underline=True, bgcolor="#3a3a5a")
        if i == editor.cursor and focused:
            style += Style(reverse=True)
        text.append(tok, style)
        if span is not None and i == span.end - 1:
            label = "????" if span.frame is None else str(span.frame)
            mark = "?" if suggested else ""
            text.append(f"[{label}{mark}]", Style(color=frame_colour(span.frame), dim=suggested, bold=True))
        if i < len(editor.tokens) - 1:
            text.append(" ")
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
    """Shows an `Editor`; the app sets `editor`/`raw`/`info` and calls `refresh_view` (attributes down)."""

    relayout = True  # height follows the instruction's length (up to half the screen)

    def __init__(self, **kwargs: object) -> None:
        super().__init__("", **kwargs)  # type: ignore[arg-type]
        self.editor: Editor | None = None
        self.raw = ""
        self.offsets: tuple[Any, ...] = ()  # the instruction's Tokens (text and character offsets)
        self.info = ""
        self.message = ""

    def refresh_view(self) -> None:
        body = Text()
        if self.editor is None:
            body.append("no instruction open", Style(dim=True))
        else:
            body.append_text(render_tokens(self.editor))
            if raw_differs(self.offsets):
                body.append("\nraw: ", Style(dim=True))
                body.append(self.raw, Style(color="#bcbcbc"))
            body.append("\n")
            i = self.editor.span_index_at(self.editor.cursor)
            where = (
                f"token {self.editor.cursor + 1}/{self.editor.n} {self.editor.tokens[self.editor.cursor]!r}"
                if self.editor.n
                else "no tokens"
            )
            if i is not None:
                span = self.editor.spans[i]
                frame = "no frame" if span.frame is None else f"{span.frame} = {span.frame.describe()}"
                where += f" · in segment {i + 1} ({frame})"
            if self.editor.anchor is not None:
                a, b = self.editor.selection()
                where += f" · selected {b - a} token(s)"
            body.append(where, Style(color="#8a8a8a"))
        if self.info:
            body.append("\n" + self.info, Style(color="#8a8a8a"))
        if self.message:
            body.append("\n" + self.message, Style(color="#ffaf00", bold=True))
        self.show(body)
