"""Dataset versions: export, immutability, atomicity, verify, resolve, diff."""

from __future__ import annotations

import json
import os
import stat
from dataclasses import replace
from pathlib import Path

import pytest

from tests.helpers.datasets import make_dataset, write_dataset
from wayframe.corpus.annotation import release
from wayframe.corpus.annotation.release import export_version
from wayframe.corpus.datasets import versions
from wayframe.corpus.datasets.dataset import load_dataset, save_dataset
from wayframe.corpus.datasets.validate import check_tables
from wayframe.corpus.datasets.versions import (
    diff_datasets,
    list_versions,
    resolve,
    verify_version,
    version_info,
)
from wayframe.schema.errors import ValidationError, WayframeError
from wayframe.schema.frames import Frame
from wayframe.schema.segments import Segment


@pytest.fixture
def ws(tmp_path: Path) -> Path:
    return write_dataset(tmp_path / "ws", make_dataset(12, ("alice", "bob"), disagree=0.5))


def test_export_writes_tables_maps_and_manifest(ws: Path, tmp_path: Path) -> None:
    root = tmp_path / "exports"
    r = export_version(ws, name="corpus", message="first cut", root=root)
    assert r.created and r.spec == "corpus@v1" and r.path == root / "corpus" / "v1"
    m = json.loads((r.path / "manifest.json").read_text())
    assert m["parent"] is None and m["message"] == "first cut" and m["schema_version"] == "1"
    assert m["wayframe_version"] and m["created"].endswith("+00:00")
    assert m["rows"] == {
        "instructions": 12,
        "annotations": 24,
        "gold": 12,
        "gold_segments": sum(m["frames"].values()),
        "maps": 1,
    }
    assert m["annotators"] == {"alice": 12, "bob": 12}
    ds = load_dataset(r.path)
    assert load_dataset(ws).content_hash() == ds.content_hash()
    assert m["content_hash"] == versions.table_hash(ds.instructions_table(), ds.annotations_table(), ds.maps)
    gold_frames: dict[str, int] = {}
    for a in ds.annotations:
        if a.gold:
            for s in a.segments:
                gold_frames[str(s.frame)] = gold_frames.get(str(s.frame), 0) + 1
    assert m["frames"] == gold_frames
    assert set(m["files"]) == {"instructions.parquet", "annotations.parquet", "maps/default.json"}
    for rel, entry in m["files"].items():
        assert entry["sha256"] == versions.file_sha256(r.path / rel)
        assert not (r.path / rel).stat().st_mode & (stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH)  # read-only


def test_unchanged_export_makes_no_version_changed_one_does(ws: Path, tmp_path: Path) -> None:
    root = tmp_path / "exports"
    export_version(ws, root=root)
    again = export_version(ws, root=root, message="nothing new")
    assert not again.created and again.spec == "ws@v1"
    assert versions.version_numbers("ws", root) == [1]
    ds = load_dataset(ws)
    a = ds.annotation("i0003", "bob")
    save_dataset(ds.with_annotation(replace(a, segments=a.segments[:-1])), ws)
    second = export_version(ws, root=root, message="bob fixed")
    assert second.created and second.spec == "ws@v2" and second.manifest["parent"] == "ws@v1"
    assert [v.spec for v in list_versions(root)] == ["ws@v1", "ws@v2"]
    assert [v.message for v in list_versions(root, "ws")] == ["", "bob fixed"]


