"""`crf` and `crf-backend`: a linear-chain CRF over IOB2 tags trained by CRFsuite (L-BFGS, L2).

CRFsuite trains; we read the learned weights out of `Tagger.info()` into transition and state
matrices and decode with our own Viterbi (`model.linear_chain`), so that `crf-backend` can put the
pose into the search with exactly the same weights. CRFsuite has no start-transition weights, so
`start` is zero. The label set is what CRFsuite knows: O plus the tags seen in training.
Decoding is IOB2-constrained (CRFsuite's own tagger is not; a test checks both agree wherever
the tagger's output is well formed, and that the unconstrained decoder equals the tagger always).
"""

from __future__ import annotations

import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from wayframe.model.decode.analysis import Analysis
from wayframe.model.decode.chain import N_TAGS, TAG_ID, ChainScorer
from wayframe.model.features.tokens import Vocabulary
from wayframe.model.systems.settings import DEFAULT_C1, DEFAULT_C2, DEFAULT_MAX_ITERATIONS
from wayframe.model.systems.sharing import shared_token_features
from wayframe.schema.pose import Pose
from wayframe.schema.segments import segments_to_bio

if TYPE_CHECKING:
    import networkx as nx

    from wayframe.corpus.datasets.dataset import Example
    from wayframe.corpus.world.simulator import Simulator

DEFAULT_ITERATIONS = DEFAULT_MAX_ITERATIONS
"""L-BFGS iterations (`max_iterations` overrides)."""


def train_crfsuite(
    sequences: Sequence[tuple[list[list[str]], list[str]]],
    path: str | Path,
    *,
    c1: float = DEFAULT_C1,
    c2: float = DEFAULT_C2,
    max_iterations: int = DEFAULT_ITERATIONS,
) -> Path:
    """Train CRFsuite (L-BFGS with L1 `c1` and L2 `c2`) on (token feature strings, tags) pairs;
    writes its model file."""
    import pycrfsuite

    trainer = pycrfsuite.Trainer(algorithm="lbfgs", verbose=False)
    trainer.set_params({"c1": float(c1), "c2": float(c2), "max_iterations": int(max_iterations)})
    for xseq, yseq in sequences:
        trainer.append(xseq, yseq)
    trainer.train(str(path))
    return Path(path)


def scorer_from_crfsuite(path: str | Path, vocabulary: Vocabulary) -> ChainScorer:
    """Read a CRFsuite model's weights into our (state, trans) matrices over `vocabulary`."""
    import pycrfsuite

    tagger = pycrfsuite.Tagger()
    tagger.open(str(path))
    try:
        info = tagger.info()
    finally:
        tagger.close()
    state = np.zeros((len(vocabulary), N_TAGS))
    trans = np.zeros((N_TAGS, N_TAGS))
    labels = np.zeros(N_TAGS, dtype=bool)
    for label in info.labels:
        labels[TAG_ID[label]] = True
    for (attr, label), weight in info.state_features.items():
        j = vocabulary.index.get(attr)
        if j is not None:
            state[j, TAG_ID[label]] = weight
    for (a, b), weight in info.transitions.items():
        trans[TAG_ID[a], TAG_ID[b]] = weight
    return ChainScorer(vocabulary, state, trans, np.zeros(N_TAGS), labels)


def crf_sequences(examples: Sequence[Example]) -> list[tuple[list[list[str]], list[str]]]:
    """(token features, gold IOB2 tags) per example: the same features every model uses."""
    out = []
    for ex in examples:
        feats = shared_token_features([t.text for t in ex.instruction.tokens])
        out.append((feats, segments_to_bio(ex.segments, len(feats))))
    return out


class CRFModel:
    """CRF weights decoded plainly (`crf`) or with the pose in the state (`crf-backend`)."""

    def __init__(self, scorer: ChainScorer, backend: bool, params: Mapping[str, Any] | None = None) -> None:
        self.scorer = scorer
        self.backend = bool(backend)
        # files written before c1 was a setting trained with c1 = 0
        self._params = {"c1": DEFAULT_C1, "c2": DEFAULT_C2, "max_iterations": DEFAULT_ITERATIONS, **(params or {})}

    @property
    def params(self) -> dict[str, Any]:
        """c1, c2 and max_iterations of the training."""
        return dict(self._params)

    @property
    def system(self) -> str:
        return "crf-backend" if self.backend else "crf"

    @classmethod
    def train(
        cls,
        examples: Sequence[Example],
        maps: Mapping[str, nx.Graph],
        *,
        seed: int = 0,
        backend: bool = False,
        c1: float = DEFAULT_C1,
        c2: float = DEFAULT_C2,
        max_iterations: int = DEFAULT_ITERATIONS,
    ) -> CRFModel:
        """L-BFGS is deterministic, so `seed` changes nothing."""
        sequences = crf_sequences(examples)
        vocabulary = Vocabulary.fit(f for f, _ in sequences)
        c1, c2, max_iterations = float(c1), float(c2), int(max_iterations)
        with tempfile.TemporaryDirectory(prefix="wayframe-crf-") as tmp:
            path = train_crfsuite(sequences, Path(tmp) / "model.crfsuite", c1=c1, c2=c2, max_iterations=max_iterations)
            scorer = scorer_from_crfsuite(path, vocabulary)
        return cls(scorer, backend, {"c1": c1, "c2": c2, "max_iterations": max_iterations})

    def predict(self, tokens: Sequence[str], start: Pose, sim: Simulator, k: int = 1) -> list[Analysis]:
        return self.scorer.analyses(tokens, start, sim, k, self.backend)

    def to_arrays(self) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
        s = self.scorer
        arrays = {"state": s.state, "trans": s.trans, "start": s.start, "labels": s.labels}
        return arrays, {"vocabulary": s.vocabulary.to_json(), "backend": self.backend, "params": self._params}

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray], meta: Mapping[str, Any]) -> CRFModel:
        labels = np.asarray(arrays["labels"])
        if labels.dtype != bool:
            raise ValueError(f"labels: expected booleans, got {labels.dtype}")
        scorer = ChainScorer(
            Vocabulary.from_json(meta["vocabulary"]),
            np.asarray(arrays["state"], np.float64),
            np.asarray(arrays["trans"], np.float64),
            np.asarray(arrays["start"], np.float64),
            labels.copy(),
        )
        return cls(scorer, bool(meta["backend"]), meta.get("params"))
