"""fs / fs-backend (and the shared segment-model machinery): training, O text, valid frames only,
online learning, arrays round trip."""

from __future__ import annotations

import numpy as np
import pytest

from tests.helpers.segments import HAND_START, hand_examples, hand_floor, random_model
from wayframe.corpus.world.simulator import Simulator
from wayframe.model.systems.frame_segment import FILLER_COLUMNS, N_COLUMNS, FrameSegmentModel
from wayframe.model.systems.segment_model import segments_to_items
from wayframe.model.systems.semimarkov import SemiMarkovModel
from wayframe.schema.frames import VALID_FRAMES, Frame
from wayframe.schema.segments import Segment

MAPS = {"hand": hand_floor()}
SIM = Simulator(MAPS["hand"])
SYSTEMS = [(SemiMarkovModel, False), (FrameSegmentModel, False), (FrameSegmentModel, True)]


@pytest.fixture(scope="module")
def trained():
    exs = hand_examples()
    models, mistakes = {}, {}
    for cls, b in SYSTEMS:
        log: list[int] = []
        models[(cls, b)] = cls.train(
            exs, MAPS, seed=0, epochs=30, backend=b, progress=lambda e, m, log=log: log.append(m)
        )
        mistakes[(cls, b)] = log
    return exs, models, mistakes


@pytest.mark.parametrize("cls,backend", SYSTEMS)
def test_training_fits_the_training_set(trained, cls, backend):
    exs, models, mistakes = trained
    model = models[(cls, backend)]
    assert model.system == ("fs-backend" if backend else cls.name)
    # training stops after an epoch without mistakes: the final weights decode every example
    assert mistakes[(cls, backend)][-1] == 0 and mistakes[(cls, backend)][0] > 0
    model._averaged = model.state.w
    for ex in exs:
        assert model.predict(ex.words, HAND_START, SIM, 1)[0].segments == ex.segments, ex.instruction.text
    # O text is represented: "please go straight ," stays outside every segment
    last = model.predict(exs[7].words, HAND_START, SIM, 1)[0]
    assert last.segments[0].start == 4 and last.tags(len(exs[7].words))[:4] == ["O"] * 4
    model._averaged = None
    # the averaged weights (what predict uses) generalise; on ten examples they get nearly all right
    right = sum(model.predict(ex.words, HAND_START, SIM, 1)[0].segments == ex.segments for ex in exs)
    assert right >= len(exs) - 2


@pytest.mark.parametrize("cls,backend", SYSTEMS)
def test_training_is_deterministic_and_seeded(trained, cls, backend):
    exs, models, _ = trained
    again = cls.train(exs, MAPS, seed=0, epochs=30, backend=backend)
    np.testing.assert_array_equal(again.state.w, models[(cls, backend)].state.w)
    assert again.state.c == models[(cls, backend)].state.c


@pytest.mark.parametrize("cls,backend", SYSTEMS)
def test_arrays_round_trip_gives_identical_predictions(trained, cls, backend):
    exs, models, _ = trained
    model = models[(cls, backend)]
    arrays, meta = model.to_arrays()
    assert all(isinstance(v, np.ndarray) and v.dtype != object for v in arrays.values())
    import json

    meta = json.loads(json.dumps(meta))
    back = cls.from_arrays(arrays, meta)
    assert back.system == model.system and back.max_len == model.max_len
    for text in ["take the second door on the right", "turn left . then enter the last room", "go"]:
        words = text.split()
        assert back.predict(words, HAND_START, SIM, 5) == model.predict(words, HAND_START, SIM, 5)


def test_from_arrays_refuses_mismatches(trained):
    _, models, _ = trained
    arrays, meta = models[(FrameSegmentModel, True)].to_arrays()
    with pytest.raises(ValueError, match="segment_feature_version"):
        FrameSegmentModel.from_arrays(arrays, {**meta, "segment_feature_version": 99})
    with pytest.raises(ValueError, match="weights"):
        FrameSegmentModel.from_arrays({**arrays, "w": arrays["w"][:-1], "u": arrays["u"][:-1]}, meta)
    with pytest.raises(ValueError, match="max_len"):
        FrameSegmentModel.from_arrays(arrays, {**meta, "max_len": "7"})
    with pytest.raises(ValueError, match="backend"):
        FrameSegmentModel.from_arrays(arrays, {**meta, "backend": "yes"})
    with pytest.raises(ValueError, match="no map-aware variant"):
        SemiMarkovModel.from_arrays(arrays, meta)  # an fs-backend file
    with pytest.raises(ValueError, match="weights"):
        SemiMarkovModel.from_arrays(arrays, {**meta, "backend": False})  # another system's layout


def test_backend_predictions_are_feasible_and_k_best_distinct(trained):
    _, models, _ = trained
    model = models[(FrameSegmentModel, True)]
    words = "take the third door on the right and then turn left".split()
    got = model.predict(words, HAND_START, SIM, 5)
    assert len(got) == 5 and len({a.segments for a in got}) == 5
    assert [a.score for a in got] == sorted((a.score for a in got), reverse=True)
    for a in got:
        assert SIM.follow(HAND_START, a.frames).failed_at is None  # no third door on the right here
    with pytest.raises(ValueError, match="k must be"):
        model.predict(words, HAND_START, SIM, 6)


