"""The linear-chain perceptron systems: training, map-aware training, online learning."""

from __future__ import annotations

import numpy as np
import pytest

from tests.helpers.toydata import START, toy_examples, toy_map
from wayframe.corpus.world.simulator import Simulator
from wayframe.model.decode.chain import emissions, path_score, tags_to_ids
from wayframe.model.features.tokens import token_features
from wayframe.model.systems.chain_perceptron import ChainPerceptron, chain_phi, split_weights, weight_dim
from wayframe.schema.frames import Frame
from wayframe.schema.segments import Segment, segments_to_bio

MAPS = {"toy": toy_map()}


def test_phi_dot_w_is_the_path_score() -> None:
    rng = np.random.default_rng(0)
    model = ChainPerceptron.train(toy_examples(20), MAPS, epochs=1)
    f = len(model.vocabulary)
    w = rng.normal(size=weight_dim(f))
    state, trans, start = split_weights(w, f)
    for ex in toy_examples(5, seed=4):
        y = tags_to_ids(segments_to_bio(ex.segments, len(ex.words)))
        encoded = model.vocabulary.encode(token_features(ex.words))
        idx, vals = chain_phi(encoded, y, f)
        emit = emissions(state, *encoded)
        assert float(w[idx] @ vals) == pytest.approx(path_score(emit, trans, start, y), abs=1e-9)


def test_training_is_deterministic_and_learns() -> None:
    train, test = toy_examples(80, seed=0), toy_examples(40, seed=1)
    a = ChainPerceptron.train(train, MAPS, seed=3)
    b = ChainPerceptron.train(train, MAPS, seed=3)
    np.testing.assert_array_equal(a.state.averaged(), b.state.averaged())
    sim = Simulator(toy_map())
    right = sum(a.predict(ex.words, START, sim)[0].segments == ex.segments for ex in test)
    assert right >= 30


def test_backend_system_trains_with_the_map_and_predicts_only_feasible_frames() -> None:
    train, test = toy_examples(80, seed=0), toy_examples(40, seed=2)
    model = ChainPerceptron.train(train, MAPS, seed=0, backend=True)
    assert model.system == "perceptron-backend"
    sim = Simulator(toy_map())
    right = 0
    for ex in test:
        answers = model.predict(ex.words, START, sim, k=5)
        assert len({a.segments for a in answers}) == len(answers)
        for a in answers:
            assert sim.follow(START, a.frames).ok
        right += answers[0].segments == ex.segments
    assert right >= 32


def _margin(model: ChainPerceptron, tokens, gold, sim) -> float:
    """Averaged-weight score of the gold tags minus the best other analysis."""
    best = [a for a in model.predict(tokens, START, sim, k=2) if a.segments != gold][0]
    scorer = model._scorer(model.state.averaged())
    emit = emissions(scorer.state, *scorer.encode(tokens))
    y = tags_to_ids(segments_to_bio(gold, len(tokens)))
    return path_score(emit, scorer.trans, scorer.start, y) - best.score


def _raw_prediction(model: ChainPerceptron, tokens) -> tuple[int, ...]:
    from wayframe.model.systems.chain_perceptron import _Item

    return model._decode_raw(model.state.w, _Item(model.vocabulary.encode(token_features(tokens)), (), None))


def test_learn_updates_towards_an_accepted_annotation() -> None:
    model = ChainPerceptron.train(toy_examples(40, seed=0), MAPS, seed=0)
    sim = Simulator(toy_map())
    tokens = "please enter the third office on the left".split()
    gold = (Segment(1, 8, Frame.parse("EDL3")),)
    y = tags_to_ids(segments_to_bio(gold, len(tokens)))
    before = _margin(model, tokens, gold, sim)
    assert _raw_prediction(model, tokens) != y
    c0 = model.state.c
    changed = [model.learn(tokens, START, sim, gold) for _ in range(10)]
    assert changed[0] is True and model.state.c == c0 + 10
    assert _raw_prediction(model, tokens) == y
    assert changed[-1] is False  # once the current weights get it right, a step changes nothing
    assert _margin(model, tokens, gold, sim) > before


def test_learn_can_add_a_frame_unseen_in_training() -> None:
    examples = [ex for ex in toy_examples(60, seed=0) if "GHSZ" not in map(str, ex.frames)]
    model = ChainPerceptron.train(examples, MAPS, seed=0)
    assert not model.labels[1 + 2 * Frame.parse("GHSZ").index]
    sim = Simulator(toy_map())
    tokens = "walk to the end of the hall".split()
    gold = (Segment(0, 7, Frame.parse("GHSZ")),)
    for _ in range(10):
        model.learn(tokens, START, sim, gold)
    assert model.labels[1 + 2 * Frame.parse("GHSZ").index]
    assert _raw_prediction(model, tokens) == tags_to_ids(segments_to_bio(gold, 7))
