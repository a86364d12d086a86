"""JSON Lines and raw-text records: offsets in tokens or characters, defaults, every problem named."""

from __future__ import annotations

import io
import json

from wayframe.corpus.formats.jsonl import Record, Rejected, read_jsonl
from wayframe.corpus.formats.rawtext import read_raw_csv, read_raw_jsonl
from wayframe.schema.frames import Frame
from wayframe.schema.segments import Segment


def one(line: dict | str) -> Record | Rejected:
    text = line if isinstance(line, str) else json.dumps(line)
    (item,) = list(read_jsonl(io.StringIO(text + "\n"), "in.jsonl"))
    return item


def test_character_offsets_become_token_spans() -> None:
    rec = one(
        {
            "id": "a",
            "text": "Go left, then the door.",
            "start": "J2@0",
            "annotator": "al",
            "segments": [
                {"char_start": 0, "char_end": 7, "frame": "GHL1"},
                {"char_start": 9, "char_end": 22, "frame": "EDSZ"},
            ],
        }
    )
    assert isinstance(rec, Record)
    (ann,) = rec.annotations
    assert ann.annotator == "al" and not ann.gold
    assert ann.segments == (Segment(0, 2, Frame.parse("GHL1")), Segment(3, 6, Frame.parse("EDSZ")))


def test_token_offsets_and_given_tokens() -> None:
    rec = one(
        {
            "id": "a",
            "text": "go  left",
            "tokens": ["go", "left"],
            "start": "J2@0",
            "annotations": [
                {
                    "annotator": "bo",
                    "segments": [[0, 2, "ghl1"]],
                    "gold": True,
                    "created": "2026-12-01T10:00:00.123+01:00",
                }
            ],
        }
    )
    assert isinstance(rec, Record)
    assert [(t.start, t.end) for t in rec.instruction.tokens] == [(0, 2), (4, 8)]
    (ann,) = rec.annotations
    assert ann.gold and ann.segments == (Segment(0, 2, Frame.parse("GHL1")),)
    assert ann.created.isoformat() == "2026-12-01T09:00:00.123000+00:00"


def test_every_field_problem_is_listed_with_line_and_field() -> None:
    bad = one({"id": "", "text": 5, "start": "J2", "colour": 1, "goal": ""})
    assert isinstance(bad, Rejected)
    text = "\n".join(str(p) for p in bad.problems)
    for piece in (
        "in.jsonl line 1: unknown key(s) colour",
        "field id: is empty",
        "field text: must be a string",
        "field goal",
        "field start",
    ):
        assert piece in text, text


def test_segment_problems() -> None:
    base = {"id": "a", "text": "go left now", "start": "J2@0"}
    cases = {
        "not one of the 18 valid frames": [{"start": 0, "end": 1, "frame": "EDS1"}],
        "not inside": [{"start": 2, "end": 9, "frame": "GHL1"}],
        "token boundaries": [{"char_start": 1, "char_end": 7, "frame": "GHL1"}],
        "overlap": [[0, 2, "GHL1"], [1, 3, "GHR1"]],
    }
    for expected, segments in cases.items():
        bad = one({**base, "segments": segments})
        assert isinstance(bad, Rejected), expected
        assert expected in str(bad.problems[0]), (expected, bad.problems)
    two_gold = one(
        {
            **base,
            "annotations": [
                {"annotator": "a", "segments": [], "gold": True},
                {"annotator": "b", "segments": [], "gold": True},
            ],
        }
    )
    assert isinstance(two_gold, Rejected) and "more than one" in str(two_gold.problems[0])


def test_bad_json_is_a_rejected_line_and_reading_goes_on() -> None:
    items = list(read_jsonl(io.StringIO('{"id": "a", "text": "x", "start": "J2@0"}\n\n{oops\n[1]\n'), "in.jsonl"))
    assert [type(i).__name__ for i in items] == ["Record", "Rejected", "Rejected"]
    assert items[1].line == 3 and "not valid JSON" in str(items[1].problems[0])
    assert items[2].line == 4 and "JSON object" in str(items[2].problems[0])


def test_raw_csv_defaults_ids_and_reports_rows() -> None:
    csv = 'text,start_node,start_heading,goal,giver\n"Go left, then in.",J2,90,R214,g1\n\nshort,J2,x,,\nonly,two\n'
    items = list(read_raw_csv(io.StringIO(csv), "raw.csv"))
    first, second, third = items
    assert isinstance(first, Record) and first.annotations == ()
    assert first.instruction.id == "raw-000001" and first.instruction.goal == "R214" and first.instruction.giver == "g1"
    assert [t.text for t in first.instruction.tokens] == ["Go", "left", ",", "then", "in", "."]
    assert isinstance(second, Rejected) and second.line == 4 and "heading 'x'" in str(second.problems[0])
    assert isinstance(third, Rejected) and third.line == 5 and "2 cells" in str(third.problems[0])


def test_raw_csv_header_must_be_known() -> None:
    import pytest

    from wayframe.schema.errors import WayframeError

    with pytest.raises(WayframeError, match="raw.csv line 1: unknown column"):
        list(read_raw_csv(io.StringIO("text,start,colour\n"), "raw.csv"))


def test_raw_jsonl_gets_ids() -> None:
    items = list(
        read_raw_jsonl(
            io.StringIO('{"text": "go", "start": "J2@0"}\n{"id": "x", "text": "in", "start": "J2@0"}\n'), "new.jsonl"
        )
    )
    assert [i.instruction.id for i in items] == ["new-000001", "x"]
