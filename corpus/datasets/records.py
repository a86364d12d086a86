"""Dataset records: instructions, their annotations and the maps they use, in memory, and their Arrow tables.

In memory a dataset is a frozen `Dataset` of frozen `Instruction`s and `Annotation`s; conversions to
and from the `instructions` / `annotations` tables (layouts in `schema.tables`) are column-wise.
On disk a dataset is a folder with `instructions.parquet`, `annotations.parquet` and
`maps/<map_id>.json` (the names below); `corpus.datasets.dataset` loads and saves such folders.
"""

from __future__ import annotations

import contextlib
import gc
import hashlib
import json
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime, timedelta
from functools import cached_property
from types import MappingProxyType
from typing import Any

import networkx as nx
import numpy as np
import pyarrow as pa

from wayframe.corpus.datasets.tokenizer import Token, tokenize
from wayframe.schema.errors import WayframeError
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose
from wayframe.schema.segments import Segment, frames_of
from wayframe.schema.tables import ANNOTATIONS, INSTRUCTIONS, SEGMENT, schema_for

__all__ = [
    "Annotation",
    "Dataset",
    "Example",
    "Instruction",
    "Token",
    "annotations_from_table",
    "annotations_to_table",
    "instructions_from_table",
    "instructions_to_table",
]

INSTRUCTIONS_FILE = "instructions.parquet"
ANNOTATIONS_FILE = "annotations.parquet"
MAPS_FOLDER = "maps"


@contextlib.contextmanager
def paused_gc() -> Iterator[None]:
    """Pause the cyclic garbage collector while building millions of small objects (they hold no
    cycles); without this, generational collections make loading 100,000 instructions several times slower."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


def _utc_ms(moment: datetime) -> datetime:
    """`moment` in UTC, truncated to the millisecond that is stored."""
    if moment.tzinfo is None or moment.utcoffset() is None:
        raise ValueError(f"annotation time {moment.isoformat()} has no time zone (use datetime.now(timezone.utc))")
    if moment.tzinfo is UTC and moment.microsecond % 1000 == 0:
        return moment
    utc = moment.astimezone(UTC)
    return utc.replace(microsecond=utc.microsecond // 1000 * 1000, tzinfo=UTC)


@dataclass(frozen=True, slots=True)
class Instruction:
    """One route instruction: raw text, its tokens, who wrote it for which route, and where it starts."""

    id: str
    text: str
    tokens: tuple[Token, ...]
    giver: str
    route: str
    map_id: str
    start: Pose
    goal: str | None
    area: str

    @classmethod
    def from_text(cls, id: str, text: str, **fields: Any) -> Instruction:
        """An instruction whose tokens come from `corpus.tokenizer.tokenize(text)`."""
        return cls(id=id, text=text, tokens=tokenize(text), **fields)

    @property
    def words(self) -> tuple[str, ...]:
        """The token strings, what the models see."""
        return tuple(t.text for t in self.tokens)


@dataclass(frozen=True, slots=True)
class Annotation:
    """One annotator's segmentation of one instruction. `created` is timezone-aware (stored in UTC, ms)."""

    instruction_id: str
    annotator: str
    segments: tuple[Segment, ...]
    created: datetime
    gold: bool
    status: str = "done"
    note: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "segments", tuple(self.segments))
        object.__setattr__(self, "created", _utc_ms(self.created))

    @property
    def frames(self) -> tuple[Frame, ...]:
        """The frames in text order: what the back end follows."""
        return frames_of(self.segments)


@dataclass(frozen=True, slots=True)
class Example:
    """An instruction with its gold segments: what training and evaluation use."""

    instruction: Instruction
    segments: tuple[Segment, ...]

    @property
    def words(self) -> tuple[str, ...]:
        return self.instruction.words

    @property
    def frames(self) -> tuple[Frame, ...]:
        """The frames in text order: what the back end follows."""
        return frames_of(self.segments)


