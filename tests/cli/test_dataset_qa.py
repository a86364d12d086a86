"""Acceptance review of issue 6 (dataset management): one test per defect found, each failing
before its fix."""

from __future__ import annotations

from pathlib import Path

import pytest

import wayframe.corpus.datasets.dataset as dataset_module
from tests.helpers.datasets import make_dataset, write_dataset
from wayframe.cli import main
from wayframe.corpus.annotation.release import export_version
from wayframe.corpus.datasets.dataset import DEFAULT_FOLDER, load_dataset
from wayframe.corpus.datasets.stats import corpus_stats, format_stats


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def _old_stats_output(folder: Path) -> str:
    """What `corpus stats` printed when it went through load_dataset (the reference output)."""
    ds = load_dataset(folder)
    title = (
        f"dataset {folder}: {len(ds.instructions)} instructions\n"
        "paper = Shimizu & Haas (2009), Table 1 and section 3, on their own corpus\n"
    )
    return format_stats(corpus_stats(ds), title=title) + "\n"


def test_corpus_stats_reads_the_tables_not_the_python_objects(capsys, tmp_path, monkeypatch) -> None:
    ws = write_dataset(tmp_path / "ws", make_dataset(12, ("alice", "bob"), disagree=0.5))
    root = tmp_path / "exports"
    spec = export_version(ws, name="corpus", root=root).spec
    expected = {"bundled": _old_stats_output(DEFAULT_FOLDER), "version": _old_stats_output(root / "corpus" / "v1")}

    def slow_path(*args: object, **kwargs: object) -> None:
        raise AssertionError("corpus stats must not build the dataset's Python objects")

    monkeypatch.setattr(dataset_module, "load_dataset", slow_path)
    monkeypatch.setenv("WAYFRAME_EXPORTS", str(root))
    code, out, err = run(capsys, "corpus", "stats", str(DEFAULT_FOLDER))
    assert (code, err) == (0, "") and out == expected["bundled"]
    code, out, err = run(capsys, "corpus", "stats", spec)
    assert (code, err) == (0, "") and out == expected["version"]


def test_corpus_stats_refuses_a_bad_table_layout_naming_the_file(capsys, tmp_path) -> None:
    import pyarrow as pa

    from wayframe.corpus.store import read_table, write_table

    ws = write_dataset(tmp_path / "ws", make_dataset(6, ("alice",)))
    inst = read_table(ws / "instructions.parquet", "instructions")
    # an annotations table where the instructions table belongs
    write_table(read_table(ws / "annotations.parquet", "annotations"), ws / "instructions.parquet", "annotations")
    code, out, err = run(capsys, "corpus", "stats", str(ws))
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "instructions.parquet" in err
    # a gold segment beyond the instruction's tokens: refused, not an IndexError
    write_table(inst, ws / "instructions.parquet", "instructions")
    ann = read_table(ws / "annotations.parquet", "annotations").to_pylist()
    ann[0]["segments"][0]["end"] = 999
    write_table(
        pa.Table.from_pylist(ann, schema=read_table(ws / "annotations.parquet", "annotations").schema),
        ws / "annotations.parquet",
        "annotations",
    )
    code, out, err = run(capsys, "corpus", "stats", str(ws))
    assert code == 2 and out == "" and "annotations.parquet row 0" in err and "Traceback" not in err


def test_diff_of_a_version_missing_its_annotations_is_an_error_not_an_empty_table(capsys, tmp_path) -> None:
    import os
    import shutil

    ws = write_dataset(tmp_path / "ws", make_dataset(8, ("alice", "bob")))
    root = tmp_path / "exports"
    v1 = export_version(ws, name="corpus", root=root)
    damaged = v1.path / "annotations.parquet"
    os.chmod(v1.path, 0o755)
    damaged.unlink()
    code, out, err = run(capsys, "dataset", "diff", "corpus@v1", str(ws), "--exports", str(root))
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert str(damaged) in err and "no such file" in err
    # a workspace with nothing annotated yet still diffs (no annotations.parquet there is normal)
    fresh = tmp_path / "fresh"
    fresh.mkdir()
    shutil.copy(ws / "instructions.parquet", fresh / "instructions.parquet")
    shutil.copytree(ws / "maps", fresh / "maps")
    code, out, err = run(capsys, "dataset", "diff", str(fresh), str(fresh))
    assert code == 0 and err == "" and "0 annotation change(s)" in out


