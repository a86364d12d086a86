"""Segments and IOB2 tags (SPEC §1): `B-EDL2 I-EDL2 O` <-> `Segment(0, 2, EDL2)`."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from wayframe.schema.errors import BIOError, FrameError
from wayframe.schema.frames import VALID_FRAMES, Frame

OUTSIDE = "O"
TAGS: tuple[str, ...] = (OUTSIDE,) + tuple(f"{p}-{f}" for f in VALID_FRAMES for p in ("B", "I"))
"""All 37 IOB2 tags in a fixed order: O, B-/I- for each valid frame."""


@dataclass(frozen=True, slots=True, order=True)
class Segment:
    """Tokens `start .. end-1` (end exclusive) describe one action `frame`."""

    start: int
    end: int
    frame: Frame

    def __post_init__(self) -> None:
        if not (0 <= self.start < self.end):
            raise ValueError(f"segment [{self.start}, {self.end}) is empty or negative")

    def __len__(self) -> int:
        return self.end - self.start

    def overlaps(self, other: Segment) -> bool:
        return self.start < other.end and other.start < self.end


def bio_to_segments(tags: Sequence[str], where: str = "") -> list[Segment]:
    """Maximal runs `B-X I-X ... I-X` become segments. An `I-X` that does not continue `B-X`/`I-X`
    is a data error (BIOError naming the token), never silently repaired."""
    prefix = f"{where}: " if where else ""
    segments: list[Segment] = []
    start: int | None = None
    current: Frame | None = None
    for i, tag in enumerate(tags):
        if tag == OUTSIDE:
            if current is not None:
                segments.append(Segment(start, i, current))  # type: ignore[arg-type]
            start, current = None, None
            continue
        kind, _, label = tag.partition("-")
        try:
            frame = Frame.parse(label) if kind in ("B", "I") and label == label.strip() else None
        except FrameError as err:
            raise BIOError(f"{prefix}token {i}: tag {tag!r}: {err}") from None
        if frame is None or str(frame) != label:  # tags are exact: B-edl2 is not repaired into B-EDL2
            raise BIOError(f"{prefix}token {i}: tag {tag!r} is not O, B-<frame> or I-<frame>")
        if kind == "B":
            if current is not None:
                segments.append(Segment(start, i, current))  # type: ignore[arg-type]
            start, current = i, frame
        elif current != frame:
            after = (
                "O" if current is None else f"an {current} segment" if current.action == "E" else f"a {current} segment"
            )
            raise BIOError(f"{prefix}token {i}: {tag} follows {after}, not B-{frame} or I-{frame}")
    if current is not None:
        segments.append(Segment(start, len(tags), current))  # type: ignore[arg-type]
    return segments


def segments_to_bio(segments: Iterable[Segment], n_tokens: int) -> list[str]:
    """Segments (non-overlapping, inside `0..n_tokens`) -> IOB2 tags; O outside every segment."""
    tags = [OUTSIDE] * n_tokens
    for seg in sorted(segments):
        if seg.end > n_tokens:
            raise BIOError(f"segment [{seg.start}, {seg.end}) {seg.frame} ends past the {n_tokens} tokens")
        if any(t != OUTSIDE for t in tags[seg.start : seg.end]):
            raise BIOError(f"segment [{seg.start}, {seg.end}) {seg.frame} overlaps another segment")
        tags[seg.start] = f"B-{seg.frame}"
        for i in range(seg.start + 1, seg.end):
            tags[i] = f"I-{seg.frame}"
    return tags


def frames_of(segments: Iterable[Segment]) -> tuple[Frame, ...]:
    """The frame sequence, in text order, that the back end follows."""
    return tuple(s.frame for s in sorted(segments))
