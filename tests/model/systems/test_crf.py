"""CRF: weights read out of CRFsuite decode exactly like CRFsuite's own tagger."""

from __future__ import annotations

import numpy as np
import pycrfsuite
import pytest

from tests.helpers.toydata import START, toy_examples, toy_map
from wayframe.corpus.datasets.dataset import load_dataset
from wayframe.corpus.world.simulator import Simulator
from wayframe.model.decode.chain import decode, ids_to_tags
from wayframe.model.features.tokens import Vocabulary
from wayframe.model.systems.crf import CRFModel, crf_sequences, scorer_from_crfsuite, train_crfsuite
from wayframe.schema.segments import bio_to_segments


@pytest.fixture(scope="module")
def corpus_examples():
    return load_dataset(verify=False).examples()


@pytest.fixture(scope="module")
def trained(tmp_path_factory, corpus_examples):
    """CRFsuite trained on 250 instructions of the bundled corpus."""
    train = crf_sequences(corpus_examples[:250])
    path = train_crfsuite(train, tmp_path_factory.mktemp("crf") / "m.crfsuite", max_iterations=60)
    vocab = Vocabulary.fit(f for f, _ in train)
    return path, scorer_from_crfsuite(path, vocab)


@pytest.fixture(scope="module")
def instructions(corpus_examples):
    """Held-out corpus instructions, plus a few edited ones with unknown words and odd punctuation."""
    from wayframe.model.features.tokens import token_features

    held_out = [f for f, _ in crf_sequences(corpus_examples[250:400])]
    extra = [
        "go past the lobby , then take the 2nd door on the left . thanks",
        "turn right turn left enter the door",
        "left left left",
    ]
    return held_out + [token_features(t.split()) for t in extra]


def test_unconstrained_viterbi_equals_crfsuite_tagger(trained, instructions) -> None:
    path, scorer = trained
    tagger = pycrfsuite.Tagger()
    tagger.open(str(path))
    for feats in instructions:
        theirs = tagger.tag(feats)
        encoded = scorer.vocabulary.encode(feats)
        (s1, best), (s2, second) = decode(scorer.emit(encoded), scorer.trans, scorer.start, 2, constrained=False)
        assert ids_to_tags(best) == theirs
        # log P(y) = score(y) - log Z in CRFsuite: score differences must match ours (weights are
        # printed with 6 decimals by CRFsuite's dump, hence the tolerance)
        tagger.set(feats)
        log_ratio = np.log(tagger.probability(theirs)) - np.log(tagger.probability(ids_to_tags(second)))
        assert log_ratio == pytest.approx(s1 - s2, abs=1e-3)


def test_constrained_decoding_agrees_where_crfsuite_is_well_formed(trained, instructions) -> None:
    path, scorer = trained
    tagger = pycrfsuite.Tagger()
    tagger.open(str(path))
    agreed = 0
    for feats in instructions:
        theirs = tagger.tag(feats)
        try:
            bio_to_segments(theirs)
        except Exception:
            continue
        _, ours = decode(scorer.emit(scorer.vocabulary.encode(feats)), scorer.trans, scorer.start, 1)[0]
        assert ids_to_tags(ours) == theirs
        agreed += 1
    assert agreed >= 100


def test_crf_and_crf_backend_share_weights_and_backend_is_feasible() -> None:
    maps = {"toy": toy_map()}
    model = CRFModel.train(toy_examples(80, seed=0), maps)
    backend = CRFModel(model.scorer, backend=True)
    assert (model.system, backend.system) == ("crf", "crf-backend")
    sim = Simulator(toy_map())
    hits = 0
    for ex in toy_examples(30, seed=5):
        plain = model.predict(ex.words, START, sim, k=5)
        mapped = backend.predict(ex.words, START, sim, k=5)
        assert mapped[0].score <= plain[0].score + 1e-9
        for a in mapped:
            assert sim.follow(START, a.frames).ok
        hits += mapped[0].segments == ex.segments
        assert [a.score for a in plain] == sorted((a.score for a in plain), reverse=True)
    assert hits >= 20


def test_crf_labels_are_those_seen_in_training() -> None:
    examples = [ex for ex in toy_examples(80, seed=0) if all(f.entity == "D" for f in ex.frames)]
    model = CRFModel.train(examples, {"toy": toy_map()})
    sim = Simulator(toy_map())
    for ex in toy_examples(20, seed=9):
        for a in model.predict(ex.words, START, sim, k=3):
            assert all(f.entity == "D" for f in a.frames)
