"""The entry bar: the frame, note, id, filter or goal room being typed, drawn under the instruction
(hidden when nothing is being typed). Its screen calls `show_entry` (attributes down)."""

from __future__ import annotations

from typing import Any

from rich.style import Style
from rich.text import Text

from wayframe.annotate.entry import Entry
from wayframe.annotate.state import FrameEntry
from wayframe.annotate.theme import Palette, palette
from wayframe.annotate.widgets.quiet import QuietStatic
from wayframe.schema.frames import FILLER_MEANING, SLOTS

_HINTS = {
    "frame": "letters/digits type (a whole frame is set at once) · ↑↓ cycle the slot · backspace · enter · esc",
    "flag": "type the note · enter flags · esc cancels",
    "jump": "type the id · enter opens it · esc cancels",
    "filter": "status:todo frame:EDL2 flag:yes annotator:NAME or words · enter · esc",
    "goal": "type the room number · ↑↓ move (the map shows it) · enter picks · esc cancels",
}


def render_frame_entry(e: FrameEntry, colours: Palette) -> Text:
    """The four slots (the next one in reverse video), the next slot's options and the matches."""
    t = Text()
    for k in range(len(SLOTS)):
        filled = e.slots[k] if k < len(e.slots) else "_"
        t.append(f" {filled} ", Style(bold=True, reverse=k == len(e.slots)))
        t.append(" ")
    if len(e.slots) < 4:
        slot = SLOTS[len(e.slots)]
        options = ", ".join(f"{f} ({FILLER_MEANING[f]})" for f in e.allowed())
        t.append(f"  {slot}: {options}", colours.style("entry-options"))
    t.append("\nmatches: ", Style(dim=True))
    for f in e.completions()[:12]:
        t.append(f"{f} ", colours.frame(f, bold=True))
    if e.frame is not None:
        t.append(f"\n{e.frame} = {e.frame.describe()}   enter to set", colours.style("entry-complete"))
    return t


def render_entry(entry: Entry, colours: Palette) -> Text:
    t = Text()
    t.append(entry.title + "  ", Style(bold=True))
    if entry.kind == "frame" and entry.frame is not None:
        t.append("\n")
        t.append_text(render_frame_entry(entry.frame, colours))
    elif entry.kind == "goal" and entry.rooms is not None:
        picker = entry.rooms
        t.append(f"› {picker.query}▏", Style(bold=True))
        found = picker.matches()
        t.append("\n")
        start = max(0, min(picker.index - 4, len(found) - 9))
        for k, (_node, label) in enumerate(found[start : start + 9], start):
            mine = k == picker.index
            t.append(f"{'▶' if mine else ' '}{label} ", Style(bold=mine, reverse=mine))
        if not found:
            t.append("no room matches", Style(dim=True))
    else:
        t.append(f"› {entry.line.text}▏", Style(bold=True))
    if entry.message:
        t.append(f"\n{entry.message}", colours.style("entry-refused", bold=True))
    t.append(f"\n{_HINTS[entry.kind]}", Style(dim=True))
    return t


class EntryBar(QuietStatic):
    """Shows the open `Entry`, or nothing (and takes no room) when none is open."""

    relayout = True

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("", **kwargs)
        self.entry: Entry | None = None

    def show_entry(self, entry: Entry | None) -> None:
        self.entry = entry
        self.display = entry is not None
        self.refresh_view()

    def refresh_view(self) -> None:
        if self.entry is None:
            self.show(Text())
            return
        self.show(render_entry(self.entry, palette(self.app.theme_variables)))
