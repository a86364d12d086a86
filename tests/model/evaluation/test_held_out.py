"""Held-out evaluation (`model.evaluation.held_out`, `wayframe.evaluate_held_out`), the building
partition run end to end, and frame-sequence accuracy against a brute definition."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pyarrow as pa
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import wayframe
from tests.helpers.toydata import toy_dataset, two_building_dataset
from wayframe.corpus.datasets.dataset import Dataset
from wayframe.model.evaluation.held_out import HELD_OUT, combined
from wayframe.model.evaluation.metrics import frame_sequence_correct
from wayframe.model.evaluation.runs import EvalResult, read_results, segments_of
from wayframe.model.reports.evaluation_report import score as report_score
from wayframe.schema.errors import WayframeError
from wayframe.schema.frames import VALID_FRAMES
from wayframe.schema.segments import Segment
from wayframe.scoring import scores_of

FRAMES = st.sampled_from(VALID_FRAMES[:4])


@st.composite
def analyses(draw: st.DrawFn) -> tuple[Segment, ...]:
    """Non-overlapping segments over up to 12 tokens, in any stored order."""
    cuts = sorted(draw(st.sets(st.integers(0, 12), max_size=8)))
    spans = [(a, b) for a, b in zip(cuts, cuts[1:], strict=False) if draw(st.booleans())]
    segments = [Segment(a, b, draw(FRAMES)) for a, b in spans]
    return tuple(draw(st.permutations(segments)))


def brute_frames(segments: tuple[Segment, ...]) -> list[str]:
    """The frames met walking the tokens left to right, one per segment start."""
    return [str(s.frame) for t in range(13) for s in segments if s.start == t]


@settings(max_examples=300, deadline=None)
@given(analyses(), analyses(), st.booleans())
def test_frame_sequence_accuracy_matches_a_brute_definition(gold, pred, swap_only_boundaries) -> None:
    if swap_only_boundaries and gold:  # the same frames in order with other boundaries still count
        pred = tuple(
            Segment(s.start, s.end + (1 if k == len(gold) - 1 else 0), s.frame) for k, s in enumerate(sorted(gold))
        )
    expected = brute_frames(gold) == brute_frames(pred)
    assert frame_sequence_correct(gold, pred) is expected
    assert scores_of([(gold, pred, False)]).frames_exact == int(expected)
    row = {
        "gold_segments": [{"start": s.start, "end": s.end, "frame": str(s.frame)} for s in gold],
        "pred_segments": [{"start": s.start, "end": s.end, "frame": str(s.frame)} for s in pred],
        "success": False,
        "fold": 0,
        "decode_seconds": 0.0,
    }
    assert report_score("held-out", "x", [row]).frames_exact == int(expected)


@pytest.fixture(scope="module")
def train() -> Dataset:
    return toy_dataset(60)


@pytest.fixture(scope="module")
def test() -> Dataset:
    return toy_dataset(30, seed=7)


@pytest.fixture(scope="module")
def held(train, test):
    return wayframe.evaluate_held_out(["heuristic", "perceptron"], train, test, epochs=2, source="toy-train")


def test_held_out_rows_one_per_system_and_test_instruction(held, test) -> None:
    rows = held.results.to_pylist()
    assert Counter((r["system"], r["instruction_id"]) for r in rows) == Counter(
        (s, e.instruction.id) for s in ("heuristic", "perceptron") for e in test.examples()
    )
    assert {(r["partition"], r["fold"], r["n_train"]) for r in rows} == {(HELD_OUT, 0, 60)}
    info = held.info
    assert info.partitions == (HELD_OUT,) and info.dataset == "toy-train" and info.test_dataset == "dataset"
    assert info.test_dataset_hash == test.content_hash() and info.test_dataset_size == 30


def test_held_out_equals_training_once_and_scoring(held, train, test) -> None:
    for system in ("heuristic", "perceptron"):
        params = {"epochs": 2} if system == "perceptron" else {}
        direct = wayframe.score(wayframe.train(system, train, **params), test)
        mine = held.scores(system)
        assert (mine.reached, mine.frames_exact, mine.exact, mine.overlap) == (
            direct.reached,
            direct.frames_exact,
            direct.exact,
            direct.overlap,
        )
    summary = held.summary().to_pylist()
    assert [r["system"] for r in summary] == ["heuristic", "perceptron"]
    assert summary[1]["frame_sequence_accuracy"] == held.scores("perceptron").frame_sequence_accuracy


def test_a_saved_model_is_scored_as_it_is(train, test, tmp_path) -> None:
    model = wayframe.train("perceptron", train, epochs=2, source="toy-train")
    path = model.save(tmp_path / "m.npz")
    loaded = wayframe.load_model(path)
    run = wayframe.evaluate_held_out(loaded, test=test, model_file=str(path))
    direct = wayframe.score(model, test)
    got = run.scores("perceptron")
    assert (got.reached, got.frames_exact, got.exact) == (direct.reached, direct.frames_exact, direct.exact)
    assert run.info.model_file == str(path) and run.info.dataset == "toy-train" and run.info.dataset_size == 60
    assert {r["n_train"] for r in run.results.to_pylist()} == {60}
    back = read_results(run.write(tmp_path / "run"))
    assert back.info == run.info and back.table.equals(run.results)
    with pytest.raises(WayframeError, match="scored as it is"):
        wayframe.evaluate_held_out(loaded, train, test)


def test_held_out_needs_a_test_set_and_gold(train) -> None:
    with pytest.raises(WayframeError, match="no test dataset"):
        wayframe.evaluate_held_out(["heuristic"], train)
    empty = Dataset(train.instructions, (), train.maps)
    with pytest.raises(WayframeError, match="the test dataset has no gold annotations"):
        wayframe.evaluate_held_out(["heuristic"], train, empty)


def test_training_on_two_datasets_records_every_part(test) -> None:
    a, b = toy_dataset(20), two_building_dataset(20)
    b_only = Dataset(
        tuple(i for i in b.instructions if i.map_id == "toy2"),
        tuple(a2 for a2 in b.annotations if a2.instruction_id.startswith("b2-")),
        {"toy2": b.maps["toy2"]},
    )
    run = wayframe.evaluate_held_out(["heuristic"], [a, b_only], test)
    assert [(p["hash"], p["size"]) for p in run.info.dataset_parts] == [
        (a.content_hash(), 20),
        (b_only.content_hash(), 20),
    ]
    assert {r["n_train"] for r in run.results.to_pylist()} == {40}
    with pytest.raises(WayframeError, match="instruction id 'toy000' and 19 more also in dataset 1"):
        wayframe.evaluate_held_out(["heuristic"], [a, a], test)


def test_building_partition_trains_on_one_map_and_tests_on_the_other() -> None:
    both = two_building_dataset(30)
    cv = wayframe.cross_validate(["perceptron"], both, partitions=["building"], folds=2, epochs=2)
    rows = cv.results.to_pylist()
    assert {(r["map_id"], r["fold"], r["n_train"]) for r in rows} == {("toy", 0, 30), ("toy2", 1, 30)}
    toy2 = Dataset(
        tuple(i for i in both.instructions if i.map_id == "toy2"),
        tuple(a for a in both.annotations if a.instruction_id.startswith("b2-")),
        {"toy2": both.maps["toy2"]},
    )
    toy = Dataset(
        tuple(i for i in both.instructions if i.map_id == "toy"),
        tuple(a for a in both.annotations if not a.instruction_id.startswith("b2-")),
        {"toy": both.maps["toy"]},
    )
    held = wayframe.evaluate_held_out(["perceptron"], toy2, toy, epochs=2)
    fold0 = [r for r in rows if r["fold"] == 0]
    assert [r["success"] for r in fold0] == [r["success"] for r in held.results.to_pylist()]
    assert [segments_of(r["pred_segments"]) for r in fold0] == [
        segments_of(r["pred_segments"]) for r in held.results.to_pylist()
    ]
    with pytest.raises(
        WayframeError, match=r"one fold per map, and the dataset has 2 maps \(toy, toy2\); use --folds 2"
    ):
        wayframe.cross_validate(["heuristic"], both, partitions=["building"], folds=4)


def test_cross_validation_and_held_out_combine_side_by_side(train, test) -> None:
    cv = wayframe.cross_validate(["heuristic"], train, partitions=["mixed"], folds=2)
    held = wayframe.evaluate_held_out(["heuristic"], train, test)
    both = combined(
        EvalResult(cv.results, cv.learning, cv.info, cv.maps),
        EvalResult(held.results, held.learning, held.info, held.maps),
    )
    assert both.info.partitions == ("mixed", HELD_OUT) and both.info.folds == 2
    assert both.results.num_rows == 60 + 30
    assert pa.compute.value_counts(both.results["partition"]).to_pylist() == [
        {"values": "mixed", "counts": 60},
        {"values": HELD_OUT, "counts": 30},
    ]
    other = wayframe.evaluate_held_out(["heuristic"], test, train)
    with pytest.raises(WayframeError, match="trained on different data"):
        combined(
            EvalResult(cv.results, cv.learning, cv.info, cv.maps),
            EvalResult(other.results, other.learning, other.info, other.maps),
        )
    assert np.isclose(
        held.scores("heuristic").follow_through, wayframe.score(wayframe.train("heuristic", train), test).follow_through
    )