@dataclass(frozen=True, eq=False)
class Dataset:
    """Instructions, annotations (several annotators per instruction; at most one gold) and maps.

    Immutable: the `with_*` helpers return a new Dataset. Compare datasets with `content_hash()`.
    """

    instructions: tuple[Instruction, ...]
    annotations: tuple[Annotation, ...] = ()
    maps: Mapping[str, nx.Graph] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "instructions", tuple(self.instructions))
        object.__setattr__(self, "annotations", tuple(self.annotations))
        object.__setattr__(self, "maps", MappingProxyType(dict(self.maps)))

    def __len__(self) -> int:
        return len(self.instructions)

    # ---- lookups -----------------------------------------------------------------------------

    @cached_property
    def _by_id(self) -> dict[str, Instruction]:
        return {i.id: i for i in self.instructions}

    @cached_property
    def _annotations_by_id(self) -> dict[str, tuple[Annotation, ...]]:
        grouped: dict[str, list[Annotation]] = {}
        for a in self.annotations:
            grouped.setdefault(a.instruction_id, []).append(a)
        return {k: tuple(v) for k, v in grouped.items()}

    def instruction(self, instruction_id: str) -> Instruction:
        try:
            return self._by_id[instruction_id]
        except KeyError:
            raise WayframeError(f"no instruction with id {instruction_id!r} in this dataset") from None

    def annotations_for(self, instruction_id: str) -> tuple[Annotation, ...]:
        """Every annotator's annotation of the instruction, in stored order."""
        return self._annotations_by_id.get(instruction_id, ())

    def annotation(self, instruction_id: str, annotator: str) -> Annotation | None:
        return next((a for a in self.annotations_for(instruction_id) if a.annotator == annotator), None)

    def gold(self, instruction_id: str) -> Annotation | None:
        """The gold (adjudicated) annotation of the instruction, or None."""
        return next((a for a in self.annotations_for(instruction_id) if a.gold), None)

    def examples(self) -> tuple[Example, ...]:
        """Instructions that have a gold annotation, with its segments, in id order."""
        out = []
        for inst in sorted(self.instructions, key=lambda i: i.id):
            g = self.gold(inst.id)
            if g is not None:
                out.append(Example(inst, g.segments))
        return tuple(out)

    def map_for(self, instruction: Instruction | str) -> nx.Graph:
        inst = self.instruction(instruction) if isinstance(instruction, str) else instruction
        try:
            return self.maps[inst.map_id]
        except KeyError:
            raise WayframeError(f"instruction {inst.id}: map {inst.map_id!r} is not in this dataset") from None

    # ---- edits (new datasets) ----------------------------------------------------------------

    def with_annotations(self, annotations: Iterable[Annotation]) -> Dataset:
        """Add or replace annotations, keyed by (instruction, annotator); replaced ones keep their
        position. An incoming gold annotation demotes any other gold of its instruction."""
        incoming: dict[tuple[str, str], Annotation] = {}
        for a in annotations:
            incoming[(a.instruction_id, a.annotator)] = a
        new_gold = {k[0] for k, a in incoming.items() if a.gold}
        kept: list[Annotation] = []
        for a in self.annotations:
            key = (a.instruction_id, a.annotator)
            if key in incoming:
                kept.append(incoming.pop(key))
            elif a.gold and a.instruction_id in new_gold:
                kept.append(replace(a, gold=False))
            else:
                kept.append(a)
        kept.extend(incoming.values())
        return Dataset(self.instructions, tuple(kept), self.maps)

    def with_annotation(self, annotation: Annotation) -> Dataset:
        return self.with_annotations([annotation])

    def without_annotation(self, instruction_id: str, annotator: str) -> Dataset:
        kept = tuple(a for a in self.annotations if (a.instruction_id, a.annotator) != (instruction_id, annotator))
        return Dataset(self.instructions, kept, self.maps)

    def with_gold(self, instruction_id: str, annotator: str) -> Dataset:
        """Mark `annotator`'s annotation of the instruction gold, and only that one."""
        chosen = self.annotation(instruction_id, annotator)
        if chosen is None:
            raise WayframeError(f"instruction {instruction_id}: no annotation by {annotator!r} to mark gold")
        return self.with_annotation(replace(chosen, gold=True))

    def with_instructions(self, instructions: Iterable[Instruction]) -> Dataset:
        """Add or replace instructions by id (replaced ones keep their position)."""
        incoming = {i.id: i for i in instructions}
        kept = [incoming.pop(i.id, i) for i in self.instructions]
        kept.extend(incoming.values())
        return Dataset(tuple(kept), self.annotations, self.maps)

    def with_maps(self, maps: Mapping[str, nx.Graph]) -> Dataset:
        return Dataset(self.instructions, self.annotations, {**self.maps, **maps})

    # ---- tables and hashing ------------------------------------------------------------------

    @cached_property
    def _instructions_table(self) -> pa.Table:
        return instructions_to_table(self.instructions)

    @cached_property
    def _annotations_table(self) -> pa.Table:
        return annotations_to_table(self.annotations)

    def instructions_table(self) -> pa.Table:
        """The INSTRUCTIONS table of this dataset (built once; the dataset is immutable)."""
        return self._instructions_table

    def annotations_table(self) -> pa.Table:
        """The ANNOTATIONS table of this dataset (built once; the dataset is immutable)."""
        return self._annotations_table

    def content_hash(self) -> str:
        """SHA-256 (hex) of a canonical serialization of the content: instructions by id,
        annotations by (instruction, annotator), maps by id with sorted nodes and edges. It does
        not depend on file encoding or row order, so a regenerated corpus hashes the same."""
        h = hashlib.sha256()
        for line in _canonical_lines(self):
            h.update(line.encode("utf-8"))
            h.update(b"\n")
        return h.hexdigest()


