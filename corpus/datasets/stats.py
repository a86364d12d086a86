"""Corpus statistics next to the paper's (Table 1 and section 3): what `wayframe corpus stats` prints.

The computation is column-wise on the Arrow tables (pyarrow compute and pandas group-bys, no
Python loop over instructions or segments), so it takes seconds on 100,000 instructions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.compute as pc

from wayframe.corpus.datasets.dataset import Dataset
from wayframe.schema.frames import PAPER_FRAMES, VALID_FRAMES

PAPER_COUNTS: dict[str, int] = {
    "GHL1": 277,
    "GHL2": 12,
    "GHLZ": 82,
    "GHR1": 315,
    "GHR2": 6,
    "GHRZ": 110,
    "EDLZ": 47,
    "EDSZ": 112,
    "EDL1": 201,
    "EDL2": 169,
    "EDL3": 47,
    "EDR1": 152,
    "EDR2": 84,
    "EDR3": 8,
    "EDRZ": 25,
}
"""The paper's Table 1: count of each label."""
PAPER_LENGTHS: dict[str, float] = {
    "GHL1": 8.8,
    "GHL2": 6.9,
    "GHLZ": 15.0,
    "GHR1": 10.4,
    "GHR2": 15.3,
    "GHRZ": 11.8,
    "EDLZ": 14.6,
    "EDSZ": 16.0,
    "EDL1": 10.1,
    "EDL2": 11.4,
    "EDL3": 13.0,
    "EDR1": 10.4,
    "EDR2": 12.7,
    "EDR3": 12.5,
    "EDRZ": 18.0,
}
"""The paper's Table 1: average segment length (tokens) of each label."""
PAPER = {
    "instructions": 840,
    "actions_per_instruction": 1.96,
    "period_inside": 389,
    "segments": 1647,
    "routes": 45,
    "instructions_per_route": 18.6,
    "start_poses": 15,
    "destinations_per_start": 3.0,
    "memorize": 0.30,
}
"""The paper's corpus figures from section 3 (start poses = 45 routes / 3 destinations)."""
_SENTENCE_MARK = r"^[.!?]+$"


@dataclass(frozen=True)
class CorpusStats:
    """Figures of one dataset (gold annotations only), comparable with the paper's.

    `frames` has one row per frame that occurs or is in the paper's Table 1, in `VALID_FRAMES`
    order: `frame`, `count`, `mean_length`, `paper_count`, `paper_length`.
    """

    instructions: int
    annotated: int
    segments: int
    actions_per_instruction: float
    period_inside: int
    routes: int
    instructions_per_route: float
    start_poses: int
    destinations_per_start: float
    givers: int
    memorize: float
    frames: pa.Table

    @property
    def period_inside_share(self) -> float:
        return self.period_inside / self.segments if self.segments else 0.0


def corpus_stats(dataset: Dataset) -> CorpusStats:
    """Statistics of `dataset` (see `table_stats`)."""
    return table_stats(dataset.instructions_table(), dataset.annotations_table())


