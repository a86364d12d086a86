"""Raw, unsegmented instructions for annotation: CSV with a header row, or JSON Lines.

Columns (CSV) or keys (JSONL): `text` and `start` (a pose `J3@90`; CSV may give `start_node` and
`start_heading` instead) are required; `id` (default `<file stem>-<record number>`), `goal` (empty:
none yet, the annotator picks it on the map), `giver`, `route`, `map` (default `default`), `area`
(default: the start node's area on the map) are optional. Text is tokenized with
`corpus.tokenizer`. JSON Lines records may also carry annotations (see `corpus.jsonl`).
"""

from __future__ import annotations

import csv
from collections.abc import Iterable, Iterator
from datetime import datetime
from pathlib import Path
from typing import TextIO

from wayframe.corpus.datasets.dataset import Annotation, Instruction
from wayframe.corpus.formats.jsonl import Record, Rejected, build_record, capped_lines, read_jsonl
from wayframe.schema.errors import Problem, WayframeError

CSV_COLUMNS = ("id", "text", "start", "start_node", "start_heading", "goal", "giver", "route", "map", "area")


def default_id(name: str, n: int) -> str:
    return f"{Path(name).stem}-{n:06d}"


def read_raw_csv(handle: TextIO, name: str, *, now: datetime | None = None) -> Iterator[Record | Rejected]:
    """Stream the rows of a CSV file of raw instructions."""
    reader = csv.reader(capped_lines(handle, name))
    try:
        header = next(reader)
    except StopIteration:
        return
    except csv.Error as err:
        raise WayframeError(f"{name} line 1: not a CSV header row ({err})") from None
    columns = [c.strip().lower() for c in header]
    unknown = [c for c in columns if c not in CSV_COLUMNS]
    if unknown or "text" not in columns:
        problem = f"unknown column(s) {', '.join(unknown)}" if unknown else "no text column"
        raise WayframeError(f"{name} line 1: {problem} (columns: {', '.join(CSV_COLUMNS)})")
    if "start" not in columns and not {"start_node", "start_heading"} <= set(columns):
        raise WayframeError(f"{name} line 1: no start column (or start_node and start_heading)")
    n = 0
    line = reader.line_num + 1
    while True:
        try:
            row = next(reader)
        except StopIteration:
            return
        except csv.Error as err:
            yield Rejected(line, "", (Problem(f"{name} line {line}", f"not a CSV row ({err})"),))
            line = reader.line_num + 1
            continue
        first, line = line, reader.line_num + 1
        if not any(cell.strip() for cell in row):
            continue
        n += 1
        raw = _csv_line(row)
        where = f"{name} line {first}"
        if len(row) != len(columns):
            yield Rejected(first, raw, (Problem(where, f"{len(row)} cells, the header has {len(columns)}"),))
            continue
        cells = dict(zip(columns, row))
        fields: dict[str, object] = {k: v for k, v in cells.items() if k not in ("start_node", "start_heading")}
        if "start" not in cells:
            fields["start"] = f"{cells['start_node'].strip()}@{cells['start_heading'].strip()}"
        fields["id"] = cells.get("id", "").strip() or default_id(name, n)
        for key in ("goal", "map", "area"):
            if key in fields and not str(fields[key]).strip():
                del fields[key]
        yield build_record(fields, line=first, raw=raw, where=where, now=now)  # empty text: as in every format


def _csv_line(row: list[str]) -> str:
    import io

    out = io.StringIO()
    csv.writer(out, lineterminator="").writerow(row)
    return out.getvalue()


def read_raw_jsonl(handle: TextIO, name: str, *, now: datetime | None = None) -> Iterator[Record | Rejected]:
    """Stream a JSON Lines file of raw instructions (`id` optional)."""
    return read_jsonl(handle, name, now=now, default_id=lambda n: default_id(name, n))


CSV_HEADER = ("id", "text", "start", "goal", "giver", "route", "map", "area")


def write_raw_csv(items: Iterable[tuple[Instruction, Iterable[Annotation]]], handle: TextIO) -> int:
    """Write instructions (annotations are dropped: raw text) as CSV with `CSV_HEADER`."""
    writer = csv.writer(handle, lineterminator="\n")
    writer.writerow(CSV_HEADER)
    n = 0
    for i, _annotations in items:
        writer.writerow([i.id, i.text, str(i.start), i.goal or "", i.giver, i.route, i.map_id, i.area])
        n += 1
    return n
