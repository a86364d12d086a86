"""Scoring on data a model never saw (`score`), cross-validation (`cross_validate`, what `wayframe
evaluate` runs) and held-out evaluation (`evaluate_held_out`, `wayframe evaluate --test`). Measures are
`model.evaluation.metrics`' (SPEC §5), pooled over instructions.

Training data may be one dataset or several (a list or tuple of datasets/specs): several are
combined by `corpus.datasets.union` (instruction ids must not clash, shared map ids must agree),
and the run info records every part's spec, content hash and size."""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeAlias, cast

from wayframe.model.evaluation.metrics import (
    Counts,
    frame_sequence_correct,
    overlap_counts,
    pooled_per_frame,
    total,
)
from wayframe.model.evaluation.metrics import exact_counts as exact_match_counts
from wayframe.schema.errors import WayframeError
from wayframe.schema.segments import Segment

if TYPE_CHECKING:
    import networkx as nx
    import pyarrow as pa

    from wayframe.api import DatasetLike, Model
    from wayframe.corpus.datasets.dataset import Dataset
    from wayframe.estimators import Estimator
    from wayframe.model.evaluation.runs import Job, RunInfo

PARTITIONS = ("mixed", "giver", "start")
"""The paper's three partitions, cross-validated by default; `building` is also available (several maps)."""
TrainingData: TypeAlias = "DatasetLike | Sequence[DatasetLike]"
"""One dataset (see `DatasetLike`) or a list/tuple of them, trained on as their union."""


@dataclass(frozen=True)
class Scores:
    """How well predictions match gold on `instructions` instructions.

    Rates are fractions in [0, 1]. `exact` and `overlap` are pooled chunk counts with `precision`,
    `recall` and `f1`; `per_frame` is an Arrow table (frame, precision, recall, f1, support) of
    exact-match figures per frame, support = gold segments of the frame.
    """

    instructions: int
    reached: int
    """Instructions whose predicted frames, followed from the start, end at the goal."""
    frames_exact: int
    """Instructions whose predicted frame sequence equals the gold one (in order)."""
    segments_exact: int
    """Instructions whose predicted segments equal the gold ones (boundaries and frames)."""
    exact: Counts
    overlap: Counts
    per_frame: pa.Table

    @property
    def follow_through(self) -> float:
        return self.reached / self.instructions if self.instructions else 0.0

    @property
    def frame_sequence_accuracy(self) -> float:
        return self.frames_exact / self.instructions if self.instructions else 0.0

    @property
    def segmentation_accuracy(self) -> float:
        return self.segments_exact / self.instructions if self.instructions else 0.0

    @property
    def exact_precision(self) -> float:
        return self.exact.precision

    @property
    def exact_recall(self) -> float:
        return self.exact.recall

    @property
    def exact_f1(self) -> float:
        return self.exact.f1

    @property
    def overlap_precision(self) -> float:
        return self.overlap.precision

    @property
    def overlap_recall(self) -> float:
        return self.overlap.recall

    @property
    def overlap_f1(self) -> float:
        return self.overlap.f1


def scores_of(outcomes: Iterable[tuple[Sequence[Segment], Sequence[Segment], bool]]) -> Scores:
    """Scores of (gold segments, predicted segments, reached the goal) per instruction."""
    import pyarrow as pa

    pairs: list[tuple[tuple[Segment, ...], tuple[Segment, ...]]] = []
    reached = 0
    for gold, pred, success in outcomes:
        pairs.append((tuple(sorted(gold)), tuple(sorted(pred))))
        reached += bool(success)
    per_frame = pooled_per_frame(pairs)
    frames = sorted(per_frame)
    table = pa.table(
        {
            "frame": pa.array([str(f) for f in frames], pa.string()),
            "precision": pa.array([per_frame[f].precision for f in frames], pa.float64()),
            "recall": pa.array([per_frame[f].recall for f in frames], pa.float64()),
            "f1": pa.array([per_frame[f].f1 for f in frames], pa.float64()),
            "support": pa.array([per_frame[f].n_gold for f in frames], pa.int64()),
        }
    )
    return Scores(
        instructions=len(pairs),
        reached=reached,
        frames_exact=sum(frame_sequence_correct(g, p) for g, p in pairs),
        segments_exact=sum(g == p for g, p in pairs),
        exact=total(exact_match_counts(g, p) for g, p in pairs),
        overlap=total(overlap_counts(g, p) for g, p in pairs),
        per_frame=table,
    )


