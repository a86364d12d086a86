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
