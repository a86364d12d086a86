"""Measures on hand-made cases, and exact match against seqeval (strict IOB2) on real outputs."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from seqeval.metrics import f1_score, precision_score, recall_score
from seqeval.scheme import IOB2

from tests.helpers.datasets import corpus_slice, seg
from tests.helpers.runs import small_run
from wayframe.corpus.world.simulator import Simulator
from wayframe.model.evaluation.metrics import (
    Counts,
    exact_counts,
    follow_through,
    overlap_counts,
    per_frame_counts,
    pooled_per_frame,
    total,
)
from wayframe.model.evaluation.runs import segments_of
from wayframe.schema.frames import VALID_FRAMES, Frame
from wayframe.schema.segments import Segment, segments_to_bio

F = Frame.parse


def test_exact_match_needs_both_boundaries_and_the_frame():
    gold = [seg(0, 4, "EDL2"), seg(5, 9, "GHR1")]
    assert exact_counts(gold, gold) == Counts(2, 2, 2, 2)
    c = exact_counts(gold, [seg(0, 4, "EDL2"), seg(5, 8, "GHR1")])  # right boundary off by one
    assert (c.precision, c.recall) == (0.5, 0.5)
    c = exact_counts(gold, [seg(0, 4, "EDL1"), seg(5, 9, "GHR1"), seg(10, 11, "EDSZ")])  # wrong frame + extra
    assert c == Counts(1, 3, 1, 2)
    assert c.f1 == pytest.approx(2 * (1 / 3) * 0.5 / (1 / 3 + 0.5))


def test_overlap_match_counts_precision_and_recall_separately():
    gold = [seg(0, 4, "EDL2"), seg(5, 9, "EDL2")]
    merged = [seg(2, 7, "EDL2")]  # one predicted segment touching both gold ones
    c = overlap_counts(gold, merged)
    assert c == Counts(1, 1, 2, 2)
    assert (c.precision, c.recall, c.f1) == (1.0, 1.0, 1.0)
    assert exact_counts(gold, merged).f1 == 0.0
    # the same overlap with another frame counts for nothing
    assert overlap_counts(gold, [seg(2, 7, "EDR2")]) == Counts(0, 1, 0, 2)
    # adjacent is not overlapping (end is exclusive)
    assert overlap_counts([seg(0, 4, "GHL1")], [seg(4, 6, "GHL1")]) == Counts(0, 1, 0, 1)
    # a split gold segment: both halves count for precision, the gold once for recall
    assert overlap_counts([seg(0, 6, "GHL1")], [seg(0, 2, "GHL1"), seg(3, 6, "GHL1")]) == Counts(2, 2, 1, 1)


def test_empty_prediction_scores_zero_not_an_error():
    gold = [seg(0, 3, "GHLZ")]
    for counts in (exact_counts(gold, []), overlap_counts(gold, [])):
        assert (counts.precision, counts.recall, counts.f1) == (0.0, 0.0, 0.0)
    assert exact_counts([], []) == Counts(0, 0, 0, 0) and Counts().f1 == 0.0
    # pooled with a perfect instruction, the empty one still costs recall only
    pooled = total([exact_counts(gold, []), exact_counts(gold, gold)])
    assert (pooled.precision, pooled.recall) == (1.0, 0.5)


def test_per_frame_counts_split_by_frame_and_pool():
    gold = [seg(0, 3, "GHL1"), seg(4, 8, "EDR2")]
    pred = [seg(0, 3, "GHL1"), seg(4, 8, "EDR1")]
    per = per_frame_counts(gold, pred)
    assert per == {F("GHL1"): Counts(1, 1, 1, 1), F("EDR2"): Counts(0, 0, 0, 1), F("EDR1"): Counts(0, 1, 0, 0)}
    pooled = pooled_per_frame([(gold, pred), (gold, gold)])
    assert pooled[F("EDR2")] == Counts(1, 1, 1, 2)
    assert total(pooled.values()) == exact_counts(gold, pred) + exact_counts(gold, gold)


def test_follow_through_on_the_bundled_map():
    ds = corpus_slice()
    ex = ds.examples()[0]
    sim = Simulator(ds.map_for(ex.instruction))
    ok = follow_through(sim, ex.instruction.start, ex.frames, ex.instruction.goal)
    assert ok.success and ok.destination == ex.instruction.goal and ok.failed_at is None
    nothing = follow_through(sim, ex.instruction.start, (), ex.instruction.goal)
    assert not nothing.success and nothing.destination == ex.instruction.start.node
    assert not follow_through(sim, ex.instruction.start, ex.frames, None).success
    # GHSZ then EDSZ ten times cannot all be feasible from a room
    bad = follow_through(sim, ex.instruction.start, ex.frames + (F("GHL1"),), ex.instruction.goal)
    assert not bad.success


def _tags(rows, column):
    return [segments_to_bio(segments_of(r[column]), len(r["tokens"])) for r in rows]


def test_exact_match_equals_seqeval_strict_iob2_on_real_outputs():
    table = small_run().results
    for system in ("heuristic", "perceptron", "fs-backend"):
        rows = [r for r in table.to_pylist() if r["system"] == system and r["partition"] == "mixed"]
        ours = total(exact_counts(segments_of(r["gold_segments"]), segments_of(r["pred_segments"])) for r in rows)
        y_true, y_pred = _tags(rows, "gold_segments"), _tags(rows, "pred_segments")
        kw = dict(mode="strict", scheme=IOB2, zero_division=0)
        assert ours.precision == pytest.approx(precision_score(y_true, y_pred, **kw), abs=1e-12)
        assert ours.recall == pytest.approx(recall_score(y_true, y_pred, **kw), abs=1e-12)
        assert ours.f1 == pytest.approx(f1_score(y_true, y_pred, **kw), abs=1e-12)
        assert 0 < ours.n_pred and 0 < ours.n_gold


@st.composite
def segmentations(draw, n: int):
    out, i = [], 0
    while i < n:
        if draw(st.booleans()):
            j = draw(st.integers(i + 1, n))
            out.append(Segment(i, j, draw(st.sampled_from(VALID_FRAMES[:4]))))
            i = j
        else:
            i += 1
    return out


@settings(max_examples=150, deadline=None)
@given(st.data())
def test_exact_match_equals_seqeval_on_random_segmentations(data):
    docs = []
    for _ in range(data.draw(st.integers(1, 4))):
        n = data.draw(st.integers(1, 9))
        docs.append((n, data.draw(segmentations(n)), data.draw(segmentations(n))))
    ours = total(exact_counts(g, p) for _, g, p in docs)
    y_true = [segments_to_bio(g, n) for n, g, _ in docs]
    y_pred = [segments_to_bio(p, n) for n, _, p in docs]
    kw = dict(mode="strict", scheme=IOB2, zero_division=0)
    assert ours.precision == pytest.approx(precision_score(y_true, y_pred, **kw), abs=1e-12)
    assert ours.recall == pytest.approx(recall_score(y_true, y_pred, **kw), abs=1e-12)
