"""The averaged perceptron: lazy averaging equals explicit averaging; training is deterministic."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from wayframe.model.systems.perceptron import PerceptronState, train_perceptron


@settings(max_examples=60, deadline=None)
@given(
    st.lists(
        st.one_of(st.none(), st.lists(st.tuples(st.integers(0, 4), st.integers(-3, 3)), max_size=4)),
        min_size=1,
        max_size=12,
    )
)
def test_lazy_average_equals_average_of_all_weight_vectors(steps) -> None:
    """`averaged()` is the mean of the weights in force after each example (Algorithm 4.1)."""
    state = PerceptronState.zeros(5)
    explicit = np.zeros(5)
    history = []
    for step in steps:
        if step is None:
            state.tick()
        else:
            idx = np.array([i for i, _ in step], dtype=np.int64)
            val = np.array([v for _, v in step], dtype=np.float64)
            state.update((idx, val), (np.zeros(0, np.int64), np.zeros(0)))
            np.add.at(explicit, idx, val)
        history.append(explicit.copy())
    assert state.c == len(steps)
    np.testing.assert_allclose(state.w, explicit)
    np.testing.assert_allclose(state.averaged(), np.mean(history, axis=0), atol=1e-12)


def test_update_sums_repeated_indices_and_reports_no_change() -> None:
    state = PerceptronState.zeros(3)
    gold = (np.array([0, 0, 2]), np.array([1.0, 1.0, 1.0]))
    pred = (np.array([2, 1]), np.array([1.0, 1.0]))
    assert state.update(gold, pred) is True
    np.testing.assert_allclose(state.w, [2.0, -1.0, 0.0])
    same = (np.array([1, 1]), np.array([0.5, 0.5]))
    assert state.update(same, (np.array([1]), np.array([1.0]))) is False
    np.testing.assert_allclose(state.w, [2.0, -1.0, 0.0])
    assert state.c == 2


def _reference_update(state: PerceptronState, gold, pred) -> bool:
    """The update written with np.unique + np.bincount (the form the kernel replaced)."""
    idx = np.concatenate([np.asarray(gold[0], np.int64), np.asarray(pred[0], np.int64)])
    vals = np.concatenate([np.asarray(gold[1], np.float64), -np.asarray(pred[1], np.float64)])
    changed = False
    if idx.size:
        uniq, inverse = np.unique(idx, return_inverse=True)
        net = np.bincount(inverse, weights=vals, minlength=uniq.size)
        keep = net != 0.0
        if keep.any():
            state.w[uniq[keep]] += net[keep]
            state.u[uniq[keep]] += state.c * net[keep]
            changed = True
    state.c += 1
    return changed


_VALUES = st.one_of(
    st.floats(-3, 3, allow_subnormal=False),  # real-valued features: the stably sorted path
    st.integers(-3, 3).map(float),  # counts: the entry-by-entry path
    st.sampled_from([2.0**52, -(2.0**52), 0.5]),  # integers too large to add exactly, a fraction
)


@settings(max_examples=120, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.lists(st.tuples(st.integers(0, 7), _VALUES), max_size=9),
            st.lists(st.tuples(st.integers(0, 7), _VALUES), max_size=9),
        ),
        min_size=1,
        max_size=8,
    ),
    st.booleans(),
)
def test_update_is_bit_identical_to_the_unique_bincount_form(steps, counts_only) -> None:
    """Counts, real values and huge integers with repeated indices: the same float64 weights and
    accumulators, bit for bit, and the same changed flags as the np.unique + np.bincount form."""
    if counts_only:
        steps = [([(i, float(round(v)) % 4) for i, v in g], [(i, float(round(v)) % 4) for i, v in p]) for g, p in steps]
    kernel, reference = PerceptronState.zeros(8), PerceptronState.zeros(8)
    for gold_pairs, pred_pairs in steps:
        gold = (np.array([i for i, _ in gold_pairs], np.int64), np.array([v for _, v in gold_pairs]))
        pred = (np.array([i for i, _ in pred_pairs], np.int64), np.array([v for _, v in pred_pairs]))
        assert kernel.update(gold, pred) == _reference_update(reference, gold, pred)
        assert kernel.w.tobytes() == reference.w.tobytes() and kernel.u.tobytes() == reference.u.tobytes()
    assert kernel.c == reference.c


def _toy_problem(seed: int):
    """Multiclass: 3 classes, 4 features, class = argmax of a hidden weight matrix."""
    rng = np.random.default_rng(seed)
    hidden = rng.normal(size=(3, 4))
    xs = rng.normal(size=(60, 4))
    ys = np.argmax(xs @ hidden.T, axis=1)
    examples = [(x, int(y)) for x, y in zip(xs, ys)]

    def decode(w, ex):
        return int(np.argmax(w.reshape(3, 4) @ ex[0]))

    def phi(ex, y):
        return np.arange(4, dtype=np.int64) + 4 * y, ex[0]

    return examples, decode, phi


def test_training_learns_a_separable_problem_and_is_deterministic() -> None:
    examples, decode, phi = _toy_problem(1)
    a = train_perceptron(examples, 12, decode, phi, epochs=30, seed=7)
    b = train_perceptron(examples, 12, decode, phi, epochs=30, seed=7)
    np.testing.assert_array_equal(a.averaged(), b.averaged())
    one_7 = train_perceptron(examples, 12, decode, phi, epochs=1, seed=7)
    one_8 = train_perceptron(examples, 12, decode, phi, epochs=1, seed=8)
    assert not np.array_equal(one_7.w, one_8.w)  # the seed sets the order
    avg = a.averaged()
    accuracy = np.mean([decode(avg, ex) == ex[1] for ex in examples])
    assert accuracy >= 0.9


def test_training_continues_from_a_saved_state() -> None:
    examples, decode, phi = _toy_problem(2)
    first = train_perceptron(examples, 12, decode, phi, epochs=2, seed=3)
    saved = PerceptronState.from_arrays({k: v.copy() for k, v in first.to_arrays("p_").items()}, "p_")
    assert saved.c == first.c
    np.testing.assert_array_equal(saved.averaged(), first.averaged())
    progress: list[tuple[int, int]] = []
    more = train_perceptron(
        examples, 12, decode, phi, epochs=1, seed=4, state=saved, progress=lambda e, m: progress.append((e, m))
    )
    assert more.c == first.c + len(examples)
    assert progress and progress[0][0] == 1
