"""CoNLL BIO reading and writing: headers, tag columns, line-numbered problems, lossless round trips."""

from __future__ import annotations

import io
from datetime import UTC, datetime, timedelta

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wayframe.corpus.datasets.dataset import Annotation, Instruction
from wayframe.corpus.datasets.tokenizer import tokenize
from wayframe.corpus.formats.conll import read_conll, write_conll
from wayframe.corpus.formats.jsonl import Record, Rejected, read_jsonl, write_jsonl
from wayframe.schema.frames import VALID_FRAMES, Frame
from wayframe.schema.pose import Pose
from wayframe.schema.segments import Segment

GOOD = """\
# a comment line without an equals sign
# id = i1
# text = Turn right,then enter the 2nd door on the left.
# giver = g07
# route = r3
# map = default
# start = J2@90
# goal = R214
# area = B
# annotator = alice
# gold = true
Turn\tB-GHR1
right\tI-GHR1
,\tO
then\tB-EDL2
enter\tI-EDL2
the\tI-EDL2
2nd\tI-EDL2
door\tI-EDL2
on\tI-EDL2
the\tI-EDL2
left\tI-EDL2
.\tO

# id = i2
# start = J4@0
go
straight
"""


def read(text: str) -> list[Record | Rejected]:
    return list(read_conll(io.StringIO(text), "in.conll"))


def test_reads_headers_tokens_offsets_and_segments() -> None:
    first, second = read(GOOD)
    assert isinstance(first, Record) and isinstance(second, Record)
    inst = first.instruction
    assert (inst.id, inst.giver, inst.route, inst.map_id, inst.goal, inst.area) == (
        "i1",
        "g07",
        "r3",
        "default",
        "R214",
        "B",
    )
    assert inst.start == Pose("J2", 90)
    assert inst.text == "Turn right,then enter the 2nd door on the left."
    # offsets come from aligning the tokens to the text header (no space before ',' or 'then')
    assert [(t.text, t.start, t.end) for t in inst.tokens[1:4]] == [("right", 5, 10), (",", 10, 11), ("then", 11, 15)]
    assert all(inst.text[t.start : t.end] == t.text for t in inst.tokens)
    (ann,) = first.annotations
    assert ann.annotator == "alice" and ann.gold and ann.status == "done"
    assert ann.segments == (Segment(0, 2, Frame.parse("GHR1")), Segment(3, 11, Frame.parse("EDL2")))
    assert first.line == 1
    # a block of bare tokens (whitespace separated) is raw text: no annotation, text = tokens joined
    assert second.instruction.text == "go straight" and second.annotations == ()
    assert second.instruction.goal is None and second.line == 25
    assert {"goal", "area", "giver"} <= second.absent and "area" not in first.absent


def test_i_after_o_is_reported_with_its_own_line() -> None:
    text = "# id = x\n# start = J2@0\ngo\tO\nleft\tI-GHL1\nnow\tO\n"
    (bad,) = read(text)
    assert isinstance(bad, Rejected)
    (problem,) = bad.problems
    assert problem.where == "in.conll line 4"
    assert "I-GHL1 follows O" in problem.message


def test_every_problem_of_a_block_is_listed_and_reading_goes_on() -> None:
    text = (
        "# id = a\n# start = nowhere\n# colour = red\nx\tB-XXXX\n\n"
        "# id = b\n# start = J2@0\ny\tO\tO\nz\tO\n\n"
        "# id = c\n# start = J2@0\nfine\tO\n"
    )
    a, b, c = read(text)
    assert isinstance(a, Rejected) and isinstance(b, Rejected) and isinstance(c, Record)
    messages = " | ".join(str(p) for p in a.problems)
    assert "in.conll line 3: unknown header 'colour'" in messages
    assert "field start" in messages
    assert str(b.problems[0]).startswith("in.conll line 9: 1 tag column(s), but line 8 has 2")
    assert a.raw.startswith("# id = a") and a.line == 1 and b.line == 6


def test_tokens_must_match_the_text_header() -> None:
    (bad,) = read("# id = a\n# text = go left\n# start = J2@0\ngo\tO\nright\tO\n")
    assert isinstance(bad, Rejected)
    assert "line 5" in str(bad.problems[0]) and "'right'" in str(bad.problems[0])


