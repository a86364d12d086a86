"""Partitions: each instruction tested exactly once, no giver in two folds, one fold per start area."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest

from tests.helpers.toydata import two_building_dataset
from wayframe.corpus.datasets.dataset import load_dataset
from wayframe.model.evaluation.partitions import PAPER_PARTITIONS, assign_folds, grouped_folds, mixed_folds
from wayframe.schema.errors import WayframeError


@pytest.fixture(scope="module")
def examples():
    return load_dataset().examples()


@pytest.mark.parametrize("kind", PAPER_PARTITIONS)
def test_every_instruction_in_exactly_one_fold_and_deterministic(examples, kind):
    folds = assign_folds(examples, kind, 4, seed=0)
    assert folds.shape == (len(examples),) and set(folds.tolist()) == {0, 1, 2, 3}
    assert np.array_equal(folds, assign_folds(examples, kind, 4, seed=0))


def test_mixed_is_balanced_and_seeded(examples):
    folds = assign_folds(examples, "mixed", 4, seed=0)
    sizes = Counter(folds.tolist())
    assert max(sizes.values()) - min(sizes.values()) <= 1
    assert not np.array_equal(folds, assign_folds(examples, "mixed", 4, seed=1))
    assert sorted(Counter(mixed_folds(10, 3, 5).tolist()).values()) == [3, 3, 4]


def test_no_giver_in_two_folds(examples):
    folds = assign_folds(examples, "giver", 4, seed=0)
    by_giver: dict[str, set[int]] = {}
    for ex, f in zip(examples, folds):
        by_giver.setdefault(ex.instruction.giver, set()).add(int(f))
    assert len(by_giver) >= 4 and all(len(s) == 1 for s in by_giver.values())
    sizes = Counter(folds.tolist())
    assert max(sizes.values()) < 1.5 * min(sizes.values())  # greedy balancing keeps folds comparable


def test_one_fold_per_start_area(examples):
    folds = assign_folds(examples, "start", 4, seed=0)
    areas = {ex.instruction.area for ex in examples}
    assert len(areas) == 4
    area_of_fold: dict[int, set[str]] = {}
    for ex, f in zip(examples, folds):
        area_of_fold.setdefault(int(f), set()).add(ex.instruction.area)
    assert sorted(len(a) for a in area_of_fold.values()) == [1, 1, 1, 1]
    assert set().union(*area_of_fold.values()) == areas


def test_grouped_folds_balance_by_hand():
    keys = ["a"] * 5 + ["b"] * 3 + ["c"] * 2 + ["d"] * 2
    folds = grouped_folds(keys, 2)
    # largest first into the lightest fold: a(5)->0, b(3)->1, c(2)->1 (3<5), d(2): 5 vs 5, lower index -> 0
    fold_of = dict(zip(keys, folds.tolist()))
    assert fold_of == {"a": 0, "b": 1, "c": 1, "d": 0}
    assert Counter(folds.tolist()) == {0: 7, 1: 5}


def test_errors_name_the_problem(examples):
    with pytest.raises(WayframeError, match="only 4 distinct"):
        assign_folds(examples, "start", 5)
    with pytest.raises(WayframeError, match="unknown"):
        assign_folds(examples, "route", 4)
    with pytest.raises(WayframeError, match="at least 2"):
        mixed_folds(10, 1)
    with pytest.raises(WayframeError, match="cannot fill"):
        mixed_folds(3, 4)


def test_building_partition_is_one_fold_per_map() -> None:
    examples = two_building_dataset(12).examples()
    folds = assign_folds(examples, "building", 2)
    assert {(e.instruction.map_id, int(f)) for e, f in zip(examples, folds, strict=True)} == {("toy", 0), ("toy2", 1)}
    with pytest.raises(WayframeError, match=r"^building partition: one fold per map, .* use --folds 2$"):
        assign_folds(examples, "building", 3)
    one_map = [e for e in examples if e.instruction.map_id == "toy"]
    with pytest.raises(WayframeError, match=r"^building partition: the dataset has one map \(toy\); it needs"):
        assign_folds(one_map, "building", 2)
