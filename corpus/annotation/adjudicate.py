"""Adjudication: decide the gold annotation of each instruction that several annotators finished.

Per instruction with two or more finished (`done`) annotations:
- an annotation by the adjudicator (annotator `adjudicator` unless told otherwise) wins: that is
  how a disagreement from the queue is resolved in the annotation UI;
- otherwise the annotators vote: `unanimous` needs every annotation identical, `majority` needs
  one segmentation chosen by more than half of them;
- the winner must be follow-able (its frames reach the goal); then it becomes gold (the first of
  its annotators by name) and every other annotation of the instruction stops being gold.
Everything else goes to the adjudication queue, and loses any gold it had (an undecided
instruction is not training data). Instructions annotated once are left as they are. An
instruction the adjudicator rejected (status `rejected`, the reason in its note; the UI's reject
key) is settled as unusable: no gold on any of its rows, and no queue entry.

The queue is `WORKSPACE/queues/adjudication.jsonl`, one JSON object per instruction to resolve, in
id order (the format is fixed in docs/architecture.md, "Workspace"):

```json
{"v": 1, "id": "i0042", "reason": "annotators disagree (no majority: 1 vs 1)", "rule": "majority",
 "goal": "R214", "candidates": [{"annotators": ["alice"], "segments": [[0, 2, "GHR1"], [3, 9, "EDL2"]],
 "frames": "GHR1 EDL2", "destination": "R214", "reaches_goal": true}, ...]}
```
"""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import pyarrow as pa

from wayframe.corpus.annotation.locks import compact_lock
from wayframe.corpus.annotation.workspace import REJECTED, compact
from wayframe.corpus.datasets.columns import annotation_rows, destinations, join_groups
from wayframe.corpus.datasets.folder import folder_maps
from wayframe.corpus.store import atomic_write_files, read_table, table_to_bytes
from wayframe.schema.errors import WayframeError

RULES = ("unanimous", "majority")
ADJUDICATOR = "adjudicator"
QUEUE = Path("queues") / "adjudication.jsonl"
QUEUE_VERSION = 1


@dataclass(frozen=True, slots=True)
class Decision:
    instruction_id: str
    annotator: str  # whose annotation is now gold
    how: str  # "unanimous", "majority" or "adjudicator"
    votes: int  # annotators behind the chosen segmentation
    of: int  # annotators of the instruction (the adjudicator not counted)


@dataclass(frozen=True, slots=True)
class Disagreement:
    instruction_id: str
    reason: str
    queue_line: dict[str, Any]


@dataclass(frozen=True)
class Adjudication:
    rule: str
    decisions: tuple[Decision, ...]
    disagreements: tuple[Disagreement, ...]
    annotations: pa.Table  # the annotations table with the gold flags decided
    changed: int  # rows whose gold flag changed
    considered: int  # instructions with two or more finished annotations
    rejected: tuple[str, ...] = ()  # instructions the adjudicator rejected (no gold, not queued)


