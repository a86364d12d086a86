"""The cross-validation runner: one row per (partition, fold, system, instruction), reproducible
whatever --jobs is, self-contained results files that refuse foreign input."""

from __future__ import annotations

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from tests.helpers.datasets import corpus_slice
from tests.helpers.runs import small_run, written_run
from wayframe.cli import main
from wayframe.corpus.world.simulator import Simulator
from wayframe.model.evaluation.partitions import assign_folds
from wayframe.model.evaluation.runs import (
    RESULTS,
    EvalConfig,
    evaluate,
    plan_jobs,
    pose_of,
    read_results,
    segments_of,
    training_subset,
)
from wayframe.schema.errors import WayframeError

TIMES = ("decode_seconds", "train_seconds")


def _figures(table: pa.Table) -> pa.Table:
    return table.select([c for c in table.column_names if c not in TIMES])


def test_each_instruction_tested_exactly_once_per_partition_and_system():
    run = small_run()
    rows = run.results.to_pylist()
    ids = sorted(e.instruction.id for e in corpus_slice().examples())
    for part in ("mixed", "giver", "start"):
        folds = dict(zip(ids, assign_folds(corpus_slice().examples(), part, 4, 0).tolist()))
        for system in ("heuristic", "perceptron", "fs-backend"):
            mine = [r for r in rows if r["partition"] == part and r["system"] == system]
            assert sorted(r["instruction_id"] for r in mine) == ids
            assert all(r["fold"] == folds[r["instruction_id"]] for r in mine)
            # trained on the other folds only
            for f in range(4):
                assert {r["n_train"] for r in mine if r["fold"] == f} == {sum(v != f for v in folds.values())}
    assert run.results.num_rows == 3 * 3 * len(ids) and run.results.schema.equals(RESULTS)


def test_rows_are_consistent_with_the_simulator():
    run = small_run()
    ds = corpus_slice()
    sim = Simulator(ds.maps["default"])
    for r in run.results.to_pylist()[::7]:
        start = pose_of(r["start"])
        gold = segments_of(r["gold_segments"])
        assert sim.follow(start, tuple(s.frame for s in gold)).reaches(r["goal"])  # gold is follow-able
        pred = [s.frame for s in segments_of(r["pred_segments"])]
        assert [str(f) for f in pred] == r["pred_frames"]
        res = sim.follow(start, tuple(pred))
        assert r["success"] == res.reaches(r["goal"]) and r["pred_destination"] == res.destination
        assert r["failed_at"] == res.failed_at and r["decode_seconds"] >= 0
        assert r["text"] == ds.instruction(r["instruction_id"]).text


def test_backend_predictions_are_always_feasible():
    rows = [r for r in small_run().results.to_pylist() if r["system"] == "fs-backend"]
    assert rows and all(r["failed_at"] is None for r in rows)


def test_figures_identical_whatever_jobs_is():
    ds = corpus_slice(48)
    config = EvalConfig(
        ("heuristic", "perceptron"), ("mixed", "giver"), folds=4, seed=3, epochs=1, learning_fractions=(0.5,)
    )
    one = evaluate(ds, config, jobs=1)
    two = evaluate(ds, config, jobs=2)
    assert _figures(one.results).equals(_figures(two.results))
    assert _figures(one.learning).equals(_figures(two.learning))
    other_seed = evaluate(ds, EvalConfig(("perceptron",), ("mixed",), epochs=1, seed=4), jobs=1)
    assert not _figures(other_seed.results).equals(
        _figures(
            one.results.filter(
                pa.compute.and_(
                    pa.compute.equal(one.results["system"], "perceptron"),
                    pa.compute.equal(one.results["partition"], "mixed"),
                )
            )
        )
    )


