"""Practice mode (`wayframe annotate WS --practice`): the annotation UI on the instructions that have
gold, with the gold hidden (the workspace's dataset is given to the UI without annotations) and no
model, writing to the practice journal (`corpus.annotation.practice`), and scoring each finished
instruction against its gold as it is saved.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from wayframe.corpus.annotation.practice import PracticeScore, gold_segments, practice_path, practice_report, score
from wayframe.corpus.annotation.workspace import Journal, Record, Workspace, check_annotator, default_annotator
from wayframe.schema.errors import WayframeError
from wayframe.schema.segments import Segment


class PracticeWorkspace(Workspace):
    """A workspace whose journal is the practice journal and whose dataset hides the gold; each
    done annotation is scored against the hidden gold and handed to `on_scored`."""

    def __init__(
        self,
        folder: Path,
        annotator: str,
        dataset: Any,
        journal: Journal,
        gold: dict[str, tuple[Segment, ...]],
        full: Any,
    ) -> None:
        super().__init__(folder, annotator, dataset, journal)
        self.gold = gold
        self.full = full  # the dataset with its gold, for scoring only
        self.on_scored: Callable[[PracticeScore], None] | None = None
        self.last_score: PracticeScore | None = None

    def save_annotation(self, instruction_id: str, segments: tuple[Segment, ...], **kwargs: Any) -> Record:
        record = super().save_annotation(instruction_id, segments, **kwargs)
        if record.status == "done" and instruction_id in self.gold:
            inst = next(i for i in self.instructions if i.id == instruction_id)
            self.last_score = score(inst, self.gold[instruction_id], record.segments, self.simulator(inst.map_id))
            if self.on_scored is not None:
                self.on_scored(self.last_score)
        return record

    def report(self) -> Any:
        return practice_report(self.folder, self.annotator, self.full)

    def compact(self) -> Any:
        """Practice never reaches the annotations table: nothing to compact."""
        return None

    def practice_ids(self) -> list[str]:
        """The instructions to practise on: those with gold, in workspace order."""
        return [i.id for i in self.instructions if i.id in self.gold]


def open_practice(folder: str | os.PathLike[str], annotator: str | None = None) -> PracticeWorkspace:
    """Open `folder` for practice by `annotator` (the login name by default)."""
    from wayframe.corpus.annotation.workspace import is_workspace
    from wayframe.corpus.datasets.dataset import Dataset, load_dataset

    ws = Path(folder)
    if not is_workspace(ws):
        raise WayframeError(f"{ws}: not a workspace (no instructions.parquet); practice needs one with gold")
    name = check_annotator(annotator or default_annotator())
    full = load_dataset(ws)
    gold = gold_segments(full)
    if not gold:
        raise WayframeError(f"{ws}: no instruction has a gold annotation to practise against")
    hidden = Dataset(full.instructions, (), full.maps)  # the UI never sees the gold
    journal = Journal(practice_path(ws, name))
    return PracticeWorkspace(ws, name, hidden, journal, gold, full)
