"""`dataset agreement` with Krippendorff's alpha and imported gold left out, `dataset progress`, and
`dataset convert --to doccano|labelstudio|hf` / `corpus import --format doccano|labelstudio`:
a workspace goes out and comes back with the same ids, text, poses, goals, segments and frames."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.helpers.datasets import make_dataset, write_dataset
from wayframe.cli import main
from wayframe.corpus.annotation.workspace import Workspace
from wayframe.corpus.datasets.dataset import Dataset, load_dataset


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def workspace_with_synth(tmp_path: Path) -> Path:
    """Gold by `synth` (imported), alice and bob annotating in journals; bob differs on some."""
    ds = make_dataset(10, ("synth",), seed=3)
    ws = write_dataset(tmp_path / "ws", ds)
    (ws / "journals").mkdir()
    for who in ("alice", "bob"):
        w = Workspace.open(ws, who)
        for k, a in enumerate(ds.annotations):
            segs = a.segments
            if who == "bob" and k % 3 == 0:
                segs = segs[:-1]
            w.save_annotation(a.instruction_id, segs, seconds=10.0 + k)
        w.close()
    return ws


def test_agreement_leaves_out_imported_gold_and_reports_alpha(tmp_path: Path, capsys) -> None:
    ws = workspace_with_synth(tmp_path)
    code, out, _ = run(capsys, "dataset", "agreement", str(ws))
    assert code == 0
    assert "imported corpus gold left out: synth" in out
    pairs = [line.split()[0:3] for line in out.splitlines() if " ~ " in line]
    assert pairs == [["alice", "~", "bob"]]
    assert "alpha" in out.splitlines()[3] and "Krippendorff's alpha over all annotators" in out
    code, out, _ = run(capsys, "dataset", "agreement", str(ws), "--include-imported")
    assert "alice ~ synth (imported)" in out and "synth (imported) 10" in out
    code, out, _ = run(capsys, "dataset", "agreement", str(ws), "--json")
    data = json.loads(out)
    assert data["left_out_imported"] == ["synth"] and data["annotators"] == ["alice", "bob"]
    alpha = data["krippendorff_alpha"]
    assert set(alpha) == {"token", "action", "entity", "side", "ordinal"} and 0 < alpha["token"] < 1
    assert data["pairs"][0]["alpha"] == pytest.approx(alpha["token"])  # two annotators: the same units


def test_progress_per_annotator(tmp_path: Path, capsys) -> None:
    ws = workspace_with_synth(tmp_path)
    w = Workspace.open(ws, "carol")
    w.reject("i0001", "two goals")
    w.save_draft("i0002", ((0, 1, None),), 0, False)
    w.close(compact_now=False)
    code, out, _ = run(capsys, "dataset", "progress", str(ws))
    lines = {line.split()[0]: line.split() for line in out.splitlines()[2:-1]}
    assert lines["alice"][:6] == ["alice", "10", "0", "0", "0", "0"] and lines["alice"][7] == "14.5"
    assert lines["carol"][:6] == ["carol", "0", "1", "0", "0", "1"] and lines["carol"][7] == "-"
    code, out, _ = run(capsys, "dataset", "progress", str(ws), "--json")
    assert {r["annotator"]: r["done"] for r in json.loads(out)} == {"alice": 10, "bob": 10, "carol": 0}


def _same(a: Dataset, b: Dataset, annotators: set[str]) -> None:
    assert [i.id for i in b.instructions] == [i.id for i in a.instructions]
    for x, y in zip(a.instructions, b.instructions):
        assert (x.text, x.tokens, x.start, x.goal, x.map_id, x.giver, x.route, x.area) == (
            y.text,
            y.tokens,
            y.start,
            y.goal,
            y.map_id,
            y.giver,
            y.route,
            y.area,
        )
    for x in a.instructions:
        for who in annotators:
            assert b.annotation(x.id, who).segments == a.annotation(x.id, who).segments


@pytest.mark.parametrize("fmt", ["doccano", "labelstudio"])
def test_workspace_out_and_back_through_a_span_tool(tmp_path: Path, capsys, fmt: str) -> None:
    ws = workspace_with_synth(tmp_path)
    run(capsys, "annotate", str(ws), "--compact")
    before = load_dataset(ws)
    out = tmp_path / f"out.{fmt}.json"
    code, text, _ = run(capsys, "dataset", "convert", str(ws), "--to", fmt, "--out", str(out))
    assert code == 0 and "wrote 10 instruction(s)" in text
    code, _, err = run(capsys, "dataset", "convert", str(ws), "--to", fmt, "--out", str(out))
    assert code == 2 and "already exists" in err  # created exclusively
    code, text, _ = run(capsys, "corpus", "import", str(out), "--format", fmt, "--into", str(tmp_path / "back"))
    assert code == 0, text
    back = load_dataset(tmp_path / "back")
    # Label Studio carries every annotator; doccano the gold one (synth)
    _same(before, back, {"synth", "alice", "bob"} if fmt == "labelstudio" else {"synth"})
    assert back.gold("i0000").annotator == "synth"


def test_hf_export_from_the_cli(tmp_path: Path, capsys) -> None:
    import pyarrow.parquet as pq

    ws = workspace_with_synth(tmp_path)
    out = tmp_path / "train.parquet"
    code, text, _ = run(capsys, "dataset", "convert", str(ws), "--to", "hf", "--out", str(out))
    assert code == 0 and "wrote 10 instruction(s) as hf" in text
    table = pq.read_table(out)
    assert table.column("id").to_pylist() == [f"i{k:04d}" for k in range(10)]
    assert b"huggingface" in table.schema.metadata
    code, _, err = run(capsys, "dataset", "convert", str(ws), "--to", "hf", "--out", str(out))
    assert code == 2 and "already exists" in err


def test_a_bad_record_is_named_by_its_line_and_nothing_is_imported(tmp_path: Path, capsys) -> None:
    ds = make_dataset(2)
    lines = [
        json.dumps({"text": ds.instructions[0].text, "id": "a", "start": str(ds.instructions[0].start)}),
        json.dumps({"text": "go left", "id": "b", "start": "NOPE@0"}),
    ]
    src = tmp_path / "in.jsonl"
    src.write_text("\n".join(lines) + "\n")
    code, _, err = run(capsys, "corpus", "import", str(src), "--format", "doccano", "--into", str(tmp_path / "w"))
    assert code == 2 and "in.jsonl line 2" in err and "NOPE" in err
    assert not (tmp_path / "w").exists()
