"""Fixtures shared across the test folders; the builders behind them are in tests/helpers/."""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.helpers.datasets import corpus_slice, write_dataset
from tests.helpers.toydata import toy_dataset


@pytest.fixture(scope="session")
def toy_dataset_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A dataset folder holding `toy_dataset()` (60 gold-annotated instructions on the toy map)."""
    return write_dataset(tmp_path_factory.mktemp("ds") / "toy", toy_dataset())


@pytest.fixture(scope="session")
def corpus_slice_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A dataset folder holding the first 48 instructions of the bundled corpus."""
    return write_dataset(tmp_path_factory.mktemp("ds") / "slice", corpus_slice(48))
