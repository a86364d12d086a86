"""Per-annotator progress of a workspace, read from the journals (the source of truth, so it is
current while annotators work): done, in progress (a draft newer than any decision), skipped,
flagged, rejected, done today, and seconds per done instruction. For `wayframe dataset progress`
and the UI's progress screen.
"""

from __future__ import annotations

import os
import statistics
from collections.abc import Iterable
from dataclasses import dataclass
from datetime import date
from pathlib import Path

from wayframe.corpus.annotation.workspace import REJECTED, JournalView, read_journals
from wayframe.schema.errors import WayframeError

COLUMNS = ("done", "in progress", "skipped", "flagged", "rejected")


@dataclass(frozen=True, slots=True)
class AnnotatorProgress:
    annotator: str
    done: int
    in_progress: int
    skipped: int
    flagged: int
    rejected: int
    today: int  # done on the given day (local time)
    mean_seconds: float | None  # per done instruction
    median_seconds: float | None

    def counts(self) -> tuple[int, ...]:
        """The figures in `COLUMNS` order."""
        return (self.done, self.in_progress, self.skipped, self.flagged, self.rejected)


def of_view(name: str, view: JournalView, today: date) -> AnnotatorProgress:
    """One annotator's figures from their journal's view."""
    by_status: dict[str, int] = {}
    for r in view.records.values():
        by_status[r.status] = by_status.get(r.status, 0) + 1
    done = [r for r in view.records.values() if r.status == "done"]
    secs = [r.seconds for r in done]
    return AnnotatorProgress(
        name,
        by_status.get("done", 0),
        len(view.drafts),
        by_status.get("skipped", 0),
        by_status.get("flagged", 0),
        by_status.get(REJECTED, 0),
        sum(1 for r in done if r.time.astimezone().date() == today),
        statistics.fmean(secs) if secs else None,
        statistics.median(secs) if secs else None,
    )


def workspace_progress(folder: str | os.PathLike[str], *, today: date | None = None) -> tuple[AnnotatorProgress, ...]:
    """Every annotator with a journal in the workspace, by name."""
    ws = Path(folder)
    if not (ws / "instructions.parquet").is_file():
        raise WayframeError(f"{ws}: not a workspace (no instructions.parquet)")
    day = today or date.today()
    return tuple(of_view(name, view, day) for name, view in sorted(read_journals(ws).items()))


def format_progress(rows: Iterable[AnnotatorProgress], total: int) -> str:
    """The progress table: one line per annotator, figures out of `total` instructions."""
    rows = list(rows)
    if not rows:
        return "no annotator has a journal yet"
    width = max(9, *(len(r.annotator) for r in rows))
    head = (
        f"{'annotator':<{width}} "
        + " ".join(f"{c:>11}" for c in COLUMNS)
        + f" {'today':>6} {'s/instr':>8} {'median s':>8}"
    )
    lines = [head]
    for r in rows:
        mean = f"{r.mean_seconds:8.1f}" if r.mean_seconds is not None else f"{'-':>8}"
        median = f"{r.median_seconds:8.1f}" if r.median_seconds is not None else f"{'-':>8}"
        lines.append(
            f"{r.annotator:<{width}} " + " ".join(f"{n:>11}" for n in r.counts()) + f" {r.today:>6} {mean} {median}"
        )
    lines.append(f"({total} instructions in the workspace)")
    return "\n".join(lines)
