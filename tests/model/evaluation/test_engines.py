"""Where and how often the evaluation trains: crf and crf-backend share one CRFsuite training per
fold (same figures as training each), joblib workers and a real Dask LocalCluster give the rows
`--jobs 1` gives, and `wayframe evaluate --backend dask` writes the same results and report."""

from __future__ import annotations

import re
import subprocess
import sys

import numpy as np
import pyarrow.parquet as pq
import pytest

import wayframe.model.systems.crf as crf_module
from tests.helpers.datasets import write_dataset
from tests.helpers.toydata import START, toy_dataset, toy_examples, toy_map
from wayframe.corpus.world.simulator import Simulator
from wayframe.model.evaluation.runs import EvalConfig, Job, evaluate, plan_jobs, plan_tasks, run_job
from wayframe.model.systems.registry import SYSTEMS, retarget, train_system, training_key
from wayframe.schema.errors import WayframeError

TIMING = ["decode_seconds", "train_seconds"]


def test_only_crf_and_crf_backend_share_a_training_key() -> None:
    keys = {name: training_key(name) for name in SYSTEMS}
    assert keys["crf"] == keys["crf-backend"] == "crf"
    others = [k for name, k in keys.items() if name not in ("crf", "crf-backend")]
    assert len(set(others)) == len(others) == len(SYSTEMS) - 2


def test_a_retargeted_crf_is_the_crf_backend_model() -> None:
    examples = toy_examples(60)
    maps = {"toy": toy_map()}
    shared = retarget(train_system("crf", examples, maps), "crf-backend")
    own = train_system("crf-backend", examples, maps)
    assert shared.system == own.system == "crf-backend"
    a, meta_a = shared.to_arrays()
    b, meta_b = own.to_arrays()
    assert meta_a == meta_b and a.keys() == b.keys()
    assert all(np.array_equal(a[k], b[k]) for k in a)
    sim = Simulator(toy_map())
    for ex in toy_examples(20, seed=4):
        assert shared.predict(ex.instruction.words, START, sim, k=3) == own.predict(
            ex.instruction.words, START, sim, k=3
        )
    with pytest.raises(ValueError):
        retarget(own, "fs")


def test_tasks_group_crf_with_crf_backend_per_fold_and_fraction() -> None:
    config = EvalConfig(("crf", "fs", "crf-backend"), ("mixed", "giver"), folds=2, learning_fractions=(0.5,))
    settings = {s: config.system_settings(s) for s in config.systems}
    tasks = plan_tasks(plan_jobs(config), settings)
    assert sorted(map(str, (job for task in tasks for job in task))) == sorted(map(str, plan_jobs(config)))
    shared = [task for task in tasks if len(task) > 1]
    assert len(shared) == 2 * 2 + 2  # two partitions x two folds, and the curve's two folds
    assert all({j.system for j in task} == {"crf", "crf-backend"} for task in shared)
    assert all(len({(j.partition, j.fold, j.fraction) for j in task}) == 1 for task in shared)
    other = {**settings, "crf-backend": {**settings["crf-backend"], "c2": 0.5}}
    assert all(len(task) == 1 for task in plan_tasks(plan_jobs(config), other))  # other settings: no sharing


def test_crf_and_crf_backend_train_once_per_fold_with_the_rows_of_separate_training(monkeypatch) -> None:
    ds = toy_dataset(60)
    config = EvalConfig(("crf", "crf-backend"), ("mixed",), folds=3)
    trainings = []
    real = crf_module.train_crfsuite

    def counting(*args, **kwargs):
        trainings.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(crf_module, "train_crfsuite", counting)
    result = evaluate(ds, config)
    assert len(trainings) == 3
    from wayframe.model.evaluation.partitions import assign_folds

    examples = ds.examples()
    folds = assign_folds(examples, "mixed", 3, 0)
    alone = [
        row
        for system in ("crf", "crf-backend")
        for fold in range(3)
        for row in run_job(
            Job("mixed", fold, system), examples, folds, ds.maps, settings=config.system_settings(system)
        )
    ]
    assert len(trainings) == 3 + 6
    key = ("partition", "fraction", "system", "fold", "instruction_id")
    alone.sort(key=lambda r: tuple(r[k] for k in key))
    assert result.results.drop(TIMING).to_pylist() == [{k: v for k, v in r.items() if k not in TIMING} for r in alone]


