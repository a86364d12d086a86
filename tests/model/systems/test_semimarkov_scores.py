"""The semi-Markov item scores: the kernel that adds each item's inside score gives the numpy form's
float64 values bit for bit (prefix sums as np.cumsum accumulates, -inf past the end, signed zeros)."""

from __future__ import annotations

import numpy as np
import pytest

from wayframe.model.decode.segments import NEG
from wayframe.model.systems.semimarkov import with_inside


def _numpy_form(seg: np.ndarray, state: np.ndarray) -> np.ndarray:
    n, dmax, n_labels = seg.shape
    cum = np.vstack([np.zeros((1, n_labels)), np.cumsum(state, axis=0)])
    q = np.arange(n)[:, None]
    r = np.minimum(q + np.arange(1, dmax + 1)[None, :], n)
    out = seg + (cum[r] - cum[q])
    out[:, 1:, 0] = NEG
    return out


@pytest.mark.parametrize("seed", range(6))
def test_inside_scores_equal_the_numpy_form_bit_for_bit(seed: int) -> None:
    rng = np.random.default_rng(seed)
    for _ in range(40):
        n, dmax, n_labels = int(rng.integers(0, 12)), int(rng.integers(1, 9)), 19
        seg = rng.normal(0, 3, (n, dmax, n_labels))
        state = rng.normal(0, 3, (n, n_labels))
        if seed % 2:  # perceptron-like: small integers and zeros of both signs
            seg, state = np.round(seg), np.round(state) * rng.choice([1.0, -1.0], state.shape)
            state[rng.random(state.shape) < 0.3] = -0.0
        for q in range(n):  # past the end of the instruction
            seg[q, n - q :, :] = -np.inf
        got, want = with_inside(seg, state, NEG), _numpy_form(seg, state)
        assert got.shape == want.shape and got.tobytes() == want.tobytes()