def test_a_crash_during_export_leaves_nothing(ws: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    root = tmp_path / "exports"
    calls = []

    def crash(path: Path) -> str:
        calls.append(path)
        if len(calls) == 2:
            raise OSError("disk on fire")
        return "0" * 64

    monkeypatch.setattr(release, "file_sha256", crash)
    with pytest.raises(OSError, match="disk on fire"):
        export_version(ws, root=root)
    assert list((root / "ws").iterdir()) == []  # neither v1 nor a half-built hidden folder
    monkeypatch.undo()
    assert export_version(ws, root=root).spec == "ws@v1"
    assert verify_version("ws@v1", root).ok


def test_invalid_workspace_is_refused_and_nothing_written(tmp_path: Path) -> None:
    ds = make_dataset(3)
    folder = write_dataset(tmp_path / "ws", ds)
    a = ds.annotations[0]
    bad = ds.with_annotation(replace(a, segments=(Segment(0, 1, Frame.parse("EDR3")),)))
    save_dataset(bad, folder, verify=False)
    with pytest.raises(ValidationError):
        export_version(folder, root=tmp_path / "exports")
    assert not (tmp_path / "exports" / "ws").exists()


def test_verify_names_every_changed_missing_and_added_file(ws: Path, tmp_path: Path) -> None:
    root = tmp_path / "exports"
    path = export_version(ws, root=root).path
    assert verify_version("ws@v1", root).ok
    ann = path / "annotations.parquet"
    ann.chmod(0o644)
    data = bytearray(ann.read_bytes())
    data[len(data) // 2] ^= 0xFF  # flip a byte, same size
    ann.write_bytes(bytes(data))
    (path / "maps" / "default.json").chmod(0o644)
    (path / "maps" / "default.json").unlink()
    (path / "notes.txt").write_text("hand edit")
    r = verify_version("ws@v1", root)
    assert not r.ok
    assert r.changed == ("annotations.parquet",) and r.missing == ("maps/default.json",) and r.added == ("notes.txt",)
    text = "\n".join(r.problems())
    assert f"{ann}: changed since export" in text and "notes.txt: added after export" in text


def test_verify_catches_a_manifest_edited_to_match(ws: Path, tmp_path: Path) -> None:
    root = tmp_path / "exports"
    path = export_version(ws, root=root).path
    manifest = path / "manifest.json"
    m = json.loads(manifest.read_text())
    m["files"]["instructions.parquet"]["sha256"] = "f" * 64
    manifest.chmod(0o644)
    manifest.write_text(json.dumps(m))
    r = verify_version("ws@v1", root)
    assert r.changed == ("instructions.parquet",) and r.manifest_problems


def test_resolve_and_specs(ws: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    root = tmp_path / "exports"
    export_version(ws, root=root)
    assert resolve("ws@v1", root) == root / "ws" / "v1" == resolve("ws@latest", root)
    with pytest.raises(WayframeError, match=r"ws has no version 7 \(versions: v1\)"):
        resolve("ws@v7", root)
    with pytest.raises(WayframeError, match="no dataset named 'other'.*exported datasets: ws"):
        resolve("other@v1", root)
    with pytest.raises(WayframeError, match="NAME@vN"):
        resolve("ws-v1", root)
    # load_dataset and version_info find versions under $WAYFRAME_EXPORTS
    monkeypatch.setenv(versions.EXPORTS_ENV, str(root))
    monkeypatch.chdir(tmp_path)
    assert load_dataset("ws@v1").content_hash() == load_dataset(ws).content_hash()
    info = version_info("ws@v1")
    assert (
        info["spec"] == "ws@v1"
        and info["content_hash"] == json.loads((root / "ws/v1/manifest.json").read_text())["content_hash"]
    )


def test_diff_lists_added_removed_edited_and_reannotated(ws: Path, tmp_path: Path) -> None:
    root = tmp_path / "exports"
    export_version(ws, root=root)
    ds = load_dataset(ws)
    gone = ds.instructions[0].id
    keep = [i for i in ds.instructions if i.id != gone]
    keep[0] = replace(keep[0], giver="someone else")
    extra = make_dataset(1, seed=9)
    new_inst = replace(extra.instructions[0], id="zz01")
    new_ann = replace(extra.annotations[0], instruction_id="zz01")
    anns = [a for a in ds.annotations if a.instruction_id != gone]
    target = ds.annotation("i0005", "alice")
    seg = target.segments[-1]
    assert len(seg) > 1
    shorter = Segment(seg.start, seg.end - 1, seg.frame)
    edited = replace(target, segments=target.segments[:-1] + (shorter,), gold=False)
    anns = [edited if (a.instruction_id, a.annotator) == ("i0005", "alice") else a for a in anns]
    anns = [a for a in anns if (a.instruction_id, a.annotator) != ("i0006", "bob")]
    save_dataset(type(ds)(tuple(keep) + (new_inst,), tuple(anns) + (new_ann,), ds.maps), ws, verify=False)
    export_version(ws, root=root)

    d = diff_datasets("ws@v1", "ws@v2", root)
    assert d.added == ("zz01",) and d.removed == (gone,)
    assert d.edited == ((keep[0].id, ("giver",)),)
    changes = {(c.instruction_id, c.annotator): c for c in d.reannotated}
    assert set(changes) == {("i0005", "alice"), ("i0006", "bob")}
    c = changes[("i0005", "alice")]
    assert c.kind == "changed" and c.gold == (True, False)
    assert c.removed == (f"{seg.frame}[{seg.start}:{seg.end}]",) and c.added == (
        f"{seg.frame}[{seg.start}:{seg.end - 1}]",
    )
    assert (
        c.describe()
        == f"i0005 alice: -{seg.frame}[{seg.start}:{seg.end}] +{seg.frame}[{seg.start}:{seg.end - 1}] no longer gold"
    )
    assert changes[("i0006", "bob")].kind == "removed"
    assert diff_datasets("ws@v2", "ws@v2", root).empty
    # a folder works as well as a spec
    assert diff_datasets(root / "ws" / "v1", ws).added == ("zz01",)


def test_exports_root_is_the_projects_from_anywhere(monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.delenv(versions.EXPORTS_ENV, raising=False)
    project = tmp_path / "project"
    (project / "exports").mkdir(parents=True)
    (project / "pyproject.toml").write_text("[project]\nname = 'x'\n")
    (project / "work" / "ws").mkdir(parents=True)
    monkeypatch.chdir(project / "work")
    assert versions.exports_root() == project / "exports"  # walked up from the current folder
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    assert versions.exports_root(start=project / "work" / "ws") == project / "exports"  # from the workspace
    (elsewhere / "wayframe.toml").write_text('exports = "releases"\n')
    assert versions.exports_root() == elsewhere / "releases"  # a project file names its own
    (elsewhere / "wayframe.toml").write_text("exports = 3\n")
    with pytest.raises(WayframeError, match="exports must be a folder name"):
        versions.exports_root()
    (elsewhere / "wayframe.toml").unlink()
    installed = Path(versions.__file__).resolve().parents[2]
    found = versions.exports_root()
    assert found == (installed / "exports" if (installed / "exports").is_dir() else Path("exports"))
    monkeypatch.setenv(versions.EXPORTS_ENV, str(tmp_path))
    assert versions.exports_root() == tmp_path
    assert versions.exports_root(tmp_path / "x") == tmp_path / "x"
    assert os.fspath(versions.exports_root("y")) == "y"


def test_table_hash_ignores_encoding_and_row_order_but_not_content(tmp_path: Path) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    ds = make_dataset(10, ("alice", "bob"), disagree=0.5)
    inst, ann = ds.instructions_table(), ds.annotations_table()
    h = versions.table_hash(inst, ann, ds.maps)
    reversed_rows = versions.table_hash(
        inst.take(pa.array(range(9, -1, -1))), ann.take(pa.array(range(19, -1, -1))), ds.maps
    )
    pq.write_table(inst, tmp_path / "i.parquet", compression="snappy", row_group_size=3)
    reread = versions.table_hash(pq.read_table(tmp_path / "i.parquet"), ann.slice(0, 20), ds.maps)
    assert h == reversed_rows == reread
    a = ds.annotations[3]
    changed = ds.with_annotation(replace(a, note="x"))
    assert versions.table_hash(inst, changed.annotations_table(), ds.maps) != h
    renamed = ds.with_instructions([replace(ds.instructions[0], text=ds.instructions[0].text + " ")])
    assert versions.table_hash(renamed.instructions_table(), ann, ds.maps) != h


def test_check_tables_names_every_problem_with_its_row() -> None:
    ds = make_dataset(4, ("alice", "bob"))
    i0, i1 = ds.instructions[0], ds.instructions[1]
    bad = type(ds)(
        ds.instructions + (i1, replace(i1, id="i0009", start=replace(i1.start, node="nowhere"))),
        ds.annotations
        + (
            replace(ds.annotations[0], instruction_id="ghost"),
            replace(ds.annotation(i0.id, "bob"), gold=True, annotator="carol"),
            replace(ds.annotation(i1.id, "bob"), annotator="dan", segments=(Segment(0, 99, Frame.parse("EDL1")),)),
        ),
        ds.maps,
    )
    problems = [str(p) for p in check_tables(bad.instructions_table(), bad.annotations_table(), bad.maps, "ws")]
    expected = [
        "ws/instructions.parquet row 4 (id i0001), field id: duplicate id (first at row 1)",
        "ws/instructions.parquet row 5 (id i0009), field start_node: no node 'nowhere' in map 'default'",
        "ws/annotations.parquet row 8 (instruction ghost), field instruction_id: no instruction with id 'ghost'",
    ]
    for line in expected:
        assert line in problems, problems
    for start in (
        "ws/annotations.parquet row 9 (instruction i0000), field gold: a second gold annotation for this instruction",
        "ws/annotations.parquet row 10 (instruction i0001), field segments[0]: tokens 0..99 run past the instruction's",
    ):
        assert any(p.startswith(start) for p in problems), problems
    assert check_tables(ds.instructions_table(), ds.annotations_table(), ds.maps) == []
