"""Every key of the annotation screen, with the id of its binding (the help screen, a keymap and
tests name a key by it) and the help screen's line for it."""

from __future__ import annotations

from collections.abc import Callable, Iterable

from textual.binding import Binding, BindingType


def _b(key: str, action: str, description: str, id: str, show: bool = False, key_display: str | None = None) -> Binding:
    return Binding(key, action, description, show=show, id=id, key_display=key_display)


HELP_TEXT: dict[str, str] = {
    "accept": "accept the annotation as it stands, learn from it, go to the next unfinished",
    "edit.make": "make a segment of the selection (or the cursor token), then type its frame",
    "edit.frame": "type the frame of the segment at the cursor (edl2), completed as typed; set once whole",
    "select.phrase": "select from the cursor to the next cue: punctuation, then/and/after, or a verb",
    "edit.start_here": "the start of the segment under the cursor (else the next one) moves to the cursor",
    "edit.end_here": "the end of the segment under the cursor (else the previous one) moves to the cursor",
    "queue.next": "next instruction in the queue",
    "map.zoom_in": "zoom the map in (+ or =); the map pane starts on the route, start and goal",
    "map.zoom_out": "zoom the map out, down to the whole floor",
    "map.reset": "the map's own view again: the route, start and goal (the whole floor when it is legible)",
    "app.help": "this help: keys and the frame guidelines",
    "app.quit": "quit (compacts the journal into the Parquet tables)",
}


BINDINGS: list[BindingType] = [
    _b("enter", "accept", "accept", "accept", True, "⏎"),
    *(_b(str(k), f"alternative({k})", f"use suggestion {k}", f"alternative.{k}") for k in range(1, 6)),
    _b("left,h", "move(-1)", "previous token", "cursor.left"),
    _b("right,l", "move(1)", "next token", "cursor.right"),
    _b("b", "cue(-1)", "previous cue word (ordinal, side, door, hall, verb, punctuation)", "cursor.cue_left"),
    _b("w", "cue(1)", "next cue word", "cursor.cue_right"),
    _b("greater_than_sign", "segment(1)", "first token of the next segment", "cursor.next_segment", False, ">"),
    _b("less_than_sign", "segment(-1)", "first token of the previous segment", "cursor.previous_segment", False, "<"),
    _b("home", "edge(0)", "first token", "cursor.home"),
    _b("end", "edge(1)", "last token", "cursor.end"),
    _b("shift+left,H", "extend(-1)", "extend the selection left", "select.left"),
    _b("shift+right,L", "extend(1)", "extend the selection right", "select.right"),
    _b("v", "anchor", "set / clear the selection anchor", "select.anchor"),
    _b(
        "a",
        "phrase",
        "select the phrase from the cursor to the next cue (punctuation, then/and, a verb)",
        "select.phrase",
    ),
    _b("e", "grow", "grow the selection over the next phrase", "select.grow"),
    _b("escape", "clear_selection", "clear the selection", "select.clear"),
    _b("m", "make", "segment", "edit.make", True),
    _b("f", "set_frame", "frame", "edit.frame", True),
    _b("exclamation_mark", "cycle_slot(0)", "cycle the action slot (G/E)", "edit.slot1", False, "!"),
    _b("at", "cycle_slot(1)", "cycle the entity slot (H/D)", "edit.slot2", False, "@"),
    _b("number_sign", "cycle_slot(2)", "cycle the side slot (L/R/S)", "edit.slot3", False, "#"),
    _b("dollar_sign", "cycle_slot(3)", "cycle the ordinal slot (1/2/3/Z)", "edit.slot4", False, "$"),
    _b("d,delete", "delete", "delete the segment at the cursor", "edit.delete"),
    _b("x", "mark_outside", "mark the selection as non-action text", "edit.outside"),
    _b("s", "split", "split the segment at the cursor", "edit.split"),
    _b("j", "merge", "merge the segment with the next", "edit.merge"),
    _b("left_square_bracket", "nudge('start', -1)", "segment start one token left", "edit.start_left", False, "["),
    _b("right_square_bracket", "nudge('start', 1)", "segment start one token right", "edit.start_right", False, "]"),
    _b("left_curly_bracket", "nudge('end', -1)", "segment end one token left", "edit.end_left", False, "{"),
    _b("right_curly_bracket", "nudge('end', 1)", "segment end one token right", "edit.end_right", False, "}"),
    _b("left_parenthesis", "edge_to_cursor('start')", "segment start to the cursor", "edit.start_here", False, "("),
    _b("right_parenthesis", "edge_to_cursor('end')", "segment end to the cursor", "edit.end_here", False, ")"),
    _b("X", "clear", "clear every segment (start from scratch)", "edit.clear"),
    _b("u,ctrl+z", "undo", "undo", "edit.undo", True),
    _b("ctrl+r,ctrl+y", "redo", "redo", "edit.redo"),
    _b("F", "flag", "flag with a note", "instruction.flag"),
    _b("S", "skip", "skip", "instruction.skip"),
    _b("n,pagedown", "next", "next", "queue.next", True),
    _b("p,pageup", "previous", "previous instruction", "queue.previous"),
    _b("N", "next_unfinished", "next unfinished instruction", "queue.next_unfinished"),
    _b("g", "jump", "jump to an instruction by id", "queue.jump"),
    _b("slash", "filter", "filter the queue", "queue.filter", False, "/"),
    _b("o", "toggle_order", "order: corpus / uncertainty", "queue.order"),
    _b("G", "pick_goal", "pick the goal room on the map", "map.goal"),
    _b("plus,equals_sign", "map_zoom(1)", "zoom the map in", "map.zoom_in", False, "+"),
    _b("minus", "map_zoom(-1)", "zoom the map out (to the whole floor)", "map.zoom_out", False, "-"),
    _b("0", "map_reset", "map: back to the view of the route", "map.reset"),
    _b("ctrl+left", "map_pan(-1, 0)", "pan the map west", "map.pan_west"),
    _b("ctrl+right", "map_pan(1, 0)", "pan the map east", "map.pan_east"),
    _b("ctrl+up", "map_pan(0, 1)", "pan the map north", "map.pan_north"),
    _b("ctrl+down", "map_pan(0, -1)", "pan the map south", "map.pan_south"),
    _b("M", "toggle_map", "show / hide the map (more room for the text and suggestions)", "map.toggle"),
    _b("c", "compact", "compact the journal into the Parquet tables", "workspace.compact"),
    _b("question_mark", "help", "help", "app.help", True, "?"),
    _b("q", "app.quit", "quit", "app.quit", True),  # the app compacts the journal, then exits
]


