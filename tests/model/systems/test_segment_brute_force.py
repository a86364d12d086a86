"""semimarkov, fs and fs-backend against brute force: random weights, random words (fs-backend: up to
6 tokens), random small maps.

Every structure is enumerated (O tokens and action segments up to the length cap, all 18 frames;
for fs-backend only frame sequences feasible on the map from the start pose) and scored by the
model's own feature vector, w . phi(x, y). The decoder must find the same best and k-best scores.
"""

from __future__ import annotations

import numpy as np
import pytest

from tests.helpers.segments import LEXICON, START, enumerate_analyses, random_floor, random_model
from wayframe.corpus.world.simulator import Simulator
from wayframe.model.systems.frame_segment import FrameSegmentModel
from wayframe.model.systems.semimarkov import SemiMarkovModel


def check(model, words, sim, succ, k):
    x = model.encode(words)
    w = model.state.w
    analyses = list(enumerate_analyses(len(words), model.max_len, succ))
    analyses = [a for a in analyses if a] or analyses  # an answer has an action when any analysis has one
    truth = sorted((model.score(w, x, segs) for segs in analyses), reverse=True)
    model._averaged = w  # predict with the raw random weights
    got = model.predict(words, START, sim, k)
    assert len(got) == min(k, len(truth))
    np.testing.assert_allclose([a.score for a in got], truth[: len(got)], atol=1e-8)
    assert len({a.segments for a in got}) == len(got)
    for a in got:
        assert abs(model.score(w, x, a.segments) - a.score) < 1e-8
        if succ is not None:
            assert sim.follow(START, a.frames).failed_at is None


@pytest.mark.parametrize("cls", [SemiMarkovModel, FrameSegmentModel])
@pytest.mark.parametrize("seed", range(6))
def test_without_map(cls, seed):
    rng = np.random.default_rng(seed)
    model = random_model(cls, rng, max_len=int(rng.integers(1, 4)))
    words = list(rng.choice(LEXICON, size=int(rng.integers(0, 4))))
    check(model, words, None, None, int(rng.integers(1, 6)))


@pytest.mark.parametrize("seed", range(16))
def test_fs_backend(seed):
    rng = np.random.default_rng(100 + seed)
    sim = Simulator(random_floor(rng))
    succ = sim.pose_graph(START).succ
    model = random_model(FrameSegmentModel, rng, backend=True, max_len=int(rng.integers(1, 5)))
    words = list(rng.choice(LEXICON, size=int(rng.integers(1, 7))))
    check(model, words, sim, succ, int(rng.integers(1, 6)))


def test_fs_backend_differs_from_fs_when_the_best_is_infeasible():
    rng = np.random.default_rng(5)
    for _ in range(20):
        sim = Simulator(random_floor(rng))
        fs = random_model(FrameSegmentModel, rng, max_len=4)
        words = list(rng.choice(LEXICON, size=4))
        fs._averaged = fs.state.w
        free = fs.predict(words, START, sim, 1)[0]
        if sim.follow(START, free.frames).failed_at is not None:
            fs.backend = True
            mapped = fs.predict(words, START, sim, 1)[0]
            assert mapped.score < free.score and sim.follow(START, mapped.frames).failed_at is None
            return
    pytest.fail("no random case where the map-free best is infeasible")
