"""Train, load, save and use a segmentation model: instruction text -> analyses -> a route on a map.

`Model` wraps one trained system (`model.systems`) with what its file records. Maps: `predict` and
`follow` take `map=` (a networkx map, a `Simulator`, or a map file/folder path); without it they use
the bundled default floor. A start is a `Pose` or its text `"NODE@HEADING"`.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeAlias

from wayframe.schema.errors import WayframeError
from wayframe.schema.frames import Frame
from wayframe.schema.pose import Pose
from wayframe.schema.segments import Segment

if TYPE_CHECKING:
    import networkx as nx

    from wayframe.corpus.datasets.dataset import Dataset
    from wayframe.corpus.world import simulator
    from wayframe.model.io.modelfile import TrainingInfo
    from wayframe.model.systems.registry import Segmenter

DatasetLike: TypeAlias = "Dataset | str | os.PathLike[str] | None"
"""A `Dataset`, a dataset folder or `NAME@vN` version, or None for the bundled corpus."""
MapLike: TypeAlias = "nx.Graph | simulator.Simulator | str | os.PathLike[str] | None"
"""A map graph, a `Simulator` on one, a map file or folder, or None for the bundled default floor."""
MAX_K = 5


@dataclass(frozen=True)
class Prediction:
    """One analysis of an instruction: its tokens, the segments found (sorted) and the model's score."""

    tokens: tuple[str, ...]
    segments: tuple[Segment, ...]
    score: float

    @property
    def frames(self) -> tuple[Frame, ...]:
        """The frame sequence the back end follows."""
        return tuple(s.frame for s in self.segments)

    def phrase(self, segment: Segment) -> str:
        """The words of `segment`, joined by spaces."""
        return " ".join(self.tokens[segment.start : segment.end])


@dataclass(frozen=True)
class FollowResult:
    """An analysis followed on the map from `start`: where it leads, or at which frame and why it fails.

    `outcome` is the simulator's own result (poses and paths per frame); `map` the graph walked.
    """

    prediction: Prediction
    start: Pose
    outcome: simulator.FollowResult
    map: nx.Graph = field(repr=False)

    @property
    def tokens(self) -> tuple[str, ...]:
        return self.prediction.tokens

    @property
    def segments(self) -> tuple[Segment, ...]:
        return self.prediction.segments

    @property
    def frames(self) -> tuple[Frame, ...]:
        return self.prediction.frames

    @property
    def score(self) -> float:
        return self.prediction.score

    @property
    def route(self) -> tuple[str, ...]:
        """Every node walked, start first (up to the failing frame when following fails)."""
        return self.outcome.route

    @property
    def destination(self) -> str | None:
        """The node reached, None when following fails."""
        return self.outcome.destination

    @property
    def ok(self) -> bool:
        """Every frame was feasible."""
        return self.outcome.ok

    @property
    def failed_at(self) -> int | None:
        """Index of the first infeasible frame (and segment), None when all ran."""
        return self.outcome.failed_at

    @property
    def reason(self) -> str:
        """Why following fails ("" when it does not)."""
        return self.outcome.reason

    def reaches(self, goal: str) -> bool:
        return self.outcome.reaches(goal)


def tokens_of(text_or_tokens: str | Sequence[str]) -> tuple[str, ...]:
    """A text tokenized with the project's tokenizer, or a token sequence as given; never empty."""
    if isinstance(text_or_tokens, str):
        from wayframe.corpus.datasets.tokenizer import token_texts

        tokens = tuple(token_texts(text_or_tokens))
    else:
        tokens = tuple(str(t) for t in text_or_tokens)
    if not tokens:
        raise WayframeError("the instruction is empty: nothing to follow")
    return tokens


def map_graph(map: MapLike = None) -> nx.Graph:
    """The graph `map` names (see `MapLike`)."""
    from wayframe.corpus.world.floor import default_map, load_map
    from wayframe.corpus.world.simulator import Simulator

    if map is None:
        return default_map()
    if isinstance(map, Simulator):
        return map.graph
    if isinstance(map, str | os.PathLike):
        return load_map(map)
    return map


def start_pose(start: Pose | str, graph: nx.Graph, where: str = "start") -> Pose:
    """`start` as a Pose on a hallway node of `graph`; WayframeError (prefixed by `where`) otherwise."""
    pose = Pose.parse(start) if isinstance(start, str) else start
    if pose.node not in graph:
        raise WayframeError(f"{where} {pose}: map {graph.graph.get('name', '?')!r} has no node {pose.node!r}")
    if graph.nodes[pose.node].get("kind") == "room":
        raise WayframeError(f"{where} {pose}: {pose.node} is a room; start poses are on hallway nodes")
    return pose


