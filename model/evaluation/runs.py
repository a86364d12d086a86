"""Cross-validation runner: train each system on each fold of each partition, decode the test fold,
and keep one result row per (partition, fold, system, instruction) in `results.parquet`.

A job is one (partition, fold, system[, training fraction]); jobs run through joblib with
`jobs` workers. Every job is a pure function of the dataset, the partition's fold assignment and
the seed, and the rows are sorted before they are written, so the figures are identical whatever
`jobs` is (only the measured times differ). The results file is self-contained: it stores the
instruction text and tokens, the gold and predicted segments, and in its metadata the dataset
spec, version, content hash, run settings and the maps, so that every table, significance test
and error report can be recomputed later without retraining or the original dataset.
"""

from __future__ import annotations

import io
import json
import logging
import math
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from wayframe.model.evaluation.metrics import follow_through
from wayframe.model.evaluation.partitions import PAPER_PARTITIONS, PARTITIONS, assign_folds
from wayframe.schema.errors import WayframeError
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose
from wayframe.schema.segments import Segment
from wayframe.schema.tables import SEGMENT

if TYPE_CHECKING:
    import networkx as nx

    from wayframe.corpus.datasets.dataset import Dataset, Example

RESULTS_FORMAT = "wayframe-results"
RESULTS_VERSION = "1"
META_KEY = b"wayframe.results"
MAPS_KEY = b"wayframe.maps"
LEARNING_FRACTIONS: tuple[float, ...] = (0.1, 0.25, 0.5, 1.0)

RESULTS = pa.schema(
    [
        pa.field("partition", pa.string(), nullable=False),
        pa.field("fold", pa.int32(), nullable=False),
        pa.field("system", pa.string(), nullable=False),
        pa.field("fraction", pa.float64(), nullable=False),  # share of the training fold used (learning curve)
        pa.field("n_train", pa.int32(), nullable=False),
        pa.field("instruction_id", pa.string(), nullable=False),
        pa.field("giver", pa.string(), nullable=False),
        pa.field("route", pa.string(), nullable=False),
        pa.field("area", pa.string(), nullable=False),
        pa.field("map_id", pa.string(), nullable=False),
        pa.field("start", pa.string(), nullable=False),  # Pose as "J3@90"
        pa.field("goal", pa.string(), nullable=True),
        pa.field("text", pa.string(), nullable=False),
        pa.field("tokens", pa.list_(pa.string()), nullable=False),
        pa.field("gold_segments", pa.list_(SEGMENT), nullable=False),
        pa.field("pred_segments", pa.list_(SEGMENT), nullable=False),
        pa.field("gold_frames", pa.list_(pa.string()), nullable=False),
        pa.field("pred_frames", pa.list_(pa.string()), nullable=False),
        pa.field("pred_score", pa.float64(), nullable=True),  # null: the system returned no analysis
        pa.field("pred_destination", pa.string(), nullable=True),  # null: following failed
        pa.field("failed_at", pa.int32(), nullable=True),  # first infeasible predicted frame
        pa.field("success", pa.bool_(), nullable=False),
        pa.field("decode_seconds", pa.float64(), nullable=False),
        pa.field("train_seconds", pa.float64(), nullable=False),  # of the job's model (same on each of its rows)
    ]
)


