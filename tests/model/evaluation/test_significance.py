"""Paired t-test and McNemar's exact test against hand-computed values."""

from __future__ import annotations

import math

import pytest

from wayframe.model.evaluation.significance import compare, mcnemar_exact, paired_t
from wayframe.schema.errors import WayframeError

A = [1, 1, 1, 0, 0, 1, 1, 0]
B = [0, 1, 0, 0, 0, 0, 1, 1]


def test_paired_t_by_hand():
    # differences 1,0,1,0,0,1,0,-1: mean 1/4, sample variance 3.5/7 = 1/2, se = sqrt(1/2)/sqrt(8) = 1/4 -> t = 1
    t, p = paired_t(A, B)
    assert t == pytest.approx(1.0)
    # two-sided p for t = 1 with 7 degrees of freedom (t-table: 0.3506)
    assert p == pytest.approx(0.35062, abs=1e-4)
    t2, p2 = paired_t(B, A)
    assert t2 == pytest.approx(-1.0) and p2 == pytest.approx(p)


def test_mcnemar_exact_by_hand():
    # discordant pairs: 3 only-A, 1 only-B; two-sided binomial(4, 1/2): P(X<=1) + P(X>=3) = (1+4+4+1)/16
    assert mcnemar_exact(A, B) == pytest.approx(10 / 16)
    # 6 only-A, 0 only-B: 2 * (1/2)^6
    assert mcnemar_exact([1] * 6 + [0, 1], [0] * 6 + [0, 1]) == pytest.approx(2 / 64)


def test_identical_and_constant_differences():
    assert paired_t(A, A) == (0.0, 1.0) and mcnemar_exact(A, A) == 1.0
    t, p = paired_t([1, 1, 1], [0, 0, 0])
    assert math.isinf(t) and t > 0 and p == 0.0


def test_compare_counts_discordant_pairs():
    r = compare(A, B)
    assert (r.n, r.a_only, r.b_only) == (8, 3, 1)
    assert not r.significant()
    big = compare([1] * 40 + [0] * 10, [0] * 30 + [1] * 20)
    assert big.a_only == 30 and big.b_only == 10 and big.significant() and big.mcnemar_p < 0.01


def test_length_mismatch_is_a_clear_error():
    with pytest.raises(WayframeError, match="differ in length"):
        compare([1, 0], [1])
