"""What import accepts always validates: random records (JSONL, CoNLL, raw CSV), good and bad mixed,
are imported with --skip-bad; every workspace that results passes the one dataset validator, and
a record refused is refused with problems, never an exception other than WayframeError."""

from __future__ import annotations

import csv
import io
import json
import tempfile
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from wayframe.corpus.datasets.validate import validate_path
from wayframe.corpus.formats.importing import import_file
from wayframe.corpus.world.floor import default_map
from wayframe.schema.errors import WayframeError

GRAPH = default_map()
HALL = sorted(n for n, k in GRAPH.nodes(data="kind") if k != "room")[:6]
ROOMS = sorted(n for n, k in GRAPH.nodes(data="kind") if k == "room")[:6]
FRAMES = ["EDL2", "GHR1", "EDR1", "GHL1", "EDL1", "EDR2", "XX", "EDL0"]
WORDS = ["go", "left", "right", "the", "door", ",", ".", "second", "\u00e9t\u00e9", "\u200b", " ", "\t"]


def mostly(good: st.SearchStrategy, bad: st.SearchStrategy) -> st.SearchStrategy:
    """`good` four times in five: enough records pass for the property to bite on accepted ones."""
    return st.one_of(good, good, good, good, bad)


texts = mostly(st.lists(st.sampled_from(WORDS[:8]), min_size=1, max_size=8).map(" ".join), st.text(max_size=12))
ints = mostly(st.integers(0, 5), st.integers(-3, 12) | st.sampled_from([10**9, -(10**9), 2**63]))
maps = mostly(st.just("default"), st.sampled_from(["../default", "", "a b", ".hidden", "default/../default", "nope"]))
starts = mostly(
    st.sampled_from([f"{n}@0" for n in HALL]), st.sampled_from([f"{ROOMS[0]}@90", "J5@400", "J5@nan", "@", "J5@1e400"])
)
goals = st.none() | st.sampled_from([*ROOMS, "nowhere", ""])
created = mostly(
    st.none() | st.just("2026-12-13T17:00:00.000Z"),
    st.sampled_from(["0001-01-01T00:00:00+14:00", "9999-12-31T23:59:59-14:00", "yesterday", "2026-13-01"]),
)
frames = mostly(st.sampled_from(FRAMES[:6]), st.sampled_from(FRAMES[6:]))
segment = mostly(
    st.fixed_dictionaries({"start": ints, "end": ints, "frame": frames}),
    st.fixed_dictionaries({"char_start": ints, "char_end": ints, "frame": frames}),
)
annotation = st.fixed_dictionaries(
    {
        "annotator": mostly(st.sampled_from(["alice", "bob"]), st.sampled_from(["", "a\nb"])),
        "segments": st.lists(segment, max_size=2),
    },
    optional={
        "gold": mostly(st.just(False), st.booleans() | st.just("yes")),
        "created": created,
        "status": mostly(st.sampled_from(["done", "flagged"]), st.sampled_from(["", "x y"])),
    },
)


@st.composite
def records(draw: st.DrawFn) -> dict:
    text = draw(texts)
    rec: dict = {"id": draw(mostly(st.sampled_from(["a", "b", "c"]), st.sampled_from(["", "d/e", " "]))), "text": text}
    rec["id"] += str(draw(st.integers(0, 3)))
    rec["start"] = draw(starts)
    if draw(st.booleans()):
        rec["map"] = draw(maps)
    if draw(st.booleans()):
        rec["goal"] = draw(goals)
    if draw(st.integers(0, 4)) == 0:
        toks = text.split()
        rec["tokens"] = toks
        if draw(st.booleans()):
            rec["offsets"] = draw(
                st.lists(st.lists(ints, min_size=2, max_size=2), min_size=len(toks), max_size=len(toks))
            )
    if draw(st.integers(0, 2)):
        rec["annotations"] = draw(st.lists(annotation, max_size=2))
    return rec


def check_import(tmp: Path, name: str, content: str, fmt: str) -> None:
    src = tmp / name
    src.write_text(content, encoding="utf-8", errors="surrogatepass")
    ws = tmp / "ws"
    try:
        import_file(src, ws, fmt=fmt, skip_bad=True, rejects=tmp / f"rejects-{name}")
    except WayframeError:
        assert not ws.exists() or validate_path(ws) == []
        return
    assert validate_path(ws) == [], validate_path(ws)


SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@SETTINGS
@given(st.lists(records(), min_size=1, max_size=4))
def test_jsonl_import_accepts_only_what_validates(recs: list[dict]) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        lines = "\n".join(json.dumps(r, ensure_ascii=False) for r in recs) + "\n"
        check_import(Path(tmp), "in.jsonl", lines, "jsonl")


@SETTINGS
@given(st.lists(records(), min_size=1, max_size=4))
def test_raw_csv_import_accepts_only_what_validates(recs: list[dict]) -> None:
    out = io.StringIO()
    writer = csv.writer(out)
    writer.writerow(["id", "text", "start", "goal", "map"])
    for r in recs:
        writer.writerow([r["id"], r["text"], r["start"], r.get("goal") or "", r.get("map", "")])
    with tempfile.TemporaryDirectory() as tmp:
        check_import(Path(tmp), "in.csv", out.getvalue(), "raw")


@SETTINGS
@given(
    st.lists(records(), min_size=1, max_size=4), st.lists(st.sampled_from(["B-EDL2", "I-EDL2", "O", "B-XX", "I-TR"]))
)
def test_conll_import_accepts_only_what_validates(recs: list[dict], tags: list[str]) -> None:
    blocks = []
    for r in recs:
        head = [f"# id = {r['id']}", f"# start = {r['start']}"]
        if r.get("goal"):
            head.append(f"# goal = {r['goal']}")
        if "map" in r:
            head.append(f"# map = {r['map']}")
        words = r["text"].split() or [""]
        body = [f"{w}\t{tags[i % len(tags)] if tags else 'O'}" if tags else w for i, w in enumerate(words)]
        blocks.append("\n".join(head + body))
    with tempfile.TemporaryDirectory() as tmp:
        check_import(Path(tmp), "in.conll", "\n\n".join(blocks) + "\n", "conll")


def test_the_issue_cases_are_refused(tmp_path: Path) -> None:
    """Offsets past the text, a map id that is a path, empty text, a lone surrogate, a date out of range."""
    start = f"{HALL[0]}@0"
    cases = [
        {"id": "a", "text": "go left", "tokens": ["go", "left"], "offsets": [[0, 2], [3, 1000]], "start": start},
        {"id": "b", "text": "go", "start": start, "map": "../../elsewhere"},
        {"id": "c", "text": "", "start": start},
        {"id": "d", "text": "\ud800 go", "start": start},
        {
            "id": "e",
            "text": "go",
            "start": start,
            "annotations": [{"annotator": "x", "segments": [], "created": "9999-12-31T23:59:59-14:00"}],
        },
    ]
    for k, case in enumerate(cases):
        src = tmp_path / f"in{k}.jsonl"
        src.write_text(json.dumps(case) + "\n")
        try:
            import_file(src, tmp_path / f"ws{k}", fmt="jsonl")
        except WayframeError as err:
            assert "nothing imported" in str(err)
        else:
            raise AssertionError(f"accepted {case}")
        assert not (tmp_path / f"ws{k}").exists()