def score(model: Model | Estimator, dataset: DatasetLike = None) -> Scores:
    """Predict (best analysis) every gold-annotated instruction of `dataset` from its start pose on its
    own map, and score against the gold segments (default dataset: the bundled corpus)."""
    from wayframe.api import Model, open_dataset
    from wayframe.corpus.world.simulator import Simulator
    from wayframe.model.evaluation.metrics import follow_through

    segmenter = (model if isinstance(model, Model) else model.model_).segmenter
    data = open_dataset(dataset)
    examples = data.examples()
    if not examples:
        raise WayframeError("the dataset has no gold annotations to score against")
    sims: dict[str, Simulator] = {}

    def outcomes() -> Iterable[tuple[Sequence[Segment], Sequence[Segment], bool]]:
        for ex in examples:
            inst = ex.instruction
            sim = sims.get(inst.map_id) or sims.setdefault(inst.map_id, Simulator(data.map_for(inst)))
            analyses = segmenter.predict(inst.words, inst.start, sim, k=1)
            pred = tuple(sorted(analyses[0].segments)) if analyses else ()
            reached = follow_through(sim, inst.start, [s.frame for s in pred], inst.goal).success
            yield ex.segments, pred, reached

    return scores_of(outcomes())


@dataclass(frozen=True)
class CrossValidation:
    """A cross-validation run: `results` has one row per partition, fold, system and instruction
    (`model.evaluation.runs.RESULTS`), `learning` the learning-curve rows, `info` the run's settings."""

    results: pa.Table
    learning: pa.Table
    info: RunInfo
    maps: Mapping[str, nx.Graph]

    def scores(self, system: str, partition: str = "mixed") -> Scores:
        """The pooled scores of `system` over the folds of `partition`."""
        from wayframe.model.evaluation.runs import segments_of

        rows = [r for r in self.results.to_pylist() if r["system"] == system and r["partition"] == partition]
        if not rows:
            raise WayframeError(f"no results for {system} on the {partition} partition")
        return scores_of((segments_of(r["gold_segments"]), segments_of(r["pred_segments"]), r["success"]) for r in rows)

    def summary(self) -> pa.Table:
        """One row per partition and system (run order): instructions, follow_through, exact_f1,
        overlap_f1, frame_sequence_accuracy."""
        import pyarrow as pa

        rows: list[dict[str, Any]] = []
        for partition in self.info.partitions:
            for system in self.info.systems:
                s = self.scores(system, partition)
                rows.append(
                    {
                        "partition": partition,
                        "system": system,
                        "instructions": s.instructions,
                        "follow_through": s.follow_through,
                        "exact_f1": s.exact_f1,
                        "overlap_f1": s.overlap_f1,
                        "frame_sequence_accuracy": s.frame_sequence_accuracy,
                    }
                )
        return pa.Table.from_pylist(rows)

    def write(self, folder: str | os.PathLike[str]) -> Path:
        """`results.parquet` (and `learning_curve.parquet`) in `folder`, readable by `wayframe report`."""
        from wayframe.model.evaluation.runs import EvalResult, write_run

        return write_run(EvalResult(self.results, self.learning, self.info, self.maps), Path(folder))