def adjudicate(
    instructions: pa.Table,
    annotations: pa.Table,
    maps: Mapping[str, Any],
    *,
    rule: str = "unanimous",
    adjudicator: str = ADJUDICATOR,
) -> Adjudication:
    """Decide gold for every instruction finished by two or more annotators (see the module doc).
    Column-wise: one row per instruction and condition arrays, no per-instruction DataFrame work."""
    if rule not in RULES:
        raise WayframeError(f"adjudication rule {rule!r}: choose one of {', '.join(RULES)}")
    rejected = _rejected_by(annotations, adjudicator)
    rows, _ = annotation_rows(instructions, annotations)
    rows = rows[rows["n_tokens"].notna() & ~rows["instruction_id"].isin(rejected)]
    is_adj = (rows["annotator"] == adjudicator).to_numpy()
    n_voters = rows[~is_adj].groupby("instruction_id")["annotator"].size()
    considered = set(n_voters.index[n_voters.to_numpy() >= 2]) | set(rows.loc[is_adj, "instruction_id"])
    rows = rows[rows["instruction_id"].isin(considered)].reset_index(drop=True)
    if rows.empty:
        table, changed = _with_gold(annotations, rows, [], rejected)
        return Adjudication(rule, (), (), table, changed, 0, tuple(sorted(rejected)))
    rows["destination"] = destinations(rows, maps).to_numpy()
    rows["reaches"] = rows["goal"].notna().to_numpy() & (rows["destination"].to_numpy() == rows["goal"].to_numpy())
    is_adj = (rows["annotator"] == adjudicator).to_numpy()

    # the distinct segmentations of each instruction's voters, most votes first (ties: by name)
    votes = (
        rows[~is_adj]
        .groupby(["instruction_id", "key"], sort=True)
        .agg(n=("annotator", "size"), first=("annotator", "min"), reaches=("reaches", "first"))
        .reset_index()
        .sort_values(["instruction_id", "n", "first"], ascending=[True, False, True])
    )
    per = rows.drop_duplicates("instruction_id").set_index("instruction_id")[["goal"]].sort_index()
    ids = per.index
    best = votes.drop_duplicates("instruction_id").set_index("instruction_id").reindex(ids)
    kinds = votes.groupby("instruction_id").size().reindex(ids, fill_value=0).to_numpy()
    total = n_voters.reindex(ids, fill_value=0).to_numpy()
    split = (
        pd.Series(join_groups(kinds, pa.array(votes["n"].astype(str).tolist(), pa.string()), " vs "), index=ids)
        if len(votes)
        else pd.Series("", index=ids)
    )
    adj = rows[is_adj].drop_duplicates("instruction_id").set_index("instruction_id")["reaches"]
    has_adj = ids.isin(adj.index)
    adj_ok = adj.reindex(ids, fill_value=False).to_numpy(dtype=bool)
    n = best["n"].fillna(0).to_numpy(dtype=np.int64)
    agreed = kinds == 1 if rule == "unanimous" else n * 2 > total
    goal_none = per["goal"].isna().to_numpy()
    best_reaches = best["reaches"].fillna(False).to_numpy(dtype=bool)

    why = "no majority" if rule == "majority" else "not unanimous"
    reason = np.full(len(ids), "", dtype=object)
    rest = ~has_adj
    reason[has_adj & ~adj_ok] = "the adjudicator's annotation does not reach the goal"
    disagree = rest & ~agreed
    reason[disagree] = [f"annotators disagree ({why}: {x})" for x in split.to_numpy()[disagree]]
    reason[rest & agreed & goal_none] = "the instruction has no goal yet (pick it on the map)"
    reason[rest & agreed & ~goal_none & ~best_reaches] = "the agreed annotation does not reach the goal"

    decisions = [
        Decision(iid, adjudicator, "adjudicator", 1, int(t))
        for iid, t in zip(ids[has_adj & adj_ok], total[has_adj & adj_ok])
    ]
    won = rest & agreed & ~goal_none & best_reaches
    decisions += [
        Decision(iid, str(first), "unanimous" if v == t else "majority", int(v), int(t))
        for iid, first, v, t in zip(ids[won], best["first"].to_numpy()[won], n[won], total[won])
    ]
    decisions.sort(key=lambda d: d.instruction_id)
    queued = reason != ""
    disagreements = _queue(
        rows[rows["instruction_id"].isin(set(ids[queued]))], dict(zip(ids[queued], reason[queued])), rule
    )
    table, changed = _with_gold(annotations, rows, decisions, considered | rejected)
    return Adjudication(
        rule, tuple(decisions), tuple(disagreements), table, changed, len(considered), tuple(sorted(rejected))
    )


def _rejected_by(annotations: pa.Table, adjudicator: str) -> set[str]:
    """Instructions whose adjudicator row has status `rejected`."""
    import pyarrow.compute as pc

    mask = pc.and_(
        pc.equal(annotations.column("annotator"), adjudicator), pc.equal(annotations.column("status"), REJECTED)
    )
    return set(annotations.filter(mask).column("instruction_id").to_pylist())


def _queue(rows: pd.DataFrame, reasons: dict[str, str], rule: str) -> list[Disagreement]:
    """Queue entries (one pass over the rows, sorted by instruction, segmentation and annotator)."""
    out: list[Disagreement] = []
    rows = rows.sort_values(["instruction_id", "key", "annotator"])
    current: str | None = None
    candidates: dict[str, dict[str, Any]] = {}
    goal: Any = None

    def close() -> None:
        if current is None:
            return
        cands = sorted(candidates.values(), key=lambda c: (-len(c["annotators"]), c["annotators"]))
        line = {
            "v": QUEUE_VERSION,
            "id": current,
            "reason": reasons[current],
            "rule": rule,
            "goal": goal,
            "candidates": cands,
        }
        out.append(Disagreement(current, reasons[current], line))

    cols = ["instruction_id", "key", "annotator", "frames", "destination", "reaches", "goal"]
    for iid, key, who, frames, dest, reaches, g in zip(*(rows[c].to_numpy() for c in cols)):
        if iid != current:
            close()
            current, candidates, goal = iid, {}, g
        cand = candidates.get(key)
        if cand is None:
            candidates[key] = cand = {
                "annotators": [],
                "segments": [[int(s), int(e), f] for s, e, f in (p.split(":") for p in key.split())],
                "frames": frames,
                "destination": dest,
                "reaches_goal": bool(reaches),
            }
        cand["annotators"].append(who)
    close()
    return out