def _dump(value: Any) -> str:
    return json.dumps(value, ensure_ascii=False, sort_keys=True, separators=(",", ":"), default=str)


def _canonical_lines(ds: Dataset) -> Iterator[str]:
    yield "wayframe-dataset/1"
    for i in sorted(ds.instructions, key=lambda i: i.id):
        yield _dump(
            [
                "I",
                i.id,
                i.text,
                [[t.text, t.start, t.end] for t in i.tokens],
                i.giver,
                i.route,
                i.map_id,
                i.start.node,
                repr(float(i.start.heading)),
                i.goal,
                i.area,
            ]
        )
    for a in sorted(ds.annotations, key=lambda a: (a.instruction_id, a.annotator)):
        created_ms = int(a.created.timestamp() * 1000 + (0.5 if a.created.timestamp() >= 0 else -0.5))
        yield _dump(
            [
                "A",
                a.instruction_id,
                a.annotator,
                [[s.start, s.end, str(s.frame)] for s in a.segments],
                created_ms,
                bool(a.gold),
                a.status,
                a.note,
            ]
        )
    for map_id in sorted(ds.maps):
        yield _dump(["M", map_id, _canonical_map(ds.maps[map_id])])


def _canonical_value(v: Any) -> Any:
    if isinstance(v, bool) or v is None or isinstance(v, str):
        return v
    if isinstance(v, (int, float, np.integer, np.floating)):
        return repr(float(v))
    if isinstance(v, (list, tuple)):
        return [_canonical_value(x) for x in v]
    if isinstance(v, dict):
        return {str(k): _canonical_value(x) for k, x in v.items()}
    return str(v)


def _canonical_map(graph: nx.Graph) -> dict[str, Any]:
    nodes = [[str(n), _canonical_value(dict(d))] for n, d in graph.nodes(data=True)]
    edges = [[*sorted((str(u), str(v))), _canonical_value(dict(d))] for u, v, d in graph.edges(data=True)]
    return {
        "graph": _canonical_value(dict(graph.graph)),
        "nodes": sorted(nodes, key=lambda x: x[0]),
        "edges": sorted(edges, key=lambda x: (x[0], x[1])),
    }


# ---- Arrow conversions -------------------------------------------------------------------------


def _list_column(per_row: Iterable[Iterable[Any]], value_type: pa.DataType) -> pa.Array:
    """Rows of items -> a list array, built from one flat item array and the row offsets."""
    items: list[Any] = []
    offsets = [0]
    for row in per_row:
        items.extend(row)
        offsets.append(len(items))
    return pa.ListArray.from_arrays(pa.array(offsets, pa.int32()), pa.array(items, value_type))


def instructions_to_table(instructions: Iterable[Instruction]) -> pa.Table:
    """Instructions -> an INSTRUCTIONS table (with version metadata)."""
    rows = tuple(instructions)
    s = INSTRUCTIONS

    def strings(values: Iterable[str | None]) -> pa.Array:
        return pa.array(list(values), pa.string())

    token_lists = [i.tokens for i in rows]
    cols = [
        strings(i.id for i in rows),
        strings(i.text for i in rows),
        _list_column(([t.text for t in ts] for ts in token_lists), pa.string()),
        _list_column(([t.start for t in ts] for ts in token_lists), pa.int32()),
        _list_column(([t.end for t in ts] for ts in token_lists), pa.int32()),
        strings(i.giver for i in rows),
        strings(i.route for i in rows),
        strings(i.map_id for i in rows),
        strings(i.start.node for i in rows),
        pa.array([i.start.heading for i in rows], pa.float64()),
        strings(i.goal for i in rows),
        strings(i.area for i in rows),
    ]
    cols = [c.cast(f.type) for c, f in zip(cols, s)]
    return pa.Table.from_arrays(cols, schema=schema_for("instructions"))


