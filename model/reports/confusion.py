"""Frame confusion of predicted against gold segments, over a run's result rows: the matrix that both
the evaluation report and the error report show.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from wayframe.schema.frames import VALID_FRAMES
from wayframe.schema.segments import Segment

NONE = "none"
"""The confusion label for 'no segment there'."""


def result_segments(row: Mapping[str, Any], column: str) -> tuple[Segment, ...]:
    """The segments stored in a result row's column (`gold_segments`, `pred_segments`)."""
    from wayframe.model.evaluation.runs import segments_of

    return segments_of(row[column])


def confusion(rows: Sequence[Mapping[str, Any]]) -> tuple[np.ndarray, list[str]]:
    """Gold (rows) x predicted (columns) frame counts over overlapping segment pairs, with a `none`
    row for predicted segments overlapping no gold one and a `none` column for missed gold ones.
    Labels: the frames that occur, in VALID_FRAMES order, then `none`."""
    pairs: list[tuple[str, str]] = []
    for r in rows:
        gold, pred = result_segments(r, "gold_segments"), result_segments(r, "pred_segments")
        for g in gold:
            hits = [p for p in pred if g.overlaps(p)]
            pairs += [(str(g.frame), str(p.frame)) for p in hits] or [(str(g.frame), NONE)]
        pairs += [(NONE, str(p.frame)) for p in pred if not any(p.overlaps(g) for g in gold)]
    seen = {x for pair in pairs for x in pair}
    labels = [str(f) for f in VALID_FRAMES if str(f) in seen] + [NONE]
    index = {lab: i for i, lab in enumerate(labels)}
    matrix = np.zeros((len(labels), len(labels)), dtype=np.int64)
    for gold_frame, pred_frame in pairs:
        matrix[index[gold_frame], index[pred_frame]] += 1
    return matrix, labels