@dataclass(frozen=True)
class EvalConfig:
    """What to run. `epochs`: perceptron epochs of every system trained by the perceptron (None = its
    default). `settings`: training settings by system name (`model.systems.settings`), over `epochs`.
    `learning_fractions` empty = no curve."""

    systems: tuple[str, ...]
    partitions: tuple[str, ...] = PAPER_PARTITIONS
    folds: int = 4
    seed: int = 0
    epochs: int | None = None
    learning_fractions: tuple[float, ...] = ()
    learning_partition: str = "mixed"
    settings: Mapping[str, Mapping[str, Any]] = field(default_factory=dict)

    def system_settings(self, system: str) -> dict[str, Any]:
        """The settings `system` is trained with: its defaults, `epochs` where it applies, `settings`."""
        from wayframe.model.systems.registry import system_spec

        spec = system_spec(system)
        given: dict[str, Any] = {"epochs": self.epochs} if "epochs" in spec.settings else {}
        return spec.resolve(given | dict(self.settings.get(system, {})))

    def check(self) -> None:
        if not self.systems:
            raise WayframeError("--systems: no system chosen")
        for name in self.settings:
            if name not in self.systems:
                raise WayframeError(f"settings for {name!r}, which is not among the systems evaluated")
        if self.epochs is not None and self.epochs < 1:
            raise WayframeError(f"--epochs {self.epochs}: must be at least 1")
        for s in self.systems:
            self.system_settings(s)
        for p in self.partitions:
            if p not in PARTITIONS:
                raise WayframeError(f"--partitions: {p!r} is not one of {', '.join(PARTITIONS)}")
        if not self.partitions:
            raise WayframeError("--partitions: no partition chosen")
        for f in self.learning_fractions:
            if not 0 < f <= 1:
                raise WayframeError(f"learning-curve fraction {f}: must be in (0, 1]")


@dataclass(frozen=True)
class Job:
    """One model to train and test: a system on one fold of one partition, on a share of its training fold."""

    partition: str
    fold: int
    system: str
    fraction: float = 1.0


def plan_jobs(config: EvalConfig) -> list[Job]:
    """The main jobs (systems x partitions x folds) then the learning-curve ones (fractions < 1)."""
    jobs = [Job(p, f, s) for p in config.partitions for s in config.systems for f in range(config.folds)]
    jobs += [
        Job(config.learning_partition, f, s, fr)
        for fr in sorted(set(config.learning_fractions))
        if fr < 1
        for s in config.systems
        for f in range(config.folds)
    ]
    return jobs


def plan_tasks(jobs: Sequence[Job], settings: Mapping[str, Mapping[str, Any]]) -> list[tuple[Job, ...]]:
    """`jobs` grouped by the model they train: jobs on the same (partition, fold, fraction) whose
    systems have the same `training_key` and settings (crf and crf-backend) share one training."""
    from wayframe.model.systems.registry import training_key

    groups: dict[tuple[Any, ...], list[Job]] = {}
    for job in jobs:
        given = json.dumps(dict(settings.get(job.system, {})), sort_keys=True)
        key = (job.partition, job.fold, job.fraction, training_key(job.system), given)
        groups.setdefault(key, []).append(job)
    return [tuple(group) for group in groups.values()]


TRAINING_COST: Mapping[str, float] = {
    "crf": 25.0,
    "perceptron-backend": 8.0,
    "fs-backend": 8.0,
    "semimarkov": 7.0,
    "fs": 6.0,
    "perceptron": 3.0,
    "heuristic": 0.05,
}
"""CPU seconds one fold's training took on the bundled corpus (630 instructions, default settings,
commit 3c5eed9, the README's Performance machine), by `training_key` (a system not named counts
as 1): only the order tasks are handed to the workers in, never what they compute."""


def longest_first(tasks: Sequence[tuple[Job, ...]]) -> list[tuple[Job, ...]]:
    """`tasks` with the expected longest first (cost x training share; ties keep their order), so that
    the workers finish together instead of one running the last long task alone. The rows are sorted
    before they are written, so the order changes no figure."""
    from wayframe.model.systems.registry import training_key

    def cost(task: tuple[Job, ...]) -> float:
        return TRAINING_COST.get(training_key(task[0].system), 1.0) * task[0].fraction

    return sorted(tasks, key=cost, reverse=True)


BACKENDS = ("joblib", "dask")
"""Where the fold jobs run: joblib processes on this machine, or a Dask cluster (`distributed`)."""


