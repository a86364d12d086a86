"""doccano's sequence-labelling JSONL: one instruction per line, its text with character spans
labelled by frame, and Wayframe's instruction fields as extra keys (doccano keeps extra keys as
the example's metadata).

```json
{"text": "Go right, then the 2nd door on the left.", "label": [[0, 8, "GHR1"], [10, 39, "EDL2"]],
 "id": "i0001", "start": "J3@90", "goal": "R214", "map": "default", "giver": "g07", "route": "r12",
 "area": "A", "annotator": "alice", "gold": true, "status": "done", "created": "2026-12-13T17:00:00.000Z"}
```

An example without an `id` is named `doccano-N` (the N-th example). A line carries one annotation (`spans.reference`: the gold one, else the only one); a line whose
`label` is empty and that names no `annotator` is an instruction to annotate. Only `text` and
`start` are required on import; the spans must start and end on token boundaries; `tokens` and
`offsets` appear when the text's own tokenization would differ. Every record is checked as a
JSONL record is (`jsonl.build_record`), so problems read `file line N, field label[k]: ...`.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Iterator
from datetime import datetime
from typing import Any, TextIO

from wayframe.corpus.datasets.records import Annotation, Instruction
from wayframe.corpus.formats.jsonl import Record, Rejected, annotation_dict, build_record, numbered_lines
from wayframe.corpus.formats.spans import char_spans, instruction_metadata, reference
from wayframe.schema.errors import Problem

DEFAULT_ANNOTATOR = "doccano"
INSTRUCTION_KEYS = ("id", "start", "goal", "map", "giver", "route", "area", "tokens", "offsets")
ANNOTATION_KEYS = ("annotator", "gold", "status", "note", "created")
KNOWN = frozenset({"text", "label", *INSTRUCTION_KEYS, *ANNOTATION_KEYS})


def read_doccano(handle: TextIO, name: str, *, now: datetime | None = None) -> Iterator[Record | Rejected]:
    """Stream the records of a doccano JSONL file (blank lines skipped)."""
    n = 0
    for number, line in numbered_lines(handle, name):
        if not line.strip():
            continue
        n += 1
        where = f"{name} line {number}"
        try:
            obj = json.loads(line)
        except json.JSONDecodeError as err:
            yield Rejected(number, line, (Problem(where, f"not valid JSON ({err.msg} at column {err.colno})"),))
            continue
        if not isinstance(obj, dict):
            yield Rejected(number, line, (Problem(where, "must be a JSON object, one example per line"),))
            continue
        obj.setdefault("id", f"doccano-{n}")  # an example with no id at all: named by its place
        yield from_doccano(obj, line=number, raw=line, where=where, now=now)


def from_doccano(
    obj: dict[str, Any], *, line: int, raw: str, where: str, now: datetime | None = None
) -> Record | Rejected:
    """One doccano example as a record (or every problem it has)."""
    problems: list[Problem] = []
    unknown = sorted(set(obj) - KNOWN)
    if unknown:
        problems.append(Problem(where, f"unknown key(s) {', '.join(unknown)} (known: {', '.join(sorted(KNOWN))})"))
    fields: dict[str, Any] = {k: obj[k] for k in ("text", *INSTRUCTION_KEYS) if k in obj}
    if isinstance(fields.get("id"), int) and not isinstance(fields["id"], bool):
        fields["id"] = str(fields["id"])  # doccano's own numeric example id
    label = obj.get("label", [])
    segments: list[dict[str, Any]] = []
    if not isinstance(label, list):
        problems.append(Problem(f"{where}, field label", "must be a list of [start, end, frame] spans"))
    else:
        for k, span in enumerate(label):
            if (
                not isinstance(span, list)
                or len(span) != 3
                or not all(type(x) is int for x in span[:2])
                or not isinstance(span[2], str)
            ):
                problems.append(Problem(f"{where}, field label[{k}]", f"must be [start, end, frame], not {span!r}"))
                continue
            segments.append({"char_start": span[0], "char_end": span[1], "frame": span[2]})
    if segments or any(k in obj for k in ANNOTATION_KEYS):
        entry = {k: obj[k] for k in ANNOTATION_KEYS if k in obj}
        entry.setdefault("annotator", DEFAULT_ANNOTATOR)
        entry["segments"] = segments
        fields["annotations"] = [entry]
    if problems:
        return Rejected(line, raw, tuple(problems))
    built = build_record(fields, line=line, raw=raw, where=where, now=now)
    if isinstance(built, Rejected):  # name the doccano fields, not the record model's
        renamed = tuple(
            Problem(p.where.replace("annotations[0].segments", "label").replace("annotations[0].", ""), p.message)
            for p in built.problems
        )
        return Rejected(built.line, built.raw, renamed)
    return built


def doccano_dict(instruction: Instruction, annotations: Iterable[Annotation]) -> dict[str, Any]:
    """The doccano example of one instruction and its reference annotation."""
    chosen = reference(annotations)
    out: dict[str, Any] = {"text": instruction.text}
    out["label"] = [list(s) for s in char_spans(instruction, chosen.segments)] if chosen else []
    out.update(instruction_metadata(instruction))
    if chosen is not None:
        ann = annotation_dict(chosen, segments=False)
        if not ann["note"]:
            del ann["note"]
        out.update(ann)
    return out


def write_doccano(items: Iterable[tuple[Instruction, Iterable[Annotation]]], handle: TextIO) -> int:
    """One doccano example per instruction; returns the number written."""
    n = 0
    for instruction, anns in items:
        handle.write(json.dumps(doccano_dict(instruction, anns), ensure_ascii=False) + "\n")
        n += 1
    return n
