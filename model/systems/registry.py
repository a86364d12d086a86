"""The registry of the eight systems (SPEC §6 order) and one entry point to train any of them.

Classes are imported lazily so that importing the registry stays cheap (numba, CRFsuite).
Each system names the training settings it takes (`model.systems.settings`); any other is refused.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from wayframe.model.systems.settings import (
    CRF_SETTINGS,
    NO_SETTINGS,
    PERCEPTRON_SETTINGS,
    normalized,
    setting_problem,
)
from wayframe.schema.errors import WayframeError

if TYPE_CHECKING:
    import networkx as nx

    from wayframe.corpus.datasets.dataset import Example
    from wayframe.corpus.world.simulator import Simulator
    from wayframe.model.decode.analysis import Analysis
    from wayframe.schema.pose import Pose
    from wayframe.schema.segments import Segment


class Segmenter(Protocol):
    """What every system offers (docs/architecture.md, "Models")."""

    @property
    def system(self) -> str: ...

    @property
    def params(self) -> dict[str, Any]:
        """The training settings it was made with (the `SystemSpec.settings` keys)."""
        ...

    def predict(self, tokens: Sequence[str], start: Pose, sim: Simulator, k: int = 1) -> list[Analysis]: ...

    def to_arrays(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]: ...


class OnlineSegmenter(Segmenter, Protocol):
    """Perceptron-trained systems also learn from one accepted annotation at a time."""

    def learn(self, tokens: Sequence[str], start: Pose, sim: Simulator, gold: Sequence[Segment]) -> bool: ...


@dataclass(frozen=True)
class SystemSpec:
    """One system: where its class lives, whether it decodes with the map, whether it learns online."""

    name: str
    module: str
    cls: str
    backend: bool
    online: bool
    description: str
    settings: Mapping[str, int | float] = field(default_factory=lambda: NO_SETTINGS)
    """The training settings the system takes, with their defaults."""
    trained_as: str = ""
    """The system whose training makes exactly this system's model ("" = its own): the map enters
    only its decoding, so with the same data and settings one training serves both (`retarget`)."""

    def load(self) -> Any:
        return getattr(importlib.import_module(self.module), self.cls)

    def resolve(self, given: Mapping[str, Any]) -> dict[str, int | float]:
        """The defaults updated by `given` (None values = default); WayframeError for a setting the
        system does not take or a value it cannot use."""
        out = dict(self.settings)
        for key, value in given.items():
            if value is None:
                continue
            if key not in self.settings:
                takes = f"its settings are {', '.join(self.settings)}" if self.settings else "it takes no settings"
                raise WayframeError(f"{self.name}: setting {key!r} does not apply ({takes})")
            problem = setting_problem(key, value)
            if problem:
                raise WayframeError(f"{self.name}: {key} {value!r}: {problem}")
            out[key] = normalized(key, value)
        return out


SYSTEMS: dict[str, SystemSpec] = {
    s.name: s
    for s in (
        SystemSpec(
            "heuristic",
            "wayframe.model.systems.heuristic",
            "Heuristic",
            False,
            False,
            "keyword rules and clause splitting, no learning",
        ),
        SystemSpec(
            "crf",
            "wayframe.model.systems.crf",
            "CRFModel",
            False,
            False,
            "linear-chain CRF over IOB2 tags (CRFsuite, L-BFGS + L2)",
            CRF_SETTINGS,
        ),
        SystemSpec(
            "crf-backend",
            "wayframe.model.systems.crf",
            "CRFModel",
            True,
            False,
            "the CRF's weights, decoded only along paths feasible on the map",
            CRF_SETTINGS,
            trained_as="crf",
        ),
        SystemSpec(
            "perceptron",
            "wayframe.model.systems.chain_perceptron",
            "ChainPerceptron",
            False,
            True,
            "the same linear chain trained with the averaged perceptron",
            PERCEPTRON_SETTINGS,
        ),
        SystemSpec(
            "perceptron-backend",
            "wayframe.model.systems.chain_perceptron",
            "ChainPerceptron",
            True,
            True,
            "linear-chain perceptron with the map-aware decoder in training and prediction",
            PERCEPTRON_SETTINGS,
        ),
        SystemSpec(
            "semimarkov",
            "wayframe.model.systems.semimarkov",
            "SemiMarkovModel",
            False,
            True,
            "semi-Markov model with segment features and atomic frames (Cohen & Sarawagi 2004)",
            PERCEPTRON_SETTINGS,
        ),
        SystemSpec(
            "fs",
            "wayframe.model.systems.frame_segment",
            "FrameSegmentModel",
            False,
            True,
            "frame-segment model: segments + one Markov chain per slot (the paper's section 4)",
            PERCEPTRON_SETTINGS,
        ),
        SystemSpec(
            "fs-backend",
            "wayframe.model.systems.frame_segment",
            "FrameSegmentModel",
            True,
            True,
            "frame-segment model searching only frame sequences feasible on the map",
            PERCEPTRON_SETTINGS,
        ),
    )
}


def system_spec(name: str) -> SystemSpec:
    """The registry entry, or a WayframeError listing the known systems."""
    try:
        return SYSTEMS[name]
    except KeyError:
        raise WayframeError(f"system {name!r}: unknown; choose one of {', '.join(SYSTEMS)}") from None


def train_system(
    name: str,
    examples: Sequence[Example],
    maps: Mapping[str, nx.Graph],
    *,
    seed: int = 0,
    progress: Callable[[int, int], None] | None = None,
    **settings: Any,
) -> Segmenter:
    """Train system `name` on `examples` (maps by id, for the backend systems).

    `settings`: the system's training settings (`SystemSpec.settings`: `epochs` for the perceptron
    systems, `c1`, `c2`, `max_iterations` for `crf*`); omitted or None = the default, any other is a
    WayframeError. `seed` orders the perceptron's passes (CRFsuite's L-BFGS does not use it).
    `progress(epoch, mistakes)` is called after each perceptron epoch.
    """
    spec = system_spec(name)
    resolved = spec.resolve(settings)
    if seed < 0:  # numpy's generators refuse it with a traceback deep in training
        raise WayframeError(f"{name}: seed {seed} must be a non-negative integer")
    if name != "heuristic" and not examples:
        raise WayframeError(f"{name}: no training examples (no gold annotations in the data)")
    if spec.backend:
        missing = sorted({ex.instruction.map_id for ex in examples} - set(maps))
        if missing:
            raise WayframeError(f"{name}: the examples use map(s) {', '.join(missing)} that are not given")
    cls = spec.load()
    if name == "heuristic":
        model: Segmenter = cls.train(examples, maps, seed=seed)
    elif spec.online:
        model = cls.train(examples, maps, seed=seed, backend=spec.backend, progress=progress, **resolved)
    else:
        model = cls.train(examples, maps, seed=seed, backend=spec.backend, **resolved)
    return model


def training_key(name: str) -> str:
    """Systems with the same key train the identical model from the same data and settings."""
    spec = system_spec(name)
    return spec.trained_as or spec.name


def retarget(model: Segmenter, name: str) -> Segmenter:
    """`model` as system `name`, which has the same `training_key`: the same weights, decoded as `name`
    decodes (e.g. a `crf` model as `crf-backend`). The argument itself when it is that system already."""
    if model.system == name:
        return model
    if training_key(model.system) != training_key(name):
        raise ValueError(f"a {model.system} model is not trained as {name} is")
    arrays, meta = model.to_arrays()
    return model_from_arrays(name, arrays, {**meta, "backend": system_spec(name).backend})


def model_from_arrays(name: str, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> Segmenter:
    """Rebuild a model of system `name` (raises ValueError/KeyError/TypeError on data that do not fit)."""
    model: Segmenter = system_spec(name).load().from_arrays(arrays, meta)
    if model.system != name:
        raise ValueError(f"the data describe a {model.system} model")
    return model
