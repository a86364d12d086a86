"""doccano JSONL, Label Studio tasks and the Hugging Face Parquet export: what goes out comes back
(ids, text, tokens, poses, goals, segments, frames, annotators), and bad records are named by line."""

from __future__ import annotations

import io
import json
from dataclasses import replace
from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.helpers.datasets import make_dataset
from wayframe.corpus.datasets.dataset import Dataset
from wayframe.corpus.datasets.tokenizer import Token
from wayframe.corpus.formats.doccano import read_doccano, write_doccano
from wayframe.corpus.formats.jsonl import Record, Rejected
from wayframe.corpus.formats.labelstudio import read_labelstudio, write_labelstudio
from wayframe.corpus.formats.spans import reference
from wayframe.schema.segments import TAGS, bio_to_segments

_notes = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=8)


@st.composite
def corpora(draw: st.DrawFn) -> Dataset:
    ds = make_dataset(
        draw(st.integers(1, 5)),
        draw(st.sampled_from([("alice",), ("alice", "bob"), ("a", "b", "c")])),
        seed=draw(st.integers(0, 10**6)),
        disagree=draw(st.sampled_from([0.0, 0.5, 1.0])),
    )
    anns = []
    for a in ds.annotations:
        status = "done" if a.gold else draw(st.sampled_from(["done", "flagged", "skipped", "suggested"]))
        anns.append(replace(a, note=draw(_notes), status=status))
    return Dataset(ds.instructions, tuple(anns), ds.maps)


def _items(ds: Dataset):
    return [(i, ds.annotations_for(i.id)) for i in ds.instructions]


def _records(reader, text: str) -> list[Record]:
    out = list(reader(io.StringIO(text), "f"))
    assert all(isinstance(r, Record) for r in out), [r.problems for r in out if isinstance(r, Rejected)]
    return out


def _key(anns):
    return sorted(anns, key=lambda a: a.annotator)


@settings(max_examples=15, deadline=None)
@given(corpora())
def test_label_studio_round_trip_keeps_every_annotation(ds: Dataset) -> None:
    handle = io.StringIO()
    assert write_labelstudio(_items(ds), handle) == len(ds.instructions)
    json.loads(handle.getvalue())  # one JSON array, as Label Studio imports it
    back = _records(read_labelstudio, handle.getvalue())
    assert [r.instruction for r in back] == list(ds.instructions)
    for r in back:
        assert _key(r.annotations) == _key(ds.annotations_for(r.instruction.id))


@settings(max_examples=15, deadline=None)
@given(corpora())
def test_doccano_round_trip_keeps_the_reference_annotation(ds: Dataset) -> None:
    handle = io.StringIO()
    write_doccano(_items(ds), handle)
    back = _records(read_doccano, handle.getvalue())
    assert [r.instruction for r in back] == list(ds.instructions)
    for r in back:
        ref = reference(ds.annotations_for(r.instruction.id))
        assert r.annotations == ((ref,) if ref is not None else ())


def test_doccano_line_is_text_and_character_spans() -> None:
    ds = make_dataset(1)
    inst, ann = ds.instructions[0], ds.annotations[0]
    handle = io.StringIO()
    write_doccano(_items(ds), handle)
    line = json.loads(handle.getvalue())
    assert line["text"] == inst.text and line["id"] == inst.id and line["start"] == str(inst.start)
    assert [inst.text[s:e] for s, e, _ in line["label"]] == [
        inst.text[inst.tokens[g.start].start : inst.tokens[g.end - 1].end] for g in ann.segments
    ]
    assert [f for _, _, f in line["label"]] == [str(g.frame) for g in ann.segments]
    assert "tokens" not in line  # the text's own tokenization: no offsets needed


def test_tokens_that_differ_from_the_tokenizer_travel_with_the_record() -> None:
    ds = make_dataset(1)
    inst = ds.instructions[0]
    merged = (Token(inst.text[: inst.tokens[1].end], 0, inst.tokens[1].end), *inst.tokens[2:])
    inst2 = replace(inst, tokens=merged)
    for write, read in ((write_doccano, read_doccano), (write_labelstudio, read_labelstudio)):
        handle = io.StringIO()
        write([(inst2, ())], handle)
        assert _records(read, handle.getvalue())[0].instruction == inst2


