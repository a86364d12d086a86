"""Property tests: datasets survive the Arrow/Parquet round trip exactly, and the content hash
does not depend on the order of rows."""

import random
import tempfile
from datetime import UTC, datetime, timedelta
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
from hypothesis import given, settings
from hypothesis import strategies as st

from wayframe.corpus.datasets.dataset import (
    Annotation,
    Dataset,
    Instruction,
    annotations_from_table,
    annotations_to_table,
    instructions_from_table,
    instructions_to_table,
)
from wayframe.corpus.store import open_table, table_to_bytes
from wayframe.schema.frames import VALID_FRAMES
from wayframe.schema.pose import Pose
from wayframe.schema.segments import Segment
from wayframe.schema.validate import check_annotations, check_instructions

words = st.text(alphabet=st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=40)
names = st.text(alphabet="abcxyz019_-", min_size=1, max_size=6)


@st.composite
def datasets(draw: st.DrawFn) -> Dataset:
    n = draw(st.integers(0, 6))
    instructions = []
    annotations = []
    for k in range(n):
        inst = Instruction.from_text(
            f"i{k}",
            draw(words),
            giver=draw(names),
            route=draw(names),
            map_id="m",
            start=Pose(draw(names), draw(st.floats(-720, 720, allow_nan=False))),
            goal=draw(st.none() | names),
            area=draw(st.sampled_from(["A", "B", ""])),
        )
        instructions.append(inst)
        for who in draw(st.lists(names, unique=True, max_size=3)):
            cuts = sorted(draw(st.sets(st.integers(0, len(inst.tokens)), max_size=4)))
            segs = tuple(
                Segment(a, b, draw(st.sampled_from(VALID_FRAMES))) for a, b in zip(cuts[::2], cuts[1::2]) if a < b
            )
            created = datetime(2020, 1, 1, tzinfo=UTC) + timedelta(milliseconds=draw(st.integers(0, 10**11)))
            annotations.append(
                Annotation(inst.id, who, segs, created, False, draw(st.sampled_from(["done", "flagged"])), draw(words))
            )
    return Dataset(tuple(instructions), tuple(annotations), {})


def _through_parquet(table: pa.Table, name: str, tmp: str) -> pa.Table:
    path = f"{tmp}/{name}.parquet"
    with open(path, "wb") as fh:
        fh.write(table_to_bytes(table, name))
    back, problems = open_table(path, name)
    assert problems == [] and back is not None
    return back


@settings(max_examples=60, deadline=None)
@given(datasets(), st.randoms(use_true_random=False))
def test_tables_round_trip_and_hash_ignores_order(ds: Dataset, rnd: random.Random) -> None:

    with tempfile.TemporaryDirectory() as tmp:
        it = _through_parquet(instructions_to_table(ds.instructions), "instructions", tmp)
        at = _through_parquet(annotations_to_table(ds.annotations), "annotations", tmp)
    assert check_instructions(it) == []
    counts = {i.id: len(i.tokens) for i in ds.instructions}
    assert check_annotations(at, token_counts=counts) == []
    assert instructions_from_table(it) == ds.instructions
    assert annotations_from_table(at) == ds.annotations
    shuffled_i, shuffled_a = list(ds.instructions), list(ds.annotations)
    rnd.shuffle(shuffled_i)
    rnd.shuffle(shuffled_a)
    assert Dataset(tuple(shuffled_i), tuple(shuffled_a), {}).content_hash() == ds.content_hash()


def test_plain_pyarrow_written_tables_read_back_identically(tmp_path: Path) -> None:
    ds = Dataset(
        (
            Instruction.from_text(
                "i1",
                "Go left.Then the 2nd door",
                giver="g",
                route="r",
                map_id="m",
                start=Pose("J1", 90),
                goal="R1",
                area="A",
            ),
        ),
        (Annotation("i1", "a", (Segment(0, 2, VALID_FRAMES[0]),), datetime(2026, 1, 1, tzinfo=UTC), True),),
        {},
    )
    pq.write_table(annotations_to_table(ds.annotations), tmp_path / "a.parquet", compression="none")
    back, problems = open_table(tmp_path / "a.parquet", "annotations")
    assert problems == [] and annotations_from_table(back) == ds.annotations
