"""A Parquet file that loads directly with Hugging Face `datasets`
(`load_dataset("parquet", data_files=PATH)`): one row per instruction with a reference annotation
(`spans.reference`: the gold one, else the only one), its tokens and IOB2 tags as a `ClassLabel`
sequence, like CoNLL-2003's `ner_tags` there.

Columns: `id`, `text`, `tokens`, `tags` (tag ids into `schema.segments.TAGS`: 0 = O, then B-/I- per
frame), `token_starts`, `token_ends`, `start` (NODE@HEADING), `goal`, `map`, `giver`, `route`, `area`,
`annotator`, `gold`. The `datasets` features are written into the Arrow schema metadata under
`b"huggingface"` (`{"info": {"features": ...}}`), which is where `datasets` reads them back, so
`tags` arrives as `Sequence(ClassLabel(names=TAGS))` without `datasets` being needed here.
Instructions without a reference annotation have no tags and are left out (counted).
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from wayframe.corpus.datasets.records import Annotation, Instruction
from wayframe.schema.segments import TAGS, segments_to_bio

_TAG_ID = {t: i for i, t in enumerate(TAGS)}
_STRINGS = ("id", "text")
_META = ("start", "goal", "map", "giver", "route", "area", "annotator")

SCHEMA = pa.schema(
    [
        pa.field("id", pa.string()),
        pa.field("text", pa.string()),
        pa.field("tokens", pa.list_(pa.string())),
        pa.field("tags", pa.list_(pa.int64())),
        pa.field("token_starts", pa.list_(pa.int32())),
        pa.field("token_ends", pa.list_(pa.int32())),
        *(pa.field(k, pa.string()) for k in _META),
        pa.field("gold", pa.bool_()),
    ]
)


def _value(dtype: str) -> dict[str, str]:
    return {"dtype": dtype, "_type": "Value"}


def features() -> dict[str, Any]:
    """The `datasets.Features` of the file, as `Features.to_dict()` gives them (the older
    `Sequence` spelling, which every `datasets` version reads)."""
    return {
        "id": _value("string"),
        "text": _value("string"),
        "tokens": {"feature": _value("string"), "_type": "Sequence"},
        "tags": {"feature": {"names": list(TAGS), "_type": "ClassLabel"}, "_type": "Sequence"},
        "token_starts": {"feature": _value("int32"), "_type": "Sequence"},
        "token_ends": {"feature": _value("int32"), "_type": "Sequence"},
        **{k: _value("string") for k in _META},
        "gold": _value("bool"),
    }


@dataclass(frozen=True, slots=True)
class HFResult:
    rows: int
    left_out: int  # instructions without a reference annotation


def hf_table(items: Iterable[tuple[Instruction, Iterable[Annotation]]]) -> tuple[pa.Table, int]:
    """The rows of the file, and how many instructions were left out."""
    from wayframe.corpus.formats.spans import reference

    cols: dict[str, list[Any]] = {f.name: [] for f in SCHEMA}
    left_out = 0
    for inst, anns in items:
        ann = reference(anns)
        if ann is None:
            left_out += 1
            continue
        tags = segments_to_bio(ann.segments, len(inst.tokens))
        for key, value in (
            ("id", inst.id),
            ("text", inst.text),
            ("tokens", [t.text for t in inst.tokens]),
            ("tags", [_TAG_ID[t] for t in tags]),
            ("token_starts", [t.start for t in inst.tokens]),
            ("token_ends", [t.end for t in inst.tokens]),
            ("start", str(inst.start)),
            ("goal", inst.goal),
            ("map", inst.map_id),
            ("giver", inst.giver),
            ("route", inst.route),
            ("area", inst.area),
            ("annotator", ann.annotator),
            ("gold", ann.gold),
        ):
            cols[key].append(value)
    meta = {b"huggingface": json.dumps({"info": {"features": features()}}).encode()}
    return pa.Table.from_pydict(cols, schema=SCHEMA.with_metadata(meta)), left_out


def write_hf(items: Iterable[tuple[Instruction, Iterable[Annotation]]], out: str | os.PathLike[str]) -> HFResult:
    """Write the Parquet file to `out`, a staged file: `exporting.write_output` creates it
    exclusively (`corpus.destinations.exclusive_binary_file`) and publishes it when complete."""
    table, left_out = hf_table(items)
    pq.write_table(table, Path(out), compression="zstd")
    return HFResult(table.num_rows, left_out)
