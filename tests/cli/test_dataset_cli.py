"""The `wayframe dataset` commands end to end: import a CoNLL file, annotate, export, change, export,
diff, tamper and verify, two annotators and agreement, adjudication, show, versions, convert."""

from __future__ import annotations

import io
import json
from pathlib import Path

import pytest

from tests.helpers.datasets import make_dataset
from wayframe.cli import main
from wayframe.corpus.annotation.agreement import agreement
from wayframe.corpus.annotation.workspace import Workspace
from wayframe.corpus.datasets.dataset import load_dataset
from wayframe.corpus.formats.conll import write_conll
from wayframe.schema.segments import Segment


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_the_new_user_story(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    truth = make_dataset(8, seed=11)
    raw = io.StringIO()
    write_conll(((i, ()) for i in truth.instructions), raw)  # unannotated instructions with their goals
    Path("route.conll").write_text(raw.getvalue(), encoding="utf-8")

    # 1. import the CoNLL file into a new workspace
    code, out, _ = run(capsys, "corpus", "import", "route.conll", "--into", "ws")
    assert code == 0 and "imported 8 instruction(s) and 0 annotation(s)" in out and "(new workspace)" in out

    # 2. annotate (what the UI does: the workspace journal)
    alice = Workspace.open("ws", "alice")
    for inst in truth.instructions:
        alice.save_annotation(inst.id, truth.gold(inst.id).segments)
    alice.close()

    # 3. export a version
    code, out, _ = run(capsys, "dataset", "export", "ws", "--exports", "ex", "-m", "first pass")
    assert code == 0 and "exported ws@v1" in out and "8 instructions, 8 annotations (8 gold)" in out
    code, out, _ = run(capsys, "dataset", "export", "ws", "--exports", "ex")
    assert code == 0 and "no change since ws@v1" in out

    # 4. change an annotation, 5. export again, 6. diff shows the change
    old = truth.gold("i0003").segments
    last = old[-1]
    new = old[:-1] + (Segment(last.start, last.end - 1, last.frame),)
    alice = Workspace.open("ws", "alice")
    alice.save_annotation("i0003", new)
    alice.close()
    code, out, _ = run(capsys, "dataset", "export", "ws", "--exports", "ex", "-m", "fix i0003")
    assert code == 0 and "exported ws@v2" in out and "parent ws@v1" in out
    code, out, _ = run(capsys, "dataset", "diff", "ws@v1", "ws@v2", "--exports", "ex")
    assert code == 0
    assert "0 added, 0 removed, 0 edited, 1 annotation change(s)" in out
    assert f"i0003 alice: -{last.frame}[{last.start}:{last.end}] +{last.frame}[{last.start}:{last.end - 1}]" in out

    # 7. verify catches a file tampered with by hand
    code, out, _ = run(capsys, "dataset", "verify", "ws@v1", "--exports", "ex")
    assert code == 0 and "ws@v1: ok, 3 file(s)" in out
    target = Path("ex/ws/v1/instructions.parquet")
    target.chmod(0o644)
    data = bytearray(target.read_bytes())
    data[100] ^= 1
    target.write_bytes(bytes(data))
    code, out, err = run(capsys, "dataset", "verify", "ws@v1", "--exports", "ex")
    assert code == 1 and str(target) in err
    assert "instructions.parquet: changed since export" in err and "1 problem(s)" in out

    # 8. a second annotator labels the same instructions; agreement works
    bob = Workspace.open("ws", "bob")
    for inst in truth.instructions:
        segs = truth.gold(inst.id).segments
        if inst.id in ("i0001", "i0005"):
            s = segs[0]
            segs = (Segment(s.start + 1, s.end, s.frame),) + segs[1:] if len(s) > 1 else segs
        bob.save_annotation(inst.id, segs)
    bob.close()
    code, out, _ = run(capsys, "dataset", "agreement", "ws")
    assert code == 0
    assert "8 instruction(s) finished by 2+ annotators (finished per annotator: alice 8, bob 8)" in out
    assert "alice ~ bob" in out and "overall" in out
    code, out, _ = run(capsys, "dataset", "agreement", "ws", "--json")
    figures = json.loads(out)
    ds = load_dataset("ws")
    expected = agreement(ds.instructions_table(), ds.annotations_table(), ds.maps)
    assert figures["overall"]["exact_f1"] == pytest.approx(expected.overall.exact_f1)
    assert figures["pairs"][0]["identical"] == 5  # i0001, i0005 (bob) and i0003 (alice's fix) differ
    assert figures["pairs"][0]["destination_agreement"] == 1.0  # boundaries moved, frames kept

    # 9. adjudicate: the disagreements go to the queue the UI opens
    code, out, _ = run(capsys, "dataset", "adjudicate", "ws", "--rule", "majority")
    assert code == 0 and "to resolve:   3" in out
    queue = [json.loads(line) for line in Path("ws/queues/adjudication.jsonl").read_text().splitlines()]
    assert [q["id"] for q in queue] == ["i0001", "i0003", "i0005"]


def test_show_versions_and_convert(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from wayframe.corpus.datasets.dataset import save_dataset

    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("WAYFRAME_EXPORTS", str(tmp_path / "ex"))
    ds = make_dataset(10, ("alice", "bob"), disagree=0.3, seed=2)
    Path("data").mkdir()
    save_dataset(ds, "data")
    assert run(capsys, "dataset", "export", "data", "--name", "corpus")[0] == 0
    code, out, _ = run(capsys, "dataset", "versions")
    assert code == 0 and "corpus@v1" in out and "      10       20       10" in out
    code, out, _ = run(capsys, "dataset", "show", "corpus@v1")
    assert code == 0 and "rows      10 instructions, 20 annotations, 10 gold" in out
    assert "annotators alice 10, bob 10" in out and "Table 1" in out and "GHR1" in out
    code, out, _ = run(capsys, "dataset", "show", "corpus@v1", "--json")
    from wayframe.corpus.datasets.versions import table_hash

    assert json.loads(out)["content_hash"] == table_hash(ds.instructions_table(), ds.annotations_table(), ds.maps)

    for fmt, name in (("conll", "c.conll"), ("jsonl", "c.jsonl"), ("raw", "c.csv")):
        code, out, _ = run(capsys, "dataset", "convert", "corpus@v1", "--to", fmt, "--out", name)
        assert code == 0 and f"wrote 10 instruction(s) as {fmt} to {name}" in out
    # CoNLL and JSONL are lossless: back to a dataset folder, the content hash is the same
    for name in ("c.conll", "c.jsonl"):
        code, _, _ = run(capsys, "dataset", "convert", name, "--to", "parquet", "--out", f"back-{name}")
        assert code == 0
        assert load_dataset(f"back-{name}").content_hash() == ds.content_hash()
    assert run(capsys, "dataset", "convert", "corpus@v1", "--to", "parquet", "--out", "copy")[0] == 0
    assert load_dataset("copy").content_hash() == ds.content_hash()
    assert Path("c.csv").read_text().splitlines()[0] == "id,text,start,goal,giver,route,map,area"
    code, out, _ = run(capsys, "dataset", "convert", "c.conll", "--to", "jsonl", "--out", "d.jsonl")
    assert code == 0 and Path("d.jsonl").read_text() == Path("c.jsonl").read_text()


def test_user_errors_are_one_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, "dataset", "show", "nothing@v1", "--exports", "ex")
    assert code == 2 and err.count("\n") == 1 and "wayframe: error: nothing@v1: no dataset named 'nothing'" in err
    code, _, err = run(capsys, "dataset", "export", "missing")
    assert code == 2 and "missing: no such workspace or dataset folder" in err
    Path("bad.conll").write_text("# id = a\n# start = J2@0\ngo\tO\nleft\tI-GHL1\n")
    code, _, err = run(capsys, "dataset", "convert", "bad.conll", "--to", "jsonl", "--out", "x.jsonl")
    assert code == 2 and "bad.conll line 4" in err and not Path("x.jsonl").exists()
    assert not any(p.name.endswith(".tmp") for p in tmp_path.iterdir())


def test_diff_against_a_live_workspace_sees_uncompacted_edits(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    from wayframe.corpus.datasets.dataset import save_dataset

    monkeypatch.chdir(tmp_path)
    ds = make_dataset(3, seed=4)
    Path("ws").mkdir()
    save_dataset(ds, "ws")
    assert run(capsys, "dataset", "export", "ws", "--exports", "ex")[0] == 0
    w = Workspace.open("ws", "carol")
    w.save_annotation("i0001", ds.gold("i0001").segments)
    w.journal.close()  # the UI still open: nothing compacted yet
    code, out, _ = run(capsys, "dataset", "diff", "ws@v1", "ws", "--exports", "ex")
    assert code == 0 and "i0001 carol: new annotation" in out
