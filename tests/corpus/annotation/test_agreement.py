"""Agreement measures on hand-made annotations, checked against hand counts, sklearn and Fleiss' formula."""

from __future__ import annotations

from datetime import UTC, datetime

import numpy as np
import pytest
from sklearn.metrics import cohen_kappa_score

from tests.helpers.datasets import make_dataset
from wayframe.corpus.annotation.agreement import _ranges, agreement, fleiss_kappa
from wayframe.corpus.datasets.dataset import Annotation, Instruction, annotations_to_table, instructions_to_table
from wayframe.corpus.datasets.tokenizer import tokenize
from wayframe.corpus.world.floor import default_map
from wayframe.corpus.world.simulator import Simulator
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose
from wayframe.schema.segments import TAGS, Segment, segments_to_bio

T = datetime(2026, 12, 1, tzinfo=UTC)


def inst(iid: str, n: int) -> Instruction:
    text = " ".join(f"w{k}" for k in range(n))
    return Instruction(iid, text, tokenize(text), "g", "r", "default", Pose("J2", 0), None, "A")


def ann(iid: str, who: str, *segs: tuple[int, int, str], status: str = "done") -> Annotation:
    return Annotation(iid, who, tuple(Segment(s, e, Frame.parse(f)) for s, e, f in segs), T, False, status)


INSTRUCTIONS = [inst("i1", 6), inst("i2", 4), inst("i3", 5)]
ANNOTATIONS = [
    ann("i1", "al", (0, 2, "GHR1"), (3, 6, "EDL2")),
    ann("i1", "bo", (0, 2, "GHR1"), (2, 6, "EDL1")),
    ann("i2", "al", (0, 4, "EDSZ")),
    ann("i2", "bo", (0, 4, "EDSZ")),
    ann("i3", "al", (0, 5, "GHL1")),  # bo did not finish i3:
    ann("i3", "bo", (0, 5, "GHL1"), status="skipped"),  # not compared
]


def report(annotations: list[Annotation] = ANNOTATIONS, instructions: list[Instruction] = INSTRUCTIONS, maps=None):
    return agreement(instructions_to_table(instructions), annotations_to_table(annotations), maps)


def test_pair_figures_by_hand() -> None:
    r = report()
    assert r.multi_annotated == 2 and r.annotators == ("al", "bo")
    (p,) = r.pairs
    assert (p.instructions, p.identical, p.segments_a, p.segments_b) == (2, 1, 3, 3)
    assert p.exact_matches == 2 and p.exact_f1 == pytest.approx(2 / 3)
    # overlap: EDL2 vs EDL1 have different frames, so 2 of 3 on each side
    assert (p.overlap_hits_a, p.overlap_hits_b) == (2, 2) and p.overlap_f1 == pytest.approx(2 / 3)
    tags_a = segments_to_bio(ANNOTATIONS[0].segments, 6) + segments_to_bio(ANNOTATIONS[2].segments, 4)
    tags_b = segments_to_bio(ANNOTATIONS[1].segments, 6) + segments_to_bio(ANNOTATIONS[3].segments, 4)
    assert p.tokens == 10 and p.kappa == pytest.approx(cohen_kappa_score(tags_a, tags_b))
    assert r.overall.exact_f1 == p.exact_f1 and r.fleiss is None
    assert r.counts == {"al": 3, "bo": 2}


def test_overlap_counts_partial_matches_of_the_same_frame() -> None:
    anns = [ann("i1", "al", (0, 3, "GHR1"), (3, 6, "EDL2")), ann("i1", "bo", (1, 2, "GHR1"), (2, 5, "EDL2"))]
    (p,) = report(anns).pairs
    assert p.exact_matches == 0 and p.exact_f1 == 0
    assert p.overlap_f1 == 1.0


