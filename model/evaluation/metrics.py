"""Evaluation measures (SPEC §5): exact match, overlap match, per-frame P/R/F1, follow-through.

Counts are kept per instruction and pooled (summed) before dividing, as conlleval does: figures
over a corpus are micro-averages, never means of per-instruction ratios. A ratio with a zero
denominator is 0 (conlleval's and seqeval's convention), so an empty prediction has precision 0.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

from wayframe.schema.frames import Frame
from wayframe.schema.segments import Segment

if TYPE_CHECKING:
    from wayframe.corpus.world.simulator import Simulator
    from wayframe.schema.pose import Pose


def _ratio(a: int, b: int) -> float:
    return a / b if b else 0.0


@dataclass(frozen=True, slots=True)
class Counts:
    """Pooled chunk counts. Exact match: `pred_hit == gold_hit` (a correct chunk counts for both).
    Overlap match: they differ (a predicted chunk may hit several gold ones and vice versa)."""

    pred_hit: int = 0
    n_pred: int = 0
    gold_hit: int = 0
    n_gold: int = 0

    def __add__(self, other: Counts) -> Counts:
        return Counts(
            self.pred_hit + other.pred_hit,
            self.n_pred + other.n_pred,
            self.gold_hit + other.gold_hit,
            self.n_gold + other.n_gold,
        )

    @property
    def precision(self) -> float:
        return _ratio(self.pred_hit, self.n_pred)

    @property
    def recall(self) -> float:
        return _ratio(self.gold_hit, self.n_gold)

    @property
    def f1(self) -> float:
        p, r = self.precision, self.recall
        return 2 * p * r / (p + r) if p + r else 0.0


def total(counts: Iterable[Counts]) -> Counts:
    """The pooled sum of several counts."""
    out = Counts()
    for c in counts:
        out = out + c
    return out


def exact_counts(gold: Sequence[Segment], pred: Sequence[Segment]) -> Counts:
    """conlleval semantics: a predicted chunk is correct when a gold chunk has the same start, end
    and frame. Segments never overlap within one analysis, so this is a set intersection."""
    hit = len(set(gold) & set(pred))
    return Counts(hit, len(pred), hit, len(gold))


def _overlapping(seg: Segment, others: Sequence[Segment]) -> bool:
    return any(o.frame == seg.frame and seg.overlaps(o) for o in others)


def overlap_counts(gold: Sequence[Segment], pred: Sequence[Segment]) -> Counts:
    """SPEC §5 overlap match: a predicted segment counts for precision when it shares a token with
    a gold segment of the same frame; a gold segment counts for recall when it shares a token with
    a predicted segment of the same frame."""
    return Counts(
        sum(_overlapping(p, gold) for p in pred), len(pred), sum(_overlapping(g, pred) for g in gold), len(gold)
    )


def per_frame_counts(gold: Sequence[Segment], pred: Sequence[Segment]) -> dict[Frame, Counts]:
    """Exact-match counts split by frame (a chunk belongs to its own frame's row, as conlleval's
    per-type lines): only frames that occur in gold or prediction appear."""
    hits = set(gold) & set(pred)
    out: dict[Frame, Counts] = {}
    for frame in {s.frame for s in (*gold, *pred)}:
        h = sum(s.frame == frame for s in hits)
        out[frame] = Counts(h, sum(s.frame == frame for s in pred), h, sum(s.frame == frame for s in gold))
    return out


def pooled_per_frame(pairs: Iterable[tuple[Sequence[Segment], Sequence[Segment]]]) -> dict[Frame, Counts]:
    """Per-frame exact-match counts pooled over many (gold, predicted) pairs."""
    out: dict[Frame, Counts] = {}
    for gold, pred in pairs:
        for frame, c in per_frame_counts(gold, pred).items():
            out[frame] = out.get(frame, Counts()) + c
    return out


@dataclass(frozen=True, slots=True)
class FollowOutcome:
    """Predicted frames followed from the start pose: where they end and whether that is the goal."""

    success: bool
    destination: str | None
    failed_at: int | None


def follow_through(sim: Simulator, start: Pose, frames: Sequence[Frame], goal: str | None) -> FollowOutcome:
    """SPEC §5 follow-through: the frames, followed from `start`, end at `goal` (never when goal is None)."""
    result = sim.follow(start, tuple(frames))
    return FollowOutcome(goal is not None and result.reaches(goal), result.destination, result.failed_at)


def frame_sequence_correct(gold: Sequence[Segment], pred: Sequence[Segment]) -> bool:
    """Frame-sequence accuracy's test for one instruction: the predicted frames, in text order, equal
    the gold frames in text order (boundaries may differ; an extra, missing or swapped frame fails)."""
    return [s.frame for s in sorted(gold)] == [s.frame for s in sorted(pred)]
