"""Adjudication: decide the gold annotation of each instruction that several annotators finished.

Per instruction with two or more finished (`done`) annotations:
- an annotation by the adjudicator (annotator `adjudicator` unless told otherwise) wins: that is
  how a disagreement from the queue is resolved in the annotation UI;
- otherwise the annotators vote: `unanimous` needs every annotation identical, `majority` needs
  one segmentation chosen by more than half of them;
- the winner must be follow-able (its frames reach the goal); then it becomes gold (the first of
  its annotators by name) and every other annotation of the instruction stops being gold.
Everything else goes to the adjudication queue, and loses any gold it had (an undecided
instruction is not training data). Instructions annotated once are left as they are.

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

from schema.errors import WayframeError

RULES = ("unanimous", "majority")
ADJUDICATOR = "adjudicator"
QUEUE = Path("queues") / "adjudication.jsonl"
QUEUE_VERSION = 1


@dataclass(frozen=True, slots=True)
class Decision:
    instruction_id: str
    annotator: str          # whose annotation is now gold
    how: str                # "unanimous", "majority" or "adjudicator"
    votes: int              # annotators behind the chosen segmentation
    of: int                 # annotators of the instruction (the adjudicator not counted)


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
    annotations: pa.Table        # the annotations table with the gold flags decided
    changed: int                 # rows whose gold flag changed
    considered: int              # instructions with two or more finished annotations


def adjudicate(instructions: pa.Table, annotations: pa.Table, maps: Mapping[str, Any], *,
               rule: str = "unanimous", adjudicator: str = ADJUDICATOR) -> Adjudication:
    """Decide gold for every instruction finished by two or more annotators (see the module doc)."""
    from corpus.agreement import annotation_rows, destinations

    if rule not in RULES:
        raise WayframeError(f"adjudication rule {rule!r}: choose one of {', '.join(RULES)}")
    rows, _ = annotation_rows(instructions, annotations)
    rows = rows[rows["n_tokens"].notna()]
    voters = rows[rows["annotator"] != adjudicator]
    n_voters = voters.groupby("instruction_id")["annotator"].size()
    adjudicated = set(rows.loc[rows["annotator"] == adjudicator, "instruction_id"])
    considered = set(n_voters.index[n_voters.to_numpy() >= 2]) | adjudicated
    rows = rows[rows["instruction_id"].isin(considered)].reset_index(drop=True)
    if rows.empty:
        return Adjudication(rule, (), (), annotations, 0, 0)
    rows["destination"] = destinations(rows, maps).to_numpy()
    rows["reaches"] = [g is not None and d == g for d, g in zip(rows["destination"], rows["goal"])]

    # candidate segmentations per instruction: annotators sharing a key
    votes = (rows[rows["annotator"] != adjudicator].groupby(["instruction_id", "key"], sort=True)
             .agg(n=("annotator", "size"), first=("annotator", "min"), reaches=("reaches", "first"))
             .reset_index())
    top = votes.sort_values(["instruction_id", "n", "first"], ascending=[True, False, True])
    best = top.drop_duplicates("instruction_id").set_index("instruction_id")
    kinds = votes.groupby("instruction_id").size()
    by_id = {iid: g for iid, g in rows.groupby("instruction_id", sort=True)}

    decisions: list[Decision] = []
    disagreements: list[Disagreement] = []
    for iid in sorted(considered):
        group = by_id[iid]
        total = int(n_voters.get(iid, 0))
        adj = group[group["annotator"] == adjudicator]
        if len(adj):
            if bool(adj["reaches"].iat[0]):
                decisions.append(Decision(iid, adjudicator, "adjudicator", 1, total))
            else:
                disagreements.append(_queued(iid, group, rule, "the adjudicator's annotation does not reach the goal"))
            continue
        b = best.loc[iid]
        n = int(b["n"])
        agreed = kinds[iid] == 1 if rule == "unanimous" else n * 2 > total
        if not agreed:
            split = " vs ".join(str(x) for x in sorted(votes.loc[votes["instruction_id"] == iid, "n"], reverse=True))
            why = "no majority" if rule == "majority" else "not unanimous"
            disagreements.append(_queued(iid, group, rule, f"annotators disagree ({why}: {split})"))
        elif group["goal"].iat[0] is None:
            disagreements.append(_queued(iid, group, rule, "the instruction has no goal yet (pick it on the map)"))
        elif not bool(b["reaches"]):
            disagreements.append(_queued(iid, group, rule, "the agreed annotation does not reach the goal"))
        else:
            decisions.append(Decision(iid, str(b["first"]), "unanimous" if n == total else "majority", n, total))

    table, changed = _with_gold(annotations, rows, decisions, considered)
    return Adjudication(rule, tuple(decisions), tuple(disagreements), table, changed, len(considered))


def _queued(iid: str, group: pd.DataFrame, rule: str, reason: str) -> Disagreement:
    candidates = []
    for key, g in group.groupby("key", sort=False):
        candidates.append({
            "annotators": sorted(g["annotator"]),
            "segments": [[int(s), int(e), f] for s, e, f in (p.split(":") for p in key.split())] if key else [],
            "frames": g["frames"].iat[0],
            "destination": g["destination"].iat[0],
            "reaches_goal": bool(g["reaches"].iat[0]),
        })
    candidates.sort(key=lambda c: (-len(c["annotators"]), c["annotators"]))
    line = {"v": QUEUE_VERSION, "id": iid, "reason": reason, "rule": rule, "goal": group["goal"].iat[0],
            "candidates": candidates}
    return Disagreement(iid, reason, line)


def _with_gold(annotations: pa.Table, rows: pd.DataFrame, decisions: list[Decision],
               considered: set[str]) -> tuple[pa.Table, int]:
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


def adjudicate_workspace(workspace: str | os.PathLike[str], *, rule: str = "unanimous",
                         adjudicator: str = ADJUDICATOR, queue: str | os.PathLike[str] | None = None,
                         dry_run: bool = False) -> tuple[Adjudication, Path]:
    """Compact the workspace's journals, adjudicate, write the gold flags and the queue (atomically,
    under the compaction lock). `dry_run` writes nothing."""
    from corpus.agreement import folder_maps
    from corpus.store import atomic_write_text, read_table, write_table
    from corpus.workspace import _compact_lock, compact

    ws = Path(workspace)
    if not (ws / "instructions.parquet").is_file():
        raise WayframeError(f"{ws}: not a workspace (no instructions.parquet)")
    if (ws / "journals").is_dir() and not dry_run:
        compact(ws)
    queue_path = Path(queue) if queue else ws / QUEUE
    ann_path = ws / "annotations.parquet"
    if not ann_path.exists():
        raise WayframeError(f"{ws}: has no annotations.parquet (nothing annotated yet)")
    maps = folder_maps(ws)
    with _compact_lock(ws):
        instructions = read_table(ws / "instructions.parquet", "instructions")
        annotations = read_table(ann_path, "annotations")
        result = adjudicate(instructions, annotations, maps, rule=rule, adjudicator=adjudicator)
        if not dry_run:
            if result.changed:
                write_table(result.annotations, ann_path, "annotations")
            queue_path.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_text(queue_path, "".join(json.dumps(d.queue_line, ensure_ascii=False) + "\n"
                                                  for d in result.disagreements))
    return result, queue_path


def read_queue(path: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The queue's entries (for the UI): each has at least `id`, `reason` and `candidates`."""
    p = Path(path)
    out = []
    for number, line in enumerate(p.read_text(encoding="utf-8").splitlines(), 1):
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
