"""Checks of stored tables that report EVERY problem with its place (file, row, field).

Rows are numbered from 0, as in `table.slice(row)` and `DataFrame.iloc[row]`. A place reads like
`annotations.parquet row 17 (instruction i0042), field segments[1].frame`.
"""

from __future__ import annotations

import math
import operator
from collections import Counter
from collections.abc import Mapping

import pyarrow as pa
import pyarrow.compute as pc

from wayframe.schema.errors import Problem
from wayframe.schema.frames import VALID_FRAMES
from wayframe.schema.kinds import EDGE_KINDS, NODE_KINDS
from wayframe.schema.tables import KNOWN_VERSIONS, STATUSES, TABLES, table_name_of, version_of

_FRAME_STRINGS: frozenset[str] = frozenset(str(f) for f in VALID_FRAMES)


def loose_type(t: pa.DataType) -> pa.DataType:
    """`t` with every nested field nullable and list items named `item`: what a layout check
    compares, since other Parquet writers differ in exactly these details."""
    if pa.types.is_list(t) or pa.types.is_large_list(t):
        return pa.list_(loose_type(t.value_type))
    if pa.types.is_struct(t):
        return pa.struct([pa.field(t.field(i).name, loose_type(t.field(i).type)) for i in range(t.num_fields)])
    return t


def check_layout(schema: pa.Schema, name: str, where: str) -> list[Problem]:
    """Version metadata present and known, table name matching, required columns of the right types."""
    problems: list[Problem] = []
    stored_name = table_name_of(schema)
    version = version_of(schema)
    if version is None:
        problems.append(Problem(where, "no wayframe.schema_version in the Parquet metadata (not written by Wayframe?)"))
    elif version not in KNOWN_VERSIONS:
        known = ", ".join(sorted(KNOWN_VERSIONS))
        problems.append(Problem(where, f"schema version {version!r} is unknown (this Wayframe reads {known})"))
    if stored_name is not None and stored_name != name:
        problems.append(Problem(where, f"holds a {stored_name!r} table, expected {name!r}"))
        return problems  # its columns are another table's: listing each as missing says nothing more
    expected = TABLES[name]
    for field in expected:
        index = schema.get_field_index(field.name)
        if index < 0:
            problems.append(Problem(f"{where}, field {field.name}", f"required column is missing (type {field.type})"))
        elif not loose_type(schema.field(index).type).equals(loose_type(field.type)):
            got = schema.field(index).type
            problems.append(Problem(f"{where}, field {field.name}", f"has type {got}, expected {field.type}"))
    return problems


def _null_problems(table: pa.Table, name: str, where: str, label: list[str]) -> list[Problem]:
    """Nulls in non-nullable columns, and null items inside non-nullable list columns."""
    problems: list[Problem] = []
    for field in TABLES[name]:
        if field.nullable or field.name not in table.column_names:
            continue
        column = table.column(field.name)
        if column.null_count:
            for i in pc.indices_nonzero(pc.is_null(column)).to_pylist():
                problems.append(Problem(f"{where} row {i}{label[i]}, field {field.name}", "is missing (null)"))
        if pa.types.is_list(field.type) and pc.list_flatten(column).null_count:
            for i, items in enumerate(column.to_pylist()):
                if items is not None and any(v is None for v in items):
                    problems.append(Problem(f"{where} row {i}{label[i]}, field {field.name}", "has a null item"))
    return problems


def _offsets_ok(text: str, tokens: list[str], starts: list[int], ends: list[int]) -> bool:
    """Fast path (C-level loops): every token is `text[start:end]`, offsets in order, in range."""
    if not tokens:
        return True
    if None in starts or None in ends or starts[0] < 0 or ends[-1] > len(text):
        return False
    if not (all(map(operator.lt, starts, ends)) and all(map(operator.le, ends, starts[1:]))):
        return False
    return list(map(text.__getitem__, map(slice, starts, ends))) == tokens


