"""`perceptron` and `perceptron-backend`: the linear chain over IOB2 tags trained with the averaged
perceptron (Collins 2002). The backend variant decodes with the map-aware Viterbi both in training
and in prediction, so the weights learn to rank only among paths the map allows.

Weight vector layout (one flat `w`, F features, T = 37 tags): `state[F, T] | trans[T, T] | start[T]`.
The label set is O plus the frames seen in training (and any frame an online `learn` step sees).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from wayframe.model.decode.analysis import Analysis
from wayframe.model.decode.chain import N_FRAMES, N_TAGS, ChainScorer, best_tags, frames_to_mask, tags_to_ids
from wayframe.model.features.tokens import Vocabulary
from wayframe.model.jit import njit
from wayframe.model.systems.perceptron import PerceptronState, SparseVector, train_perceptron
from wayframe.model.systems.settings import DEFAULT_EPOCHS, LEGACY_EPOCHS
from wayframe.model.systems.sharing import shared_token_features
from wayframe.schema.pose import Pose
from wayframe.schema.segments import Segment, segments_to_bio

if TYPE_CHECKING:
    import networkx as nx

    from wayframe.corpus.datasets.dataset import Example
    from wayframe.corpus.world.simulator import Simulator


@dataclass(frozen=True)
class _Item:
    """One training instruction, encoded once: features (CSR), gold tag ids, pose table (backend)."""

    encoded: tuple[np.ndarray, np.ndarray]
    y: tuple[int, ...]
    succ: np.ndarray | None


_NO_MAP = np.zeros((1, N_FRAMES), np.int64)
"""The pose table `best_tags` takes without a map (unread)."""


def _pose_table(succ: np.ndarray | None) -> np.ndarray | None:
    """A pose table as `best_tags` takes it: int64, C order, writable (one array type, so the
    kernel is compiled once; `PoseGraph.succ` is a read-only int32 table)."""
    return None if succ is None else np.require(succ, np.int64, ["C", "W"])


def weight_dim(n_features: int) -> int:
    return n_features * N_TAGS + N_TAGS * N_TAGS + N_TAGS


def split_weights(w: np.ndarray, n_features: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Views of the flat vector as (state[F, T], trans[T, T], start[T]); no copy."""
    a, b = n_features * N_TAGS, n_features * N_TAGS + N_TAGS * N_TAGS
    return w[:a].reshape(n_features, N_TAGS), w[a:b].reshape(N_TAGS, N_TAGS), w[b:]


def chain_phi(encoded: tuple[np.ndarray, np.ndarray], y: Sequence[int], n_features: int) -> SparseVector:
    """phi(x, y): one count per (token feature, tag), per (tag, next tag) and for the first tag."""
    indptr, indices = encoded
    if len(y) != indptr.shape[0] - 1:
        raise ValueError(f"{len(y)} tags for {indptr.shape[0] - 1} tokens")
    idx = _chain_phi_ids(indptr, indices, np.asarray(y, dtype=np.int64), n_features * N_TAGS)
    return idx, np.ones(idx.size)


@njit(cache=True)
def _chain_phi_ids(indptr: np.ndarray, indices: np.ndarray, tags: np.ndarray, base: int) -> np.ndarray:
    """The weight ids of `chain_phi`: state ids token by token, then transitions, then the start."""
    n = tags.shape[0]
    if n == 0:
        return np.zeros(0, np.int64)
    out = np.empty(indptr[n] - indptr[0] + n, np.int64)
    m = 0
    for i in range(n):
        for a in range(indptr[i], indptr[i + 1]):
            out[m] = indices[a] * N_TAGS + tags[i]
            m += 1
    for i in range(n - 1):
        out[m] = base + tags[i] * N_TAGS + tags[i + 1]
        m += 1
    out[m] = base + N_TAGS * N_TAGS + tags[0]
    return out


