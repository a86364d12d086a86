"""Column-wise views of a dataset's tables: one DataFrame row per annotation (with its instruction's
token count, map, start pose and goal), one per segment, and where each annotation's frames lead.

Agreement, adjudication, version diffs and the dataset checks all read annotations this way, so a
workspace of 100,000 doubly-annotated instructions is handled in seconds.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc

from wayframe.corpus.world.simulator import Simulator
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose

FINISHED = ("done",)
"""Annotation statuses that count as an annotator's finished judgement."""


def annotation_rows(
    instructions: pa.Table, annotations: pa.Table, *, statuses: Iterable[str] | None = FINISHED
) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Annotation rows and their segments as two DataFrames (vectorized).

    `rows`: one line per annotation (`row` = position in `annotations`), with the instruction's
    token count, map, start pose and goal, and `key`, a canonical string of the segments
    (`"0:2:GHR1 3:9:EDL2"`), equal for equal annotations.
    `segs`: one line per segment: `row`, `instruction_id`, `annotator`, `start`, `end`, `frame`.
    `statuses=None` keeps every row.
    """
    ann = annotations
    if statuses is not None:
        mask = pc.is_in(ann.column("status"), value_set=pa.array(list(statuses), pa.string()))
        keep = np.flatnonzero(mask.to_numpy(zero_copy_only=False))
    else:
        keep = np.arange(ann.num_rows)
    ann = ann.take(pa.array(keep, pa.int64()))
    seg_col = ann.column("segments").combine_chunks()
    parents = pc.list_parent_indices(seg_col)
    flat = pc.list_flatten(seg_col)
    start, end, frame = (pc.struct_field(flat, f) for f in ("start", "end", "frame"))
    order = pc.sort_indices(pa.table({"p": parents, "s": start}), sort_keys=[("p", "ascending"), ("s", "ascending")])
    parents, start, end, frame = (a.take(order) for a in (parents, start, end, frame))
    segs = pd.DataFrame(
        {
            "pos": parents.to_numpy().astype(np.int64),
            "start": start.to_numpy(zero_copy_only=False).astype(np.int64),
            "end": end.to_numpy(zero_copy_only=False).astype(np.int64),
            "frame": frame.to_numpy(zero_copy_only=False).astype(object),
        }
    )
    rows = pd.DataFrame(
        {
            "row": keep,
            "instruction_id": ann.column("instruction_id").to_numpy(zero_copy_only=False).astype(object),
            "annotator": ann.column("annotator").to_numpy(zero_copy_only=False).astype(object),
            "gold": ann.column("gold").to_numpy(zero_copy_only=False).astype(bool),
            "status": ann.column("status").to_numpy(zero_copy_only=False).astype(object),
        }
    )
    # per-row strings joined in Arrow (the segments are sorted by row, then start)
    counts = np.bincount(segs["pos"].to_numpy(), minlength=len(rows)) if len(rows) else np.zeros(0, np.int64)
    pieces = pc.binary_join_element_wise(pc.cast(start, pa.string()), pc.cast(end, pa.string()), frame, ":")
    rows["key"] = join_groups(counts, pieces, " ")
    rows["frames"] = join_groups(counts, frame, " ")

    inst = instruction_frame(instructions).drop_duplicates("id")  # a duplicate id is reported elsewhere
    rows = rows.merge(inst, left_on="instruction_id", right_on="id", how="left", sort=False).drop(columns="id")
    segs["row"] = rows["row"].to_numpy()[segs["pos"].to_numpy()]
    segs["instruction_id"] = rows["instruction_id"].to_numpy()[segs["pos"].to_numpy()]
    segs["annotator"] = rows["annotator"].to_numpy()[segs["pos"].to_numpy()]
    return rows, segs.drop(columns="pos")


def join_groups(counts: np.ndarray, strings: pa.Array, sep: str) -> np.ndarray:
    """`strings` cut into consecutive groups of `counts[i]` items, each group joined by `sep`
    (in Arrow, not a Python loop): one string per group, "" for an empty group."""
    offsets = np.concatenate([[0], np.cumsum(counts)]).astype(np.int32)
    lists = pa.ListArray.from_arrays(pa.array(offsets, pa.int32()), strings)
    return pc.binary_join(lists, sep).to_numpy(zero_copy_only=False).astype(object)


def instruction_frame(instructions: pa.Table) -> pd.DataFrame:
    """id, n_tokens, map_id, start_node, start_heading, goal of every instruction."""
    return pd.DataFrame(
        {
            "id": instructions.column("id").to_numpy(zero_copy_only=False).astype(object),
            "n_tokens": pc.list_value_length(instructions.column("tokens"))
            .to_numpy(zero_copy_only=False)
            .astype(np.int64),
            "map_id": instructions.column("map_id").to_numpy(zero_copy_only=False).astype(object),
            "start_node": instructions.column("start_node").to_numpy(zero_copy_only=False).astype(object),
            "start_heading": instructions.column("start_heading").to_numpy(zero_copy_only=False).astype(float),
            "goal": pd.Series(instructions.column("goal").to_pylist(), dtype=object),  # None, not NaN
        }
    )


def destinations(rows: pd.DataFrame, maps: Mapping[str, object]) -> pd.Series:
    """Node each annotation's frames reach from the instruction's start pose (None when following
    fails), followed once per distinct (map, start, frames): corpora repeat routes a lot."""
    cols = ["map_id", "start_node", "start_heading", "frames"]
    distinct = rows[cols].drop_duplicates()
    sims: dict[str, Simulator] = {}
    reached: list[str | None] = []
    for map_id, node, heading, frames in distinct.itertuples(index=False):
        if map_id not in sims:
            sims[map_id] = Simulator(maps[map_id])
        seq = tuple(Frame.parse(f) for f in frames.split()) if frames else ()
        reached.append(sims[map_id].follow(Pose(node, heading), seq).destination)
    distinct = distinct.assign(destination=pd.Series(reached, index=distinct.index, dtype=object))
    merged = rows[cols].merge(distinct, on=cols, how="left", sort=False)
    return pd.Series(merged["destination"].to_numpy(dtype=object), index=rows.index, name="destination", dtype=object)