def check_instructions(table: pa.Table, where: str = "instructions.parquet") -> list[Problem]:
    """Nulls, unique ids, token lists of equal length, offsets in order and matching the text."""
    ids = table.column("id").to_pylist()
    label = [f" (id {i})" if i is not None else "" for i in ids]
    problems = _null_problems(table, "instructions", where, label)
    counts = Counter(i for i in ids if i is not None)
    first_row: dict[str, int] = {}
    for row, iid in enumerate(ids):
        if iid is None:
            continue
        if iid == "":
            problems.append(Problem(f"{where} row {row}, field id", "is empty"))
        if counts[iid] > 1:
            if iid in first_row:
                problems.append(
                    Problem(f"{where} row {row}{label[row]}, field id", f"duplicate id (first at row {first_row[iid]})")
                )
            else:
                first_row[iid] = row
    texts = table.column("text").to_pylist()
    tokens = table.column("tokens").to_pylist()
    starts = table.column("token_starts").to_pylist()
    ends = table.column("token_ends").to_pylist()
    for row, (text, toks, ss, es) in enumerate(zip(texts, tokens, starts, ends)):
        if text is None or toks is None or ss is None or es is None:
            continue
        place = f"{where} row {row}{label[row]}, field tokens"
        if not (len(toks) == len(ss) == len(es)):
            problems.append(Problem(place, f"{len(toks)} tokens but {len(ss)} token_starts and {len(es)} token_ends"))
            continue
        if _offsets_ok(text, toks, ss, es):
            continue
        previous_end = 0
        for k, (tok, s, e) in enumerate(zip(toks, ss, es)):
            if tok is None or s is None or e is None:
                continue
            if not (0 <= s < e <= len(text)):
                problems.append(Problem(place, f"token {k} offsets {s}..{e} are outside the text (length {len(text)})"))
            elif text[s:e] != tok:
                problems.append(
                    Problem(place, f"token {k} offsets {s}..{e} do not match the text ({text[s:e]!r} != {tok!r})")
                )
            elif s < previous_end:
                problems.append(Problem(place, f"token {k} offsets {s}..{e} overlap or precede the token before"))
            if s is not None and e is not None:
                previous_end = max(previous_end, e)
    headings = table.column("start_heading").to_pylist()
    for row, h in enumerate(headings):
        if h is not None and not math.isfinite(h):
            problems.append(
                Problem(f"{where} row {row}{label[row]}, field start_heading", f"{h} is not a finite number of degrees")
            )
    for row, node in enumerate(table.column("start_node").to_pylist()):
        if node == "":
            problems.append(Problem(f"{where} row {row}{label[row]}, field start_node", "is empty"))
    for row, map_id in enumerate(table.column("map_id").to_pylist()):
        if map_id == "":
            problems.append(Problem(f"{where} row {row}{label[row]}, field map_id", "is empty"))
    return problems


def check_annotations(
    table: pa.Table,
    where: str = "annotations.parquet",
    token_counts: Mapping[str, int] | None = None,
) -> list[Problem]:
    """Nulls; segments sorted, non-overlapping, in range and with valid frames; unique
    (instruction, annotator); at most one gold per instruction; references to existing
    instructions when `token_counts` (instruction id -> number of tokens) is given."""
    iids = table.column("instruction_id").to_pylist()
    label = [f" (instruction {i})" if i is not None else "" for i in iids]
    problems = _null_problems(table, "annotations", where, label)
    annotators = table.column("annotator").to_pylist()
    segments = table.column("segments").to_pylist()
    golds = table.column("gold").to_pylist()
    statuses = table.column("status").to_pylist()
    seen: dict[tuple[str, str], int] = {}
    gold_row: dict[str, int] = {}
    for row, (iid, who, segs, gold, status) in enumerate(zip(iids, annotators, segments, golds, statuses)):
        at = f"{where} row {row}{label[row]}"
        if iid is not None and token_counts is not None and iid not in token_counts:
            problems.append(Problem(f"{at}, field instruction_id", f"no instruction with id {iid!r}"))
        if who == "":
            problems.append(Problem(f"{at}, field annotator", "is empty"))
        if status == "":
            problems.append(
                Problem(f"{at}, field status", f"is empty (use one of {', '.join(repr(s) for s in STATUSES)})")
            )
        if iid is not None and who is not None:
            key = (iid, who)
            if key in seen:
                problems.append(
                    Problem(
                        f"{at}, field annotator",
                        f"second annotation by {who!r} for this instruction (first at row {seen[key]})",
                    )
                )
            else:
                seen[key] = row
        if gold and iid is not None:
            if iid in gold_row:
                problems.append(
                    Problem(
                        f"{at}, field gold",
                        f"a second gold annotation for this instruction (first at row {gold_row[iid]})",
                    )
                )
            else:
                gold_row[iid] = row
        if segs is None:
            continue
        n_tokens = token_counts.get(iid) if token_counts is not None and iid is not None else None
        previous_end: int | None = None
        for k, seg in enumerate(segs):
            if seg is None:
                continue
            place = f"{at}, field segments[{k}]"
            start, end, frame = seg.get("start"), seg.get("end"), seg.get("frame")
            if frame is None or frame not in _FRAME_STRINGS:
                problems.append(Problem(f"{place}.frame", f"{frame!r} is not a valid frame"))
            if start is None or end is None:
                problems.append(Problem(place, "start or end is missing (null)"))
                continue
            if not (0 <= start < end):
                problems.append(Problem(place, f"tokens {start}..{end} are empty or negative"))
            elif n_tokens is not None and end > n_tokens:
                problems.append(Problem(place, f"tokens {start}..{end} run past the instruction's {n_tokens} tokens"))
            if previous_end is not None and start < previous_end:
                problems.append(
                    Problem(
                        place,
                        f"tokens {start}..{end} overlap or come before the previous segment (ending at {previous_end})",
                    )
                )
            previous_end = end if previous_end is None else max(previous_end, end)
    return problems


