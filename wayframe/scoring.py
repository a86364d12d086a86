"""Scoring on data a model never saw (`score`), and cross-validation (`cross_validate`, what
`wayframe evaluate` runs). Measures are `model.evaluation.metrics`' (SPEC §5), pooled over instructions."""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from wayframe.model.evaluation.metrics import Counts, overlap_counts, pooled_per_frame, total
from wayframe.model.evaluation.metrics import exact_counts as exact_match_counts
from wayframe.schema.errors import WayframeError
from wayframe.schema.segments import Segment

if TYPE_CHECKING:
    import networkx as nx
    import pyarrow as pa

    from wayframe.api import DatasetLike, Model
    from wayframe.estimators import Estimator
    from wayframe.model.evaluation.runs import Job, RunInfo

PARTITIONS = ("mixed", "giver", "start")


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
        frames_exact=sum([s.frame for s in g] == [s.frame for s in p] for g, p in pairs),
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
    dataset: DatasetLike = None,
    *,
    partitions: Sequence[str] = PARTITIONS,
    folds: int = 4,
    seed: int = 0,
    jobs: int = 1,
    epochs: int | None = None,
    learning_fractions: Sequence[float] = (),
    progress: Callable[[Job], None] | None = None,
    source: str | None = None,
) -> CrossValidation:
    """Partitioned k-fold cross-validation (`model.evaluation.runs`): each system trained on the other
    folds and tested on each fold, per partition; figures identical whatever `jobs` is.

    `systems`: registry names or estimators (an estimator's settings are used; one per system name),
    or "all". `epochs`: perceptron epochs of every perceptron-trained system given by name.
    `learning_fractions`: also train on these shares of each training fold (first partition).
    `source` names a Dataset object's origin (folder or NAME@vN) in the run's metadata.
    """
    from wayframe.api import dataset_source, open_dataset
    from wayframe.estimators import Estimator
    from wayframe.model.evaluation.runs import EvalConfig, evaluate
    from wayframe.model.systems.registry import SYSTEMS

    chosen = list(SYSTEMS) if systems == "all" else [systems] if isinstance(systems, str) else list(systems)
    names: list[str] = []
    settings: dict[str, dict[str, Any]] = {}
    for s in chosen:
        name = s.system if isinstance(s, Estimator) else s
        if name in names:
            raise WayframeError(f"system {name!r} is given twice; cross-validate each system once")
        names.append(name)
        if isinstance(s, Estimator):
            settings[name] = s.training_settings()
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
    data = open_dataset(dataset)
    run = evaluate(data, config, jobs=jobs, dataset_spec=dataset_source(dataset, source), progress=progress)
    return CrossValidation(run.results, run.learning, run.info, run.maps)