@dataclass(frozen=True)
class FoldData:
    """What every job reads: the examples and the maps. Sent to each worker once (Dask: scattered
    to every worker; joblib: a dataset folder each worker process reads once), never with each job."""

    examples: tuple[Example, ...]
    maps: Mapping[str, nx.Graph]


def training_subset(indices: np.ndarray, fraction: float, seed: int, fold: int) -> np.ndarray:
    """A seeded share of a training fold; smaller fractions are prefixes of larger ones (nested)."""
    if fraction >= 1:
        return indices
    order = np.random.default_rng([seed, fold, 7]).permutation(indices.size)
    keep = max(1, math.ceil(fraction * indices.size))
    return np.sort(indices[order[:keep]])


def _segments_value(segments: Sequence[Segment]) -> list[dict[str, Any]]:
    return [{"start": s.start, "end": s.end, "frame": str(s.frame)} for s in segments]


def run_job(
    job: Job,
    examples: Sequence[Example],
    folds: np.ndarray,
    maps: Mapping[str, nx.Graph],
    *,
    seed: int = 0,
    settings: Mapping[str, Any] | None = None,
) -> list[dict[str, Any]]:
    """Train `job.system` on the other folds (or a share of them) with its training `settings`,
    decode the test fold: one row each."""
    return run_task((job,), examples, folds, maps, seed=seed, settings=settings)[0][1]


def run_task(
    task: Sequence[Job],
    examples: Sequence[Example],
    folds: np.ndarray,
    maps: Mapping[str, nx.Graph],
    *,
    seed: int = 0,
    settings: Mapping[str, Any] | None = None,
) -> list[tuple[Job, list[dict[str, Any]], float]]:
    """Jobs that share one training (`plan_tasks`): train the model once, decode the test fold as
    each job's system. (job, rows, train + decode seconds) per job; each job's rows are what
    `run_job` gives it alone (the shared training time on each)."""
    from wayframe.model.systems.registry import retarget, train_system
    from wayframe.model.systems.sharing import sharing

    first = task[0]
    train_idx = training_subset(np.flatnonzero(folds != first.fold), first.fraction, seed, first.fold)
    train = [examples[i] for i in train_idx]
    t0 = time.perf_counter()
    # token features, pose tables and walks are worked out once per process, not per system and fold
    with sharing():
        model = train_system(first.system, train, maps, seed=seed, **dict(settings or {}))
        train_seconds = time.perf_counter() - t0
        out = []
        for job in task:
            t0 = time.perf_counter()
            rows = _decode_rows(job, retarget(model, job.system), len(train), train_seconds, examples, folds, maps)
            out.append((job, rows, train_seconds + time.perf_counter() - t0))
    return out


def _decode_rows(
    job: Job,
    model: Any,
    n_train: int,
    train_seconds: float,
    examples: Sequence[Example],
    folds: np.ndarray,
    maps: Mapping[str, nx.Graph],
) -> list[dict[str, Any]]:
    test = [examples[int(i)] for i in np.flatnonzero(folds == job.fold)]
    return decode_rows(
        model,
        test,
        maps,
        partition=job.partition,
        fold=job.fold,
        fraction=job.fraction,
        system=job.system,
        n_train=n_train,
        train_seconds=train_seconds,
    )