_MS = timedelta(milliseconds=1)


def annotations_to_table(annotations: Iterable[Annotation]) -> pa.Table:
    """Annotations -> an ANNOTATIONS table (with version metadata)."""
    rows = tuple(annotations)
    s = ANNOTATIONS
    starts: list[int] = []
    ends: list[int] = []
    frames: list[str] = []
    offsets = [0]
    for a in rows:
        for g in a.segments:
            starts.append(g.start)
            ends.append(g.end)
            frames.append(str(g.frame))
        offsets.append(len(starts))
    segments = pa.ListArray.from_arrays(
        pa.array(offsets, pa.int32()),
        pa.StructArray.from_arrays(
            [pa.array(starts, pa.int32()), pa.array(ends, pa.int32()), pa.array(frames, pa.string())],
            fields=list(SEGMENT),
        ),
    )
    created = pa.array([(a.created - _EPOCH) // _MS for a in rows], pa.int64()).cast(s.field("created").type)
    cols = [
        pa.array([a.instruction_id for a in rows], pa.string()),
        pa.array([a.annotator for a in rows], pa.string()),
        segments,
        created,
        pa.array([a.gold for a in rows], pa.bool_()),
        pa.array([a.status for a in rows], pa.string()),
        pa.array([a.note for a in rows], pa.string()),
    ]
    cols = [c.cast(f.type) for c, f in zip(cols, s)]
    return pa.Table.from_arrays(cols, schema=schema_for("annotations"))


def _flat_lists(column: pa.ChunkedArray) -> tuple[pa.Array, list[int]]:
    """A list column as (all items flattened, row offsets into them): one pass, no nested Python lists."""
    array = column.combine_chunks() if isinstance(column, pa.ChunkedArray) else column
    offsets = np.asarray(array.offsets)
    return array.flatten(), (offsets - offsets[0]).tolist()


def _grouped(items: list[Any], offsets: list[int]) -> list[tuple[Any, ...]]:
    return [tuple(items[a:b]) for a, b in zip(offsets, offsets[1:])]


def instructions_from_table(table: pa.Table) -> tuple[Instruction, ...]:
    """An INSTRUCTIONS table (already checked) -> Instructions, in row order."""
    with paused_gc():
        toks, offsets = _flat_lists(table.column("tokens"))
        starts, _ = _flat_lists(table.column("token_starts"))
        ends, _ = _flat_lists(table.column("token_ends"))
        tokens = _grouped(list(map(Token, toks.to_pylist(), starts.to_pylist(), ends.to_pylist())), offsets)
        col = {name: table.column(name).to_pylist() for name in INSTRUCTIONS.names if not name.startswith("token")}
        poses = list(map(Pose, col["start_node"], col["start_heading"]))
        return tuple(
            map(
                Instruction,
                col["id"],
                col["text"],
                tokens,
                col["giver"],
                col["route"],
                col["map_id"],
                poses,
                col["goal"],
                col["area"],
            )
        )


_FRAMES_BY_STRING: dict[str, Frame] = {}
_EPOCH = datetime(1970, 1, 1, tzinfo=UTC)


def _frame(text: str) -> Frame:
    f = _FRAMES_BY_STRING.get(text)
    if f is None:
        f = _FRAMES_BY_STRING[text] = Frame.parse(text)
    return f


def annotations_from_table(table: pa.Table) -> tuple[Annotation, ...]:
    """An ANNOTATIONS table (already checked) -> Annotations, in row order."""
    with paused_gc():
        flat, offsets = _flat_lists(table.column("segments"))
        frames = list(map(_frame, flat.field("frame").to_pylist()))
        segments = _grouped(
            list(map(Segment, flat.field("start").to_pylist(), flat.field("end").to_pylist(), frames)), offsets
        )
        millis = table.column("created").cast(pa.int64()).to_pylist()
        created = [_EPOCH + timedelta(milliseconds=ms) for ms in millis]
        col = {
            name: table.column(name).to_pylist() for name in ("instruction_id", "annotator", "gold", "status", "note")
        }
        return tuple(
            map(
                Annotation,
                col["instruction_id"],
                col["annotator"],
                segments,
                created,
                col["gold"],
                col["status"],
                col["note"],
            )
        )
