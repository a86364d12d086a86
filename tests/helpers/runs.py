"""A small real cross-validation run on a slice of the bundled corpus (`corpus_slice`), shared by the evaluation,
report and error-analysis tests (cached per test session)."""

from __future__ import annotations

from functools import cache
from pathlib import Path

from tests.helpers.datasets import corpus_slice
from wayframe.model.evaluation.runs import EvalConfig, EvalResult, evaluate, write_run


@cache
def small_run(
    systems: tuple[str, ...] = ("heuristic", "perceptron", "fs-backend"),
    partitions: tuple[str, ...] = ("mixed", "giver", "start"),
    fractions: tuple[float, ...] = (0.25,),
) -> EvalResult:
    """Cross-validate a few systems (two perceptron epochs) on `corpus_slice()`, with a 25% learning-curve point."""
    config = EvalConfig(systems, partitions, folds=4, seed=0, epochs=2, learning_fractions=fractions)
    return evaluate(corpus_slice(), config, jobs=1)


def written_run(tmp: Path, **kwargs) -> Path:
    """`small_run(**kwargs)` written into `tmp` (results.parquet and, with fractions, the curve)."""
    return write_run(small_run(**kwargs), tmp)