def decode_rows(
    model: Any,
    test: Sequence[Example],
    maps: Mapping[str, nx.Graph],
    *,
    partition: str,
    fold: int,
    system: str,
    fraction: float,
    n_train: int,
    train_seconds: float,
) -> list[dict[str, Any]]:
    """Decode every test example (best analysis) on its own map and follow it: one results row each
    (the layout of RESULTS), for cross-validation folds and held-out runs alike."""
    from wayframe.corpus.world.simulator import Simulator
    from wayframe.model.systems.sharing import shared_simulator

    sims: dict[str, Simulator] = {}
    rows = []
    for ex in test:
        inst = ex.instruction
        # the decode is timed with a simulator of this run's own (a backend system builds its pose
        # table in the time it is measured for); following, untimed, may use one shared process-wide
        sim = sims.get(inst.map_id) or sims.setdefault(inst.map_id, Simulator(maps[inst.map_id]))
        t0 = time.perf_counter()
        analyses = model.predict(inst.words, inst.start, sim, k=1)
        decode = time.perf_counter() - t0
        pred = tuple(sorted(analyses[0].segments)) if analyses else ()
        gold = tuple(sorted(ex.segments))
        outcome = follow_through(shared_simulator(maps[inst.map_id]), inst.start, [s.frame for s in pred], inst.goal)
        rows.append(
            {
                "partition": partition,
                "fold": fold,
                "system": system,
                "fraction": fraction,
                "n_train": n_train,
                "instruction_id": inst.id,
                "giver": inst.giver,
                "route": inst.route,
                "area": inst.area,
                "map_id": inst.map_id,
                "start": str(inst.start),
                "goal": inst.goal,
                "text": inst.text,
                "tokens": list(inst.words),
                "gold_segments": _segments_value(gold),
                "pred_segments": _segments_value(pred),
                "gold_frames": [str(s.frame) for s in gold],
                "pred_frames": [str(s.frame) for s in pred],
                "pred_score": float(analyses[0].score) if analyses else None,
                "pred_destination": outcome.destination,
                "failed_at": outcome.failed_at,
                "success": outcome.success,
                "decode_seconds": decode,
                "train_seconds": train_seconds,
            }
        )
    return rows


@dataclass(frozen=True)
class RunInfo:
    """The metadata stored with the results: what was evaluated on what, and how."""

    dataset: str
    dataset_version: str
    dataset_hash: str
    dataset_size: int
    systems: tuple[str, ...]
    partitions: tuple[str, ...]
    folds: int
    seed: int
    epochs: int | None
    learning_fractions: tuple[float, ...]
    learning_partition: str
    wayframe_version: str
    created: str
    jobs: int
    seconds: float
    format: str = RESULTS_FORMAT
    format_version: str = RESULTS_VERSION
    timings: dict[str, float] = field(default_factory=dict)  # "partition/system" -> train + decode seconds
    command: str = ""  # the command line that made the run, when it came from the CLI
    dataset_version_hash: str = ""  # the version manifest's content hash, when the dataset is NAME@vN
    settings: dict[str, dict[str, Any]] = field(default_factory=dict)  # system -> training settings used
    # the training data's parts when it is a union (`--dataset A --dataset B`): spec, content hash, size each
    dataset_parts: list[dict[str, Any]] = field(default_factory=list)
    # held-out evaluation (`model.evaluation.held_out`): the test set, and the model file when one was scored
    test_dataset: str = ""
    test_dataset_hash: str = ""
    test_dataset_size: int = 0
    model_file: str = ""
    # where the folds ran: "joblib" (`jobs` local processes) or "dask"; for dask the scheduler's
    # address ("" = a LocalCluster started for the run) and the cluster's workers when it started
    backend: str = "joblib"
    scheduler: str = ""
    workers: int = 0

    def to_json(self) -> str:
        return json.dumps(asdict(self), sort_keys=True)

    @classmethod
    def from_json(cls, text: str, where: str) -> RunInfo:
        try:
            data = json.loads(text)
            data["systems"] = tuple(data["systems"])
            data["partitions"] = tuple(data["partitions"])
            data["learning_fractions"] = tuple(data["learning_fractions"])
            return cls(**data)
        except (ValueError, KeyError, TypeError) as err:
            raise WayframeError(f"{where}: unreadable run metadata ({err})") from None


@dataclass(frozen=True)
class EvalResult:
    """Main rows (fraction 1), learning-curve rows (fraction < 1), run info and maps."""

    results: pa.Table
    learning: pa.Table
    info: RunInfo
    maps: Mapping[str, nx.Graph]


def _table(rows: list[dict[str, Any]]) -> pa.Table:
    rows = sorted(rows, key=lambda r: (r["partition"], r["fraction"], r["system"], r["fold"], r["instruction_id"]))
    return pa.Table.from_pylist(rows, schema=RESULTS)