def _with_gold(
    annotations: pa.Table, rows: pd.DataFrame, decisions: list[Decision], considered: set[str]
) -> tuple[pa.Table, int]:
    """The annotations table with gold set on each decided row and cleared on every other row of
    a considered instruction (rows of other instructions keep their flag)."""
    gold = annotations.column("gold").to_numpy(zero_copy_only=False).astype(bool)
    iids = np.asarray(annotations.column("instruction_id").to_numpy(zero_copy_only=False), dtype=object)
    who = np.asarray(annotations.column("annotator").to_numpy(zero_copy_only=False), dtype=object)
    new = gold.copy()
    new[pd.Series(iids).isin(considered).to_numpy()] = False
    if decisions:
        chosen = [(d.instruction_id, d.annotator) for d in decisions]
        status = np.asarray(annotations.column("status").to_numpy(zero_copy_only=False), dtype=object)
        hit = pd.MultiIndex.from_arrays([iids, who]).isin(chosen) & (status == "done")
        new[hit] = True
    index = annotations.schema.get_field_index("gold")
    table = annotations.set_column(index, annotations.schema.field(index), pa.array(new, pa.bool_()))
    return table, int((new != gold).sum())


def adjudicate_workspace(
    workspace: str | os.PathLike[str],
    *,
    rule: str = "unanimous",
    adjudicator: str = ADJUDICATOR,
    queue: str | os.PathLike[str] | None = None,
    dry_run: bool = False,
) -> tuple[Adjudication, Path]:
    """Compact the workspace's journals, adjudicate, write the gold flags and the queue (atomically,
    under the compaction lock). `dry_run` writes nothing."""
    ws = Path(workspace)
    if not (ws / "instructions.parquet").is_file():
        raise WayframeError(f"{ws}: not a workspace (no instructions.parquet)")
    if not dry_run:
        from wayframe.corpus.destinations import refuse_version_folder

        refuse_version_folder(ws, "write gold flags into it")
    if (ws / "journals").is_dir() and not dry_run:
        compact(ws)
    queue_path = Path(queue) if queue else ws / QUEUE
    ann_path = ws / "annotations.parquet"
    if not ann_path.exists():
        raise WayframeError(f"{ws}: has no annotations.parquet (nothing annotated yet)")
    maps = folder_maps(ws)
    with compact_lock(ws):
        instructions = read_table(ws / "instructions.parquet", "instructions")
        annotations = read_table(ann_path, "annotations")
        result = adjudicate(instructions, annotations, maps, rule=rule, adjudicator=adjudicator)
        if not dry_run:
            if queue is None:
                queue_path.parent.mkdir(exist_ok=True)  # WORKSPACE/queues; a --queue folder must exist
            lines = "".join(json.dumps(d.queue_line, ensure_ascii=False) + "\n" for d in result.disagreements)
            files = {queue_path: lines.encode("utf-8")}
            if result.changed:
                files[ann_path] = table_to_bytes(result.annotations, "annotations", str(ann_path))
            # Both staged before either is replaced: a bad queue path leaves the gold flags untouched.
            atomic_write_files(files)
    return result, queue_path


def read_queue(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The queue's entries (for the UI): each has at least `id`, `reason` and `candidates`."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise WayframeError(f"{p}: no such adjudication queue (write it with `wayframe dataset adjudicate`)") from None
    except (OSError, UnicodeDecodeError) as err:
        raise WayframeError(f"{p}: cannot read the adjudication queue ({err})") from None
    out = []
    for number, line in enumerate(text.splitlines(), 1):
        if not line.strip():
            continue
        try:
            entry = json.loads(line)
        except json.JSONDecodeError as err:
            raise WayframeError(f"{p} line {number}: not JSON ({err.msg})") from None
        if not isinstance(entry, dict) or entry.get("v") != QUEUE_VERSION or "id" not in entry:
            raise WayframeError(f"{p} line {number}: not an adjudication queue entry (v {QUEUE_VERSION} with an id)")
        out.append(entry)
    return out
