"""JSON Lines: one instruction per line, with its annotations; and the record model every import
format shares (CoNLL and raw text build the same field dictionary and go through `build_record`).

A line, as written (every key but `text` and `start` may be left out on import):

```json
{"id": "i0001", "text": "Go right, then the 2nd door on the left.",
 "tokens": ["Go", "right", ","], "offsets": [[0, 2], [3, 8], [8, 9]],
 "giver": "g07", "route": "r12", "map": "default", "start": "J3@90", "goal": "R214", "area": "A",
 "annotations": [{"annotator": "alice", "segments": [{"start": 0, "end": 2, "frame": "GHR1"}],
                  "created": "2026-12-13T17:00:00.000Z", "gold": true, "status": "done", "note": ""}]}
```

On import, segments are token offsets (`start`, `end`: end exclusive) or character offsets into
`text` (`char_start`, `char_end`, which must fall on token boundaries); `tokens` without `offsets`
are aligned to the text; no `tokens` means the text is tokenized with `corpus.tokenizer`; a
top-level `segments` (with an optional `annotator`) is shorthand for one annotation. Unknown keys
are errors, so nothing is dropped silently.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterable, Iterator, Mapping
from dataclasses import dataclass
from datetime import UTC, datetime
from typing import Any, TextIO

from wayframe.corpus.datasets.dataset import Annotation, Instruction
from wayframe.corpus.datasets.tokenizer import Token, tokenize
from wayframe.corpus.limits import loads
from wayframe.schema.errors import FrameError, Problem, WayframeError
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose
from wayframe.schema.segments import Segment

INSTRUCTION_KEYS = frozenset(
    {
        "id",
        "text",
        "tokens",
        "offsets",
        "giver",
        "route",
        "map",
        "start",
        "goal",
        "area",
        "annotations",
        "segments",
        "annotator",
    }
)
ANNOTATION_KEYS = frozenset({"annotator", "segments", "created", "gold", "status", "note"})
DEFAULT_ANNOTATOR = "import"
DEFAULT_MAP = "default"


@dataclass(frozen=True, slots=True)
class Record:
    """One instruction read from a file, with its annotations and the line it starts on."""

    line: int
    instruction: Instruction
    annotations: tuple[Annotation, ...]
    raw: str  # the record as it stood in the file (for a rejects file)
    absent: frozenset[str] = frozenset()  # optional fields the file did not give (defaults used)


@dataclass(frozen=True, slots=True)
class Rejected:
    """A record that cannot be imported: where it starts, its raw text, and every problem found."""

    line: int
    raw: str
    problems: tuple[Problem, ...]


class FieldProblems:
    """Collects the problems of one record, each naming `where` and the field."""

    def __init__(self, where: str) -> None:
        self.where = where
        self.problems: list[Problem] = []

    def __call__(self, field: str, message: str) -> None:
        self.problems.append(Problem(f"{self.where}, field {field}" if field else self.where, message))


# ----------------------------------------------------------------------------- building records


def build_record(
    fields: Mapping[str, Any], *, line: int, raw: str, where: str, now: datetime | None = None
) -> Record | Rejected:
    """Check a field dictionary and turn it into a Record; every problem found goes into a Rejected.

    `where` names the place (`file.jsonl line 12`); problems read `where, field X: message`."""
    bad = FieldProblems(where)
    problems = bad.problems
    unknown = sorted(set(fields) - INSTRUCTION_KEYS)
    if unknown:
        bad("", f"unknown key(s) {', '.join(unknown)} (known: {', '.join(sorted(INSTRUCTION_KEYS))})")
    iid = _string(fields, "id", bad, required=True)
    text = fields.get("text")
    if not isinstance(text, str):
        bad("text", "missing" if text is None else f"must be a string, not {type(text).__name__}")
        text = None
    elif not text.strip():
        bad("text", "is empty (nothing to annotate)")
        text = None
    giver = _string(fields, "giver", bad)
    route = _string(fields, "route", bad)
    map_id = _string(fields, "map", bad) or DEFAULT_MAP
    if not is_map_id(map_id):
        bad("map", f"{map_id!r} is not a map id (letters, digits, '_', '-', '.'; not starting with '.')")
    area = _string(fields, "area", bad)
    goal = fields.get("goal")
    if goal is not None and (not isinstance(goal, str) or not goal.strip()):
        bad("goal", f"must be a node id or null, not {goal!r}")
        goal = None
    start = _pose(fields.get("start"), bad)
    tokens = _tokens(text, fields.get("tokens"), fields.get("offsets"), bad) if text is not None else None
    if problems or tokens is None or start is None or text is None:
        return Rejected(line, raw, tuple(problems))
    instruction = Instruction(iid, text, tokens, giver, route, map_id, start, goal.strip() if goal else None, area)

    entries = _annotation_entries(fields, bad)
    annotations: list[Annotation] = []
    seen: set[str] = set()
    for n, entry in enumerate(entries):
        ann = _annotation(instruction, entry, f"annotations[{n}]", bad, now)
        if ann is None:
            continue
        if ann.annotator in seen:
            bad(f"annotations[{n}].annotator", f"{ann.annotator!r} annotates this instruction twice")
            continue
        seen.add(ann.annotator)
        annotations.append(ann)
    if sum(a.gold for a in annotations) > 1:
        bad("annotations", "more than one annotation is marked gold")
    if problems:
        return Rejected(line, raw, tuple(problems))
    absent = frozenset(k for k in ("giver", "route", "map", "area", "goal") if k not in fields)
    return Record(line, instruction, tuple(annotations), raw, absent)


def is_map_id(map_id: str) -> bool:
    """A map id names `maps/<id>.json`: a plain name, never a path (the validator's rule)."""
    return bool(map_id) and not map_id.startswith(".") and all(c.isalnum() or c in "_-." for c in map_id)


def _string(fields: Mapping[str, Any], key: str, bad: FieldProblems, *, required: bool = False) -> str:
    value = fields.get(key)
    if value is None:
        if required:
            bad(key, "missing")
        return ""
    if not isinstance(value, str):
        bad(key, f"must be a string, not {type(value).__name__}")
        return ""
    if required and not value.strip():
        bad(key, "is empty")
    return value


def _pose(value: Any, bad: FieldProblems) -> Pose | None:
    if value is None:
        bad("start", "missing (the start pose, NODE@HEADING, e.g. J3@90)")
        return None
    if not isinstance(value, str):
        bad("start", f"must be a string NODE@HEADING, not {type(value).__name__}")
        return None
    try:
        return Pose.parse(value)
    except WayframeError as err:
        bad("start", str(err))
        return None


def _tokens(text: str, tokens: Any, offsets: Any, bad: FieldProblems) -> tuple[Token, ...] | None:
    if tokens is None:
        if offsets is not None:
            bad("offsets", "given without tokens")
            return None
        return tokenize(text)
    if not isinstance(tokens, list) or not all(isinstance(t, str) and t for t in tokens):
        bad("tokens", "must be a list of non-empty strings")
        return None
    if offsets is None:
        return align_tokens(text, tokens, bad)
    if (
        not isinstance(offsets, list)
        or len(offsets) != len(tokens)
        or not all(isinstance(o, list) and len(o) == 2 and all(type(x) is int for x in o) for o in offsets)
    ):
        bad("offsets", f"must be a list of {len(tokens)} [start, end] integer pairs, one per token")
        return None
    out = []
    previous_end = 0
    for i, (tok, (s, e)) in enumerate(zip(tokens, offsets)):
        if not 0 <= s < e <= len(text) or s < previous_end or text[s:e] != tok:
            bad(f"offsets[{i}]", f"{s}..{e} does not hold token {tok!r} in the text (in order)")
            return None
        previous_end = e
        out.append(Token(tok, s, e))
    return tuple(out)


def align_tokens(
    text: str, tokens: Iterable[str], bad: FieldProblems, first_line: int | None = None
) -> tuple[Token, ...] | None:
    """Character offsets of `tokens` found in order in `text`, with only white space between them.
    `first_line`, when tokens come one per line, names the token's line in the problem."""
    out = []
    cursor = 0
    for i, tok in enumerate(tokens):
        at = text.find(tok, cursor)
        if at < 0 or text[cursor:at].strip():
            place = f" (line {first_line + i})" if first_line is not None else f"[{i}]"
            bad(f"tokens{place}", f"token {tok!r} is not next in the text (after character {cursor})")
            return None
        out.append(Token(tok, at, at + len(tok)))
        cursor = at + len(tok)
    if text[cursor:].strip():
        bad("tokens", f"the text goes on after the last token: {text[cursor : cursor + 20]!r}")
        return None
    return tuple(out)


def _annotation_entries(fields: Mapping[str, Any], bad: FieldProblems) -> list[Mapping[str, Any]]:
    entries = fields.get("annotations")
    if entries is not None and not isinstance(entries, list):
        bad("annotations", "must be a list of annotation objects")
        entries = None
    entries = list(entries or [])
    if "segments" in fields:
        entries.append({"annotator": fields.get("annotator", DEFAULT_ANNOTATOR), "segments": fields["segments"]})
    elif "annotator" in fields:
        bad("annotator", "given without segments")
    return entries


def _annotation(
    inst: Instruction, entry: Any, field: str, bad: FieldProblems, now: datetime | None
) -> Annotation | None:
    if not isinstance(entry, Mapping):
        bad(field, "must be an object")
        return None
    n_before = len(bad.problems)
    unknown = sorted(set(entry) - ANNOTATION_KEYS)
    if unknown:
        bad(field, f"unknown key(s) {', '.join(unknown)} (known: {', '.join(sorted(ANNOTATION_KEYS))})")
    annotator = entry.get("annotator", DEFAULT_ANNOTATOR)
    if not isinstance(annotator, str) or not annotator.strip():
        bad(f"{field}.annotator", f"must be a non-empty name, not {annotator!r}")
    status = entry.get("status", "done")
    if not isinstance(status, str) or not status.strip() or not status.isidentifier():
        bad(f"{field}.status", f"must be a word (done, flagged, skipped, suggested...), not {status!r}")
    note = entry.get("note", "")
    if not isinstance(note, str):
        bad(f"{field}.note", "must be a string")
    gold = entry.get("gold", False)
    if not isinstance(gold, bool):
        bad(f"{field}.gold", f"must be true or false, not {gold!r}")
    created = _created(entry.get("created"), f"{field}.created", bad, now)
    segments = _segments(inst, entry.get("segments", []), f"{field}.segments", bad)
    if len(bad.problems) > n_before or segments is None or created is None:
        return None
    return Annotation(inst.id, annotator, segments, created, gold, status, note)


def _created(value: Any, field: str, bad: FieldProblems, now: datetime | None) -> datetime | None:
    if value is None:
        return now or datetime.now(UTC)
    if not isinstance(value, str):
        bad(field, f"must be an ISO 8601 time, not {value!r}")
        return None
    try:
        moment = datetime.fromisoformat(value)
    except ValueError:
        bad(field, f"{value!r} is not an ISO 8601 time (e.g. 2026-12-13T17:00:00.000Z)")
        return None
    if moment.tzinfo is None:
        bad(field, f"{value!r} has no time zone (add Z for UTC)")
        return None
    try:
        moment.astimezone(UTC).timestamp()
    except (OverflowError, ValueError, OSError):
        bad(field, f"{value!r} is out of range once in UTC")
        return None
    return moment


def _segments(inst: Instruction, value: Any, field: str, bad: FieldProblems) -> tuple[Segment, ...] | None:
    if not isinstance(value, list):
        bad(field, "must be a list of segments")
        return None
    starts = {t.start: i for i, t in enumerate(inst.tokens)}
    ends = {t.end: i + 1 for i, t in enumerate(inst.tokens)}
    out: list[Segment] = []
    for k, seg in enumerate(value):
        place = f"{field}[{k}]"
        if isinstance(seg, list) and len(seg) == 3:
            seg = {"start": seg[0], "end": seg[1], "frame": seg[2]}
        if not isinstance(seg, Mapping) or "frame" not in seg:
            bad(place, "must be {start, end, frame} (token offsets) or {char_start, char_end, frame}")
            return None
        try:
            frame = Frame.parse(seg["frame"]) if isinstance(seg["frame"], str) else None
        except FrameError as err:
            bad(f"{place}.frame", str(err))
            return None
        if frame is None:
            bad(f"{place}.frame", f"must be a frame string such as EDL2, not {seg['frame']!r}")
            return None
        keys = set(seg) - {"frame"}
        if keys == {"start", "end"}:
            s, e = seg["start"], seg["end"]
            if type(s) is not int or type(e) is not int or not 0 <= s < e <= len(inst.tokens):
                bad(place, f"token span {s!r}..{e!r} is not inside the {len(inst.tokens)} tokens")
                return None
        elif keys == {"char_start", "char_end"}:
            cs, ce = seg["char_start"], seg["char_end"]
            s, e = starts.get(cs) if type(cs) is int else None, ends.get(ce) if type(ce) is int else None
            if s is None or e is None or s >= e:
                bad(place, f"characters {cs!r}..{ce!r} do not start and end on token boundaries")
                return None
        else:
            bad(place, "must have start/end (token offsets) or char_start/char_end (character offsets)")
            return None
        out.append(Segment(s, e, frame))
    out.sort()
    for a, b in zip(out, out[1:]):
        if b.start < a.end:
            bad(field, f"segments {a.start}..{a.end} {a.frame} and {b.start}..{b.end} {b.frame} overlap")
            return None
    return tuple(out)


# ----------------------------------------------------------------------------- reading and writing


def read_jsonl(
    handle: TextIO, name: str, *, now: datetime | None = None, default_id: Callable[[int], str] | None = None
) -> Iterator[Record | Rejected]:
    """Stream the records of a JSON Lines file; blank lines are skipped. `default_id(n)` names
    the n-th record (from 1) when it has no `id` (raw text for annotation)."""
    n = 0
    for number, line in numbered_lines(handle, name):
        if not line.strip():
            continue
        n += 1
        where = f"{name} line {number}"
        try:
            obj = loads(line, where, one_line=True)
        except WayframeError as err:
            yield Rejected(number, line, (Problem("", str(err)),))
            continue
        if not isinstance(obj, dict):
            yield Rejected(number, line, (Problem(where, "must be a JSON object, one instruction per line"),))
            continue
        if default_id is not None:
            obj.setdefault("id", default_id(n))
        yield build_record(obj, line=number, raw=line, where=where, now=now)


def numbered_lines(handle: TextIO, name: str) -> Iterator[tuple[int, str]]:
    """(line number, line without its end) for each line; a decoding error names its line, and a
    line longer than the cap (`WAYFRAME_MAX_LINE_BYTES`, `corpus.limits`) is refused before it is
    held whole."""
    for number, line in enumerate(capped_lines(handle, name), 1):
        yield number, line.rstrip("\r\n")


def capped_lines(handle: TextIO, name: str) -> Iterator[str]:
    """The lines of `handle` (ends kept), each at most the line cap: one line never takes more memory."""
    from wayframe.corpus.limits import cap, human

    most = cap("WAYFRAME_MAX_LINE_BYTES")
    number = 0
    while True:
        number += 1
        try:
            line = handle.readline(most + 1)
        except UnicodeDecodeError as err:
            raise WayframeError(f"{name} line {number}: not UTF-8 text ({err.reason})") from None
        if not line:
            return
        if len(line) > most:
            raise WayframeError(
                f"{name} line {number}: longer than {human(most)} (set WAYFRAME_MAX_LINE_BYTES to allow more)"
            )
        yield line


def iso(moment: datetime) -> str:
    """UTC, milliseconds, `Z`: the form annotation times are written in."""
    return moment.astimezone(UTC).isoformat(timespec="milliseconds").replace("+00:00", "Z")


def record_dict(instruction: Instruction, annotations: Iterable[Annotation]) -> dict[str, Any]:
    """The JSON object of one instruction (lossless: offsets, goal, every annotation's fields)."""
    i = instruction
    return {
        "id": i.id,
        "text": i.text,
        "tokens": [t.text for t in i.tokens],
        "offsets": [[t.start, t.end] for t in i.tokens],
        "giver": i.giver,
        "route": i.route,
        "map": i.map_id,
        "start": str(i.start),
        "goal": i.goal,
        "area": i.area,
        "annotations": [annotation_dict(a) for a in annotations],
    }


def annotation_dict(a: Annotation, *, segments: bool = True) -> dict[str, Any]:
    out: dict[str, Any] = {"annotator": a.annotator}
    if segments:
        out["segments"] = [{"start": s.start, "end": s.end, "frame": str(s.frame)} for s in a.segments]
    out.update({"created": iso(a.created), "gold": a.gold, "status": a.status, "note": a.note})
    return out


def write_jsonl(items: Iterable[tuple[Instruction, Iterable[Annotation]]], handle: TextIO) -> int:
    """Write one line per instruction; returns the number written."""
    n = 0
    for instruction, anns in items:
        handle.write(json.dumps(record_dict(instruction, anns), ensure_ascii=False))
        handle.write("\n")
        n += 1
    return n