def check_map_nodes(table: pa.Table, where: str = "nodes.parquet") -> list[Problem]:
    """Nulls, known node kinds, finite coordinates, node ids unique within each map."""
    ids = table.column("id").to_pylist()
    maps = table.column("map_id").to_pylist()
    label = [f" (node {i})" if i is not None else "" for i in ids]
    problems = _null_problems(table, "map_nodes", where, label)
    seen: dict[tuple[str, str], int] = {}
    for row, (m, i, kind, x, y) in enumerate(
        zip(maps, ids, table.column("kind").to_pylist(), table.column("x").to_pylist(), table.column("y").to_pylist())
    ):
        at = f"{where} row {row}{label[row]}"
        if kind is not None and kind not in NODE_KINDS:
            problems.append(Problem(f"{at}, field kind", f"{kind!r} is not one of {', '.join(sorted(NODE_KINDS))}"))
        for axis, v in (("x", x), ("y", y)):
            if v is not None and not math.isfinite(v):
                problems.append(Problem(f"{at}, field {axis}", f"{v} is not a finite coordinate"))
        if m is not None and i is not None:
            if (m, i) in seen:
                problems.append(
                    Problem(f"{at}, field id", f"duplicate node id in map {m!r} (first at row {seen[(m, i)]})")
                )
            else:
                seen[(m, i)] = row
    return problems


def check_map_edges(
    table: pa.Table, where: str = "edges.parquet", nodes: set[tuple[str, str]] | None = None
) -> list[Problem]:
    """Nulls, known edge kinds, and (given the `(map_id, node_id)` set) endpoints that exist."""
    problems = _null_problems(table, "map_edges", where, [""] * table.num_rows)
    for row, (m, s, t, kind) in enumerate(
        zip(*(table.column(c).to_pylist() for c in ("map_id", "source", "target", "kind")))
    ):
        at = f"{where} row {row}"
        if kind is not None and kind not in EDGE_KINDS:
            problems.append(Problem(f"{at}, field kind", f"{kind!r} is not one of {', '.join(sorted(EDGE_KINDS))}"))
        if nodes is not None and m is not None:
            for field, node in (("source", s), ("target", t)):
                if node is not None and (m, node) not in nodes:
                    problems.append(Problem(f"{at}, field {field}", f"no node {node!r} in map {m!r}"))
    return problems


def rows_with_problems(problems: list[Problem], where: str) -> set[int]:
    """Row numbers named by problems whose place is `{where} row N...` (the format used above)."""
    prefix = f"{where} row "
    rows: set[int] = set()
    for p in problems:
        if p.where.startswith(prefix):
            digits = p.where[len(prefix) :].split(" ", 1)[0].split(",", 1)[0]
            if digits.isdigit():
                rows.add(int(digits))
    return rows


CHECKS = {
    "instructions": check_instructions,
    "annotations": check_annotations,
    "map_nodes": check_map_nodes,
    "map_edges": check_map_edges,
}
"""Table name -> its row-level check (called with the table and its place)."""
