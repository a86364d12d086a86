"""Wayframe: route instructions in free English -> action frames -> a destination on the map.

The public API (docs/api.md). Names are imported on first use, so `import wayframe` stays cheap
(no numba, CRFsuite, pandas, scipy, scikit-learn, matplotlib or Textual until a model needs them).

    import wayframe as w
    model = w.train("crf", w.load_dataset(), max_iterations=50)
    print(model.follow("take the second door on the left", "J6@0").destination)
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from wayframe.api import FollowResult, Model, Prediction, default_model, load_model, train
    from wayframe.corpus.datasets.dataset import load_dataset
    from wayframe.corpus.world.floor import default_map, load_map
    from wayframe.corpus.world.simulator import Simulator
    from wayframe.estimators import CRF, Estimator, FrameSegment, Heuristic, Perceptron, SemiMarkov, estimator
    from wayframe.schema.frames import Frame
    from wayframe.schema.pose import Pose
    from wayframe.schema.segments import Segment
    from wayframe.scoring import CrossValidation, HeldOut, Scores, cross_validate, evaluate_held_out, score

    __version__: str

_EXPORTS: dict[str, str] = {
    "load_dataset": "wayframe.corpus.datasets.dataset",
    "load_map": "wayframe.corpus.world.floor",
    "default_map": "wayframe.corpus.world.floor",
    "Simulator": "wayframe.corpus.world.simulator",
    "Frame": "wayframe.schema.frames",
    "Pose": "wayframe.schema.pose",
    "Segment": "wayframe.schema.segments",
    "train": "wayframe.api",
    "load_model": "wayframe.api",
    "default_model": "wayframe.api",
    "Model": "wayframe.api",
    "Prediction": "wayframe.api",
    "FollowResult": "wayframe.api",
    "Scores": "wayframe.scoring",
    "score": "wayframe.scoring",
    "cross_validate": "wayframe.scoring",
    "CrossValidation": "wayframe.scoring",
    "evaluate_held_out": "wayframe.scoring",
    "HeldOut": "wayframe.scoring",
    "Estimator": "wayframe.estimators",
    "estimator": "wayframe.estimators",
    "Heuristic": "wayframe.estimators",
    "CRF": "wayframe.estimators",
    "Perceptron": "wayframe.estimators",
    "SemiMarkov": "wayframe.estimators",
    "FrameSegment": "wayframe.estimators",
}

__all__ = [
    "load_dataset",
    "load_map",
    "default_map",
    "Simulator",
    "Frame",
    "Pose",
    "Segment",
    "train",
    "load_model",
    "default_model",
    "Model",
    "Prediction",
    "FollowResult",
    "Scores",
    "score",
    "cross_validate",
    "CrossValidation",
    "evaluate_held_out",
    "HeldOut",
    "Estimator",
    "estimator",
    "Heuristic",
    "CRF",
    "Perceptron",
    "SemiMarkov",
    "FrameSegment",
    "__version__",
]


def __getattr__(name: str) -> Any:
    if name == "__version__":
        from importlib.metadata import PackageNotFoundError, version

        try:
            value: Any = version("wayframe")
        except PackageNotFoundError:
            value = "0+unknown"
    elif name in _EXPORTS:
        value = getattr(importlib.import_module(_EXPORTS[name]), name)
    else:
        raise AttributeError(f"module 'wayframe' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
