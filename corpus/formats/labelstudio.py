"""Label Studio tasks JSON for span labelling (the `Labels` tag over a `Text` tag): a JSON array of
tasks, each with `data.text`, pre-annotations in `predictions` and reviewed annotations in
`annotations`, both with `result[].value.{start, end, text, labels}` character spans.

```json
[{"data": {"text": "Go right, then the 2nd door on the left.", "id": "i0001", "start": "J3@90",
           "goal": "R214", "map": "default", "giver": "g07", "route": "r12", "area": "A"},
  "annotations": [{"completed_by": "alice", "created_at": "2026-12-13T17:00:00.000Z",
                   "ground_truth": true, "was_cancelled": false,
                   "result": [{"id": "i0001-0", "from_name": "label", "to_name": "text", "type": "labels",
                               "value": {"start": 0, "end": 8, "text": "Go right", "labels": ["GHR1"]}}]}],
  "predictions": [{"model_version": "fs-backend", "created_at": "...", "result": [...]}]}]
```

Every annotation of an instruction is carried: a `suggested` one (a model's) as a prediction
(`model_version` = its annotator), the others as annotations (`completed_by` = the annotator,
`ground_truth` = gold, `was_cancelled` = skipped; `status` and `note` are added when they say
more). On import, predictions come in as `suggested` annotations (pre-annotations to review) and
annotations as finished ones; a numeric `completed_by` (a Label Studio user id) becomes
`ls-user-N`; a task with neither `data.id` nor a task id is named `labelstudio-N` (the N-th task). The reader also takes one task per line (the form a rejects file is written in).
Problems name the task and its line: `file task 3 (line 12), field annotations[0].result[1]: ...`.
"""

from __future__ import annotations

import json
import re
from collections.abc import Iterable, Iterator
from datetime import datetime
from typing import Any, TextIO

from wayframe.corpus.datasets.records import Annotation, Instruction
from wayframe.corpus.formats.jsonl import Record, Rejected, build_record, iso
from wayframe.corpus.formats.spans import char_spans, instruction_metadata
from wayframe.schema.errors import Problem, WayframeError

DEFAULT_MODEL = "labelstudio-model"
FROM_NAME, TO_NAME = "label", "text"
DATA_KEYS = frozenset({"text", "id", "start", "goal", "map", "giver", "route", "area", "tokens", "offsets"})
TASK_KEYS = frozenset({"id", "data", "annotations", "predictions", "meta", "created_at", "updated_at", "project"})
ANNOTATION_KEYS = frozenset(
    {
        "id",
        "completed_by",
        "created_at",
        "updated_at",
        "ground_truth",
        "was_cancelled",
        "result",
        "status",
        "note",
        "lead_time",
        "model_version",
        "score",
    }
)


# ----------------------------------------------------------------------------- reading


def tasks_of(text: str, name: str) -> Iterator[tuple[int, int, Any, str | None]]:
    """(task number from 1, line, task object, decoding problem) for each task of a JSON array or of
    JSON lines; a syntax error ends the array (its place is reported)."""
    decoder = json.JSONDecoder()
    stripped = text.lstrip()
    if not stripped.startswith("["):
        n = 0
        for number, row in enumerate(text.splitlines(), 1):
            if not row.strip():
                continue
            n += 1
            try:
                yield n, number, json.loads(row), None
            except json.JSONDecodeError as err:
                yield n, number, None, f"not valid JSON ({err.msg} at column {err.colno})"
        return
    pos = len(text) - len(stripped) + 1
    n, line, counted = 0, 1, 0

    def at(p: int) -> int:
        nonlocal line, counted
        line += text.count("\n", counted, p)
        counted = p
        return line

    while True:
        while pos < len(text) and text[pos] in " \t\r\n":
            pos += 1
        if pos >= len(text):
            yield n + 1, at(pos), None, "the task array is not closed (missing ])"
            return
        if text[pos] == "]":
            return
        n += 1
        try:
            obj, end = decoder.raw_decode(text, pos)
        except json.JSONDecodeError as err:
            yield n, at(err.pos), None, f"not valid JSON ({err.msg})"
            return
        yield n, at(pos), obj, None
        pos = end
        while pos < len(text) and text[pos] in " \t\r\n":
            pos += 1
        if pos < len(text) and text[pos] == ",":
            pos += 1
        elif pos < len(text) and text[pos] != "]":
            yield n + 1, at(pos), None, "expected , or ] after a task"
            return