def _dataset_version(spec: str | None) -> str:
    from wayframe.corpus.datasets.versions import is_spec

    return spec if spec and is_spec(spec) else ""


def _dataset_version_hash(spec: str | None) -> str:
    """The exported version's own content hash (`corpus.versions.table_hash`), so that a report can be
    matched to its version by hash as well as by name."""
    from wayframe.corpus.datasets.versions import version_info

    version = _dataset_version(spec)
    return str(version_info(version)["content_hash"]) if version else ""


def evaluate(
    dataset: Dataset,
    config: EvalConfig,
    *,
    jobs: int = 1,
    dataset_spec: str | None = None,
    progress: Callable[[Job], None] | None = None,
    backend: str = "joblib",
    scheduler: str | None = None,
) -> EvalResult:
    """Cross-validate `config.systems` on `dataset`'s gold examples; `progress(job)` after each job.

    `backend`: "joblib" (`jobs` local processes) or "dask": the jobs run on the Dask cluster whose
    scheduler is at `scheduler` (e.g. "tcp://10.0.0.5:8786"), or on a `LocalCluster` of `jobs`
    worker processes (2 when `jobs` is 1 or -1) started for the run when `scheduler` is None."""
    from wayframe.model.io.modelfile import wayframe_version

    config.check()
    examples = dataset.examples()
    if not examples:
        raise WayframeError("the dataset has no gold annotations to evaluate on")
    folds = {
        p: assign_folds(examples, p, config.folds, config.seed)
        for p in {*config.partitions, *([config.learning_partition] if config.learning_fractions else [])}
    }
    maps = dict(dataset.maps)
    planned = plan_jobs(config)
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    timings: dict[str, float] = {}
    settings = {s: config.system_settings(s) for s in config.systems}
    tasks = longest_first(plan_tasks(planned, settings))
    data = FoldData(tuple(examples), maps)
    cluster: dict[str, int] = {}
    try:
        for job, job_rows, seconds in _run_tasks(
            tasks, data, folds, config.seed, settings, jobs, backend, scheduler, source=dataset, cluster=cluster
        ):
            rows.extend(job_rows)
            if job.fraction == 1:
                key = f"{job.partition}/{job.system}"
                timings[key] = timings.get(key, 0.0) + seconds
            if progress is not None:
                progress(job)
    finally:
        from wayframe.model.systems import sharing as shared

        shared.clear()  # what this process memoised for the run (jobs 1)
    info = RunInfo(
        dataset=dataset_spec or "bundled",
        dataset_version=_dataset_version(dataset_spec),
        dataset_version_hash=_dataset_version_hash(dataset_spec),
        dataset_hash=dataset.content_hash(),
        dataset_size=len(examples),
        systems=config.systems,
        partitions=config.partitions,
        folds=config.folds,
        seed=config.seed,
        epochs=config.epochs,
        learning_fractions=config.learning_fractions,
        learning_partition=config.learning_partition,
        wayframe_version=wayframe_version(),
        created=datetime.now(UTC).isoformat(timespec="seconds"),
        jobs=jobs,
        seconds=time.perf_counter() - t0,
        timings=dict(sorted(timings.items())),
        settings=settings,
        backend=backend,
        scheduler=scheduler or "",
        workers=cluster.get("workers", 0),
    )
    main = [r for r in rows if r["fraction"] == 1]
    curve = [r for r in rows if r["fraction"] < 1]
    return EvalResult(_table(main), _table(curve), info, maps)


TaskResult = list[tuple[Job, list[dict[str, Any]], float]]