PASS_THROUGH = frozenset({"tab", "shift+tab", "ctrl+p", "ctrl+q", "ctrl+c", "ctrl+backslash"})
"""Keys the annotation screen leaves to Textual (focus, the command palette, quitting, copying)."""


def key_actions(bindings: Iterable[BindingType]) -> dict[str, str]:
    """Every key of `bindings` -> its action string (`"move(-1)"`), for the screen's own key routing."""
    out: dict[str, str] = {}
    for b in bindings:
        assert isinstance(b, Binding)
        for k in b.key.split(","):
            out.setdefault(k.strip(), b.action)
    return out


def key_help(bindings: Iterable[BindingType], key_display: Callable[[Binding], str]) -> list[tuple[str, str]]:
    """(keys, what they do) for every binding, for the help screen; `key_display` is the app's."""
    out = []
    for b in bindings:
        assert isinstance(b, Binding)
        keys = b.key_display or " ".join(key_display(Binding(k.strip(), "")) for k in b.key.split(","))
        out.append((keys, HELP_TEXT.get(b.id or "", b.description)))
    out.append(("ctrl+p", "command palette"))
    return out


# -- the adjudication screen (annotate/screens/adjudication.py) --------------------------------------
ADJUDICATION_BINDINGS: list[BindingType] = [
    *(
        _b(str(k), f"take({k})", f"take version {k}", f"adjudication.take.{k}", k == 1, "1-9" if k == 1 else None)
        for k in range(1, 10)
    ),
    _b("up,k", "row(-1)", "previous row", "adjudication.row_up"),
    _b("down,j", "row(1)", "next row", "adjudication.row_down"),
    _b("e", "edit", "edit", "adjudication.edit", True),
    _b("R", "reject", "reject", "adjudication.reject", True),
    _b("n,pagedown", "step(1)", "next", "adjudication.next", True),
    _b("p,pageup", "step(-1)", "previous", "adjudication.previous", True),
    _b("escape,q", "close", "back", "adjudication.close", True),
]