def read_labelstudio(handle: TextIO, name: str, *, now: datetime | None = None) -> Iterator[Record | Rejected]:
    """Stream the records of a Label Studio tasks file."""
    try:
        text = handle.read()
    except UnicodeDecodeError as err:
        raise WayframeError(f"{name}: not UTF-8 text ({err.reason})") from None
    for n, line, obj, problem in tasks_of(text, name):
        where = f"{name} task {n} (line {line})"
        raw = json.dumps(obj, ensure_ascii=False) if obj is not None else ""
        if problem is not None:
            yield Rejected(line, raw, (Problem(where, problem),))
        elif not isinstance(obj, dict):
            yield Rejected(line, raw, (Problem(where, "a task must be a JSON object"),))
        else:
            yield from_task(obj, line=line, raw=raw, where=where, now=now, number=n)


def _annotator(value: Any) -> str | None:
    if isinstance(value, str) and value.strip():
        return value
    if isinstance(value, int) and not isinstance(value, bool):
        return f"ls-user-{value}"
    if isinstance(value, dict):
        email = value.get("email")
        if isinstance(email, str) and email.split("@")[0]:
            return re.sub(r"[^A-Za-z0-9._-]", "_", email.split("@")[0])
        if isinstance(value.get("id"), int):
            return f"ls-user-{value['id']}"
    return None


def _spans(result: Any, text: str, field: str, problems: list[Problem], where: str) -> list[dict[str, Any]]:
    if not isinstance(result, list):
        problems.append(Problem(f"{where}, field {field}", "must be a list of labelled spans"))
        return []
    out = []
    for k, item in enumerate(result):
        place = f"{where}, field {field}[{k}]"
        if (
            not isinstance(item, dict)
            or item.get("type", "labels") != "labels"
            or not isinstance(item.get("value"), dict)
        ):
            kind = item.get("type") if isinstance(item, dict) else type(item).__name__
            problems.append(Problem(place, f"must be a span of type labels with a value, not {kind!r}"))
            continue
        v = item["value"]
        s, e, labels = v.get("start"), v.get("end"), v.get("labels")
        if type(s) is not int or type(e) is not int or not 0 <= s < e <= len(text):
            problems.append(Problem(place, f"value start/end {s!r}..{e!r} is not a span of the {len(text)} characters"))
            continue
        if not (isinstance(labels, list) and len(labels) == 1 and isinstance(labels[0], str)):
            problems.append(Problem(place, f"value labels must hold exactly one frame, not {labels!r}"))
            continue
        if "text" in v and v["text"] != text[s:e]:
            problems.append(Problem(place, f"value text {v['text']!r} is not the text at {s}..{e} ({text[s:e]!r})"))
            continue
        out.append({"char_start": s, "char_end": e, "frame": labels[0]})
    return out