def cross_validate(
    systems: Sequence[str | Estimator] | str = "all",
    dataset: TrainingData = None,
    *,
    partitions: Sequence[str] = PARTITIONS,
    folds: int = 4,
    seed: int = 0,
    jobs: int = 1,
    epochs: int | None = None,
    learning_fractions: Sequence[float] = (),
    progress: Callable[[Job], None] | None = None,
    source: str | None = None,
    backend: str = "joblib",
    scheduler: str | None = None,
) -> CrossValidation:
    """Partitioned k-fold cross-validation (`model.evaluation.runs`): each system trained on the other
    folds and tested on each fold, per partition; figures identical whatever `jobs` is.

    `systems`: registry names or estimators (an estimator's settings are used; one per system name),
    or "all". `epochs`: perceptron epochs of every perceptron-trained system given by name.
    `learning_fractions`: also train on these shares of each training fold (first partition).
    `dataset`: one dataset, or a list/tuple of them cross-validated as their union (e.g. two buildings
    for the `building` partition). `source` names a Dataset object's origin (folder or NAME@vN) in the
    run's metadata.
    """
    from wayframe.model.evaluation.runs import EvalConfig, evaluate

    names, settings = _systems(systems, "cross-validate")
    parts = tuple(partitions)
    config = EvalConfig(
        tuple(names),
        parts,
        folds=folds,
        seed=seed,
        epochs=epochs,
        learning_fractions=tuple(learning_fractions),
        learning_partition=parts[0] if parts else "mixed",
        settings=settings,
    )
    config.check()
    if jobs == 0:
        raise WayframeError("jobs 0: give a positive number of workers, or -1 for all cores")
    data, spec, data_parts = training_data(dataset, source)
    run = evaluate(data, config, jobs=jobs, dataset_spec=spec, progress=progress, backend=backend, scheduler=scheduler)
    info = dataclasses.replace(run.info, dataset_parts=data_parts)
    return CrossValidation(run.results, run.learning, info, run.maps)


def _systems(systems: Sequence[str | Estimator] | str, verb: str) -> tuple[list[str], dict[str, dict[str, Any]]]:
    """System names (registry names, estimators or "all") and the settings of those given as estimators."""
    from wayframe.estimators import Estimator
    from wayframe.model.systems.registry import SYSTEMS

    chosen = list(SYSTEMS) if systems == "all" else [systems] if isinstance(systems, str) else list(systems)
    names: list[str] = []
    settings: dict[str, dict[str, Any]] = {}
    for s in chosen:
        name = s.system if isinstance(s, Estimator) else s
        if name in names:
            raise WayframeError(f"system {name!r} is given twice; {verb} each system once")
        names.append(name)
        if isinstance(s, Estimator):
            settings[name] = s.training_settings()
    return names, settings


def training_data(dataset: TrainingData, source: str | None = None) -> tuple[Dataset, str | None, list[dict[str, Any]]]:
    """The dataset to train on (the union when several are given), the spec to record for it, and
    every part's spec, content hash and gold size. `source` names the whole when given."""
    from wayframe.api import dataset_source, open_dataset
    from wayframe.corpus.datasets.union import union

    given: list[DatasetLike] = list(dataset) if isinstance(dataset, list | tuple) else [cast("DatasetLike", dataset)]
    if not given:
        raise WayframeError("no training dataset given")
    opened = [open_dataset(d) for d in given]
    names = [dataset_source(d, None) or ("bundled" if d is None else f"dataset {k + 1}") for k, d in enumerate(given)]
    data = union(opened, names)
    parts = [
        {"spec": n, "hash": d.content_hash(), "size": len(d.examples())} for n, d in zip(names, opened, strict=True)
    ]
    if len(given) == 1:
        return data, dataset_source(given[0], source), parts
    return data, source or " + ".join(names), parts


