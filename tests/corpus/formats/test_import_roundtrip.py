"""Whole datasets survive export to CoNLL / JSONL and import back: the content hash is unchanged."""

from __future__ import annotations

import tempfile
from dataclasses import replace
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st

from tests.helpers.datasets import make_dataset
from wayframe.corpus.datasets.dataset import Dataset, load_dataset, save_dataset
from wayframe.corpus.formats.exporting import convert
from wayframe.corpus.formats.importing import import_file

_notes = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=10)


@st.composite
def corpora(draw: st.DrawFn) -> Dataset:
    ds = make_dataset(
        draw(st.integers(1, 6)),
        draw(st.sampled_from([("alice",), ("alice", "bob"), ("a", "b", "c")])),
        seed=draw(st.integers(0, 10**6)),
        disagree=draw(st.sampled_from([0.0, 0.5, 1.0])),
    )
    anns = []
    for a in ds.annotations:
        status = "done" if a.gold else draw(st.sampled_from(["done", "flagged", "skipped"]))
        anns.append(replace(a, note=draw(_notes), status=status))
    insts = [replace(i, giver=draw(_notes), route=draw(_notes)) for i in ds.instructions]
    return Dataset(tuple(insts), tuple(anns), ds.maps)


@settings(max_examples=12, deadline=None)
@given(corpora(), st.sampled_from(["conll", "jsonl"]))
def test_dataset_round_trip_through_a_file_is_lossless(ds: Dataset, fmt: str) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "ds"
        folder.mkdir()
        save_dataset(ds, folder)
        out = Path(tmp) / f"all.{fmt}"
        assert convert(folder, out, fmt).instructions == len(ds.instructions)
        result = import_file(out, Path(tmp) / "back")
        assert result.instructions == len(ds.instructions) and result.annotations == len(ds.annotations)
        back = load_dataset(Path(tmp) / "back")
        assert back.content_hash() == ds.content_hash()
        assert back.instructions == ds.instructions and back.annotations == ds.annotations