def test_learning_curve_uses_nested_growing_training_sets():
    idx = np.arange(100, 200)
    small, half = training_subset(idx, 0.1, 0, 2), training_subset(idx, 0.5, 0, 2)
    assert len(small) == 10 and len(half) == 50 and set(small) <= set(half)
    assert np.array_equal(training_subset(idx, 1.0, 0, 2), idx)
    run = small_run()
    curve = run.learning.to_pylist()
    assert {r["fraction"] for r in curve} == {0.25} and {r["partition"] for r in curve} == {"mixed"}
    full = {(r["system"], r["fold"]): r["n_train"] for r in run.results.to_pylist() if r["partition"] == "mixed"}
    for r in curve:
        assert r["n_train"] == -(-full[(r["system"], r["fold"])] * 25 // 100)
    assert len(plan_jobs(EvalConfig(("crf",), ("mixed",), learning_fractions=(0.1, 0.5, 1.0)))) == 4 + 8


def test_results_file_round_trip_with_run_info_and_maps(tmp_path):
    run = small_run()
    folder = written_run(tmp_path)
    loaded = read_results(folder / "results.parquet")
    assert loaded.table.equals(run.results)
    assert loaded.info == run.info
    assert loaded.info.dataset_hash == corpus_slice().content_hash() and loaded.info.dataset_size == 96
    assert loaded.info.systems == ("heuristic", "perceptron", "fs-backend") and loaded.info.folds == 4
    g, h = loaded.maps["default"], corpus_slice().maps["default"]
    assert sorted(g.nodes) == sorted(h.nodes) and g.number_of_edges() == h.number_of_edges()
    assert read_results(folder).table.num_rows == run.results.num_rows  # a folder works too


def test_foreign_or_broken_results_are_refused(tmp_path):
    folder = written_run(tmp_path / "run")
    with pytest.raises(WayframeError, match="no such results file"):
        read_results(tmp_path / "nope.parquet")
    junk = tmp_path / "junk.parquet"
    junk.write_bytes(b"not parquet at all")
    with pytest.raises(WayframeError, match="not a readable Parquet file"):
        read_results(junk)
    cut = tmp_path / "cut.parquet"
    cut.write_bytes((folder / "results.parquet").read_bytes()[:5000])
    with pytest.raises(WayframeError, match="cut.parquet"):
        read_results(cut)
    foreign = tmp_path / "foreign.parquet"
    pq.write_table(pa.table({"a": [1, 2]}), foreign)
    with pytest.raises(WayframeError, match="not a wayframe results file"):
        read_results(foreign)
    table = pq.read_table(folder / "results.parquet")
    dropped = tmp_path / "dropped.parquet"
    pq.write_table(table.drop(["success"]).replace_schema_metadata(table.schema.metadata), dropped)
    with pytest.raises(WayframeError, match="missing column.*success"):
        read_results(dropped)


def test_config_errors_are_one_line():
    ds = corpus_slice(48)
    with pytest.raises(WayframeError, match="unknown"):
        evaluate(ds, EvalConfig(("nosuch",)))
    with pytest.raises(WayframeError, match="route"):
        evaluate(ds, EvalConfig(("heuristic",), ("route",)))
    with pytest.raises(WayframeError, match="fraction"):
        evaluate(ds, EvalConfig(("heuristic",), learning_fractions=(1.5,)))


def test_cli_evaluate_writes_results_and_reports(corpus_slice_folder, tmp_path, capsys):
    out = tmp_path / "report"
    code = main(
        [
            "evaluate",
            "--dataset",
            str(corpus_slice_folder),
            "--systems",
            "heuristic,perceptron",
            "--partitions",
            "mixed,start",
            "--epochs",
            "1",
            "--out",
            str(out),
            "--compare",
            "heuristic:perceptron",
        ]
    )
    assert code == 0
    printed = capsys.readouterr().out
    assert "Mixed partition" in printed and "Start position partition" in printed and "perceptron" in printed
    for name in ("results.parquet", "report.md", "report.html", "plots/follow_through.png"):
        assert (out / name).exists(), name
    loaded = read_results(out)
    assert loaded.info.dataset == str(corpus_slice_folder) and loaded.info.partitions == ("mixed", "start")
    assert loaded.table.num_rows == 2 * 2 * 48
    assert loaded.info.command.startswith("wayframe evaluate --dataset ") and "--epochs 1" in loaded.info.command
    md = (out / "report.md").read_text()
    assert "heuristic → perceptron" in md and "--systems heuristic,perceptron" in md


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--systems", "heuristic,bogus"], "bogus"),
        (["--partitions", "mixed,areas"], "areas"),
        (["--compare", "crf-fs"], "A:B"),
        (["--jobs", "0"], "--jobs 0"),
    ],
)
def test_cli_evaluate_user_errors(corpus_slice_folder, tmp_path, capsys, argv, message):
    code = main(["evaluate", "--dataset", str(corpus_slice_folder), "--out", str(tmp_path / "o"), *argv])
    err = capsys.readouterr().err
    assert code == 2 and message in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_cli_evaluate_refuses_a_non_empty_out_folder(corpus_slice_folder, tmp_path, capsys):
    (tmp_path / "o").mkdir()
    (tmp_path / "o" / "keep.txt").write_text("mine")
    assert main(["evaluate", "--dataset", str(corpus_slice_folder), "--out", str(tmp_path / "o")]) == 2
    assert "not empty" in capsys.readouterr().err
    assert [p.name for p in (tmp_path / "o").iterdir()] == ["keep.txt"]


def test_cli_evaluate_on_a_version_records_its_spec_and_version_hash(corpus_slice_folder, tmp_path, monkeypatch):
    from wayframe.corpus.annotation.release import export_version
    from wayframe.corpus.datasets.versions import version_info

    monkeypatch.setenv("WAYFRAME_EXPORTS", str(tmp_path / "exports"))
    export_version(corpus_slice_folder, name="tiny")
    out = tmp_path / "report"
    code = main(
        ["evaluate", "--dataset", "tiny@v1", "--systems", "heuristic", "--partitions", "mixed", "--out", str(out)]
    )
    assert code == 0
    info = read_results(out).info
    manifest_hash = version_info("tiny@v1")["content_hash"]
    assert info.dataset_version == "tiny@v1" and info.dataset_version_hash == manifest_hash
    assert f"version tiny@v1, version hash `{manifest_hash[:16]}" in (out / "report.md").read_text()
