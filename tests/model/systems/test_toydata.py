"""The toy floor and template instructions of tests/helpers/toydata.py are what the model tests need."""

from __future__ import annotations

from tests.helpers.toydata import START, toy_examples, toy_map
from wayframe.corpus.world.simulator import Simulator


def test_toy_examples_are_follow_able_and_deterministic() -> None:
    sim = Simulator(toy_map())
    examples = toy_examples(40, seed=3)
    assert examples == toy_examples(40, seed=3)
    for ex in examples:
        result = sim.follow(ex.instruction.start, ex.frames)
        assert result.reaches(ex.instruction.goal), ex.instruction.text
    assert len({ex.frames for ex in examples}) > 10


def test_toy_map_pose_graph_is_nontrivial() -> None:
    pg = Simulator(toy_map()).pose_graph(START)
    assert len(pg.poses) > 10 and (pg.succ[0] >= 0).sum() >= 8
