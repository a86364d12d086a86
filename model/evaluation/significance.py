"""Significance of a difference in per-instruction success between two systems (SPEC §5).

Both tests pair the two systems' outcomes on the same instructions: the paired t-test the paper
uses (scipy.stats.ttest_rel on 0/1 success) and McNemar's exact test (a two-sided binomial test
on the discordant pairs, scipy.stats.binomtest), which suits binary outcomes better.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt
from scipy import stats

from wayframe.schema.errors import WayframeError

Outcomes = Sequence[bool] | npt.NDArray[np.bool_]
"""Per-instruction success of one system, as a list or a boolean array."""


@dataclass(frozen=True, slots=True)
class PairedTest:
    """`a_only`: instructions only system a gets right; `b_only`: only b. p = 1 when they never differ."""

    n: int
    a_only: int
    b_only: int
    t_statistic: float
    t_p: float
    mcnemar_p: float

    def significant(self, alpha: float = 0.05) -> bool:
        """By the paper's test (the paired t-test)."""
        return self.t_p < alpha


def _pair(a: Outcomes, b: Outcomes) -> tuple[np.ndarray, np.ndarray]:
    x, y = np.asarray(a, dtype=bool), np.asarray(b, dtype=bool)
    if x.shape != y.shape or x.ndim != 1:
        raise WayframeError(f"paired test: outcome vectors differ in length ({x.size} vs {y.size})")
    return x, y


def paired_t(a: Outcomes, b: Outcomes) -> tuple[float, float]:
    """(t, two-sided p) of the paired t-test on success; (0, 1) when the differences are all zero."""
    x, y = _pair(a, b)
    d = x.astype(float) - y.astype(float)
    if x.size < 2 or not d.any():
        return 0.0, 1.0
    if np.all(d == d[0]):  # constant non-zero difference: zero variance, the difference is certain
        return float(np.sign(d[0]) * np.inf), 0.0
    res = stats.ttest_rel(x.astype(float), y.astype(float))
    return float(res.statistic), float(res.pvalue)


def mcnemar_exact(a: Outcomes, b: Outcomes) -> float:
    """Two-sided exact McNemar p-value: binomial test of a-only successes among discordant pairs."""
    x, y = _pair(a, b)
    a_only, b_only = int(np.sum(x & ~y)), int(np.sum(~x & y))
    if a_only + b_only == 0:
        return 1.0
    return float(stats.binomtest(a_only, a_only + b_only, 0.5).pvalue)


def compare(a: Outcomes, b: Outcomes) -> PairedTest:
    """Both tests on two systems' per-instruction success, aligned by instruction."""
    x, y = _pair(a, b)
    t, p = paired_t(x, y)
    return PairedTest(int(x.size), int(np.sum(x & ~y)), int(np.sum(~x & y)), t, p, mcnemar_exact(x, y))
