"""The pure editing model behind the annotation UI: spans, cursor, selection, edits, undo/redo."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wayframe.annotate.state import Editor, EditRefused, FrameEntry, Snapshot, Span, spans_from_segments, word_class
from wayframe.schema.frames import Frame
from wayframe.schema.segments import Segment

TOKENS = "go to the second hall on the right , then enter the first door on the left".split()
EDL1, GHR2, EDL2 = Frame.parse("EDL1"), Frame.parse("GHR2"), Frame.parse("EDL2")


def spans(ed: Editor) -> list[tuple[int, int, str | None]]:
    return [(s.start, s.end, None if s.frame is None else str(s.frame)) for s in ed.spans]


def test_build_segment_from_selection_then_frame_then_undo_redo() -> None:
    ed = Editor(TOKENS)
    ed.move(1, extend=True)
    ed.move(7, extend=True)
    assert ed.selection() == (0, 9)
    ed.make_segment()
    assert spans(ed) == [(0, 9, None)]
    assert ed.anchor is None
    with pytest.raises(EditRefused, match="segment 1 .* has no frame"):
        ed.segments()
    ed.set_frame(GHR2)
    assert ed.segments() == (Segment(0, 9, GHR2),)
    ed.undo()
    assert spans(ed) == [(0, 9, None)]
    ed.undo()
    assert spans(ed) == []
    with pytest.raises(EditRefused, match="nothing to undo"):
        ed.undo()
    ed.redo()
    ed.redo()
    assert spans(ed) == [(0, 9, "GHR2")]
    with pytest.raises(EditRefused, match="nothing to redo"):
        ed.redo()


def test_new_edit_clears_redo_and_generation_counts_every_change() -> None:
    ed = Editor(TOKENS)
    ed.make_segment(EDL1)
    ed.undo()
    g = ed.generation
    ed.move(3)
    assert ed.generation == g  # moving is not an edit
    ed.make_segment(EDL2)
    assert not ed.can_redo
    assert ed.generation == g + 1


def test_sticky_anchor_from_v_survives_plain_moves_shift_anchor_does_not() -> None:
    ed = Editor(TOKENS)
    ed.toggle_anchor()
    ed.move(2)
    assert ed.selection() == (0, 3)
    ed.toggle_anchor()
    assert ed.selection() == (2, 3)
    ed.move(1, extend=True)
    assert ed.selection() == (2, 4)
    ed.move(1)
    assert ed.anchor is None


def test_make_segment_trims_overlapped_spans_and_mark_outside_cuts_holes() -> None:
    ed = Editor(TOKENS, None)
    ed.apply([Span(0, 9, GHR2), Span(11, 17, EDL1)])
    ed.move_to(3)
    ed.toggle_anchor()
    ed.move_to(4)
    ed.mark_outside()
    assert spans(ed) == [(0, 3, "GHR2"), (5, 9, "GHR2"), (11, 17, "EDL1")]
    ed.move_to(8)
    ed.toggle_anchor()
    ed.move_to(12)
    ed.make_segment(EDL2)
    assert spans(ed) == [(0, 3, "GHR2"), (5, 8, "GHR2"), (8, 13, "EDL2"), (13, 17, "EDL1")]
    ed.move_to(10)
    ed.clear_selection()
    with pytest.raises(EditRefused):
        Editor(TOKENS).mark_outside()


def test_split_merge_delete() -> None:
    ed = Editor(TOKENS)
    ed.apply([Span(0, 9, GHR2), Span(11, 17, EDL1)])
    ed.move_to(0)
    with pytest.raises(EditRefused, match="first token"):
        ed.split()
    ed.move_to(4)
    ed.split()
    assert spans(ed) == [(0, 4, "GHR2"), (4, 9, "GHR2"), (11, 17, "EDL1")]
    ed.merge_next()
    assert spans(ed) == [(0, 4, "GHR2"), (4, 17, "GHR2")]
    with pytest.raises(EditRefused, match="no next segment"):
        ed.merge_next()
    ed.delete_segment()
    assert spans(ed) == [(0, 4, "GHR2")]
    ed.move_to(9)
    with pytest.raises(EditRefused, match="cursor is not on a segment"):
        ed.delete_segment()


def test_nudge_moves_shared_boundary_and_never_empties() -> None:
    ed = Editor(TOKENS)
    ed.apply([Span(0, 9, GHR2), Span(9, 17, EDL1)])
    ed.move_to(10)
    ed.nudge("start", -1)  # shared boundary moves left: the first span shrinks
    assert spans(ed) == [(0, 8, "GHR2"), (8, 17, "EDL1")]
    ed.nudge("start", 2)
    assert spans(ed) == [(0, 10, "GHR2"), (10, 17, "EDL1")]
    ed.nudge("end", -1)
    assert spans(ed) == [(0, 10, "GHR2"), (10, 16, "EDL1")]
    with pytest.raises(EditRefused, match="leave the text"):
        ed.nudge("end", 2)
    ed.move_to(0)
    with pytest.raises(EditRefused):
        ed.nudge("start", -1)
    one = Editor(TOKENS)
    one.make_segment(EDL1)
    with pytest.raises(EditRefused, match="empty"):
        one.nudge("end", -1)


def test_cycle_slot_keeps_frames_valid() -> None:
    ed = Editor(TOKENS)
    ed.make_segment(EDL2)
    ed.cycle_slot(0)  # E -> G forces the entity to H
    assert str(ed.spans[0].frame) == "GHL2"
    ed.cycle_slot(2)  # L -> R
    assert str(ed.spans[0].frame) == "GHR2"
    ed.cycle_slot(2)  # R -> S forces Z
    assert str(ed.spans[0].frame) == "GHSZ"


def test_suggested_flag_until_edited() -> None:
    ed = Editor(TOKENS)
    ed.apply([Span(0, 9, GHR2)], suggested=True)
    assert ed.suggested
    ed.move(3)
    assert ed.suggested
    ed.set_frame(EDL2)
    assert not ed.suggested
    ed.undo()
    assert ed.suggested


def test_cue_word_jumps() -> None:
    ed = Editor(TOKENS)
    ed.next_cue(1)
    assert TOKENS[ed.cursor] == "second"
    ed.next_cue(1)
    assert TOKENS[ed.cursor] == "hall"
    ed.move_to(len(TOKENS) - 1)
    ed.next_cue(-1)
    assert TOKENS[ed.cursor] == "door"
    assert word_class(",") == "punct" and word_class("Left") == "side" and word_class("the") == ""


def test_frame_entry_completes_and_refuses() -> None:
    fe = FrameEntry()
    assert fe.type("g") is None
    assert fe.text == "GH"  # G allows only H
    assert fe.type("h") is None  # typing the completed letter is fine
    assert fe.text == "GH"
    assert fe.type("s") is None
    assert fe.text == "GHSZ"
    assert fe.frame == Frame.parse("GHSZ")
    fe = FrameEntry("ed")
    reason = fe.type("h")
    assert reason is not None and "side" in reason
    assert fe.type("l") is None and fe.type("2") is None
    assert fe.frame == EDL2
    fe.backspace()
    assert fe.frame is None and set(fe.allowed()) == {"1", "2", "3", "Z"}
    assert {str(f) for f in fe.completions()} == {"EDL1", "EDL2", "EDL3", "EDLZ"}
    fe.cycle()
    assert fe.text == "EDL1"
    fe.cycle()
    assert fe.text == "EDL2"


def test_spans_from_segments_round_trip() -> None:
    segs = (Segment(5, 9, EDL1), Segment(0, 3, GHR2))
    ed = Editor(TOKENS)
    ed.apply(spans_from_segments(segs))
    assert ed.segments() == tuple(sorted(segs))


OPS = st.lists(
    st.tuples(
        st.sampled_from(
            [
                "move",
                "extend",
                "anchor",
                "make",
                "outside",
                "delete",
                "split",
                "merge",
                "nudge_s",
                "nudge_e",
                "frame",
                "undo",
                "redo",
                "cycle",
            ]
        ),
        st.integers(-3, 3),
    ),
    max_size=40,
)


@settings(max_examples=150, deadline=None)
@given(OPS)
def test_random_edit_sequences_keep_spans_valid_and_undo_restores(ops) -> None:
    ed = Editor(TOKENS)
    for op, k in ops:
        before = ed.spans
        try:
            match op:
                case "move":
                    ed.move(k)
                case "extend":
                    ed.move(k, extend=True)
                case "anchor":
                    ed.toggle_anchor()
                case "make":
                    ed.make_segment()
                case "outside":
                    ed.mark_outside()
                case "delete":
                    ed.delete_segment()
                case "split":
                    ed.split()
                case "merge":
                    ed.merge_next()
                case "nudge_s":
                    ed.nudge("start", k or 1)
                case "nudge_e":
                    ed.nudge("end", k or 1)
                case "frame":
                    ed.set_frame(EDL2)
                case "cycle":
                    ed.cycle_slot(abs(k) % 4)
                case "undo":
                    ed.undo()
                case "redo":
                    ed.redo()
        except EditRefused:
            assert ed.spans == before
        last = 0
        for s in ed.spans:
            assert s.start >= last and s.end <= len(TOKENS)
            last = s.end
        assert 0 <= ed.cursor < len(TOKENS)
    while ed.can_undo:
        ed.undo()
    assert ed.spans == ()


def test_an_instruction_without_tokens_refuses_edits() -> None:
    ed = Editor([])
    ed.move(1)
    with pytest.raises(EditRefused, match="no tokens"):
        ed.make_segment()
    with pytest.raises(EditRefused):
        ed.mark_outside()
    assert ed.segments() == ()


def test_snapshot_that_does_not_fit_is_refused() -> None:
    from wayframe.annotate.state import Snapshot

    with pytest.raises(ValueError):
        Editor(["a", "b"], Snapshot((Span(0, 5, EDL1),)))


def test_phrase_selection_stops_at_the_next_cue_and_grows_over_the_next() -> None:
    words = "walk down the hall , then turn left and enter the second door".split()
    ed = Editor(words)
    ed.select_phrase()  # from "walk" to the token before ","
    assert ed.selection() == (0, 4)
    ed.grow_phrase()  # over ", " up to "then"? the comma is a stop of its own: one token
    assert ed.selection() == (0, 5)
    ed.grow_phrase()
    assert ed.selection() == (0, 6)  # "then" is a connective, then "turn" a verb
    ed.move_to(6)
    ed.clear_selection()
    ed.select_phrase()  # "turn left" (stops before "and")
    assert ed.selection() == (6, 8)
    ed.make_segment()
    assert ed.spans == (Span(6, 8),)


def test_nudges_work_from_just_outside_the_segment() -> None:
    ed = Editor("a b c d e f".split(), Snapshot((Span(2, 4, Frame.parse("EDL2")),), cursor=1))
    ed.nudge("start", -1)  # the cursor just left of the segment: its start takes the cursor token
    assert ed.spans == (Span(1, 4, Frame.parse("EDL2")),)
    ed.move_to(4)  # just right of it
    ed.nudge("end", 1)
    assert ed.spans == (Span(1, 5, Frame.parse("EDL2")),)
    ed.move_to(0)
    ed.nudge("start", 1)  # next to the start: shrinks it
    assert ed.spans == (Span(2, 5, Frame.parse("EDL2")),)
    ed.move_to(0)  # two tokens away: not next to any segment
    with pytest.raises(EditRefused, match="nor next to one"):
        ed.nudge("start", -1)


def test_the_pre_applied_suggestion_is_where_undo_stops() -> None:
    ed = Editor("a b c".split())
    ed.start_from((Span(0, 3, Frame.parse("EDL2")),))
    ed.delete_segment()
    ed.undo()
    assert ed.spans == (Span(0, 3, Frame.parse("EDL2")),) and ed.suggested
    with pytest.raises(EditRefused, match="X clears it"):
        ed.undo()
    ed.clear()
    assert ed.spans == ()


def test_frame_entry_says_what_is_missing_and_what_it_completed() -> None:
    e = FrameEntry()
    assert e.incomplete() == "type a frame first, e.g. edl2 (escape cancels)"
    e.type("e")
    assert e.text == "ED" and e.echo == ("D",)
    assert e.incomplete() == "ED is not a whole frame yet: type the side (L, R, S)"
    e.type("s")
    assert e.frame is not None and str(e.frame) == "EDSZ" and e.echo == ("Z",)


def test_a_boundary_moves_to_the_cursor_in_one_key() -> None:
    f = Frame.parse("EDL2")
    ed = Editor("a b c d e f g h".split(), Snapshot((Span(1, 3, f), Span(3, 6, f)), cursor=5))
    with pytest.raises(EditRefused, match="already ends here"):
        ed.edge_to_cursor("end")  # inside segment 2, which already ends after the cursor
    ed.move_to(7)
    ed.edge_to_cursor("end")  # outside: the previous segment grows to the cursor
    assert ed.spans == (Span(1, 3, f), Span(3, 8, f))
    ed.move_to(0)
    ed.edge_to_cursor("start")  # outside: the next segment's start comes to the cursor
    assert ed.spans == (Span(0, 3, f), Span(3, 8, f))
    ed.move_to(1)
    ed.edge_to_cursor("end")  # inside segment 1: shrinks it (the freed token is outside both)
    assert ed.spans == (Span(0, 2, f), Span(3, 8, f))
    ed.move_to(4)
    ed.edge_to_cursor("end")  # segment 1 is not under the cursor; segment 2 is: it shrinks to 3..4
    assert ed.spans == (Span(0, 2, f), Span(3, 5, f))
    with pytest.raises(EditRefused, match="already starts here"):
        ed.move_to(0)
        ed.edge_to_cursor("start")
