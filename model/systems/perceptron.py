"""Collins' averaged perceptron over one flat weight vector (the paper's Algorithm 4.1).

Instead of storing every weight vector w_k with its survival count c_k, we use the lazy-averaging
trick: keep the current weights `w`, an accumulator `u` of step-weighted updates and the number of
examples seen `c`. Then the average of the weight vectors in force after each example is
`w - u / c`, and nothing is copied per example. The state can be saved and training resumed
(online learning in the annotation UI) without losing the average.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

from wayframe.model.jit import njit

E = TypeVar("E")
SparseVector = tuple[np.ndarray, np.ndarray]
"""(indices int64, values float64); indices may repeat and are summed."""


@dataclass(slots=True)
class PerceptronState:
    """Mutable training state: weights `w`, averaging accumulator `u`, examples seen `c`."""

    w: np.ndarray
    u: np.ndarray
    c: int = 0

    @classmethod
    def zeros(cls, dim: int) -> PerceptronState:
        return cls(np.zeros(dim, dtype=np.float64), np.zeros(dim, dtype=np.float64), 0)

    def averaged(self) -> np.ndarray:
        """The average of the weight vectors after each example seen so far (w if none seen)."""
        if self.c == 0:
            return self.w.copy()
        return self.w - self.u / self.c

    def tick(self) -> None:
        """One example predicted correctly: the current weights survive one more step."""
        self.c += 1

    def update(self, phi_gold: SparseVector, phi_pred: SparseVector) -> bool:
        """One example: w += phi(gold) - phi(pred); counts the step. True if any weight changed."""
        changed = _apply_update(
            self.w,
            self.u,
            self.c,
            np.asarray(phi_gold[0], np.int64),
            np.asarray(phi_gold[1], np.float64),
            np.asarray(phi_pred[0], np.int64),
            np.asarray(phi_pred[1], np.float64),
        )
        self.c += 1
        return bool(changed)

    def to_arrays(self, prefix: str = "") -> dict[str, np.ndarray]:
        return {f"{prefix}w": self.w, f"{prefix}u": self.u, f"{prefix}c": np.array([self.c], np.int64)}

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], prefix: str = "") -> PerceptronState:
        w = np.array(arrays[f"{prefix}w"], dtype=np.float64)
        u = np.array(arrays[f"{prefix}u"], dtype=np.float64)
        c = int(np.asarray(arrays[f"{prefix}c"]).reshape(-1)[0])
        if w.shape != u.shape or w.ndim != 1 or c < 0:
            raise ValueError(f"perceptron state: w {w.shape}, u {u.shape}, c {c} do not fit together")
        return cls(w, u, c)


EXACT = 2.0**53
"""Integers below this in magnitude are exact in float64, and so are their sums that stay below it."""


@njit(cache=True)
def _apply_update(
    w: np.ndarray,
    u: np.ndarray,
    c: int,
    gold_idx: np.ndarray,
    gold_val: np.ndarray,
    pred_idx: np.ndarray,
    pred_val: np.ndarray,
) -> bool:
    """w += phi(gold) - phi(pred), u += c * the same change; True if any weight changed.

    The reference arithmetic (the `np.unique` + `np.bincount` form this replaces): each index's net
    change is summed from 0.0 in the order its entries come (gold first, then pred), and only a
    non-zero net is added to w (and c times it to u). When every value, every touched weight and
    accumulator and every partial sum is an integer below 2**53 (the perceptron's count features:
    always, so far), float64 addition is exact and so independent of order: each entry is added
    where it points, in O(entries), with the same result bit for bit. Otherwise (real-valued
    features) the entries are stably sorted by index and summed in the reference order."""
    n_gold = gold_idx.shape[0]
    m = n_gold + pred_idx.shape[0]
    idx = np.empty(m, np.int64)
    val = np.empty(m, np.float64)
    for j in range(n_gold):
        idx[j] = gold_idx[j]
        val[j] = gold_val[j]
    for j in range(pred_idx.shape[0]):
        idx[n_gold + j] = pred_idx[j]
        val[n_gold + j] = -pred_val[j]
    if _integral(w, u, c, idx, val):
        old = np.empty(m, np.float64)
        for j in range(m):
            old[j] = w[idx[j]]
        for j in range(m):
            w[idx[j]] += val[j]
            u[idx[j]] += c * val[j]
        for j in range(m):
            if w[idx[j]] != old[j]:
                return True
        return False
    order = np.argsort(idx, kind="mergesort")  # stable: equal indices keep their order
    changed = False
    j = 0
    while j < m:
        i = idx[order[j]]
        net = 0.0
        while j < m and idx[order[j]] == i:
            net += val[order[j]]
            j += 1
        if net != 0.0:
            w[i] += net
            # The change is in force from example c+1 on; u remembers when it arrived.
            u[i] += c * net
            changed = True
    return changed


@njit(cache=True)
def _integral(w: np.ndarray, u: np.ndarray, c: int, idx: np.ndarray, val: np.ndarray) -> bool:
    """Whether adding the entries one by one is exact: integer values, integer touched w and u
    (no -0.0, which the reference would leave alone where the net is 0), and |w| + sum |val| and
    |u| + c * sum |val| below 2**53, which bounds every partial sum of both orders."""
    total = 0.0
    for j in range(val.shape[0]):
        v = val[j]
        if not (abs(v) < EXACT and v == np.floor(v)):
            return False
        total += abs(v)
    if total >= EXACT or c * total >= EXACT:
        return False
    for j in range(idx.shape[0]):
        a, b = w[idx[j]], u[idx[j]]
        if not (a == np.floor(a) and b == np.floor(b)):
            return False
        if abs(a) + total >= EXACT or abs(b) + c * total >= EXACT:
            return False
        if (a == 0.0 and np.signbit(a)) or (b == 0.0 and np.signbit(b)):
            return False
    return True


def train_perceptron(
    examples: Sequence[E],
    dim: int,
    decode: Callable[[np.ndarray, E], Any],
    phi: Callable[[E, Any], SparseVector],
    *,
    epochs: int,
    seed: int,
    gold: Callable[[E], Any] | None = None,
    state: PerceptronState | None = None,
    progress: Callable[[int, int], None] | None = None,
) -> PerceptronState:
    """Averaged perceptron: `epochs` passes in a seeded random order per epoch; deterministic.

    `decode(w, example) -> y` is the same decoder prediction uses (with the map, for a backend
    system); `gold(example) -> y` gives the reference structure (default: `example.y`, or
    `example[1]` for a pair); `phi(example, y)` its sparse features. Stops early after an epoch
    without mistakes. `progress(epoch, mistakes)` is called after each epoch. Pass `state` to
    continue training.
    """
    st = state if state is not None else PerceptronState.zeros(dim)
    if st.w.shape != (dim,):
        raise ValueError(f"perceptron state has {st.w.shape[0]} weights, the features need {dim}")
    get_gold = gold if gold is not None else _default_gold
    rng = np.random.default_rng(seed)
    for epoch in range(epochs):
        mistakes = 0
        for i in rng.permutation(len(examples)):
            example = examples[int(i)]
            y_gold = get_gold(example)
            y = decode(st.w, example)
            if y == y_gold:
                st.tick()
            else:
                mistakes += 1
                st.update(phi(example, y_gold), phi(example, y))
        if progress is not None:
            progress(epoch + 1, mistakes)
        if mistakes == 0:
            break
    return st


def _default_gold(example: Any) -> Any:
    if hasattr(example, "y"):
        return example.y
    return example[1]