def test_bad_doccano_records_are_named_by_line_and_field() -> None:
    good = json.dumps({"text": "go left", "start": "J1@0", "label": [[0, 7, "GHL1"]]})
    lines = [
        good,
        "{not json",
        json.dumps({"text": "go left", "start": "J1@0", "label": [[0, 4, "GHL1"]]}),  # ends inside a token
        json.dumps({"text": "go left", "start": "J1@0", "label": [[0, 7, "GHQ1"]]}),
        json.dumps({"text": "go left", "start": "J1@0", "label": [[0, 7]]}),
        json.dumps({"text": "go left", "label": []}),
        json.dumps({"text": "go left", "start": "J1@0", "colour": "red"}),
    ]
    out = list(read_doccano(io.StringIO("\n".join(lines) + "\n"), "d.jsonl"))
    assert isinstance(out[0], Record) and out[0].annotations[0].annotator == "doccano"
    bad = {r.line: " | ".join(str(p) for p in r.problems) for r in out if isinstance(r, Rejected)}
    assert sorted(bad) == [2, 3, 4, 5, 6, 7]
    assert bad[2].startswith("d.jsonl line 2: not valid JSON")
    assert "d.jsonl line 3, field label[0]" in bad[3] and "token boundaries" in bad[3]
    assert "d.jsonl line 4, field label[0].frame" in bad[4]
    assert "d.jsonl line 5, field label[0]: must be [start, end, frame]" in bad[5]
    assert "d.jsonl line 6, field start: missing" in bad[6]
    assert "unknown key(s) colour" in bad[7]


def test_bad_label_studio_tasks_are_named_by_task_and_line() -> None:
    task = {"data": {"text": "go left", "start": "J1@0"}, "annotations": []}
    bad_span = {
        "data": {"text": "go left", "start": "J1@0"},
        "annotations": [
            {
                "completed_by": 3,
                "result": [{"type": "labels", "value": {"start": 0, "end": 7, "text": "go", "labels": ["GHL1"]}}],
            }
        ],
    }
    text = (
        "[\n"
        + json.dumps(task)
        + ",\n"
        + json.dumps(bad_span)
        + ",\n"
        + json.dumps({"data": {"start": "J1@0"}})
        + "\n]\n"
    )
    out = list(read_labelstudio(io.StringIO(text), "ls.json"))
    assert isinstance(out[0], Record)
    assert isinstance(out[1], Rejected) and out[1].line == 3
    assert str(out[1].problems[0]).startswith(
        "ls.json task 2 (line 3), field annotations[0].result[0]: value text 'go'"
    )
    assert isinstance(out[2], Rejected) and "ls.json task 3 (line 4), field data.text: missing" in str(
        out[2].problems[0]
    )
    broken = list(read_labelstudio(io.StringIO('[\n{"data": 1},\n{oops\n]'), "ls.json"))
    assert isinstance(broken[-1], Rejected) and str(broken[-1].problems[0]).startswith(
        "ls.json task 2 (line 3): not valid JSON"
    )


def test_label_studio_user_ids_and_predictions_come_in() -> None:
    result = [{"type": "labels", "value": {"start": 0, "end": 7, "labels": ["GHL1"]}}]
    task = {
        "id": 17,
        "data": {"text": "go left", "start": "J1@0"},
        "annotations": [{"completed_by": 4, "result": result, "was_cancelled": False}],
        "predictions": [{"model_version": "crf", "result": result}],
    }
    (rec,) = _records(read_labelstudio, json.dumps([task]))
    assert rec.instruction.id == "17"
    assert {(a.annotator, a.status) for a in rec.annotations} == {("ls-user-4", "done"), ("crf", "suggested")}


def test_hugging_face_export_loads_with_datasets_offline(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import datasets  # the test extra installs it: the load is the real one, offline

    from wayframe.corpus.formats.hf import write_hf

    monkeypatch.setenv("HF_DATASETS_OFFLINE", "1")
    monkeypatch.setenv("HF_HUB_OFFLINE", "1")
    ds = make_dataset(9, ("alice", "bob"), disagree=0.5)
    ds = Dataset(ds.instructions + (replace(ds.instructions[0], id="raw", goal=None),), ds.annotations, ds.maps)
    out = tmp_path / "train.parquet"
    result = write_hf(_items(ds), out)
    assert (result.rows, result.left_out) == (9, 1)
    loaded = datasets.load_dataset("parquet", data_files=str(out), split="train", cache_dir=str(tmp_path / "cache"))
    tags = loaded.features["tags"]
    feature = getattr(tags, "feature", None) or tags
    assert isinstance(feature, datasets.ClassLabel) and feature.names == list(TAGS)
    for row, inst in zip(loaded, ds.instructions):
        gold = ds.gold(inst.id)
        assert row["id"] == inst.id and row["tokens"] == list(inst.words) and row["start"] == str(inst.start)
        assert row["goal"] == inst.goal and row["annotator"] == gold.annotator
        segs = bio_to_segments([feature.int2str(t) for t in row["tags"]])
        assert tuple(segs) == gold.segments


def test_hf_export_keeps_nothing_but_the_reference(tmp_path: Path) -> None:
    import pyarrow.parquet as pq

    from wayframe.corpus.formats.hf import write_hf

    ds = make_dataset(3, gold=False)
    write_hf(_items(ds), tmp_path / "x.parquet")
    meta = json.loads(pq.read_schema(tmp_path / "x.parquet").metadata[b"huggingface"])
    assert meta["info"]["features"]["tags"]["feature"]["names"][:2] == ["O", TAGS[1]]
    assert pq.read_table(tmp_path / "x.parquet").column("gold").to_pylist() == [False] * 3