def test_factorized_scores_never_make_an_invalid_frame():
    rng = np.random.default_rng(3)
    model = random_model(FrameSegmentModel, rng, max_len=4)
    model.state.w[:] = 0.0
    state = model.state.w[: len(model.token_vocab) * N_COLUMNS].reshape(-1, N_COLUMNS)
    # every token votes for G, D, S and 2: the slot-wise maximum would be the invalid "GDS2"
    for filler, weight in (("G", 5.0), ("D", 4.0), ("S", 3.0), ("2", 2.0), ("H", 1.0), ("Z", 0.5)):
        state[:, FILLER_COLUMNS.index(filler)] = weight
    model._averaged = model.state.w
    got = model.predict(["go", "left"], HAND_START, SIM, 3)
    for a in got:
        for f in a.frames:
            assert f in VALID_FRAMES
    # the best valid combination: G (5) with H (1) and S (3) with Z (0.5) = 9.5 beats E D S Z = 7.5
    assert got[0].frames == (Frame.parse("GHSZ"),) and got[0].segments[0] == Segment(0, 2, Frame.parse("GHSZ"))


def test_slot_scores_are_shared_between_frames(trained):
    """Factorization: the ordinal's contribution does not depend on the other slots, so what the
    model learnt about "second" from EDL2/EDR2 also scores GHR2, a frame absent from training;
    the atomic semi-Markov labels share nothing."""
    exs, models, _ = trained
    assert Frame.parse("GHR2") not in {s.frame for ex in exs for s in ex.segments}
    words = "turn right at the second hallway".split()

    def score(model, frame):
        return model.score(model.averaged(), model.encode(words), [Segment(0, 6, Frame.parse(frame))])

    fs, sm = models[(FrameSegmentModel, False)], models[(SemiMarkovModel, False)]
    for a, b in (("GHR2", "GHR1"), ("GHLZ", "GHL1")):
        c, d = "ED" + a[2:], "ED" + b[2:]
        assert score(fs, a) - score(fs, b) == pytest.approx(score(fs, c) - score(fs, d))
    assert score(sm, "GHR2") - score(sm, "GHR1") != pytest.approx(score(sm, "EDR2") - score(sm, "EDR1"))
    # two frames absent from training: fs tells them apart by their slots ("second" -> 2), the
    # atomic labels cannot (neither has any weight of its own)
    assert Frame.parse("GHR3") not in {s.frame for ex in exs for s in ex.segments}
    assert score(fs, "GHR2") > score(fs, "GHR3")
    assert score(sm, "GHR2") == pytest.approx(score(sm, "GHR3"))


@pytest.mark.parametrize("cls,backend", SYSTEMS)
def test_learn_updates_until_the_annotation_is_predicted(trained, cls, backend):
    exs, _, _ = trained
    model = cls.train(exs[:4], MAPS, seed=1, epochs=3, backend=backend)
    words = "turn left into the hall . take the first door on the right".split()
    gold = (Segment(0, 6, Frame.parse("GHL1")), Segment(6, 12, Frame.parse("EDR1")))
    before = model.state.w.copy()
    steps = [model.learn(words, HAND_START, SIM, gold) for _ in range(15)]
    assert steps[0] is True and not np.array_equal(before, model.state.w)
    assert steps[-1] is False  # learnt: the current weights now decode the annotation
    w, c = model.state.w.copy(), model.state.c
    assert model.learn(words, HAND_START, SIM, gold) is False
    np.testing.assert_array_equal(model.state.w, w)
    assert model.state.c == c + 1


def test_learn_refuses_segments_outside_the_tokens(trained):
    _, models, _ = trained
    model = models[(FrameSegmentModel, False)]
    with pytest.raises(ValueError, match="ends past"):
        model.learn(["go", "left"], HAND_START, SIM, [Segment(0, 3, Frame.parse("GHL1"))])


def test_empty_instruction():
    model = random_model(FrameSegmentModel, np.random.default_rng(0), backend=True)
    model._averaged = model.state.w
    (only,) = model.predict([], HAND_START, SIM, 3)
    assert only.segments == () and only.score == model.score(model.state.w, model.encode([]), [])


def test_o_items_are_single_tokens():
    items = segments_to_items([Segment(2, 4, Frame.parse("EDL1"))], 6)
    assert items == ((0, 1, 0), (1, 2, 0), (2, 4, 1 + Frame.parse("EDL1").index), (4, 5, 0), (5, 6, 0))


@pytest.mark.parametrize("cls,backend", SYSTEMS)
def test_training_decode_in_one_call_is_the_separate_kernels_bit_for_bit(trained, cls, backend):
    """`decode_items(..., integral=True)` (training's decode, one compiled call for fs and
    semimarkov) gives what `_scores` then `decode` give on the raw integer weights: the same
    score bytes and the same structures, k = 1 and k = 3."""
    from wayframe.model.decode.segments import decode

    exs, models, _ = trained
    model = models[(cls, backend)]
    w = model.state.w
    assert np.array_equal(w, np.round(w)) and np.any(w != 0)  # raw perceptron weights: integers
    for ex in exs:
        x = model.encode(ex.instruction.words)
        succ = SIM.pose_graph(ex.instruction.start).succ if backend else None
        for k in (1, 3):
            fused = model.decode_items(w, x, succ, k, integral=True)
            separate = decode(*model._scores(w, x, True), succ, k)
            assert [(np.float64(s).tobytes(), items) for s, items in fused] == [
                (np.float64(s).tobytes(), items) for s, items in separate
            ]