@dataclass(frozen=True, eq=False)
class Model:
    """A trained segmenter. `params` are the settings it was trained with; `training` what on."""

    segmenter: Segmenter
    training: TrainingInfo | None = None
    _simulators: dict[int, tuple[nx.Graph, simulator.Simulator]] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    @property
    def system(self) -> str:
        """The system's registry name, e.g. `fs-backend`."""
        return self.segmenter.system

    @property
    def params(self) -> dict[str, Any]:
        """The training settings (`epochs`, or `c1`, `c2`, `max_iterations`; none for the heuristic)."""
        return self.segmenter.params

    def simulator(self, map: MapLike = None) -> simulator.Simulator:
        """The simulator for `map`, kept per graph (it caches walks the decoders ask for again)."""
        from wayframe.corpus.world.simulator import Simulator

        if isinstance(map, Simulator):
            return map
        graph = map_graph(map)
        cached = self._simulators.get(id(graph))
        if cached is None or cached[0] is not graph:
            cached = self._simulators[id(graph)] = (graph, Simulator(graph))
        return cached[1]

    def predict(
        self, text_or_tokens: str | Sequence[str], start: Pose | str, k: int = 1, *, map: MapLike = None
    ) -> list[Prediction]:
        """The k (1..5) best analyses, best first; a backend system only returns ones feasible on the map."""
        if not 1 <= k <= MAX_K:
            raise WayframeError(f"k {k}: must be between 1 and {MAX_K}")
        tokens = tokens_of(text_or_tokens)
        sim = self.simulator(map)
        pose = start_pose(start, sim.graph)
        return [
            Prediction(tokens, tuple(a.segments), float(a.score)) for a in self.segmenter.predict(tokens, pose, sim, k)
        ]

    def follow(self, text_or_tokens: str | Sequence[str], start: Pose | str, *, map: MapLike = None) -> FollowResult:
        """The best analysis followed on the map."""
        return self.follow_best(text_or_tokens, start, 1, map=map)[0]

    def follow_best(
        self, text_or_tokens: str | Sequence[str], start: Pose | str, k: int, *, map: MapLike = None
    ) -> list[FollowResult]:
        """The k best analyses, each followed on the map, best first."""
        sim = self.simulator(map)
        pose = start_pose(start, sim.graph)
        return [
            FollowResult(p, pose, sim.follow(pose, p.frames), sim.graph)
            for p in self.predict(text_or_tokens, pose, k, map=sim)
        ]

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the model file (`model.io.modelfile`: arrays + JSON metadata, never a pickle), atomically."""
        from wayframe.model.io.modelfile import save_model

        return save_model(self.segmenter, path, self.training)


def open_dataset(dataset: DatasetLike = None) -> Dataset:
    """`dataset` loaded (checked) when it is a spec, as given when it is a Dataset."""
    from wayframe.corpus.datasets.dataset import Dataset, load_dataset

    return dataset if isinstance(dataset, Dataset) else load_dataset(dataset)


def dataset_source(dataset: DatasetLike, source: str | None) -> str | None:
    """What to record as the dataset's spec: `source` when given, else the spec `dataset` is."""
    if source is not None:
        return source
    return os.fspath(dataset) if isinstance(dataset, str | os.PathLike) else None


def train(
    system: str,
    dataset: DatasetLike = None,
    *,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
    source: str | None = None,
    **params: Any,
) -> Model:
    """Train `system` (a registry name: heuristic, crf, crf-backend, perceptron, perceptron-backend,
    semimarkov, fs, fs-backend) on the gold annotations of `dataset` (default: the bundled corpus).

    `params`: the system's training settings (`epochs` for the perceptron systems; `c1`, `c2`,
    `max_iterations` for crf*); omitted ones keep their defaults, any other is a WayframeError.
    `seed` orders the perceptron's passes. `progress(epoch, mistakes)` after each perceptron epoch.
    `source` names the data in the model file when `dataset` is a Dataset object.
    """
    from wayframe.model.io.modelfile import TrainingInfo
    from wayframe.model.systems.registry import train_system

    data = open_dataset(dataset)
    examples = data.examples()
    segmenter = train_system(system, examples, data.maps, seed=seed, progress=progress, **params)
    name = dataset_source(dataset, source) or ("bundled corpus" if dataset is None else "")
    return Model(segmenter, TrainingInfo.of(examples, name, data.content_hash()))


def load_model(path: str | os.PathLike[str]) -> Model:
    """The model saved at `path`, checked (a corrupt, foreign or incompatible file is a WayframeError)."""
    from wayframe.model.io.modelfile import read_model

    loaded = read_model(path)
    return Model(loaded.model, loaded.training)


def default_model(system: str = "fs-backend", *, on_train: Callable[[str], None] | None = None) -> Model:
    """The `system` model trained on the bundled corpus with default settings: the shipped file for
    fs-backend, else trained once and cached (`model.io.default_model`); `on_train(message)` before training."""
    from wayframe.model.io import default_model as defaults

    return Model(defaults.default_model(system, on_train=on_train))