def from_task(
    obj: dict[str, Any], *, line: int, raw: str, where: str, now: datetime | None = None, number: int = 0
) -> Record | Rejected:
    """One Label Studio task as a record (or every problem it has)."""
    problems: list[Problem] = []
    unknown = sorted(set(obj) - TASK_KEYS)
    if unknown:
        problems.append(Problem(where, f"unknown key(s) {', '.join(unknown)} (known: {', '.join(sorted(TASK_KEYS))})"))
    data = obj.get("data")
    if not isinstance(data, dict):
        return Rejected(
            line, raw, (*problems, Problem(f"{where}, field data", "missing (an object with text and start)"))
        )
    unknown = sorted(set(data) - DATA_KEYS)
    if unknown:
        problems.append(
            Problem(
                f"{where}, field data", f"unknown key(s) {', '.join(unknown)} (known: {', '.join(sorted(DATA_KEYS))})"
            )
        )
    fields: dict[str, Any] = dict(data)
    if "id" not in fields and isinstance(obj.get("id"), int):
        fields["id"] = str(obj["id"])  # Label Studio's own task id
    fields.setdefault("id", f"labelstudio-{number}")  # no id at all: named by its place
    given = data.get("text")
    text = given if isinstance(given, str) else ""
    entries: list[dict[str, Any]] = []
    for key in ("annotations", "predictions"):
        value = obj.get(key, [])
        if not isinstance(value, list):
            problems.append(Problem(f"{where}, field {key}", "must be a list"))
            continue
        for k, ann in enumerate(value):
            place = f"{key}[{k}]"
            if not isinstance(ann, dict):
                problems.append(Problem(f"{where}, field {place}", "must be an object"))
                continue
            extra = sorted(set(ann) - ANNOTATION_KEYS)
            if extra:
                problems.append(Problem(f"{where}, field {place}", f"unknown key(s) {', '.join(extra)}"))
            entry: dict[str, Any] = {
                "segments": _spans(ann.get("result", []), text, f"{place}.result", problems, where)
            }
            if key == "predictions":
                who = ann.get("model_version") or DEFAULT_MODEL
                entry["annotator"], entry["status"] = str(who), "suggested"
            else:
                who = _annotator(ann.get("completed_by"))
                if who is None:
                    problems.append(
                        Problem(
                            f"{where}, field {place}.completed_by", f"names no annotator: {ann.get('completed_by')!r}"
                        )
                    )
                    continue
                entry["annotator"] = who
                entry["status"] = ann.get("status", "skipped" if ann.get("was_cancelled") is True else "done")
                if "ground_truth" in ann:
                    entry["gold"] = ann["ground_truth"]
            for ours, theirs in (("created", "created_at"), ("note", "note")):
                if theirs in ann:
                    entry[ours] = ann[theirs]
            entries.append(entry)
    if problems:
        return Rejected(line, raw, tuple(problems))
    fields["annotations"] = entries
    built = build_record(fields, line=line, raw=raw, where=where, now=now)
    if isinstance(built, Rejected):
        return Rejected(
            built.line,
            built.raw,
            tuple(
                Problem(
                    p.where.replace(", field ", ", field data.", 1) if "annotations[" not in p.where else p.where,
                    p.message,
                )
                for p in built.problems
            ),
        )
    return built


# ----------------------------------------------------------------------------- writing


def _result(instruction: Instruction, ann: Annotation) -> list[dict[str, Any]]:
    text = instruction.text
    return [
        {
            "id": f"{instruction.id}-{k}",
            "from_name": FROM_NAME,
            "to_name": TO_NAME,
            "type": "labels",
            "value": {"start": s, "end": e, "text": text[s:e], "labels": [f]},
        }
        for k, (s, e, f) in enumerate(char_spans(instruction, ann.segments))
    ]


def task_dict(instruction: Instruction, annotations: Iterable[Annotation]) -> dict[str, Any]:
    """The Label Studio task of one instruction with every annotation."""
    data: dict[str, Any] = {"text": instruction.text}
    data.update(instruction_metadata(instruction))
    done: list[dict[str, Any]] = []
    predicted: list[dict[str, Any]] = []
    for a in annotations:
        if a.status == "suggested":
            prediction = {"model_version": a.annotator, "created_at": iso(a.created), "result": _result(instruction, a)}
            if a.note:
                prediction["note"] = a.note
            predicted.append(prediction)
            continue
        entry: dict[str, Any] = {
            "completed_by": a.annotator,
            "created_at": iso(a.created),
            "ground_truth": a.gold,
            "was_cancelled": a.status == "skipped",
            "result": _result(instruction, a),
        }
        if a.status not in ("done", "skipped"):
            entry["status"] = a.status
        if a.note:
            entry["note"] = a.note
        done.append(entry)
    return {"data": data, "annotations": done, "predictions": predicted}


def write_labelstudio(items: Iterable[tuple[Instruction, Iterable[Annotation]]], handle: TextIO) -> int:
    """A JSON array of tasks, one per line inside it; returns the number written."""
    n = 0
    handle.write("[")
    for instruction, anns in items:
        handle.write(("," if n else "") + "\n" + json.dumps(task_dict(instruction, anns), ensure_ascii=False))
        n += 1
    handle.write("\n]\n")
    return n