def table_stats(instructions: pa.Table, annotations: pa.Table) -> CorpusStats:
    """Statistics from an instructions table and an annotations table (schema.tables layouts).

    Segment lengths count tokens; a segment has a period inside when a sentence mark (`.`, `!`,
    `?`) is one of its tokens other than its last. Routes are distinct (map, start pose, goal);
    "memorize" is the share of instructions whose goal is the most frequent goal of their start
    pose (the paper's start-to-destination baseline, measured in-sample).
    """
    n = instructions.num_rows
    gold = annotations.filter(pc.field("gold"))
    ids = pd.Index(instructions.column("id").to_numpy(zero_copy_only=False))
    rows = ids.get_indexer(gold.column("instruction_id").to_numpy(zero_copy_only=False))
    keep = rows >= 0
    gold, rows = gold.filter(pa.array(keep)), rows[keep]

    seg_lists = gold.column("segments").combine_chunks()
    per_annotation = pc.list_value_length(seg_lists).to_numpy(zero_copy_only=False)
    flat = pc.list_flatten(seg_lists)
    starts = flat.field("start").to_numpy(zero_copy_only=False).astype(np.int64)
    ends = flat.field("end").to_numpy(zero_copy_only=False).astype(np.int64)
    frames = flat.field("frame").to_numpy(zero_copy_only=False)
    seg_rows = np.repeat(rows, per_annotation)

    tokens = instructions.column("tokens").combine_chunks()
    offsets = tokens.offsets.to_numpy()
    marks = pc.match_substring_regex(pc.list_flatten(tokens), _SENTENCE_MARK).to_numpy(zero_copy_only=False)
    cum = np.concatenate([[0], np.cumsum(marks.astype(np.int64))])
    base = offsets[seg_rows] if len(seg_rows) else np.zeros(0, dtype=np.int64)
    inside = cum[base + ends - 1] - cum[base + starts] if len(seg_rows) else np.zeros(0, dtype=np.int64)

    seg = pd.DataFrame({"frame": frames, "length": ends - starts})
    by_frame = seg.groupby("frame")["length"].agg(["count", "mean"])
    order = [str(f) for f in VALID_FRAMES if str(f) in by_frame.index or f in PAPER_FRAMES]
    by_frame = by_frame.reindex(order)
    table = pa.table(
        {
            "frame": pa.array(order, pa.string()),
            "count": pa.array(by_frame["count"].fillna(0).astype(np.int64).to_numpy()),
            "mean_length": pa.array(by_frame["mean"].to_numpy(), pa.float64(), from_pandas=True),
            "paper_count": pa.array([PAPER_COUNTS.get(f) for f in order], pa.int64()),
            "paper_length": pa.array([PAPER_LENGTHS.get(f) for f in order], pa.float64()),
        }
    )

    inst = pd.DataFrame(
        {
            "map": instructions.column("map_id").to_numpy(zero_copy_only=False),
            "node": instructions.column("start_node").to_numpy(zero_copy_only=False),
            "heading": instructions.column("start_heading").to_numpy(zero_copy_only=False),
            "goal": instructions.column("goal").to_pandas(),
            "giver": instructions.column("giver").to_numpy(zero_copy_only=False),
        }
    )
    with_goal = inst.dropna(subset=["goal"])
    starts_df = with_goal.groupby(["map", "node", "heading"], sort=False)
    route_counts = with_goal.groupby(["map", "node", "heading", "goal"], sort=False).size()
    n_routes = int(len(route_counts))
    n_starts = int(starts_df.ngroups)
    best = route_counts.groupby(level=[0, 1, 2], sort=False).max().sum() if n_routes else 0
    annotated = int(len(np.unique(rows)))
    return CorpusStats(
        instructions=n,
        annotated=annotated,
        segments=int(len(frames)),
        actions_per_instruction=float(len(frames) / annotated) if annotated else 0.0,
        period_inside=int(np.count_nonzero(inside)),
        routes=n_routes,
        instructions_per_route=float(len(with_goal) / n_routes) if n_routes else 0.0,
        start_poses=n_starts,
        destinations_per_start=float(n_routes / n_starts) if n_starts else 0.0,
        givers=int(inst["giver"].nunique()),
        memorize=float(best / len(with_goal)) if len(with_goal) else 0.0,
        frames=table,
    )


def format_stats(stats: CorpusStats, title: str = "") -> str:
    """The statistics as a plain-text report: Table 1's columns, then the corpus figures."""
    lines = [title] if title else []
    lines.append(f"{'frame':<6} {'count':>6} {'mean len':>9}   {'paper count':>11} {'paper len':>9}")
    for row in stats.frames.to_pylist():
        mean = f"{row['mean_length']:.1f}" if row["mean_length"] is not None else "-"
        pc_ = str(row["paper_count"]) if row["paper_count"] is not None else "-"
        pl = f"{row['paper_length']:.1f}" if row["paper_length"] is not None else "-"
        lines.append(f"{row['frame']:<6} {row['count']:>6} {mean:>9}   {pc_:>11} {pl:>9}")
    lines.append(f"{'total':<6} {stats.segments:>6} {'':>9}   {PAPER['segments']:>11}")
    lines.append("")
    p = PAPER
    pct = f"{stats.period_inside} ({100 * stats.period_inside_share:.1f}%)"
    paper_pct = f"{p['period_inside']} ({100 * p['period_inside'] / p['segments']:.1f}%)"
    figures = [
        ("instructions", f"{stats.instructions}", f"{p['instructions']}"),
        ("with a gold annotation", f"{stats.annotated}", f"{p['instructions']}"),
        (
            "actions per instruction",
            f"{stats.actions_per_instruction:.2f}" if stats.annotated else "-",
            f"{p['actions_per_instruction']:.2f}",
        ),
        ("segments with a period inside", pct, paper_pct),
        ("routes (start pose, goal)", f"{stats.routes}", f"{p['routes']}"),
        ("instructions per route", f"{stats.instructions_per_route:.1f}", f"{p['instructions_per_route']:.1f}"),
        ("start poses", f"{stats.start_poses}", f"~{p['start_poses']}"),
        ("destinations per start pose", f"{stats.destinations_per_start:.1f}", f"~{p['destinations_per_start']:.0f}"),
        ("givers", f"{stats.givers}", "-"),
        ("memorize start -> destination", f"{100 * stats.memorize:.1f}%", f"~{100 * p['memorize']:.0f}%"),
    ]
    lines.append(f"{'':<31} {'this corpus':>14} {'paper':>14}")
    lines.extend(f"{name:<31} {ours:>14} {paper:>14}" for name, ours, paper in figures)
    return "\n".join(lines)
