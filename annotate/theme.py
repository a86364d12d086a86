"""The annotation UI's registered Textual theme, and its colours as Rich styles for the panels that
draw their own text (tokens, the map, the queue rows, suggestions).

Every colour of the UI is a theme variable, defined once here: the `.tcss` uses them as `$name`,
and Python code looks them up by name in a `Palette` resolved from the active theme (another
theme may override any of them; `AnnotateApp.get_theme_variable_defaults` supplies these as the
fallback). No widget holds a colour of its own.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from rich.color import Color as RichColor
from rich.style import Style
from textual.color import Color, ColorParseError
from textual.theme import Theme

from wayframe.schema.frames import Frame

COLOURS: dict[str, str] = {
    # title bar and queue progress
    "title-saved": "#00d787",
    "title-saving": "#ffaf00",
    "title-unsaved": "#ff5f5f",  # `not saved: <reason>`: the journal cannot be written, edits kept in memory
    "progress-done": "#00d787",
    "progress-order": "#87afd7",
    # queue rows: the status mark, the id, the text, the open instruction's row
    "status-to-do": "#8a8a8a",
    "status-suggested": "#87afd7",
    "status-in-progress": "#ffd75f",
    "status-done": "#00d787",
    "status-flagged": "#ff5f5f",
    "status-skipped": "#af87ff",
    "status-unknown": "#ffffff",
    "queue-id": "#d0d0d0",
    "queue-text": "#9e9e9e",
    "queue-current-background": "#1f3a5f",
    # the instruction panel
    "token-plain": "#9e9e9e",
    "token-selection-background": "#3a3a5a",
    "segment-alternate-background": "#262630",
    "instruction-raw": "#bcbcbc",
    "instruction-info": "#8a8a8a",
    "instruction-message": "#ffaf00",
    # one colour per frame (segments, suggestions, the frame dialog, help), and a segment without one
    "frame-ghl1": "#5fafff",
    "frame-ghl2": "#5fd7ff",
    "frame-ghl3": "#87afff",
    "frame-ghlz": "#00afaf",
    "frame-ghr1": "#d787ff",
    "frame-ghr2": "#af87ff",
    "frame-ghr3": "#8787ff",
    "frame-ghrz": "#d7afff",
    "frame-ghsz": "#87d7af",
    "frame-edl1": "#ffaf5f",
    "frame-edl2": "#ffd75f",
    "frame-edl3": "#ff875f",
    "frame-edlz": "#d7af00",
    "frame-edr1": "#87d75f",
    "frame-edr2": "#afd700",
    "frame-edr3": "#5fd75f",
    "frame-edrz": "#d7ff87",
    "frame-edsz": "#ff87af",
    "frame-none": "#ff5f5f",
    # the map: the renderer's style classes, and the verdict line by kind
    "map-hall": "#808080",
    "map-door": "#d7af5f",
    "map-room": "#5f87af",
    "map-label": "#87afd7",
    "map-pose": "#ffff00",
    "map-route": "#5fff5f",
    "map-goal": "#ff5fff",
    "map-end": "#ff5f5f",
    "map-highlight": "#000000",
    "map-highlight-background": "#ff5fff",
    "verdict-ok": "#00ff87",
    "verdict-elsewhere": "#ffaf00",
    "verdict-impossible": "#ff5f5f",
    "verdict-nogoal": "#87d7ff",
    "verdict-empty": "#8a8a8a",
    # the suggestions panel
    "suggestion-reaches": "#00ff87",
    "suggestion-elsewhere": "#ffaf00",
    "suggestion-impossible": "#ff5f5f",
    "suggestion-status": "#8a8a8a",
    "suggestion-margin": "#8a8a8a",
    "suggestion-faint": "#6c6c6c",
    # review: the adjudication, progress and practice screens
    "review-differs": "#ffffff",
    "review-differs-background": "#5f005f",
    "review-current-background": "#1f3a5f",
    "review-annotator": "#d0d0d0",
    "review-imported": "#87afd7",
    "review-decision": "#00d787",
    "review-score-hit": "#00ff87",
    "review-score-miss": "#ff5f5f",
    # dialogs
    "entry-options": "#afafaf",
    "entry-complete": "#00ff87",
    "entry-refused": "#ff5f5f",
    "help-key": "#ffd75f",
}
"""Theme variable -> colour: the annotation UI's own variables, beside Textual's ($primary, $panel...)."""

WAYFRAME_THEME = Theme(
    name="wayframe",
    # Textual's base colours for borders, panels and dialogs (those of its `textual-dark` theme)
    primary="#0178D4",
    secondary="#004578",
    accent="#ffa62b",
    warning="#ffa62b",
    error="#ba3c5b",
    success="#4EBF71",
    foreground="#e0e0e0",
    dark=True,
    variables=dict(COLOURS),
)


def frame_variable(frame: Frame | None) -> str:
    """The theme variable of a frame's colour: `frame-edl2`, or `frame-none` for a segment without one."""
    return "frame-none" if frame is None else f"frame-{str(frame).lower()}"


class Palette:
    """The annotation colours of one theme as Rich colours, looked up by variable name."""

    def __init__(self, variables: Mapping[str, str]) -> None:
        self._colours = {name: _rich_colour(variables.get(name), default) for name, default in COLOURS.items()}

    def __getitem__(self, name: str) -> RichColor:
        return self._colours[name]

    def style(self, name: str, **attributes: Any) -> Style:
        """A Rich style in colour `name` (`bold=True`, `bgcolor=...` and the like as keywords)."""
        return Style(color=self._colours[name], **attributes)

    def frame(self, frame: Frame | None, **attributes: Any) -> Style:
        return self.style(frame_variable(frame), **attributes)


def _rich_colour(value: str | None, default: str) -> RichColor:
    try:
        return Color.parse(value if value is not None else default).rich_color
    except ColorParseError:  # a theme's value Textual cannot read as one colour
        return Color.parse(default).rich_color


_resolved: tuple[Mapping[str, str], Palette] | None = None


def palette(variables: Mapping[str, str]) -> Palette:
    """The `Palette` of `App.theme_variables`, built once per theme: Textual replaces that mapping
    whenever the theme changes, so the last one built is reused while it is the same object."""
    global _resolved
    if _resolved is None or _resolved[0] is not variables:
        _resolved = (variables, Palette(variables))
    return _resolved[1]
