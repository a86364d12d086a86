"""crf, crf-backend, perceptron and perceptron-backend, as systems, against brute force on random
small maps: random weights, random words (up to 6 tokens), a random floor from `segment_helpers`.

Unlike `test_linear_chain.py` (the decoders on raw arrays and random pose tables), this goes
through `predict` (features, emissions, the label mask, the simulator's pose graph), and the
brute force decides feasibility with `Simulator.follow` itself, not with the pose table.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from tests.helpers.segments import LEXICON, START, random_floor
from wayframe.corpus.world.simulator import Simulator
from wayframe.model.decode.chain import N_TAGS, ChainScorer, frames_to_mask, ids_to_tags
from wayframe.model.features.tokens import Vocabulary, token_features
from wayframe.model.systems.chain_perceptron import ChainPerceptron, weight_dim
from wayframe.model.systems.crf import CRFModel
from wayframe.model.systems.perceptron import PerceptronState
from wayframe.schema.frames import VALID_FRAMES
from wayframe.schema.segments import bio_to_segments

VOCAB = Vocabulary.fit([token_features(list(LEXICON))])


def _brute(scorer: ChainScorer, words: list[str], sim: Simulator, backend: bool):
    """Every well-formed tag sequence over the allowed tags (feasible on the map if `backend`),
    scored from the weights directly: (score, segments) best first."""
    indptr, indices = VOCAB.encode(token_features(words))
    emit = np.array([scorer.state[indices[indptr[i] : indptr[i + 1]]].sum(axis=0) for i in range(len(words))])
    allowed = np.flatnonzero(scorer.labels)
    feasible: dict[tuple, bool] = {}
    out = []
    for seq in itertools.product(allowed, repeat=len(words)):
        tags = ids_to_tags(tuple(int(t) for t in seq))
        if any(t.startswith("I-") and (p == "O" or p[2:] != t[2:]) for p, t in zip(["O", *tags], tags)):
            continue
        segments = tuple(bio_to_segments(tags))
        frames = tuple(s.frame for s in segments)
        if backend:
            if frames not in feasible:
                feasible[frames] = sim.follow(START, frames).failed_at is None
            if not feasible[frames]:
                continue
        score = scorer.start[seq[0]] + sum(emit[i, t] for i, t in enumerate(seq))
        score += sum(scorer.trans[a, b] for a, b in zip(seq, seq[1:]))
        out.append((float(score), segments))
    out.sort(key=lambda x: -x[0])
    return [x for x in out if x[1]] or out  # an answer has an action when any analysis has one


def _case(seed: int):
    rng = np.random.default_rng(300 + seed)
    sim = Simulator(random_floor(rng))
    n = int(rng.integers(1, 7))
    # a few frames, some of them feasible from the start, so that the map matters
    feasible = sorted(f.index for f in sim.successors(START))
    chosen = set(rng.choice(feasible, size=min(len(feasible), 2), replace=False).tolist()) if feasible else set()
    chosen |= set(rng.choice(len(VALID_FRAMES), size=3 if n <= 4 else 1, replace=False).tolist())
    labels = frames_to_mask(chosen)
    state = rng.normal(size=(len(VOCAB), N_TAGS))
    trans = rng.normal(size=(N_TAGS, N_TAGS))
    start = rng.normal(size=N_TAGS)
    words = list(rng.choice(LEXICON, size=n))
    return sim, ChainScorer(VOCAB, state, trans, start, labels), words, int(rng.integers(1, 6))


def _system(kind: str, scorer: ChainScorer, backend: bool):
    if kind == "crf":
        return CRFModel(scorer, backend)
    w = np.concatenate([scorer.state.ravel(), scorer.trans.ravel(), scorer.start])
    assert w.size == weight_dim(len(VOCAB))
    st = PerceptronState(w, np.zeros_like(w), 0)  # c = 0: the averaged weights are w itself
    return ChainPerceptron(VOCAB, st, scorer.labels, backend)


@pytest.mark.parametrize("backend", [False, True])
@pytest.mark.parametrize("kind", ["crf", "perceptron"])
@pytest.mark.parametrize("seed", range(10))
def test_system_kbest_equals_brute_force(seed: int, kind: str, backend: bool) -> None:
    sim, scorer, words, k = _case(seed)
    model = _system(kind, scorer, backend)
    assert model.system == kind + ("-backend" if backend else "")
    truth = _brute(scorer, words, sim, backend)
    got = model.predict(words, START, sim, k)
    assert len(got) == min(k, len(truth))
    np.testing.assert_allclose([a.score for a in got], [s for s, _ in truth[: len(got)]], atol=1e-9)
    assert len({a.segments for a in got}) == len(got), "k-best analyses are distinct"
    scores = dict((segs, s) for s, segs in truth)
    for a in got:
        assert a.segments in scores and abs(scores[a.segments] - a.score) < 1e-9
        if backend:
            assert sim.follow(START, a.frames).failed_at is None