def test_joblib_workers_and_a_local_dask_cluster_give_the_rows_of_one_job() -> None:
    ds = toy_dataset(60)
    config = EvalConfig(
        ("crf", "crf-backend", "perceptron-backend"), ("mixed",), folds=2, epochs=2, learning_fractions=(0.5,)
    )
    one = evaluate(ds, config, jobs=1)
    for kwargs in ({"jobs": 2}, {"backend": "dask"}):
        other = evaluate(ds, config, **kwargs)
        assert other.results.drop(TIMING).equals(one.results.drop(TIMING)), kwargs
        assert other.learning.drop(TIMING).equals(one.learning.drop(TIMING)), kwargs
        assert other.results.num_rows == 3 * 60


def test_a_scheduler_needs_the_dask_backend_and_an_unknown_backend_is_refused() -> None:
    ds = toy_dataset(20)
    config = EvalConfig(("heuristic",), ("mixed",), folds=2)
    with pytest.raises(WayframeError, match="dask backend"):
        evaluate(ds, config, scheduler="tcp://127.0.0.1:1")
    with pytest.raises(WayframeError, match="choose one of joblib, dask"):
        evaluate(ds, config, backend="spark")


def _comparable_report(text: str) -> str:
    """report.md without what differs between runs: the time of the run, its command and the timings."""
    text = re.sub(r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\+00:00", "TIME", text)
    text = re.sub(r"(?m)^Command: .*$", "", text)
    return text.split("## Timings")[0]


def _evaluate_cli(*args: str) -> str:
    done = subprocess.run(
        [sys.executable, "-m", "wayframe.cli", "evaluate", *args], capture_output=True, text=True, timeout=900
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_cli_evaluate_on_dask_writes_the_results_and_report_of_jobs_1(tmp_path) -> None:
    data = write_dataset(tmp_path / "data", toy_dataset(48))
    common = ["--dataset", str(data), "--systems", "crf,crf-backend,fs-backend", "--partitions", "mixed"]
    common += ["--folds", "2", "--epochs", "2"]
    local = _evaluate_cli(*common, "--jobs", "1", "--out", str(tmp_path / "local"))
    dask = _evaluate_cli(*common, "--backend", "dask", "--out", str(tmp_path / "dask"))
    assert "on dask (a local cluster)" in dask
    table = lambda out: out.split("\n", 1)[1].rsplit("wrote", 1)[0]  # noqa: E731
    assert table(dask) == table(local) and "crf-backend" in table(local)
    results = [pq.read_table(tmp_path / run / "results.parquet").drop(TIMING) for run in ("local", "dask")]
    assert results[0].num_rows == 3 * 48 and results[0].equals(results[1])
    reports = [_comparable_report((tmp_path / run / "report.md").read_text()) for run in ("local", "dask")]
    assert reports[0] == reports[1] and "fs-backend" in reports[0]
    assert "--backend dask" in (tmp_path / "dask" / "report.md").read_text()
    # the timings say where the folds ran: the cluster's workers, not a job count
    assert "on a local Dask cluster of 2 worker(s)" in (tmp_path / "dask" / "report.md").read_text()
    assert "with 1 job(s)" in (tmp_path / "local" / "report.md").read_text()
    from wayframe.model.evaluation.runs import read_results

    info = read_results(tmp_path / "dask").info
    assert (info.backend, info.scheduler, info.workers) == ("dask", "", 2)
    assert read_results(tmp_path / "local").info.backend == "joblib"


def test_cli_refuses_a_scheduler_without_the_dask_backend(tmp_path, capsys) -> None:
    from wayframe.cli import main

    assert main(["evaluate", "--scheduler", "tcp://127.0.0.1:8786", "--out", str(tmp_path / "o")]) == 2
    assert "give --backend dask" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()
