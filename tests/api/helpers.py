"""A small slice of the bundled corpus for the API tests (no tests here)."""

from __future__ import annotations

from functools import cache

from wayframe.corpus.datasets.dataset import Dataset, load_dataset


@cache
def corpus() -> Dataset:
    return load_dataset(None, verify=False)


@cache
def subset(n: int, offset: int = 0) -> Dataset:
    """`n` gold-annotated instructions of the bundled corpus (from `offset`, in id order), with its maps."""
    ds = corpus()
    keep = {ex.instruction.id for ex in ds.examples()[offset : offset + n]}
    return Dataset(
        tuple(i for i in ds.instructions if i.id in keep),
        tuple(a for a in ds.annotations if a.instruction_id in keep),
        ds.maps,
    )