def _run_tasks(
    tasks: Sequence[tuple[Job, ...]],
    data: FoldData,
    folds: Mapping[str, np.ndarray],
    seed: int,
    settings: Mapping[str, Mapping[str, Any]],
    jobs: int,
    backend: str,
    scheduler: str | None,
    source: Dataset | None = None,
    cluster: dict[str, int] | None = None,
) -> Iterator[tuple[Job, list[dict[str, Any]], float]]:
    """Each task's results as it finishes. A task carries its jobs and the fold assignment of its
    partition (a small integer array); the examples and maps reach each worker once. On dask,
    `cluster["workers"]` is set to the number of workers the cluster has when the run starts."""
    if backend not in BACKENDS:
        raise WayframeError(f"backend {backend!r}: choose one of {', '.join(BACKENDS)}")
    if scheduler is not None and backend != "dask":
        raise WayframeError(f"scheduler {scheduler}: a scheduler address needs the dask backend")
    args = [(task, folds[task[0].partition], seed, settings[task[0].system]) for task in tasks]
    if backend == "dask":
        yield from _run_on_dask(args, data, jobs, scheduler, cluster if cluster is not None else {})
    elif jobs == 1:
        for task, fold_ids, s, given in args:
            yield from run_task(task, data.examples, fold_ids, data.maps, seed=s, settings=given)
    elif source is None:
        for task, fold_ids, s, given in args:
            yield from run_task(task, data.examples, fold_ids, data.maps, seed=s, settings=given)
    else:
        yield from _run_on_joblib(args, source, jobs)


def _run_on_joblib(args: list[tuple[Any, ...]], source: Dataset, jobs: int) -> Iterator[Any]:
    """Local worker processes read the run's dataset once each, from a folder in the project's own
    format written for this run (no pickles), instead of receiving it with every job."""
    import tempfile

    from joblib import Parallel, delayed

    from wayframe.corpus.datasets.dataset import save_dataset

    with tempfile.TemporaryDirectory(prefix="wayframe-eval-") as tmp:
        folder = save_dataset(source, Path(tmp) / "data", verify=False)
        runner = Parallel(n_jobs=jobs, return_as="generator_unordered")
        for results in runner(delayed(_task_from_folder)(str(folder), *a) for a in args):
            yield from results


_LOADED: dict[str, FoldData] = {}


def _task_from_folder(path: str, task: tuple[Job, ...], fold_ids: np.ndarray, seed: int, given: Any) -> TaskResult:
    """A joblib worker reads the run's dataset once (by path), then runs tasks on it."""
    from wayframe.corpus.datasets.dataset import load_dataset

    if path not in _LOADED:
        from wayframe.model.systems import sharing as shared

        _LOADED.clear()
        shared.clear()
        ds = load_dataset(path, verify=False)
        _LOADED[path] = FoldData(tuple(ds.examples()), dict(ds.maps))
    data = _LOADED[path]
    return run_task(task, data.examples, fold_ids, data.maps, seed=seed, settings=given)


def _task_on_data(data: FoldData, task: tuple[Job, ...], fold_ids: np.ndarray, seed: int, given: Any) -> TaskResult:
    return run_task(task, data.examples, fold_ids, data.maps, seed=seed, settings=given)


def _run_on_dask(
    args: list[tuple[Any, ...]], data: FoldData, jobs: int, scheduler: str | None, seen: dict[str, int]
) -> Iterator[Any]:
    try:
        from distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise WayframeError("--backend dask needs Dask's distributed scheduler: pip install 'wayframe[dask]'") from None
    cluster = None
    try:
        if scheduler is None:
            workers = jobs if jobs > 1 else 2
            cluster = LocalCluster(
                n_workers=workers,
                threads_per_worker=1,
                processes=True,
                dashboard_address=None,
                silence_logs=logging.ERROR,
            )
            client = Client(cluster)
        else:
            client = Client(scheduler, timeout="30s")
    except OSError as err:
        if cluster is not None:
            cluster.close()
        raise WayframeError(f"dask scheduler {scheduler or '(local)'}: cannot connect ({err})") from None
    try:
        seen["workers"] = len(client.scheduler_info().get("workers", {}))
        shared = client.scatter(data, broadcast=True)  # every worker holds it once; jobs name it
        futures = [client.submit(_task_on_data, shared, *a, pure=False) for a in args]
        for future in as_completed(futures):
            yield from future.result()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ---- results files -----------------------------------------------------------------------------