def test_frame_confusion_pairs_each_segment_with_its_largest_overlap() -> None:
    anns = [
        ann("i1", "al", (0, 2, "GHR1"), (3, 6, "EDL2")),
        ann("i1", "bo", (0, 1, "GHL1"), (1, 4, "GHR1"), (4, 6, "EDL1")),
        ann("i2", "al", (0, 2, "EDSZ")),
        ann("i2", "bo", (2, 4, "EDSZ")),
    ]
    conf = report(anns).confusion
    assert conf.loc["GHR1", "GHR1"] == 1  # [0:2] overlaps GHL1[0:1] and GHR1[1:4] by 1: a tie goes to the same frame
    assert conf.loc["EDL2", "EDL1"] == 1  # [3:6] overlaps GHR1[1:4] by 1 and EDL1[4:6] by 2
    assert conf.loc["EDSZ", "-"] == 1 and conf.loc["-", "EDSZ"] == 1
    assert conf.loc["GHR1", "GHL1"] == 0 and conf.to_numpy().sum() == 4  # GHL1[0:1] overlaps a segment: not lone


def test_fleiss_formula_on_the_textbook_example() -> None:
    counts = np.array(
        [
            [0, 0, 0, 0, 14],
            [0, 2, 6, 4, 2],
            [0, 0, 3, 5, 6],
            [0, 3, 9, 2, 0],
            [2, 2, 8, 1, 1],
            [7, 7, 0, 0, 0],
            [3, 2, 6, 3, 0],
            [2, 5, 3, 2, 2],
            [6, 5, 2, 1, 0],
            [0, 2, 2, 3, 7],
        ]
    )
    assert fleiss_kappa(counts) == pytest.approx(0.20993, abs=1e-5)
    assert fleiss_kappa(np.array([[3, 0], [0, 3]])) == 1.0


def test_fleiss_over_tokens_with_three_annotators_matches_the_dense_formula() -> None:
    anns = [
        ann("i1", "al", (0, 2, "GHR1"), (3, 6, "EDL2")),
        ann("i1", "bo", (0, 2, "GHR1"), (2, 6, "EDL1")),
        ann("i1", "cy", (0, 3, "GHR1")),
        ann("i2", "al", (0, 4, "EDSZ")),
        ann("i2", "bo", (1, 4, "EDSZ")),
    ]
    r = report(anns)
    assert r.fleiss_instructions == 2 and len(r.pairs) == 3
    rows = []
    for iid, n in (("i1", 6), ("i2", 4)):
        tags = [segments_to_bio(a.segments, n) for a in anns if a.instruction_id == iid]
        for t in range(n):
            rows.append([sum(tag[t] == label for tag in tags) for label in TAGS])
    assert r.fleiss == pytest.approx(fleiss_kappa(np.array(rows)))


def test_destination_agreement_follows_each_annotation_on_the_map() -> None:
    ds = make_dataset(30, ("alice", "bob"), disagree=0.6, seed=5)
    r = agreement(ds.instructions_table(), ds.annotations_table(), ds.maps)
    (p,) = r.pairs
    sim = Simulator(default_map())
    same = reach = 0
    for i in ds.instructions:
        a, b = ds.annotation(i.id, "alice"), ds.annotation(i.id, "bob")
        da, db = sim.follow(i.start, a.frames).destination, sim.follow(i.start, b.frames).destination
        same += da == db
        reach += da == i.goal and db == i.goal
    assert (p.same_destination, p.both_reach_goal, p.with_goal) == (same, reach, 30)
    assert 0 < same < 30  # the perturbations change some destinations, not all


def test_ranges() -> None:
    assert _ranges(np.array([5, 0, 9]), np.array([2, 0, 3])).tolist() == [5, 6, 9, 10, 11]
    assert _ranges(np.array([]), np.array([])).tolist() == []


def test_nothing_to_compare() -> None:
    r = report([ann("i1", "al", (0, 2, "GHR1"))])
    assert r.overall is None and r.pairs == () and r.multi_annotated == 0
