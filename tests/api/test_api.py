"""The public API: train, predict, follow, save/load, score and cross-validate, against independent
computations (the simulator, seqeval, the CLI's files)."""

from __future__ import annotations

import subprocess
import sys

import pytest
from seqeval.metrics import classification_report, f1_score, precision_score, recall_score
from seqeval.scheme import IOB2

import wayframe as w
from tests.api.helpers import corpus, subset
from wayframe.corpus.world.floor import save_map
from wayframe.model.evaluation.runs import read_results
from wayframe.schema.errors import WayframeError
from wayframe.schema.segments import segments_to_bio

TEXT = "Go straight and take the first right. then the 2nd door on your left, you cant miss it"


@pytest.fixture(scope="module")
def crf() -> w.Model:
    return w.train("crf", subset(200), max_iterations=30)


@pytest.fixture(scope="module")
def fsb() -> w.Model:
    return w.default_model()


def test_done_when_command_runs() -> None:
    """The issue's acceptance command, as a user would type it."""
    code = (
        "import wayframe as w; m = w.train('crf', w.load_dataset()); print(w.score(m, w.load_dataset()).follow_through)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    value = float(out.stdout.strip())
    assert 0.8 < value <= 1.0  # the CRF fits its own training data well (the CLI reports 92.7%)


def test_predict_takes_text_or_tokens_and_a_pose_or_its_text(fsb) -> None:
    from_text = fsb.predict(TEXT, "J6@0", k=3)
    tokens = from_text[0].tokens
    assert tokens[:3] == ("Go", "straight", "and") and "." in tokens  # the project tokenizer split the period
    assert fsb.predict(list(tokens), w.Pose("J6", 0), k=3) == from_text
    assert 1 <= len(from_text) <= 3
    scores = [p.score for p in from_text]
    assert scores == sorted(scores, reverse=True)
    assert len({p.segments for p in from_text}) == len(from_text)  # distinct analyses
    best = from_text[0]
    assert [str(f) for f in best.frames] == ["GHR1", "EDL2"]
    assert best.phrase(best.segments[1]) == "then the 2nd door on your left"


def test_follow_is_the_best_analysis_walked_by_the_simulator(fsb) -> None:
    result = fsb.follow(TEXT, "J6@0")
    best = fsb.predict(TEXT, "J6@0")[0]
    assert result.prediction == best and result.segments == best.segments and result.frames == best.frames
    walked = w.Simulator(w.default_map()).follow(w.Pose("J6", 0), best.frames)
    assert result.route == walked.route and result.route[0] == "J6"
    assert result.destination == walked.destination == "R311" and result.ok and result.reason == ""
    assert [r.prediction for r in fsb.follow_best(TEXT, "J6@0", 3)] == fsb.predict(TEXT, "J6@0", k=3)


def test_follow_says_where_it_fails() -> None:
    result = w.train("heuristic").follow("take the third door on the right", "J2@90")
    assert [str(f) for f in result.frames] == ["EDR3"]
    assert not result.ok and result.failed_at == 0 and result.destination is None
    assert "only two doors on the right" in result.reason and result.route[0] == "J2"


def test_a_map_given_as_graph_path_or_simulator(fsb, tmp_path) -> None:
    path = save_map(w.default_map(), tmp_path / "floor.json")
    want = fsb.predict(TEXT, "J6@0", k=2)
    assert fsb.predict(TEXT, "J6@0", k=2, map=path) == want
    assert fsb.predict(TEXT, "J6@0", k=2, map=str(path)) == want
    assert fsb.predict(TEXT, "J6@0", k=2, map=w.Simulator(w.default_map())) == want
    assert fsb.follow(TEXT, "J6@0", map=w.load_map(path)).destination == "R311"


@pytest.mark.parametrize(
    "text, start, k, message",
    [
        ("   ", "J6@0", 1, "the instruction is empty"),
        (TEXT, "J6@0", 0, "k 0: must be between 1 and 5"),
        (TEXT, "J6@0", 6, "k 6"),
        (TEXT, "XX@0", 1, "start XX@0: map 'default' has no node 'XX'"),
        (TEXT, "R205@0", 1, "R205 is a room"),
        (TEXT, "J6", 1, "expected NODE@HEADING"),
    ],
)
def test_bad_input_is_a_wayframe_error(fsb, text, start, k, message) -> None:
    with pytest.raises(WayframeError, match=message):
        fsb.predict(text, start, k=k)


def test_params_are_the_training_settings(crf) -> None:
    assert crf.system == "crf" and crf.params == {"c1": 0.0, "c2": 1.0, "max_iterations": 30}
    assert w.train("heuristic").params == {}
    assert w.train("fs", subset(40), epochs=2).params == {"epochs": 2}


@pytest.mark.parametrize(
    "system, settings, message",
    [
        ("crf", {"epochs": 3}, "crf: setting 'epochs' does not apply \\(its settings are c1, c2, max_iterations\\)"),
        ("perceptron", {"max_iterations": 3}, "setting 'max_iterations' does not apply \\(its settings are epochs\\)"),
        ("heuristic", {"epochs": 1}, "heuristic: setting 'epochs' does not apply \\(it takes no settings\\)"),
        ("crf", {"c1": -0.5}, "c1 -0.5: must not be negative"),
        ("fs", {"epochs": 0}, "epochs 0: must be at least 1"),
        ("fs", {"epochs": 2.5}, "epochs 2.5: must be a whole number"),
        ("svm", {}, "unknown; choose one of"),
    ],
)
def test_train_refuses_settings_that_do_not_apply(system, settings, message) -> None:
    with pytest.raises(WayframeError, match=message):
        w.train(system, subset(20), **settings)


def test_save_and_load_round_trip(crf, tmp_path) -> None:
    path = crf.save(tmp_path / "crf.npz")
    again = w.load_model(path)
    assert again.system == "crf" and again.params == crf.params
    assert again.training == crf.training and again.training is not None and again.training.size == 200
    for text in (TEXT, "take the second door on the left", "walk to the end of the hall"):
        assert again.predict(text, "J6@0", k=3) == crf.predict(text, "J6@0", k=3)
    with pytest.raises(WayframeError, match="no such model file"):
        w.load_model(tmp_path / "missing.npz")


def _gold_and_predicted(model: w.Model, data):
    gold, pred, reached, frames_same = [], [], 0, 0
    for ex in data.examples():
        inst = ex.instruction
        best = model.predict(inst.words, inst.start, map=data.map_for(inst))[0]
        n = len(inst.words)
        gold.append(segments_to_bio(ex.segments, n))
        pred.append(segments_to_bio(best.segments, n))
        outcome = w.Simulator(data.map_for(inst)).follow(inst.start, best.frames)
        reached += inst.goal is not None and outcome.reaches(inst.goal)
        frames_same += best.frames == ex.frames
    return gold, pred, reached, frames_same


def test_score_agrees_with_seqeval_and_the_simulator(crf) -> None:
    held_out = subset(120, offset=400)  # instructions the model never saw
    s = w.score(crf, held_out)
    gold, pred, reached, frames_same = _gold_and_predicted(crf, held_out)
    assert s.instructions == 120
    assert s.follow_through == pytest.approx(reached / 120) and s.reached == reached
    assert s.frame_sequence_accuracy == pytest.approx(frames_same / 120)
    kw = {"mode": "strict", "scheme": IOB2}
    assert s.exact_precision == pytest.approx(precision_score(gold, pred, **kw))
    assert s.exact_recall == pytest.approx(recall_score(gold, pred, **kw))
    assert s.exact_f1 == pytest.approx(f1_score(gold, pred, **kw))
    assert s.overlap_f1 >= s.exact_f1  # an exact hit is an overlap hit
    report = classification_report(gold, pred, output_dict=True, zero_division=0, **kw)
    table = s.per_frame.to_pylist()
    assert [r["frame"] for r in table] == sorted(r["frame"] for r in table)
    for row in table:
        if row["support"]:
            want = report[row["frame"]]
            assert (row["precision"], row["recall"], row["f1"], row["support"]) == pytest.approx(
                (want["precision"], want["recall"], want["f1-score"], want["support"])
            )
    assert sum(r["support"] for r in table) == sum(len(ex.segments) for ex in held_out.examples())


def test_score_accepts_a_dataset_spec_and_refuses_one_without_gold(crf, tmp_path) -> None:
    from wayframe.corpus.datasets.dataset import Dataset, save_dataset

    folder = save_dataset(subset(30), tmp_path / "ds")
    assert w.score(crf, folder) == w.score(crf, subset(30))
    bare = Dataset(subset(30).instructions, (), subset(30).maps)
    with pytest.raises(WayframeError, match="no gold annotations"):
        w.score(crf, bare)


def test_cross_validate_runs_what_evaluate_runs(tmp_path) -> None:
    data = subset(80)
    cv = w.cross_validate(["heuristic", w.Perceptron(epochs=1)], data, partitions=["mixed"], folds=4, seed=1)
    assert cv.results.num_rows == 2 * 80 and set(cv.results.column("system").to_pylist()) == {"heuristic", "perceptron"}
    assert cv.info.settings == {"heuristic": {}, "perceptron": {"epochs": 1}} and cv.info.seed == 1
    summary = cv.summary().to_pylist()
    assert [(r["partition"], r["system"]) for r in summary] == [("mixed", "heuristic"), ("mixed", "perceptron")]
    for row in summary:
        rows = [r for r in cv.results.to_pylist() if r["system"] == row["system"]]
        assert row["instructions"] == 80
        assert row["follow_through"] == pytest.approx(sum(r["success"] for r in rows) / 80)
    # the heuristic learns nothing, so its pooled cross-validation scores are its scores on the data
    assert cv.scores("heuristic") == w.score(w.train("heuristic"), data)
    written = read_results(cv.write(tmp_path / "run"))
    assert written.table.equals(cv.results) and written.info.settings == cv.info.settings


def test_cross_validate_errors() -> None:
    with pytest.raises(WayframeError, match="given twice"):
        w.cross_validate(["crf", w.CRF(c1=0.1)], subset(20))
    with pytest.raises(WayframeError, match="'areas' is not one of"):
        w.cross_validate(["heuristic"], subset(20), partitions=["areas"])
    with pytest.raises(WayframeError, match="--epochs 0: must be at least 1"):
        w.cross_validate(["heuristic", "perceptron"], subset(20), epochs=0)
    with pytest.raises(WayframeError, match="crf: c2 -1: must not be negative"):
        w.cross_validate([w.CRF(c2=-1)], subset(20))


def test_bundled_corpus_is_the_default_dataset() -> None:
    assert w.load_dataset().content_hash() == corpus().content_hash()
