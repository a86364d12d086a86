"""One answer of a segmenter: the segments it found and the score the model gave them."""

from __future__ import annotations

from dataclasses import dataclass

from wayframe.schema.frames import Frame
from wayframe.schema.segments import Segment, segments_to_bio


@dataclass(frozen=True, slots=True)
class Analysis:
    """Segments (sorted, non-overlapping) and their model score; k-best lists hold several."""

    segments: tuple[Segment, ...]
    score: float

    @property
    def frames(self) -> tuple[Frame, ...]:
        """The frame sequence the back end follows."""
        return tuple(s.frame for s in self.segments)

    def tags(self, n_tokens: int) -> list[str]:
        """IOB2 tags over `n_tokens` tokens."""
        return segments_to_bio(self.segments, n_tokens)


def with_actions(found: list[Analysis], k: int) -> list[Analysis]:
    """The first `k` of `found` (best first) without the all-O analysis, unless it is the only one.

    A route instruction says at least one action, and an empty frame sequence never reaches a goal
    (start poses are on hallway nodes, goals elsewhere), so the decoders answer the best analysis
    with a segment: when the empty one is among their k best they ask for one more and drop it
    (there is at most one)."""
    kept = [a for a in found if a.segments]
    return (kept or found)[:k]