def test_adjudicate_with_a_queue_in_a_missing_folder_writes_nothing(capsys, tmp_path) -> None:
    ws = write_dataset(tmp_path / "ws", make_dataset(12, ("alice", "bob"), disagree=0.5))
    before = (ws / "annotations.parquet").read_bytes()
    queue = tmp_path / "no" / "such" / "q.jsonl"
    code, out, err = run(capsys, "dataset", "adjudicate", str(ws), "--rule", "majority", "--queue", str(queue))
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert str(queue.parent) in err and "does not exist" in err
    assert not (tmp_path / "no").exists()  # no folder made up from a typo
    assert (ws / "annotations.parquet").read_bytes() == before  # gold flags not written without the queue
    code, out, _ = run(capsys, "dataset", "adjudicate", str(ws), "--rule", "majority")
    assert code == 0 and (ws / "queues" / "adjudication.jsonl").is_file()
    assert (ws / "annotations.parquet").read_bytes() != before  # this workspace did need gold flags changed


def test_read_queue_of_a_missing_file_is_one_line_error(tmp_path) -> None:
    from wayframe.corpus.annotation.adjudicate import read_queue
    from wayframe.schema.errors import WayframeError

    with pytest.raises(WayframeError, match="no such adjudication queue"):
        read_queue(tmp_path / "adjudication.jsonl")


def test_raw_csv_row_with_empty_text_is_a_bad_record(capsys, tmp_path) -> None:
    src = tmp_path / "raw.csv"
    src.write_text(
        'id,text,start\nr1,"turn left then enter the second door on the right",J5@0\nr2,"  ",J5@0\nr3,,BAD\n'
    )
    ws = tmp_path / "ws"
    code, out, err = run(capsys, "corpus", "import", str(src), "--into", str(ws))
    assert code == 2 and not ws.exists()
    assert f"{src.name} line 3, field text: is empty" in err
    assert f"{src.name} line 4, field text: is empty" in err and f"{src.name} line 4, field start" in err


def test_diff_refuses_a_negative_limit(capsys, tmp_path) -> None:
    ws = write_dataset(tmp_path / "ws", make_dataset(4, ("alice",)))
    with pytest.raises(SystemExit) as exit_:
        main(["dataset", "diff", str(ws), str(ws), "--limit", "-3"])
    _, err = capsys.readouterr()
    assert exit_.value.code == 2 and "--limit" in err and "'-3'" in err


def test_manifest_says_which_hash_content_hash_is(capsys, tmp_path) -> None:
    import json

    from wayframe.corpus.datasets import versions

    ds = make_dataset(6, ("alice", "bob"))
    ws = write_dataset(tmp_path / "ws", ds)
    r = export_version(ws, name="corpus", root=tmp_path / "exports")
    m = json.loads((r.path / "manifest.json").read_text())
    assert m["content_hash"] == versions.table_hash(ds.instructions_table(), ds.annotations_table(), ds.maps)
    assert m["content_hash"] != ds.content_hash()  # the two hashes differ: the manifest must say which it is
    assert (
        m["content_hash_method"].startswith("wayframe.corpus.datasets.versions.table_hash")
        and "Dataset.content_hash" in m["content_hash_method"]
    )
    code, out, _ = run(capsys, "dataset", "show", "corpus@v1", "--exports", str(tmp_path / "exports"))
    assert code == 0 and f"content   {m['content_hash']}  (versions.table_hash, not Dataset.content_hash)" in out


def test_export_into_an_exports_root_that_is_a_file_is_one_line_error(capsys, tmp_path) -> None:
    ws = write_dataset(tmp_path / "ws", make_dataset(4, ("alice",)))
    not_a_folder = tmp_path / "exports"
    not_a_folder.write_text("")
    code, out, err = run(capsys, "dataset", "export", str(ws), "--exports", str(not_a_folder))
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert err.startswith("wayframe: error:") and str(not_a_folder) in err and "Not a directory" in err