def test_several_tag_columns_need_one_annotation_header_each() -> None:
    (bad,) = read("# id = a\n# start = J2@0\ngo\tB-GHL1\tB-GHR1\n")
    assert isinstance(bad, Rejected) and "annotation" in str(bad.problems[0])
    ok = (
        '# id = a\n# start = J2@0\n# annotation = {"annotator": "al"}\n# annotation = {"annotator": "bo", "status": "flagged"}\n'
        "go\tB-GHL1\tB-GHR1\nleft\tI-GHL1\tO\n"
    )
    (rec,) = read(ok)
    assert isinstance(rec, Record)
    al, bo = rec.annotations
    assert al.segments == (Segment(0, 2, Frame.parse("GHL1")),) and bo.segments == (Segment(0, 1, Frame.parse("GHR1")),)
    assert bo.status == "flagged"


def test_writer_escapes_values_that_do_not_fit_on_a_line() -> None:
    text = "Go\nleft  "
    inst = Instruction("i 1", text, tokenize(text), " g\n", "", "default", Pose("J2", 90.5), None, "=#")
    ann = Annotation(
        "i 1",
        "alice",
        (Segment(0, 2, Frame.parse("GHL1")),),
        datetime(2026, 1, 2, 3, 4, 5, 678000, tzinfo=UTC),
        True,
        "done",
        "a\nnote",
    )
    out = io.StringIO()
    write_conll([(inst, [ann])], out)
    assert "# text.json = " in out.getvalue() and "# giver.json = " in out.getvalue()
    (rec,) = read(out.getvalue())
    assert rec.instruction == inst and rec.annotations == (ann,)


# ----------------------------------------------------------------------------- round trips

_words = st.sampled_from(
    ["go", "left", "right", "2nd", "door", ",", ".", "room's", "#214", "end", "ÜBER", "x=y", "\t", "  ", "\n"]
)
_texts = st.lists(_words, min_size=1, max_size=14).map(lambda ws: "".join(w if w.isspace() else w + " " for w in ws))
_free = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=8)
_names = st.sampled_from(["alice", "bob", "carol", "dan"])
_frames = st.sampled_from(VALID_FRAMES)
T0 = datetime(2026, 1, 1, tzinfo=UTC)


@st.composite
def records(draw: st.DrawFn) -> tuple[Instruction, tuple[Annotation, ...]]:
    text = draw(_texts.filter(lambda t: tokenize(t)))
    tokens = tokenize(text)
    iid = draw(_free.filter(lambda s: s.strip()))
    start = Pose(draw(st.sampled_from(["J2", "J4", "E1"])), draw(st.sampled_from([0, 90, 180.25, 359.5])))
    inst = Instruction(
        iid,
        text,
        tokens,
        draw(_free),
        draw(_free),
        draw(st.sampled_from(["default", "floor-2"])),
        start,
        draw(st.none() | st.sampled_from(["R214", "J3"])),
        draw(_free),
    )
    annotators = draw(st.lists(_names, unique=True, max_size=3))
    gold_at = draw(st.none() | st.integers(0, 2))
    anns = []
    for k, who in enumerate(annotators):
        cuts = sorted(draw(st.sets(st.integers(0, len(tokens)), max_size=6)))
        segs = []
        for s, e in zip(cuts[::2], cuts[1::2]):
            if s < e:
                segs.append(Segment(s, e, draw(_frames)))
        created = T0 + timedelta(milliseconds=draw(st.integers(0, 10**11)))
        anns.append(
            Annotation(
                inst.id,
                who,
                tuple(segs),
                created,
                gold_at == k,
                draw(st.sampled_from(["done", "flagged", "skipped", "suggested"])),
                draw(_free),
            )
        )
    return inst, tuple(anns)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(records(), min_size=1, max_size=4))
def test_conll_round_trip_is_lossless(corpus: list[tuple[Instruction, tuple[Annotation, ...]]]) -> None:
    out = io.StringIO()
    assert write_conll(corpus, out) == len(corpus)
    back = read(out.getvalue())
    assert all(isinstance(r, Record) for r in back), [getattr(r, "problems", None) for r in back]
    assert [(r.instruction, r.annotations) for r in back] == corpus


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(records(), min_size=1, max_size=4))
def test_jsonl_round_trip_is_lossless(corpus: list[tuple[Instruction, tuple[Annotation, ...]]]) -> None:
    out = io.StringIO()
    assert write_jsonl(corpus, out) == len(corpus)
    back = list(read_jsonl(io.StringIO(out.getvalue()), "x.jsonl"))
    assert all(isinstance(r, Record) for r in back), [getattr(r, "problems", None) for r in back]
    assert [(r.instruction, r.annotations) for r in back] == corpus
