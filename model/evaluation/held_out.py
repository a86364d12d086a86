"""Held-out evaluation: each system trained once on a training set and tested on another dataset (no
cross-validation), or a saved model tested as it is. Rows have the cross-validation layout
(`runs.RESULTS`) with partition `held-out` and fold 0, so one results file, report and error
analysis serve both, and a run may hold cross-validation and held-out rows side by side.

Training is one job per system (joblib, `jobs` workers); each job is a pure function of the data,
the seed and the settings, so the figures do not depend on `jobs`.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Mapping, Sequence
from datetime import UTC, datetime
from typing import TYPE_CHECKING, Any

import pyarrow as pa

from wayframe.model.evaluation.runs import EvalConfig, EvalResult, Job, RunInfo, _table, decode_rows
from wayframe.schema.errors import WayframeError

if TYPE_CHECKING:
    import networkx as nx

    from wayframe.corpus.datasets.dataset import Dataset, Example
    from wayframe.model.systems.registry import Segmenter

HELD_OUT = "held-out"
"""The partition value of held-out rows in a results table."""


def test_rows(
    segmenter: Segmenter,
    test: Sequence[Example],
    maps: Mapping[str, nx.Graph],
    *,
    n_train: int,
    train_seconds: float = 0.0,
) -> list[dict[str, Any]]:
    """Decode every test example (best analysis) on its own map and follow it: one results row each."""
    for ex in test:
        inst = ex.instruction
        if inst.map_id not in maps:
            raise WayframeError(f"test instruction {inst.id}: map {inst.map_id!r} is not in the test dataset")
    return decode_rows(
        segmenter,
        test,
        maps,
        partition=HELD_OUT,
        fold=0,
        system=segmenter.system,
        fraction=1.0,
        n_train=n_train,
        train_seconds=train_seconds,
    )


def _train_and_test(
    system: str,
    train: Sequence[Example],
    train_maps: Mapping[str, nx.Graph],
    test: Sequence[Example],
    test_maps: Mapping[str, nx.Graph],
    seed: int,
    settings: Mapping[str, Any],
) -> tuple[str, list[dict[str, Any]], float]:
    from wayframe.model.systems.registry import train_system

    t0 = time.perf_counter()
    segmenter = train_system(system, train, train_maps, seed=seed, **dict(settings))
    train_seconds = time.perf_counter() - t0
    rows = test_rows(segmenter, test, test_maps, n_train=len(train), train_seconds=train_seconds)
    return system, rows, time.perf_counter() - t0


def _examples(dataset: Dataset, role: str) -> tuple[Example, ...]:
    examples = dataset.examples()
    if not examples:
        raise WayframeError(f"the {role} dataset has no gold annotations")
    return examples


def _info(
    train: Dataset | None,
    test: Dataset,
    systems: Sequence[str],
    *,
    seed: int,
    epochs: int | None,
    jobs: int,
    seconds: float,
    dataset_spec: str | None,
    test_spec: str | None,
    **fields: Any,
) -> RunInfo:
    from wayframe.model.evaluation.runs import _dataset_version, _dataset_version_hash
    from wayframe.model.io.modelfile import wayframe_version

    return RunInfo(
        dataset=dataset_spec or "bundled",
        dataset_version=_dataset_version(dataset_spec),
        dataset_version_hash=_dataset_version_hash(dataset_spec),
        dataset_hash=train.content_hash() if train is not None else fields.pop("train_hash", ""),
        dataset_size=len(train.examples()) if train is not None else fields.pop("train_size", 0),
        systems=tuple(systems),
        partitions=(HELD_OUT,),
        folds=0,
        seed=seed,
        epochs=epochs,
        learning_fractions=(),
        learning_partition="mixed",
        wayframe_version=wayframe_version(),
        created=datetime.now(UTC).isoformat(timespec="seconds"),
        jobs=jobs,
        seconds=seconds,
        test_dataset=test_spec or "",
        test_dataset_hash=test.content_hash(),
        test_dataset_size=len(test.examples()),
        **fields,
    )


def _maps(train_maps: Mapping[str, nx.Graph], test_maps: Mapping[str, nx.Graph]) -> dict[str, nx.Graph]:
    """The maps stored with the rows: the test set's (what the rows were decoded on), then the training set's."""
    return {**dict(train_maps), **dict(test_maps)}


def evaluate_held_out(
    train: Dataset,
    test: Dataset,
    config: EvalConfig,
    *,
    jobs: int = 1,
    dataset_spec: str | None = None,
    test_spec: str | None = None,
    progress: Callable[[Job], None] | None = None,
) -> EvalResult:
    """Train each of `config.systems` on `train`'s gold examples (with its settings) and test it on
    `test`'s; `progress(job)` after each system."""
    from joblib import Parallel, delayed

    config.check()
    train_examples = _examples(train, "training")
    test_examples = _examples(test, "test")
    settings = {s: config.system_settings(s) for s in config.systems}
    t0 = time.perf_counter()
    runner = Parallel(n_jobs=jobs, return_as="generator_unordered")
    calls = (
        delayed(_train_and_test)(
            s, train_examples, dict(train.maps), test_examples, dict(test.maps), config.seed, settings[s]
        )
        for s in config.systems
    )
    rows: list[dict[str, Any]] = []
    timings: dict[str, float] = {}
    for system, system_rows, seconds in runner(calls):
        rows.extend(system_rows)
        timings[f"{HELD_OUT}/{system}"] = seconds
        if progress is not None:
            progress(Job(HELD_OUT, 0, system))
    info = _info(
        train,
        test,
        config.systems,
        seed=config.seed,
        epochs=config.epochs,
        jobs=jobs,
        seconds=time.perf_counter() - t0,
        dataset_spec=dataset_spec,
        test_spec=test_spec,
        timings=dict(sorted(timings.items())),
        settings=settings,
    )
    return EvalResult(_table(rows), _table([]), info, _maps(train.maps, test.maps))