def _read_conll_text(text: str) -> list[object]:
    import io

    from wayframe.corpus.formats.conll import read_conll

    return list(read_conll(io.StringIO(text), "x.conll"))


def test_conll_tags_never_land_on_another_token() -> None:
    from wayframe.corpus.formats.jsonl import Rejected

    # the first token line has no tag, the second has one: the tag belonged to 'left', not to 'turn'
    (item,) = _read_conll_text("# id = q1\n# start = J5@0\nturn\nleft\tB-GHL1\n")
    assert isinstance(item, Rejected)
    assert [str(p) for p in item.problems] == ["x.conll line 4: 1 tag column(s), but line 3 has 0"]


def test_conll_header_after_tokens_says_the_blank_line_is_missing() -> None:
    from wayframe.corpus.formats.jsonl import Rejected

    items = _read_conll_text("# id = a\n# start = J5@0\nturn\nleft\n# id = b\n# start = J5@0\ngo\n")
    assert len(items) == 1 and isinstance(items[0], Rejected)
    messages = [str(p) for p in items[0].problems]
    assert messages[0] == (
        "x.conll line 5: a header line after the tokens (is the blank line before this instruction missing?)"
    )
    assert not any("tag column" in m for m in messages)


def test_skip_bad_with_a_rejects_path_that_is_a_folder_imports_nothing(capsys, tmp_path) -> None:
    import pyarrow.parquet as pq

    ws = write_dataset(tmp_path / "ws", make_dataset(3, ("alice",)))
    before = pq.read_metadata(ws / "instructions.parquet").num_rows
    src = tmp_path / "in.conll"
    src.write_text("# id = good1\n# start = J5@0\nturn\nleft\n\n# id = bad1\n# start = NOWHERE@0\ngo\n")
    rejects = tmp_path / "rejects"
    rejects.mkdir()
    code, out, err = run(
        capsys, "corpus", "import", str(src), "--into", str(ws), "--skip-bad", "--rejects", str(rejects)
    )
    assert code == 2 and out == "" and "Traceback" not in err
    assert err.strip().splitlines()[-1] == f"wayframe: error: --rejects {rejects}: is a folder; give a file name"
    assert pq.read_metadata(ws / "instructions.parquet").num_rows == before  # good1 not imported either
    code, out, err = run(
        capsys, "corpus", "import", str(src), "--into", str(ws), "--skip-bad", "--rejects", str(rejects / "r.conll")
    )
    assert code == 0 and pq.read_metadata(ws / "instructions.parquet").num_rows == before + 1
    assert "bad1" in (rejects / "r.conll").read_text()


def test_versions_of_an_unknown_name_names_what_was_exported(capsys, tmp_path) -> None:
    ws = write_dataset(tmp_path / "ws", make_dataset(3, ("alice",)))
    root = tmp_path / "exports"
    export_version(ws, name="corpus", root=root)
    code, out, err = run(capsys, "dataset", "versions", "corpsu", "--exports", str(root))
    assert code == 2 and out == ""
    assert "no dataset named 'corpsu'" in err and "exported datasets: corpus" in err
    code, out, _ = run(capsys, "dataset", "versions", "corpus", "--exports", str(root))
    assert code == 0 and "corpus@v1" in out


def test_verify_catches_a_manifest_whose_hash_or_counts_were_edited(capsys, tmp_path) -> None:
    import json

    ws = write_dataset(tmp_path / "ws", make_dataset(5, ("alice", "bob")))
    root = tmp_path / "exports"
    path = export_version(ws, name="corpus", root=root).path
    manifest = path / "manifest.json"
    original = manifest.read_text()
    code, out, _ = run(capsys, "dataset", "verify", "corpus@v1", "--exports", str(root))
    assert code == 0 and "ok" in out
    manifest.chmod(0o644)
    m = json.loads(original)
    m["content_hash"] = "0" * 64
    m["rows"]["annotations"] += 1
    manifest.write_text(json.dumps(m))
    code, out, err = run(capsys, "dataset", "verify", "corpus@v1", "--exports", str(root))
    assert code == 1
    assert f"{manifest}: content_hash does not match the tables and maps (manifest edited?)" in err
    assert f"{manifest}: rows.annotations is {m['rows']['annotations']}, the table has 10 rows" in err
