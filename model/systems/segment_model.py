"""What the two segment systems share: encoded instructions, perceptron training, k-best analyses,
online learning and model-file arrays. `semimarkov` and `frame_segment` differ only in how a flat
weight vector turns into item scores (`_scores`) and into features of a structure (`_phi_items`).

Structures are item tuples `(q, r, label)` covering every token (`model.segment_decoders`):
label 0 is non-action text (`O`, one token per item), label `1 + frame.index` an action segment.
So an analysis (its segments) and a structure determine each other.

Segment length cap: the decoders consider segments of at most `max_len` tokens, fixed at training
as the longest training segment plus a margin of a quarter (at least 4 tokens) and saved in the
model file; longer segments cannot be predicted (gold ones are still learned from).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from wayframe.model.decode.analysis import Analysis, with_actions
from wayframe.model.decode.segments import Items, decode
from wayframe.model.features.segments import SEGMENT_FEATURE_VERSION, SegmentInputs, SegmentLayout, segment_inputs
from wayframe.model.features.tokens import FEATURE_VERSION, Vocabulary
from wayframe.model.systems.perceptron import PerceptronState, SparseVector, train_perceptron
from wayframe.model.systems.settings import DEFAULT_EPOCHS, LEGACY_EPOCHS
from wayframe.model.systems.sharing import shared_token_features
from wayframe.schema.frames import VALID_FRAMES
from wayframe.schema.pose import Pose
from wayframe.schema.segments import Segment

if TYPE_CHECKING:
    import networkx as nx

    from wayframe.corpus.datasets.dataset import Example
    from wayframe.corpus.world.simulator import Simulator

N_LABELS = 1 + len(VALID_FRAMES)
MAX_K = 5


MAX_STORED_INT = 10_000
"""The largest max_len or epochs a model file may give (a segment longer than this many tokens is
no route instruction)."""


def default_max_len(longest: int) -> int:
    return longest + max(4, longest // 4)


@dataclass(frozen=True)
class Encoded:
    """One instruction as the segment models see it: token feature rows (CSR) and segment inputs."""

    n: int
    tokens: tuple[np.ndarray, np.ndarray]
    segments: SegmentInputs


def kernel_inputs(x: Encoded) -> tuple[Any, ...]:
    """The arrays of `x` in the order the numba feature kernels take them (token CSR, then the
    segment inputs): `_phi(items, *kernel_inputs(x), offsets...)`."""
    sx = x.segments
    return (x.tokens[0], x.tokens[1], sx.bptr, sx.bidx, sx.has_prefix, sx.period_prefix, sx.after_exit, sx.n_boundary)


@dataclass(frozen=True)
class _Item:
    """A training instruction: encoded once, gold structure as items (`segments_to_items` of its
    sorted segments), pose table (backend only). Training compares and featurizes item tuples,
    which determine the segments and back (the decoders' `O` items are single tokens)."""

    x: Encoded
    y: Items
    succ: np.ndarray | None


def segments_to_items(segments: Sequence[Segment], n: int) -> Items:
    """Segments -> the structure covering all n tokens (`O` items fill the gaps)."""
    items: list[tuple[int, int, int]] = []
    pos = 0
    for s in sorted(segments):
        if s.start < pos or s.end > n:
            raise ValueError(f"segment [{s.start}, {s.end}) {s.frame} overlaps another or ends past {n} tokens")
        items.extend((t, t + 1, 0) for t in range(pos, s.start))
        items.append((s.start, s.end, 1 + s.frame.index))
        pos = s.end
    items.extend((t, t + 1, 0) for t in range(pos, n))
    return tuple(items)


def items_to_segments(items: Items) -> tuple[Segment, ...]:
    return tuple(Segment(q, r, VALID_FRAMES[lab - 1]) for q, r, lab in items if lab)


class SegmentModel:
    """Base of the segment systems: weights, vocabularies, decoding, training, arrays."""

    name: ClassVar[str]
    """System name without `-backend`."""
    has_backend: ClassVar[bool] = True

    def __init__(
        self,
        token_vocab: Vocabulary,
        state: PerceptronState,
        max_len: int,
        backend: bool = False,
        epochs: int = DEFAULT_EPOCHS,
    ) -> None:
        self.token_vocab = token_vocab
        self.layout = SegmentLayout.of(token_vocab)
        self.state = state
        self.max_len = int(max_len)
        self.backend = bool(backend)
        self.epochs = int(epochs)
        if self.max_len < 1:
            raise ValueError(f"max_len {self.max_len} must be positive")
        if self.backend and not self.has_backend:
            raise ValueError(f"{self.name} has no map-aware variant")
        if state.w.shape != (self.dim,):
            raise ValueError(f"{self.system} weights: {state.w.shape[0]} values, the feature layout needs {self.dim}")
        self._averaged: np.ndarray | None = None

    @property
    def system(self) -> str:
        return f"{self.name}-backend" if self.backend else self.name

    @property
    def params(self) -> dict[str, Any]:
        """The training settings: epochs (the seed only orders the passes and is not recorded)."""
        return {"epochs": self.epochs}

    @property
    def dim(self) -> int:
        return self.layout_dim(len(self.token_vocab), self.layout.size)

    # ---- what the subclasses define ------------------------------------------------------------

    def _scores(self, w: np.ndarray, x: Encoded, integral: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(seg (n, `_longest(x)`, N_LABELS), cls, trans) for `segment_decoders.decode`; `integral`:
        every weight in `w` is an integer (see `decode_items`)."""
        raise NotImplementedError

    def _phi_items(self, x: Encoded, items: Items) -> SparseVector:
        raise NotImplementedError

    def _longest(self, x: Encoded) -> int:
        """The segment lengths `_scores` tabulates for `x`: up to `max_len`, and no segment is
        longer than the instruction, so a short instruction's score tables stay small (the
        decoders never read a length past the end: the same result, less memory to fill)."""
        return min(self.max_len, x.n)

    # ---- encoding and decoding -----------------------------------------------------------------

    def encode(self, tokens: Sequence[str]) -> Encoded:
        """Through `Vocabulary.encode_tokens` (cached ids, no feature strings): the same as
        `encode_features(token_features(tokens))`, faster."""
        ids = self.token_vocab.encode_tokens(list(tokens))
        return Encoded(len(ids[0]) - 1, ids, segment_inputs(ids, self.layout))

    def encode_features(self, feature_lists: Sequence[Sequence[str]]) -> Encoded:
        """From token feature strings (`model.features.token_features`), e.g. extracted once."""
        tokens = self.token_vocab.encode(feature_lists)
        return Encoded(len(feature_lists), tokens, segment_inputs(tokens, self.layout))

    def decode_items(
        self, w: np.ndarray, x: Encoded, succ: np.ndarray | None, k: int = 1, *, integral: bool = False
    ) -> list[tuple[float, Items]]:
        """The k best structures under weights `w`. `integral=True` says every weight is an
        integer, as the raw perceptron weights are (sums of integer feature counts); the segment
        scores then come from a faster kernel that adds in another order, exactly."""
        seg, cls, trans = self._scores(w, x, integral)
        return decode(seg, cls, trans, succ, k)

    def phi(self, x: Encoded, segments: Sequence[Segment]) -> SparseVector:
        """phi(x, y) of the structure whose action segments are `segments`."""
        return self._phi_items(x, segments_to_items(segments, x.n))

    def score(self, w: np.ndarray, x: Encoded, segments: Sequence[Segment]) -> float:
        idx, vals = self.phi(x, segments)
        return float(w[idx] @ vals)

    def _succ(self, start: Pose, sim: Simulator | None) -> np.ndarray | None:
        if not self.backend:
            return None
        if sim is None:
            raise ValueError(f"{self.system} needs the map (a Simulator) to decode")
        return sim.pose_graph(start).succ

    def averaged(self) -> np.ndarray:
        if self._averaged is None:
            self._averaged = self.state.averaged()
        return self._averaged

    def predict(self, tokens: Sequence[str], start: Pose, sim: Simulator, k: int = 1) -> list[Analysis]:
        """The k best distinct analyses (k <= 5), best first; with the back end all feasible from `start`."""
        return self.predict_encoded(self.encode(tokens), start, sim, k)

    def predict_encoded(self, x: Encoded, start: Pose, sim: Simulator, k: int = 1) -> list[Analysis]:
        """`predict` from `encode_features` output (features extracted once, e.g. in a benchmark)."""
        return self._analyses(lambda w, succ, n: self.decode_items(w, x, succ, n), start, sim, k)

    def _analyses(
        self,
        decode_items: Callable[[np.ndarray, np.ndarray | None, int], list[tuple[float, Items]]],
        start: Pose,
        sim: Simulator,
        k: int,
    ) -> list[Analysis]:
        """The k best analyses from `decode_items(weights, pose table, n)` (the n best structures)."""
        if not 1 <= k <= MAX_K:
            raise ValueError(f"k must be between 1 and {MAX_K}, not {k}")
        w, succ = self.averaged(), self._succ(start, sim)

        def found(n: int) -> list[Analysis]:
            return [Analysis(items_to_segments(items), score) for score, items in decode_items(w, succ, n)]

        out = found(k)
        if any(not a.segments for a in out):  # the empty analysis is among them: one more to keep k
            out = found(k + 1)
        return with_actions(out, k)

    def learn(self, tokens: Sequence[str], start: Pose, sim: Simulator, gold: Sequence[Segment]) -> bool:
        """One online perceptron step on an accepted annotation; True if the weights changed."""
        x = self.encode(tokens)
        y = tuple(sorted(gold))
        segments_to_items(y, x.n)  # checks the segments fit the tokens
        self._averaged = None
        pred = items_to_segments(self.decode_items(self.state.w, x, self._succ(start, sim), 1)[0][1])
        if pred == y:
            self.state.tick()
            return False
        return self.state.update(self.phi(x, y), self.phi(x, pred))

    # ---- training --------------------------------------------------------------------------------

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
    ) -> SegmentModel:
        """Averaged perceptron with the same decoder as prediction (the map in the loop for a backend)."""
        from wayframe.model.systems.pose_tables import example_pose_tables

        epochs = int(epochs)
        words = [[t.text for t in ex.instruction.tokens] for ex in examples]
        feats = [shared_token_features(w) for w in words]
        token_vocab = Vocabulary.fit(feats)
        longest = max((len(s) for ex in examples for s in ex.segments), default=1)
        model = cls._empty(token_vocab, default_max_len(longest), backend, epochs)
        items = []
        for ex, f, succ in zip(examples, feats, example_pose_tables(examples, maps, backend)):
            x = model.encode_features(f)
            items.append(_Item(x, segments_to_items(tuple(sorted(ex.segments)), x.n), succ))
        train_perceptron(
            items,
            model.dim,
            model._decode_item,
            model._phi_item,
            epochs=epochs,
            seed=seed,
            state=model.state,
            progress=progress,
        )
        model._averaged = None
        return model

    @classmethod
    def _empty(cls, token_vocab: Vocabulary, max_len: int, backend: bool, epochs: int) -> SegmentModel:
        dim = cls.layout_dim(len(token_vocab), SegmentLayout.of(token_vocab).size)
        return cls(token_vocab, PerceptronState.zeros(dim), max_len, backend, epochs)

    @classmethod
    def layout_dim(cls, n_token_features: int, n_segment_rows: int) -> int:
        raise NotImplementedError

    def _decode_item(self, w: np.ndarray, item: _Item) -> Items:
        """Training's decode: `w` is the raw weight vector, integers only (it starts at zero and
        each update adds integer counts)."""
        return self.decode_items(w, item.x, item.succ, 1, integral=True)[0][1]

    def _phi_item(self, item: _Item, y: Items) -> SparseVector:
        return self._phi_items(item.x, y)

    # ---- model files -----------------------------------------------------------------------------

    def to_arrays(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        return self.state.to_arrays(), {
            "token_vocabulary": self.token_vocab.to_json(),
            "max_len": self.max_len,
            "backend": self.backend,
            "epochs": self.epochs,
            "token_feature_version": FEATURE_VERSION,
            "segment_feature_version": SEGMENT_FEATURE_VERSION,
        }

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> SegmentModel:
        for key, want in (
            ("token_feature_version", FEATURE_VERSION),
            ("segment_feature_version", SEGMENT_FEATURE_VERSION),
        ):
            if meta.get(key) != want:
                raise ValueError(f"{key} is {meta.get(key)!r}, this wayframe reads {want}")
        for key in ("token_vocabulary", "max_len", "backend"):
            if key not in meta:
                raise ValueError(f"metadata has no {key!r}")
        epochs = meta.get("epochs", LEGACY_EPOCHS)
        for key, value in (("max_len", meta["max_len"]), ("epochs", epochs)):
            if not isinstance(value, int) or isinstance(value, bool):
                raise ValueError(f"{key} must be an integer, not {value!r}")
            if not 1 <= value <= MAX_STORED_INT:  # sizes decoding arrays: bounded, or one file takes the memory
                raise ValueError(f"{key} {value} is outside 1..{MAX_STORED_INT}")
        if not isinstance(meta["backend"], bool):
            raise ValueError(f"backend must be true or false, not {meta['backend']!r}")
        return cls(
            Vocabulary.from_json(meta["token_vocabulary"]),
            PerceptronState.from_arrays(dict(arrays)),
            meta["max_len"],
            meta["backend"],
            epochs,
        )