@dataclass(frozen=True)
class HeldOut:
    """A held-out run: `results` has one row per system and test instruction (partition `held-out`,
    fold 0; `model.evaluation.runs.RESULTS`), `info` what was trained on what and tested on what."""

    results: pa.Table
    info: RunInfo
    maps: Mapping[str, nx.Graph]

    @property
    def learning(self) -> pa.Table:
        """No learning curve in a held-out run (an empty table, for writing the run)."""
        return self.results.slice(0, 0)

    def scores(self, system: str) -> Scores:
        """The pooled scores of `system` on the test set."""
        from wayframe.model.evaluation.held_out import HELD_OUT
        from wayframe.model.evaluation.runs import segments_of

        rows = [r for r in self.results.to_pylist() if r["system"] == system and r["partition"] == HELD_OUT]
        if not rows:
            raise WayframeError(f"no held-out results for {system}")
        return scores_of((segments_of(r["gold_segments"]), segments_of(r["pred_segments"]), r["success"]) for r in rows)

    def summary(self) -> pa.Table:
        """One row per system (run order): instructions, follow_through, frame_sequence_accuracy,
        exact_f1, overlap_f1."""
        import pyarrow as pa

        rows: list[dict[str, Any]] = []
        for system in self.info.systems:
            s = self.scores(system)
            rows.append(
                {
                    "system": system,
                    "instructions": s.instructions,
                    "follow_through": s.follow_through,
                    "frame_sequence_accuracy": s.frame_sequence_accuracy,
                    "exact_f1": s.exact_f1,
                    "overlap_f1": s.overlap_f1,
                }
            )
        return pa.Table.from_pylist(rows)

    def write(self, folder: str | os.PathLike[str]) -> Path:
        """`results.parquet` in `folder`, readable by `wayframe report`."""
        from wayframe.model.evaluation.runs import EvalResult, write_run

        return write_run(EvalResult(self.results, self.learning, self.info, self.maps), Path(folder))


def evaluate_held_out(
    systems: Sequence[str | Estimator] | str | Model = "all",
    train: TrainingData = None,
    test: DatasetLike = None,
    *,
    seed: int = 0,
    jobs: int = 1,
    epochs: int | None = None,
    progress: Callable[[Job], None] | None = None,
    source: str | None = None,
    test_source: str | None = None,
    model_file: str = "",
) -> HeldOut:
    """Train each system once on `train` (default: the bundled corpus; a list/tuple = their union)
    and score it on every gold instruction of `test`, with no cross-validation. `systems` as in
    `cross_validate`, or a trained `Model`, which is scored as it is (`train` must then be None).

    `source` / `test_source` name Dataset objects' origins in the run info; `model_file` the file a
    given Model was loaded from.
    """
    from wayframe.api import Model, dataset_source, open_dataset
    from wayframe.model.evaluation.held_out import evaluate_held_out as run_held_out
    from wayframe.model.evaluation.held_out import score_saved_model
    from wayframe.model.evaluation.runs import EvalConfig

    if test is None:
        raise WayframeError(
            "no test dataset given: held-out evaluation scores on a dataset other than the training one"
        )
    if jobs == 0:
        raise WayframeError("jobs 0: give a positive number of workers, or -1 for all cores")
    test_data = open_dataset(test)
    test_spec = dataset_source(test, test_source) or "dataset"
    if isinstance(systems, Model):
        if train is not None:
            raise WayframeError("a trained model is scored as it is: give no training dataset with it")
        t = systems.training
        run = score_saved_model(
            systems.segmenter,
            test_data,
            model_file=model_file,
            trained_on=(t.dataset if t else "") or "unknown",
            train_hash=(t.dataset_hash if t else "") or "",
            train_size=t.size if t else 0,
            test_spec=test_spec,
        )
        return HeldOut(run.results, run.info, run.maps)
    names, settings = _systems(systems, "evaluate")
    config = EvalConfig(tuple(names), seed=seed, epochs=epochs, settings=settings)
    data, spec, data_parts = training_data(train, source)
    run = run_held_out(data, test_data, config, jobs=jobs, dataset_spec=spec, test_spec=test_spec, progress=progress)
    return HeldOut(run.results, dataclasses.replace(run.info, dataset_parts=data_parts), run.maps)
