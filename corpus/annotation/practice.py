"""Practice against existing gold: an annotator segments instructions that already have a gold
annotation, without seeing it (or any suggestion), and is scored on each and in total.

Practice annotations are kept apart from real ones: they go to `WORKSPACE/practice/<annotator>.jsonl`,
a journal that compaction, adjudication and agreement never read (they read `journals/`), so a
practice annotation can never become gold or count as anyone's work.

Per instruction (done ones; skipped and flagged count as not attempted):
- exact: the same segments as the gold (boundaries and frames);
- frames: the same frame sequence (boundaries may differ);
- same room: the frames, followed on the map from the start pose, end where the gold's do.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from wayframe.corpus.annotation.workspace import check_annotator, read_journal, view_of
from wayframe.schema.segments import Segment

PRACTICE = "practice"


def practice_path(folder: str | os.PathLike[str], annotator: str) -> Path:
    """The annotator's practice journal (beside, never inside, `journals/`)."""
    return Path(folder) / PRACTICE / f"{check_annotator(annotator)}.jsonl"


@dataclass(frozen=True, slots=True)
class PracticeScore:
    """One practised instruction against its gold."""

    instruction: str
    exact: bool
    frames: bool
    same_room: bool
    yours: str  # the practised frames, e.g. "GHR1 EDL2"
    gold: str

    def describe(self) -> str:
        def mark(ok: bool) -> str:
            return "✓" if ok else "✗"

        text = f"{self.instruction}: segments {mark(self.exact)} frames {mark(self.frames)} room {mark(self.same_room)}"
        return text if self.exact else f"{text} (gold: {self.gold}; yours: {self.yours or '-'})"


@dataclass(frozen=True)
class PracticeReport:
    """Every practised instruction's score, in the order practised, and the totals."""

    scores: tuple[PracticeScore, ...]
    available: int  # instructions with gold to practise on

    @property
    def n(self) -> int:
        return len(self.scores)

    def total(self, what: str) -> int:
        return sum(1 for s in self.scores if getattr(s, what))

    def summary(self) -> str:
        if not self.scores:
            return f"no practice yet ({self.available} instructions with gold to practise on)"
        parts = [f"{label} {self.total(k)}/{self.n} ({100 * self.total(k) / self.n:.0f}%)" for k, label in _TOTALS]
        return f"practice: {self.n} of {self.available} instructions; " + ", ".join(parts)


_TOTALS = (("exact", "exact segments"), ("frames", "same frames"), ("same_room", "same room"))


def score(instruction: Any, gold: tuple[Segment, ...], segments: tuple[Segment, ...], sim: Any) -> PracticeScore:
    """Score `segments` against the gold segments of `instruction` on its map's simulator."""
    mine = tuple(s.frame for s in sorted(segments))
    theirs = tuple(s.frame for s in sorted(gold))
    reached = sim.follow(instruction.start, list(mine)).destination if mine else None
    target = sim.follow(instruction.start, list(theirs)).destination
    return PracticeScore(
        instruction.id,
        tuple(sorted(segments)) == tuple(sorted(gold)),
        mine == theirs,
        reached is not None and reached == target,
        " ".join(map(str, mine)),
        " ".join(map(str, theirs)),
    )


def gold_segments(dataset: Any) -> dict[str, tuple[Segment, ...]]:
    """Instruction id -> its gold segments, for every instruction that has gold."""
    return {a.instruction_id: a.segments for a in dataset.annotations if a.gold}


def practice_report(folder: str | os.PathLike[str], annotator: str, dataset: Any = None) -> PracticeReport:
    """The annotator's practice so far, scored (`dataset`: the workspace's, loaded when not given)."""
    from wayframe.corpus.datasets.dataset import load_dataset
    from wayframe.corpus.world.simulator import Simulator

    ds = dataset if dataset is not None else load_dataset(folder)
    gold = gold_segments(ds)
    path = practice_path(folder, annotator)
    view = view_of(read_journal(path), str(path))
    sims: dict[str, Any] = {}
    by_id = {i.id: i for i in ds.instructions}
    scores = []
    for iid, rec in sorted(view.records.items(), key=lambda kv: kv[1].time):
        if rec.status != "done" or iid not in gold:
            continue
        inst = by_id[iid]
        if inst.map_id not in sims:
            sims[inst.map_id] = Simulator(ds.maps[inst.map_id])
        scores.append(score(inst, gold[iid], rec.segments, sims[inst.map_id]))
    return PracticeReport(tuple(scores), len(gold))
