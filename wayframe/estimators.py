"""The systems as scikit-learn-style estimators: settings in the constructor (stored as given, checked
at `fit`), `get_params` / `set_params`, `fit(dataset) -> self`, then `predict` and `follow`.

One class per system family; `backend=True` is the family's map-aware variant (`crf-backend`, ...).
`estimator("fs-backend", epochs=5)` makes the estimator of a registry name.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any, ClassVar, Self

from wayframe.model.systems.settings import DEFAULT_C1, DEFAULT_C2, DEFAULT_EPOCHS, DEFAULT_MAX_ITERATIONS
from wayframe.schema.errors import WayframeError

if TYPE_CHECKING:
    from wayframe.api import DatasetLike, FollowResult, MapLike, Model, Prediction
    from wayframe.schema.pose import Pose


class Estimator:
    """Base of the estimators. `model_` is the fitted `Model` (set by `fit`)."""

    family: ClassVar[str]
    """The registry name without `-backend`."""
    model_: Model

    @classmethod
    def _param_names(cls) -> list[str]:
        return [p for p in inspect.signature(cls.__init__).parameters if p != "self"]

    def get_params(self, deep: bool = True) -> dict[str, Any]:
        """The constructor's settings, as set."""
        return {name: getattr(self, name) for name in self._param_names()}

    def set_params(self, **params: Any) -> Self:
        """Change settings (checked at the next `fit`); an unknown name is a WayframeError."""
        known = self._param_names()
        for name, value in params.items():
            if name not in known:
                raise WayframeError(
                    f"{type(self).__name__}: no setting {name!r} (its settings: {', '.join(known) or 'none'})"
                )
            setattr(self, name, value)
        return self

    def __repr__(self) -> str:
        defaults = {n: p.default for n, p in inspect.signature(type(self).__init__).parameters.items()}
        changed = {n: v for n, v in self.get_params().items() if v != defaults.get(n)}
        return f"{type(self).__name__}({', '.join(f'{n}={v!r}' for n, v in changed.items())})"

    @property
    def system(self) -> str:
        """The registry name this estimator trains."""
        return f"{self.family}-backend" if getattr(self, "backend", False) else self.family

    def training_settings(self) -> dict[str, Any]:
        """The settings `train_system` takes (all but `backend` and `seed`)."""
        return {k: v for k, v in self.get_params().items() if k not in ("backend", "seed")}

    def fit(self, dataset: DatasetLike = None, *, progress: Callable[[int, int], None] | None = None) -> Self:
        """Train on the gold annotations of `dataset` (default: the bundled corpus); returns self."""
        from wayframe.api import train

        seed = getattr(self, "seed", 0)
        self.model_ = train(self.system, dataset, seed=seed, progress=progress, **self.training_settings())
        return self

    def _fitted(self) -> Model:
        model: Model | None = getattr(self, "model_", None)
        if model is None:
            raise WayframeError(f"{self!r} is not fitted yet: call fit(dataset) first")
        return model

    def predict(
        self, text_or_tokens: str | Sequence[str], start: Pose | str, k: int = 1, *, map: MapLike = None
    ) -> list[Prediction]:
        """`Model.predict` of the fitted model."""
        return self._fitted().predict(text_or_tokens, start, k, map=map)

    def follow(self, text_or_tokens: str | Sequence[str], start: Pose | str, *, map: MapLike = None) -> FollowResult:
        """`Model.follow` of the fitted model."""
        return self._fitted().follow(text_or_tokens, start, map=map)


class Heuristic(Estimator):
    """Keyword rules and clause splitting (the paper's baseline): nothing to learn, no settings."""

    family: ClassVar[str] = "heuristic"

    def __init__(self) -> None:
        pass


class CRF(Estimator):
    """Linear-chain CRF over IOB2 tags, trained by CRFsuite's L-BFGS with L1 `c1` and L2 `c2` for at
    most `max_iterations` iterations; `backend=True` decodes only paths feasible on the map."""

    family: ClassVar[str] = "crf"

    def __init__(
        self,
        c1: float = DEFAULT_C1,
        c2: float = DEFAULT_C2,
        max_iterations: int = DEFAULT_MAX_ITERATIONS,
        backend: bool = False,
    ) -> None:
        self.c1 = c1
        self.c2 = c2
        self.max_iterations = max_iterations
        self.backend = backend


class Perceptron(Estimator):
    """The linear chain trained by the averaged perceptron for `epochs` passes (seeded order);
    `backend=True` puts the map in the decoder, in training and prediction."""

    family: ClassVar[str] = "perceptron"

    def __init__(self, epochs: int = DEFAULT_EPOCHS, backend: bool = False, seed: int = 0) -> None:
        self.epochs = epochs
        self.backend = backend
        self.seed = seed


class SemiMarkov(Estimator):
    """Semi-Markov model with atomic frame labels (Cohen & Sarawagi 2004), averaged perceptron."""

    family: ClassVar[str] = "semimarkov"

    def __init__(self, epochs: int = DEFAULT_EPOCHS, seed: int = 0) -> None:
        self.epochs = epochs
        self.seed = seed


class FrameSegment(Estimator):
    """The paper's frame-segment model (section 4), averaged perceptron; `backend=True` searches only
    frame sequences feasible on the map (`fs-backend`, the default system)."""

    family: ClassVar[str] = "fs"

    def __init__(self, epochs: int = DEFAULT_EPOCHS, backend: bool = False, seed: int = 0) -> None:
        self.epochs = epochs
        self.backend = backend
        self.seed = seed


FAMILIES: dict[str, type[Estimator]] = {c.family: c for c in (Heuristic, CRF, Perceptron, SemiMarkov, FrameSegment)}


def estimator(system: str, **params: Any) -> Estimator:
    """The estimator of registry name `system` (e.g. `crf-backend`) with `params` set."""
    from wayframe.model.systems.registry import system_spec

    spec = system_spec(system)
    family = system.removesuffix("-backend")
    est = FAMILIES[family]()
    if spec.backend:
        est.set_params(backend=True)
    return est.set_params(**params)
