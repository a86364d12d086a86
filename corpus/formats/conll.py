"""CoNLL-style BIO files: one token per line with one IOB2 tag column per annotator, a blank line
between instructions, `# key = value` header lines before each instruction's tokens.

```
# id = i0001
# text = Go right, then the 2nd door on the left.
# giver = g07
# route = r12
# map = default
# start = J3@90
# goal = R214
# area = A
# annotation = {"annotator": "alice", "created": "2026-12-13T17:00:00.000Z", "gold": true, "status": "done", "note": ""}
Go	B-GHR1
right	I-GHR1
,	O
```

Headers: `id` and `start` are required; `text` (without it the text is the tokens joined by
spaces; with it the tokens are aligned to it, so offsets survive a round trip), `giver`, `route`,
`map` (default `default`), `goal` (leave out: none yet), `area`. Tag columns are described by one
`# annotation = {JSON}` line each, in column order; a hand-written file with one column may use
`# annotator = NAME` (and `gold`, `status`, `note`, `created`) instead. A token line without tags
is raw text waiting for annotation. `KEY.json = "..."` carries a value that does not fit on a
line. Header lines without `=` are comments. An `I-X` that does not continue `B-X`/`I-X` is an
error naming its line.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Iterator
from datetime import datetime
from typing import Any, TextIO

from wayframe.corpus.datasets.dataset import Annotation, Instruction
from wayframe.corpus.formats.jsonl import (
    DEFAULT_ANNOTATOR,
    FieldProblems,
    Record,
    Rejected,
    align_tokens,
    annotation_dict,
    build_record,
    numbered_lines,
)
from wayframe.schema.errors import BIOError, Problem, WayframeError
from wayframe.schema.segments import bio_to_segments, segments_to_bio

HEADER_KEYS = ("id", "text", "giver", "route", "map", "start", "goal", "area")
SHORTHAND_KEYS = ("annotator", "created", "gold", "status", "note")
_ALIASES = {"map_id": "map", "start pose": "start", "start_pose": "start"}
_HEADER_LINE = re.compile(
    r"^#\s*(?:"
    + "|".join(re.escape(k) for k in (*HEADER_KEYS, *SHORTHAND_KEYS, "annotation", *_ALIASES))
    + r")(?:\.json)?\s*=",
    re.IGNORECASE,
)


def read_conll(handle: TextIO, name: str, *, now: datetime | None = None) -> Iterator[Record | Rejected]:
    """Stream the instructions of a CoNLL file, one Record (or Rejected, with every problem) each."""
    block: list[tuple[int, str]] = []
    for number, line in numbered_lines(handle, name):
        if line.strip():
            block.append((number, line))
        elif block:
            record = _parse_block(block, name, now)
            if record is not None:
                yield record
            block = []
    if block:
        record = _parse_block(block, name, now)
        if record is not None:
            yield record


def _parse_block(block: list[tuple[int, str]], name: str, now: datetime | None) -> Record | Rejected | None:
    first = block[0][0]
    where = f"{name} line {first}"
    raw = "\n".join(line for _, line in block)
    bad = FieldProblems(where)

    def at(number: int, message: str) -> None:
        bad.problems.append(Problem(f"{name} line {number}", message))

    headers: dict[str, Any] = {}
    annotations: list[dict[str, Any]] = []
    shorthand: dict[str, Any] = {}
    tokens: list[str] = []
    token_lines: list[int] = []
    columns: list[list[str]] = []
    for number, line in block:
        if not tokens and line.startswith("#") and "\t" not in line:
            key, sep, value = line[1:].partition("=")
            if not sep:
                continue  # a comment
            key = key.strip().lower()
            value = value[1:] if value.startswith(" ") else value
            if key.endswith(".json"):
                key = key[: -len(".json")]
                try:
                    value = json.loads(value)
                except json.JSONDecodeError as err:
                    at(number, f"header {key}.json is not JSON ({err.msg})")
                    continue
            elif key != "text":
                value = value.strip()
            key = _ALIASES.get(key, key)
            if key == "annotation":
                try:
                    meta = json.loads(value) if isinstance(value, str) else value
                except json.JSONDecodeError as err:
                    at(number, f"header annotation is not a JSON object ({err.msg})")
                    continue
                if not isinstance(meta, dict) or "segments" in meta:
                    at(number, "header annotation must be a JSON object of annotator, created, gold, status, note")
                    continue
                annotations.append(meta)
            elif key in HEADER_KEYS:
                if key in headers:
                    at(number, f"header {key} given twice")
                headers[key] = value
            elif key in SHORTHAND_KEYS:
                shorthand[key] = value
            else:
                at(number, f"unknown header {key!r} (known: {', '.join(HEADER_KEYS + SHORTHAND_KEYS)}, annotation)")
            continue
        if tokens and line.startswith("#") and "\t" not in line and _HEADER_LINE.match(line):
            at(number, "a header line after the tokens (is the blank line before this instruction missing?)")
            continue
        fields = line.split("\t") if "\t" in line else line.split()
        while len(fields) > 1 and fields[-1] == "":
            fields.pop()
        tags = [t.strip() for t in fields[1:]]
        # The first token line fixes the number of tag columns (none: raw text), so that a tag
        # can never land on another token.
        if token_lines and len(tags) != len(columns):
            at(number, f"{len(tags)} tag column(s), but line {token_lines[0]} has {len(columns)}")
            continue
        if not token_lines:
            columns = [[] for _ in tags]
        tokens.append(fields[0])
        token_lines.append(number)
        for column, tag in zip(columns, tags):
            column.append(tag)
    if not headers and not tokens and not annotations and not shorthand and not bad.problems:
        return None  # only comments

    if "goal" in headers and headers["goal"] in ("", None):
        headers["goal"] = None
    if "text" in headers and isinstance(headers["text"], str):
        aligned = align_tokens(headers["text"], tokens, bad, token_lines[0] if token_lines else None)
        offsets = [[t.start, t.end] for t in aligned] if aligned is not None else None
    else:
        headers["text"] = " ".join(tokens)
        offsets, pos = [], 0
        for tok in tokens:
            offsets.append([pos, pos + len(tok)])
            pos += len(tok) + 1
    metas = _column_metas(annotations, shorthand, len(columns), bad)
    entries = []
    for column, meta in zip(columns, metas):
        segments = _bio(column, token_lines, meta.get("annotator", DEFAULT_ANNOTATOR), at)
        if segments is not None:
            entries.append({**meta, "segments": segments})
    fields_ = {**headers, "annotations": entries}
    if offsets is not None:
        fields_.update(tokens=tokens, offsets=offsets)
    record = build_record(fields_, line=first, raw=raw, where=where, now=now)
    if not bad.problems:
        return record
    # the block's own problems first, then those of the fields (so every problem is listed)
    more = record.problems if isinstance(record, Rejected) else ()
    return Rejected(first, raw, (*bad.problems, *more))


def _column_metas(
    annotations: list[dict[str, Any]], shorthand: dict[str, Any], n_columns: int, bad: FieldProblems
) -> list[dict[str, Any]]:
    if annotations and shorthand:
        bad("annotation", f"use either '# annotation = {{...}}' lines or {', '.join(shorthand)} headers, not both")
        return []
    if shorthand:
        if n_columns != 1:
            bad("annotator", f"the annotator header describes one tag column; this instruction has {n_columns}")
            return []
        meta = dict(shorthand)
        if "gold" in meta:
            gold = str(meta["gold"]).lower()
            if gold not in ("true", "false"):
                bad("gold", f"must be true or false, not {meta['gold']!r}")
                return []
            meta["gold"] = gold == "true"
        return [meta]
    if annotations:
        if len(annotations) != n_columns:
            bad("annotation", f"{len(annotations)} annotation header(s) for {n_columns} tag column(s)")
            return []
        return annotations
    if n_columns > 1:
        bad("annotation", f"{n_columns} tag columns need one '# annotation = {{\"annotator\": ...}}' line each")
        return []
    return [{}] * n_columns


def _bio(tags: list[str], lines: list[int], annotator: str, at: Any) -> list[list[Any]] | None:
    """Tags -> [[start, end, frame], ...]; an ill-formed tag is reported with its own line."""
    try:
        segments = bio_to_segments(tags)
    except BIOError:
        for k in range(1, len(tags) + 1):
            try:
                bio_to_segments(tags[:k])
            except BIOError as err:
                at(lines[k - 1], f"tags of annotator {annotator!r}: {err}")
                return None
        raise
    return [[s.start, s.end, str(s.frame)] for s in segments]


# ----------------------------------------------------------------------------- writing


def _header(key: str, value: str, *, exact: bool = False) -> str:
    fits = not any(c in value for c in "\n\r\t") and (exact or value == value.strip())
    return f"# {key} = {value}\n" if fits else f"# {key}.json = {json.dumps(value, ensure_ascii=False)}\n"


def block_text(instruction: Instruction, annotations: Iterable[Annotation]) -> str:
    """One instruction as a CoNLL block (ending with its blank line)."""
    i = instruction
    anns = list(annotations)
    parts = [
        _header("id", i.id),
        _header("text", i.text, exact=True),
        _header("giver", i.giver),
        _header("route", i.route),
        _header("map", i.map_id),
        _header("start", str(i.start)),
    ]
    if i.goal is not None:
        parts.append(_header("goal", i.goal))
    parts.append(_header("area", i.area))
    for a in anns:
        parts.append(f"# annotation = {json.dumps(annotation_dict(a, segments=False), ensure_ascii=False)}\n")
    columns = [segments_to_bio(a.segments, len(i.tokens)) for a in anns]
    for n, token in enumerate(i.tokens):
        if any(c in token.text for c in "\t\n\r"):
            raise WayframeError(
                f"instruction {i.id}: token {n} {token.text!r} holds a tab or line break; CoNLL cannot carry it"
            )
        tags = [c[n] for c in columns]
        if tags:
            parts.append("\t".join([token.text, *tags]) + "\n")
        elif token.text.startswith("#") or any(ch.isspace() for ch in token.text):
            parts.append(f"{token.text}\t\n")
        else:
            parts.append(f"{token.text}\n")
    parts.append("\n")
    return "".join(parts)


def write_conll(items: Iterable[tuple[Instruction, Iterable[Annotation]]], handle: TextIO) -> int:
    """Write one block per instruction; returns the number written."""
    n = 0
    for instruction, anns in items:
        handle.write(block_text(instruction, anns))
        n += 1
    return n
