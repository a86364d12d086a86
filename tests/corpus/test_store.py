import os
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from wayframe.corpus import store
from wayframe.corpus.store import (
    atomic_folder,
    atomic_write_bytes,
    atomic_write_text,
    open_table,
    read_table,
    write_table,
)
from wayframe.schema.errors import ValidationError, WayframeError
from wayframe.schema.tables import MAP_EDGES, SCHEMA_KEY, VERSION_KEY


def edges(n: int = 2) -> pa.Table:
    return pa.table(
        {
            "map_id": ["m"] * n,
            "source": [f"a{i}" for i in range(n)],
            "target": [f"b{i}" for i in range(n)],
            "kind": ["hall"] * n,
        },
        schema=MAP_EDGES,
    )


def test_atomic_write_replaces_and_leaves_no_temp(tmp_path: Path) -> None:
    target = tmp_path / "f.txt"
    atomic_write_text(target, "one")
    atomic_write_text(target, "two\n")
    assert target.read_text() == "two\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.txt"]


def test_failed_rename_keeps_old_file_and_removes_temp(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    target = tmp_path / "f.bin"
    atomic_write_bytes(target, b"old")

    def boom(src: object, dst: object) -> None:
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        atomic_write_bytes(target, b"new")
    assert target.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["f.bin"]


def test_failure_while_writing_keeps_old_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    target = tmp_path / "f.bin"
    atomic_write_bytes(target, b"old")

    def boom(fd: int) -> None:
        raise OSError("io error during fsync")

    monkeypatch.setattr(os, "fsync", boom)
    with pytest.raises(OSError, match="fsync"):
        atomic_write_bytes(target, b"new contents")
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["f.bin"]


def test_write_into_missing_folder_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(WayframeError, match="does not exist"):
        atomic_write_text(tmp_path / "nope" / "f.txt", "x")


def test_table_round_trip_with_version_metadata(tmp_path: Path) -> None:
    path = tmp_path / "edges.parquet"
    write_table(edges(3), path, "map_edges")
    meta = pq.read_schema(path).metadata
    assert meta[SCHEMA_KEY] == b"map_edges" and meta[VERSION_KEY] == b"1"
    back = read_table(path, "map_edges")
    assert back.column("source").to_pylist() == ["a0", "a1", "a2"]
    assert back.num_rows == 3


def test_write_refuses_wrong_layout_and_writes_nothing(tmp_path: Path) -> None:
    path = tmp_path / "edges.parquet"
    write_table(edges(1), path, "map_edges")
    before = path.read_bytes()
    bad = pa.table({"map_id": ["m"], "source": ["a"], "target": [3], "kind": ["hall"]})
    with pytest.raises(ValidationError, match=r"edges\.parquet, field target: has type int64, expected string"):
        write_table(bad, path, "map_edges")
    missing = pa.table({"map_id": ["m"], "source": ["a"]})
    with pytest.raises(ValidationError) as err:
        write_table(missing, path, "map_edges")
    assert {p.where.rsplit(" ", 1)[-1] for p in err.value.problems} == {"target", "kind"}
    extra = edges(1).append_column("weight", pa.array([1.0]))
    with pytest.raises(ValidationError, match="unexpected column"):
        write_table(extra, path, "map_edges")
    assert path.read_bytes() == before


def _plain_parquet(path: Path, table: pa.Table) -> None:
    pq.write_table(table, path)


def test_read_refuses_missing_version(tmp_path: Path) -> None:
    path = tmp_path / "edges.parquet"
    _plain_parquet(path, edges().replace_schema_metadata(None))
    with pytest.raises(WayframeError) as err:
        read_table(path, "map_edges")
    message = str(err.value)
    assert str(path) in message and "schema_version" in message and "\n" not in message


def test_read_refuses_unknown_version(tmp_path: Path) -> None:
    path = tmp_path / "edges.parquet"
    _plain_parquet(path, edges().replace_schema_metadata({SCHEMA_KEY: b"map_edges", VERSION_KEY: b"7"}))
    with pytest.raises(WayframeError, match=r"edges\.parquet: schema version '7' is unknown"):
        read_table(path, "map_edges")


def test_read_refuses_other_table_and_wrong_schema(tmp_path: Path) -> None:
    path = tmp_path / "edges.parquet"
    write_table(edges(), path, "map_edges")
    with pytest.raises(WayframeError, match="holds a 'map_edges' table, expected 'map_nodes'"):
        read_table(path, "map_nodes")
    wrong = tmp_path / "wrong.parquet"
    _plain_parquet(
        wrong,
        pa.table({"map_id": ["m"], "source": [1], "target": ["b"], "kind": ["hall"]}).replace_schema_metadata(
            {SCHEMA_KEY: b"map_edges", VERSION_KEY: b"1"}
        ),
    )
    with pytest.raises(WayframeError, match="field source: has type int64, expected string"):
        read_table(wrong, "map_edges")


def test_read_refuses_corrupt_and_missing_files(tmp_path: Path) -> None:
    path = tmp_path / "edges.parquet"
    write_table(edges(50), path, "map_edges")
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(WayframeError, match="not a readable Parquet file") as err:
        read_table(path, "map_edges")
    assert "\n" not in str(err.value)
    (tmp_path / "junk.parquet").write_bytes(b"not parquet at all")
    with pytest.raises(WayframeError, match="junk.parquet: not a readable Parquet file"):
        read_table(tmp_path / "junk.parquet", "map_edges")
    with pytest.raises(WayframeError, match="absent.parquet: no such file"):
        read_table(tmp_path / "absent.parquet", "map_edges")


def test_open_table_takes_name_from_metadata(tmp_path: Path) -> None:
    path = tmp_path / "e.parquet"
    write_table(edges(), path, "map_edges")
    table, problems = open_table(path)
    assert problems == [] and table is not None and table.num_rows == 2


def test_nullability_and_list_names_of_other_writers_are_accepted(tmp_path: Path) -> None:
    # pandas / plain pyarrow write every column nullable; the row checks catch actual nulls.
    path = tmp_path / "edges.parquet"
    loose = pa.table({"map_id": ["m"], "source": ["a"], "target": ["b"], "kind": ["hall"]})
    _plain_parquet(path, loose.replace_schema_metadata({SCHEMA_KEY: b"map_edges", VERSION_KEY: b"1"}))
    assert read_table(path, "map_edges").num_rows == 1


def test_atomic_folder_renames_into_place(tmp_path: Path) -> None:
    dest = tmp_path / "v1"
    with atomic_folder(dest) as build:
        assert build.parent == tmp_path and build != dest
        (build / "a.txt").write_text("a")
        assert not dest.exists()
    assert (dest / "a.txt").read_text() == "a"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v1"]


def test_atomic_folder_error_leaves_nothing_and_old_intact(tmp_path: Path) -> None:
    dest = tmp_path / "v1"
    with atomic_folder(dest) as build:
        (build / "a.txt").write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_folder(dest, replace=True) as build:
            (build / "a.txt").write_text("new")
            raise RuntimeError("crash midway")
    assert (dest / "a.txt").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v1"]


def test_atomic_folder_refuses_existing_unless_replace(tmp_path: Path) -> None:
    dest = tmp_path / "v1"
    dest.mkdir()
    (dest / "keep.txt").write_text("keep")
    with pytest.raises(WayframeError, match="already exists"):
        with atomic_folder(dest):
            pass
    assert (dest / "keep.txt").read_text() == "keep"
    with atomic_folder(dest, replace=True) as build:
        (build / "new.txt").write_text("new")
    assert sorted(p.name for p in dest.iterdir()) == ["new.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v1"]


def test_atomic_folder_failed_swap_restores_old(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    dest = tmp_path / "v1"
    with atomic_folder(dest) as build:
        (build / "a.txt").write_text("old")
    real = os.replace
    calls: list[tuple[str, str]] = []

    def second_fails(src: str, dst: str) -> None:
        calls.append((str(src), str(dst)))
        if len(calls) == 2:
            raise OSError("rename failed")
        real(src, dst)

    monkeypatch.setattr(store.os, "replace", second_fails)
    with pytest.raises(OSError, match="rename failed"):
        with atomic_folder(dest, replace=True) as build:
            (build / "a.txt").write_text("new")
    assert (dest / "a.txt").read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v1"]


def test_atomic_folder_and_files_get_ordinary_permissions(tmp_path: Path) -> None:
    mask = os.umask(0o022)
    try:
        with atomic_folder(tmp_path / "v1") as build:
            atomic_write_text(build / "a.txt", "a")
    finally:
        os.umask(mask)
    assert (tmp_path / "v1").stat().st_mode & 0o777 == 0o755
    assert (tmp_path / "v1" / "a.txt").stat().st_mode & 0o777 == 0o644