RESULTS_FILE = "results.parquet"
LEARNING_FILE = "learning_curve.parquet"


def write_results(table: pa.Table, info: RunInfo, maps: Mapping[str, nx.Graph], path: str | Path) -> Path:
    """Write a results table (with run info and maps in its metadata) atomically."""
    from wayframe.corpus.store import atomic_write_bytes
    from wayframe.corpus.world.floor import map_to_json

    meta = {
        META_KEY: info.to_json().encode(),
        MAPS_KEY: json.dumps({k: map_to_json(g) for k, g in sorted(maps.items())}).encode(),
    }
    table = table.replace_schema_metadata(meta)
    sink = io.BytesIO()
    pq.write_table(table, sink)
    target = Path(path)
    atomic_write_bytes(target, sink.getvalue())
    return target


def write_run(result: EvalResult, folder: str | Path) -> Path:
    """`results.parquet` (and `learning_curve.parquet` when there is a curve) in `folder`."""
    out = Path(folder)
    out.mkdir(parents=True, exist_ok=True)
    write_results(result.results, result.info, result.maps, out / RESULTS_FILE)
    if result.learning.num_rows:
        write_results(result.learning, result.info, result.maps, out / LEARNING_FILE)
    return out


@dataclass(frozen=True)
class LoadedResults:
    table: pa.Table
    info: RunInfo
    maps: Mapping[str, nx.Graph]


def read_results(path: str | Path) -> LoadedResults:
    """Read a results file written by `write_results`, refusing anything else with one line."""
    import networkx as nx

    from wayframe.corpus.world.floor import check_map

    p = Path(path)
    if p.is_dir():
        p = p / RESULTS_FILE
    if not p.exists():
        raise WayframeError(f"{p}: no such results file")
    try:
        pf = pq.ParquetFile(p)
        table = pf.read()
    except (pa.ArrowException, OSError) as err:
        raise WayframeError(f"{p}: not a readable Parquet file ({str(err).splitlines()[0]})") from None
    meta = table.schema.metadata or {}
    if META_KEY not in meta:
        raise WayframeError(f"{p}: not a wayframe results file (no {META_KEY.decode()} metadata)")
    info = RunInfo.from_json(meta[META_KEY].decode(), str(p))
    if info.format != RESULTS_FORMAT or info.format_version != RESULTS_VERSION:
        raise WayframeError(
            f"{p}: results format {info.format} v{info.format_version} is not {RESULTS_FORMAT} v{RESULTS_VERSION}"
        )
    missing = [f.name for f in RESULTS if f.name not in table.column_names]
    if missing:
        raise WayframeError(f"{p}: missing column(s) {', '.join(missing)}")
    wrong = [f.name for f in RESULTS if not table.schema.field(f.name).type.equals(f.type)]
    if wrong:
        raise WayframeError(f"{p}: column(s) {', '.join(wrong)} have the wrong type")
    maps: dict[str, nx.Graph] = {}
    try:
        for map_id, text in json.loads(meta.get(MAPS_KEY, b"{}")).items():
            maps[map_id] = check_map(nx.node_link_graph(json.loads(text), edges="edges"), f"{p}: map {map_id}")
    except (ValueError, KeyError, TypeError) as err:
        raise WayframeError(f"{p}: unreadable maps in the metadata ({err})") from None
    return LoadedResults(table.select(RESULTS.names).cast(RESULTS), info, maps)


def segments_of(value: Sequence[Mapping[str, Any]]) -> tuple[Segment, ...]:
    """A stored segment list back to Segments."""
    return tuple(Segment(int(v["start"]), int(v["end"]), Frame.parse(v["frame"])) for v in value)


def pose_of(text: str) -> Pose:
    return Pose.parse(text)