def score_saved_model(
    segmenter: Segmenter,
    test: Dataset,
    *,
    model_file: str = "",
    trained_on: str = "",
    train_hash: str = "",
    train_size: int = 0,
    test_spec: str | None = None,
) -> EvalResult:
    """A saved model tested on `test`'s gold examples as it is (nothing trained); `trained_on`,
    `train_hash` and `train_size` are what its file records about its training data."""
    test_examples = _examples(test, "test")
    t0 = time.perf_counter()
    rows = test_rows(segmenter, test_examples, test.maps, n_train=train_size)
    seconds = time.perf_counter() - t0
    info = _info(
        None,
        test,
        (segmenter.system,),
        seed=0,
        epochs=None,
        jobs=1,
        seconds=seconds,
        dataset_spec=trained_on or "unknown",
        test_spec=test_spec,
        train_hash=train_hash,
        train_size=train_size,
        timings={f"{HELD_OUT}/{segmenter.system}": seconds},
        settings={segmenter.system: dict(segmenter.params)},
        model_file=model_file,
    )
    return EvalResult(_table(rows), _table([]), info, dict(test.maps))


def combined(cv: EvalResult, held_out: EvalResult) -> EvalResult:
    """A cross-validation run and a held-out run of the same systems on the same training data as
    one result: rows side by side (partitions then `held-out`), the CV run's settings, both timings."""
    if cv.info.dataset_hash != held_out.info.dataset_hash:
        raise WayframeError("held-out and cross-validation runs were trained on different data")
    info = dataclasses.replace(
        held_out.info,
        partitions=(*cv.info.partitions, HELD_OUT),
        folds=cv.info.folds,
        learning_fractions=cv.info.learning_fractions,
        learning_partition=cv.info.learning_partition,
        seconds=cv.info.seconds + held_out.info.seconds,
        timings=dict(sorted({**cv.info.timings, **held_out.info.timings}.items())),
    )
    results = pa.concat_tables([cv.results, held_out.results])
    return EvalResult(results, cv.learning, info, {**dict(cv.maps), **dict(held_out.maps)})
