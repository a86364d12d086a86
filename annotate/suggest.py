"""The model in the loop: k-best suggestions with where they end on the map, online learning.

No Textual here: the app calls these methods from thread workers. One lock serialises every use
of the model, because `learn` updates the weights that `predict` reads. Suggestions are cached per
instruction with the model version that made them; learning bumps the version, so `cached` (same
version) misses and the next request recomputes, while `latest` still offers the previous answer to
show at once until the fresh one arrives.
"""

from __future__ import annotations

import threading
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from wayframe.schema.errors import WayframeError
from wayframe.schema.segments import Segment

MAX_K = 5


@dataclass(frozen=True, slots=True)
class Suggestion:
    """One of the model's k best analyses, with its outcome on the map.

    `margin`: for the best, its score minus the second's (how sure the model is); for the others,
    how far below the best they score."""

    rank: int
    segments: tuple[Segment, ...]
    score: float
    margin: float
    destination: str | None
    failed_at: int | None

    def reaches(self, goal: str | None) -> bool:
        return goal is not None and self.failed_at is None and self.destination == goal


class Suggester:
    """Wraps a segmenter with `predict(tokens, start, sim, k)` and, optionally, `learn(...)`."""

    def __init__(
        self,
        model: Any,
        simulator: Callable[[str], Any],
        *,
        k: int = MAX_K,
        name: str = "",
        learned: int = 0,
        retrained_on: int | None = None,
    ) -> None:
        self.model = model
        self.name = name or type(model).__name__
        self._simulator = simulator
        self.k = max(1, min(MAX_K, k))
        self._lock = threading.Lock()
        self.version = 0
        self._cache: dict[str, tuple[int, tuple[Suggestion, ...]]] = {}
        self.learned = learned  # accepted annotations learned online (in this and earlier sessions)
        self.retrained_on = retrained_on  # gold annotations of the last retrain, if any

    def frozen(self, freeze: Callable[[Any], Any]) -> tuple[Any, int]:
        """`freeze(model)` (a copy of its arrays) taken between learning steps, with `learned`."""
        with self._lock:
            return freeze(self.model), self.learned

    def swap(self, model: Any, retrained_on: int, replay: Callable[[Any], None] | None = None) -> None:
        """Put a retrained `model` in place (`replay(model)` first teaches it, under the lock, what
        was accepted while it trained); every cached suggestion is stale from now on."""
        with self._lock:
            if replay is not None:
                replay(model)
            self.model = model
            self.version += 1
            self.retrained_on = retrained_on
            self.learned = 0

    @property
    def can_learn(self) -> bool:
        return callable(getattr(self.model, "learn", None))

    def cached(self, instruction_id: str) -> tuple[Suggestion, ...] | None:
        """Suggestions made by the current weights, or None."""
        hit = self._cache.get(instruction_id)
        return hit[1] if hit is not None and hit[0] == self.version else None

    def latest(self, instruction_id: str) -> tuple[int, tuple[Suggestion, ...]] | None:
        """(version, suggestions) of the newest answer for the instruction, perhaps from older weights."""
        return self._cache.get(instruction_id)

    def suggest(self, instruction: Any) -> tuple[Suggestion, ...]:
        """The k best analyses of `instruction` (a `corpus.dataset.Instruction`), best first."""
        hit = self.cached(instruction.id)
        if hit is not None:
            return hit
        sim = self._simulator(instruction.map_id)
        words = [t.text for t in instruction.tokens]
        with self._lock:
            version = self.version
            analyses = self.model.predict(words, instruction.start, sim, self.k) if words else []
        out = []
        for rank, a in enumerate(analyses, 1):
            if rank == 1:
                margin = a.score - analyses[1].score if len(analyses) > 1 else float("inf")
            else:
                margin = analyses[0].score - a.score
            result = sim.follow(instruction.start, [s.frame for s in a.segments])
            out.append(
                Suggestion(rank, tuple(a.segments), float(a.score), float(margin), result.destination, result.failed_at)
            )
        suggestions = tuple(out)
        old = self._cache.get(instruction.id)
        if old is None or old[0] <= version:
            self._cache[instruction.id] = (version, suggestions)
        return suggestions

    def margin(self, instruction: Any) -> float:
        """Best minus second-best score (inf when there is a single analysis): uncertainty order."""
        s = self.suggest(instruction)  # with the current weights (cached when they made it)
        return s[0].margin if s else float("inf")

    def learn(self, instruction: Any, segments: tuple[Segment, ...]) -> bool:
        """One online step from an accepted annotation; True when the weights changed."""
        if not self.can_learn or not segments:
            return False
        sim = self._simulator(instruction.map_id)
        with self._lock:
            changed = bool(self.model.learn([t.text for t in instruction.tokens], instruction.start, sim, segments))
            self.learned += 1
            if changed:
                self.version += 1
        return changed


def load_suggestion_model(path: str | None, say: Callable[[str], None] | None = None) -> tuple[Any | None, str]:
    """The model named on the command line, else the bundled warm start (`fs-backend`, trained
    once and cached by `model.default_model`; `say` hears why it waits), else the rule heuristic;
    `(None, why)` when none is available. Returns (model, description)."""
    if path:
        if not Path(path).exists():
            raise WayframeError(f"--model {path}: no such model file")
        from wayframe.model.io.modelfile import load_model

        return load_model(path), f"{Path(path).name}"
    try:
        from wayframe.model.io.default_model import default_model

        return default_model("fs-backend", on_train=say), "fs-backend (bundled)"
    except ImportError:
        pass
    try:
        from wayframe.model.systems import heuristic

        return heuristic.Heuristic(), "heuristic"
    except ImportError:
        pass
    return None, "no model available"
