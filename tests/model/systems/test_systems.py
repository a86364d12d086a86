"""The system registry: all eight systems train, predict k distinct analyses best first, and the
backend systems only ever answer with frames feasible from the start pose."""

from __future__ import annotations

import pytest

from tests.helpers.toydata import START, toy_examples, toy_map
from wayframe.corpus.world.simulator import Simulator
from wayframe.model.systems.registry import SYSTEMS, system_spec, train_system
from wayframe.schema.errors import WayframeError
from wayframe.schema.frames import VALID_FRAMES
from wayframe.schema.pose import Pose

MAPS = {"toy": toy_map()}


def test_registry_in_spec_order() -> None:
    assert list(SYSTEMS) == [
        "heuristic",
        "crf",
        "crf-backend",
        "perceptron",
        "perceptron-backend",
        "semimarkov",
        "fs",
        "fs-backend",
    ]
    assert [n for n, s in SYSTEMS.items() if s.backend] == ["crf-backend", "perceptron-backend", "fs-backend"]
    for spec in SYSTEMS.values():
        assert hasattr(spec.load(), "from_arrays")
        assert spec.online == hasattr(spec.load(), "learn")


@pytest.fixture(scope="module")
def trained():
    examples = toy_examples(80, seed=0)
    return {name: train_system(name, examples, MAPS, seed=1) for name in SYSTEMS}


@pytest.mark.parametrize("name", list(SYSTEMS))
def test_every_system_trains_and_answers(name, trained) -> None:
    model = trained[name]
    assert model.system == name
    sim = Simulator(toy_map())
    test = toy_examples(30, seed=2)
    exact = 0
    for ex in test:
        answers = model.predict(ex.words, START, sim, k=5)
        assert 1 <= len(answers) <= 5
        assert len({a.segments for a in answers}) == len(answers)
        assert [a.score for a in answers] == sorted((a.score for a in answers), reverse=True)
        for a in answers:
            assert all(0 <= s.start < s.end <= len(ex.words) for s in a.segments)
            assert all(s.frame in VALID_FRAMES for s in a.segments)
            assert all(x.end <= y.start for x, y in zip(a.segments, a.segments[1:]))
            if SYSTEMS[name].backend:
                assert sim.follow(START, a.frames).ok, (name, a)
        exact += answers[0].segments == ex.segments
    assert exact >= 15, f"{name}: {exact}/30"


@pytest.mark.parametrize("name", [n for n, s in SYSTEMS.items() if s.backend])
def test_backend_answers_depend_on_the_start_pose(name, trained) -> None:
    """Up the north side hall from J1 there is one door on the left: the plain system reads
    'the 3rd door on the left' with EDL3, infeasible there; the backend system must not."""
    sim = Simulator(toy_map())
    tokens = "take the 3rd door on the left".split()
    north = Pose("J1", 90.0)
    plain = trained[name.removesuffix("-backend")].predict(tokens, north, sim)[0]
    assert "EDL3" in [str(f) for f in plain.frames] and not sim.follow(north, plain.frames).ok
    answers = trained[name].predict(tokens, north, sim, k=5)
    assert answers and all(sim.follow(north, a.frames).ok for a in answers)
    assert answers[0].score < plain.score


def test_training_is_deterministic_per_seed() -> None:
    examples = toy_examples(40, seed=0)
    for name in ("perceptron", "fs"):
        a = train_system(name, examples, MAPS, seed=4, epochs=3)
        b = train_system(name, examples, MAPS, seed=4, epochs=3)
        assert (a.state.w == b.state.w).all()


def test_train_system_errors() -> None:
    with pytest.raises(WayframeError, match="unknown; choose one of"):
        system_spec("svm")
    with pytest.raises(WayframeError, match="no training examples"):
        train_system("crf", [], MAPS)
    with pytest.raises(WayframeError, match="map\\(s\\) toy"):
        train_system("crf-backend", toy_examples(5), {})


@pytest.mark.parametrize("name", [n for n in SYSTEMS if n != "heuristic"])
def test_an_answer_always_has_an_action(name, trained) -> None:
    """Text with no cue a model knows: the all-O analysis would be its best, but an instruction says
    at least one action, so the answer has a segment; with k = 5 the empty one is never among them."""
    sim = Simulator(toy_map())
    tokens = "well hello there my good friend".split()
    model = trained[name]
    raw = model.scorer.best(model.scorer.encode(tokens), None, 2) if name == "crf" else None
    if raw is not None:  # the plain CRF's own best path is indeed all O here
        assert all(t == 0 for t in raw[0][1])
    best = model.predict(tokens, START, sim)[0]
    assert best.segments
    answers = model.predict(tokens, START, sim, k=5)
    assert answers and all(a.segments for a in answers) and len(answers) <= 5
    assert [a.score for a in answers] == sorted((a.score for a in answers), reverse=True)


def test_with_actions_drops_only_the_empty_analysis() -> None:
    from wayframe.model.decode.analysis import Analysis, with_actions
    from wayframe.schema.frames import Frame
    from wayframe.schema.segments import Segment

    empty, one, two = Analysis((), 3.0), Analysis((Segment(0, 2, Frame.parse("GHL1")),), 2.0), Analysis((), 1.0)
    assert with_actions([empty, one], 1) == [one]
    assert with_actions([one, empty], 2) == [one]
    assert with_actions([empty], 1) == [empty]  # nothing else to answer
    assert with_actions([one, two, empty], 1) == [one]
