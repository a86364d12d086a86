"""Random linear-chain scores for the decoder tests: small integers (ties common, as with the
perceptron's weights) or normal floats."""

from __future__ import annotations

import numpy as np

from wayframe.model.decode.chain import N_TAGS


def random_chain_scores(rng: np.random.Generator, n: int, integer: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(emit (n, tags), trans (tags, tags), start (tags,)), before any mask."""
    if integer:
        return (
            rng.integers(-2, 3, (n, N_TAGS)).astype(float),
            rng.integers(-1, 2, (N_TAGS, N_TAGS)).astype(float),
            rng.integers(-1, 2, N_TAGS).astype(float),
        )
    return rng.normal(0, 2, (n, N_TAGS)), rng.normal(0, 1, (N_TAGS, N_TAGS)), rng.normal(0, 1, N_TAGS)