class ChainPerceptron:
    """Averaged-perceptron linear chain; `backend=True` is `perceptron-backend`."""

    def __init__(
        self,
        vocabulary: Vocabulary,
        state: PerceptronState,
        labels: np.ndarray,
        backend: bool,
        epochs: int = DEFAULT_EPOCHS,
    ) -> None:
        if state.w.shape != (weight_dim(len(vocabulary)),):
            raise ValueError(
                f"perceptron weights: {state.w.shape[0]} values do not fit {len(vocabulary)} features x {N_TAGS} tags"
            )
        self.vocabulary = vocabulary
        self.state = state
        self.labels = np.asarray(labels, dtype=bool)
        self.backend = bool(backend)
        self.epochs = int(epochs)
        self._averaged: ChainScorer | None = None
        # training: per item (by id), its gold tags and its last prediction, as search hints
        self._hints: dict[int, np.ndarray] = {}

    @property
    def system(self) -> str:
        return "perceptron-backend" if self.backend else "perceptron"

    @property
    def params(self) -> dict[str, Any]:
        """The training settings: epochs (the seed only orders the passes and is not recorded)."""
        return {"epochs": self.epochs}

    # ---- training ---------------------------------------------------------------------------

    @classmethod
    def train(
        cls,
        examples: Sequence[Example],
        maps: Mapping[str, nx.Graph],
        *,
        seed: int = 0,
        epochs: int = DEFAULT_EPOCHS,
        backend: bool = False,
        progress: Callable[[int, int], None] | None = None,
    ) -> ChainPerceptron:
        from wayframe.model.systems.pose_tables import example_pose_tables

        epochs = int(epochs)
        feats = [shared_token_features([t.text for t in ex.instruction.tokens]) for ex in examples]
        vocabulary = Vocabulary.fit(feats)
        items = []
        for ex, f, succ in zip(examples, feats, example_pose_tables(examples, maps, backend)):
            y = tags_to_ids(segments_to_bio(ex.segments, len(f)))
            items.append(_Item(vocabulary.encode(f), y, _pose_table(succ)))
        labels = frames_to_mask({s.frame.index for ex in examples for s in ex.segments})
        model = cls(vocabulary, PerceptronState.zeros(weight_dim(len(vocabulary))), labels, backend, epochs)
        train_perceptron(
            items,
            weight_dim(len(vocabulary)),
            model._decode_raw,
            model._phi,
            epochs=epochs,
            seed=seed,
            state=model.state,
            progress=progress,
        )
        model._hints.clear()
        return model

    def _scorer(self, w: np.ndarray) -> ChainScorer:
        state, trans, start = split_weights(w, len(self.vocabulary))
        return ChainScorer(self.vocabulary, state, trans, start, self.labels)

    def _decode_raw(self, w: np.ndarray, item: _Item, remember: bool = True) -> tuple[int, ...]:
        """The best tags under the raw weights `w` (training). With the map, the gold tags and this
        item's last prediction are feasible (or repaired) sequences whose scores make a close
        pruning floor for the map-aware search; the result does not change. `remember`: keep this
        prediction as the item's next hint."""
        state, trans, start = split_weights(w, len(self.vocabulary))
        n = len(item.y)
        hints = self._hints.get(id(item)) if remember else None
        if hints is None or hints.shape[1] != n:
            hints = np.array([item.y], np.int64).reshape(1, n)
        succ = item.succ if item.succ is not None else _NO_MAP
        tags = best_tags(state, trans, start, self.labels, *item.encoded, succ, hints, item.succ is not None)
        if remember and item.succ is not None:
            if hints.shape[0] == 1:
                hints = np.vstack([hints, tags[None, :]])
            else:
                hints[1] = tags
            self._hints[id(item)] = hints
        return tuple(tags.tolist())

    def _phi(self, item: _Item, y: tuple[int, ...]) -> SparseVector:
        return chain_phi(item.encoded, y, len(self.vocabulary))

    # ---- prediction and online learning -----------------------------------------------------

    def predict(self, tokens: Sequence[str], start: Pose, sim: Simulator, k: int = 1) -> list[Analysis]:
        if self._averaged is None:
            self._averaged = self._scorer(self.state.averaged())
        return self._averaged.analyses(tokens, start, sim, k, self.backend)

    def learn(self, tokens: Sequence[str], start: Pose, sim: Simulator, gold: Sequence[Segment]) -> bool:
        """One online perceptron step on an accepted annotation; True if the weights changed."""
        tokens = list(tokens)
        for s in gold:
            self.labels[1 + 2 * s.frame.index] = self.labels[2 + 2 * s.frame.index] = True
        succ = _pose_table(sim.pose_graph(start).succ) if self.backend else None
        item = _Item(self.vocabulary.encode_tokens(tokens), tags_to_ids(segments_to_bio(gold, len(tokens))), succ)
        self._averaged = None
        pred = self._decode_raw(self.state.w, item, remember=False)
        if pred == item.y:
            self.state.tick()
            return False
        return self.state.update(self._phi(item, item.y), self._phi(item, pred))

    # ---- model files ------------------------------------------------------------------------

    def to_arrays(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        arrays = self.state.to_arrays()
        arrays["labels"] = self.labels.copy()
        return arrays, {"vocabulary": self.vocabulary.to_json(), "backend": self.backend, "epochs": self.epochs}

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> ChainPerceptron:
        vocabulary = Vocabulary.from_json(meta["vocabulary"])
        labels = np.asarray(arrays["labels"])
        if labels.shape != (N_TAGS,) or labels.dtype != bool:
            raise ValueError(f"labels: expected {N_TAGS} booleans, got {labels.dtype} {labels.shape}")
        return cls(
            vocabulary,
            PerceptronState.from_arrays(dict(arrays)),
            labels.copy(),
            bool(meta["backend"]),
            int(meta.get("epochs", LEGACY_EPOCHS)),
        )
