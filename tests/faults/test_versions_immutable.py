"""Versions are immutable in fact: `dataset verify` fails every changed version (swapped, copied,
symlinked, escaping paths, an edited field, a damaged manifest, a fully re-hashed forgery whose
tables are invalid), and no command writes into a version folder."""

from __future__ import annotations

import json
import os
import shutil
import stat
from pathlib import Path

import pyarrow as pa
import pytest

from tests.faults.cases import run_cli
from tests.helpers.datasets import make_dataset, write_dataset
from wayframe.cli import main
from wayframe.corpus.annotation.release import export_version
from wayframe.corpus.datasets.folder import folder_maps, read_annotations
from wayframe.corpus.datasets.versions import (
    data_files,
    file_sha256,
    files_hash,
    manifest_hash,
    table_hash,
    verify_version,
)
from wayframe.corpus.store import read_table, write_table


@pytest.fixture
def versions(tmp_path: Path) -> tuple[Path, Path, Path]:
    """exports root, v1 and v2 of dataset `d` (different content)."""
    root = tmp_path / "exports"
    ws = write_dataset(tmp_path / "ws", make_dataset(4, ("alice",)))
    v1 = export_version(ws, name="d", root=root, message="first").path
    write_dataset(ws, make_dataset(6, ("alice", "bob")))
    v2 = export_version(ws, name="d", root=root, message="second").path
    return root, v1, v2


def writable(folder: Path) -> None:
    for p in [folder, *folder.rglob("*")]:
        if not p.is_symlink():
            p.chmod(p.stat().st_mode | stat.S_IWUSR)


def verify(capsys, root: Path, spec: str = "d@v1") -> tuple[int, str]:
    o = run_cli("dataset", "verify", spec, "--exports", str(root), suite="immutability")
    assert "Traceback" not in o.err and not o.traceback
    return o.code, o.out + o.err


def test_untouched_versions_verify(capsys, versions) -> None:
    root, _, _ = versions
    assert verify(capsys, root, "d@v1")[0] == 0 and verify(capsys, root, "d@v2")[0] == 0


def test_swapped_versions_fail(capsys, versions) -> None:
    root, v1, v2 = versions
    tmp = v1.with_name("tmp")
    os.rename(v1, tmp)
    os.rename(v2, v1)
    os.rename(tmp, v2)
    for spec in ("d@v1", "d@v2"):
        code, text = verify(capsys, root, spec)
        assert code == 1 and "moved or copied" in text


def test_copied_version_fails(capsys, versions) -> None:
    root, v1, _ = versions
    shutil.copytree(v1, v1.with_name("v3"))
    code, text = verify(capsys, root, "d@v3")
    assert code == 1 and "moved or copied" in text


@pytest.mark.parametrize("what", ["instructions.parquet", "maps"])
def test_symlinked_files_fail(capsys, tmp_path, versions, what) -> None:
    root, v1, _ = versions
    writable(v1)
    copy = tmp_path / f"copy-{what}"
    (shutil.copytree if (v1 / what).is_dir() else shutil.copy2)(v1 / what, copy)
    (shutil.rmtree if (v1 / what).is_dir() else os.unlink)(v1 / what)
    os.symlink(copy, v1 / what)
    code, text = verify(capsys, root)
    assert code == 1 and "symbolic link" in text


def rewrite_manifest(folder: Path, change, rehash: bool = False) -> None:
    path = folder / "manifest.json"
    path.chmod(0o644)
    m = json.loads(path.read_text())
    change(m)
    if rehash and isinstance(m, dict):
        m["manifest_hash"] = manifest_hash(m)
    path.write_text(json.dumps(m))


CHANGES = {
    "message": lambda m: m.update(message="rewritten"),
    "message-escapes": lambda m: m.update(message="x\n\x1b[2Jd@v9 fake line"),
    "created": lambda m: m.update(created="2001-01-01T00:00:00+00:00"),
    "gold-count": lambda m: m["rows"].update(gold=999),
    "annotators": lambda m: m.update(annotators={"mallory": 1}),
    "no-spec": lambda m: m.pop("spec"),
    "files-list": lambda m: m.update(files=list(m["files"])),
    "files-text": lambda m: m.update(files="nothing"),
    "version-text": lambda m: m.update(version="1"),
    "extra-field": lambda m: m.update(extra=1),
    "no-hash": lambda m: m.pop("manifest_hash"),
}
UNDERIVABLE = {"message", "message-escapes", "created"}
"""Fields the tables do not determine: only the manifest's own hash covers them, so an edit that
also recomputes that hash (it is a checksum, not a signature) is a consistent manifest."""


@pytest.mark.parametrize("name", CHANGES)
@pytest.mark.parametrize("rehash", [False, True])
def test_edited_manifest_fails(capsys, versions, name, rehash) -> None:
    root, v1, _ = versions
    rewrite_manifest(v1, CHANGES[name], rehash and name != "no-hash")
    code, text = verify(capsys, root)
    if rehash and name in UNDERIVABLE:
        assert code == 0
    else:  # 1: verify lists the problems; 2: the manifest cannot even be read as one (one line)
        assert code in (1, 2) and "manifest" in text


def test_listed_path_outside_the_version_fails(capsys, versions) -> None:
    root, v1, _ = versions

    def escape(m):
        m["files"]["../../../../etc/hostname"] = {"sha256": file_sha256(Path("/etc/hostname")), "bytes": 1}
        m["files_hash"] = files_hash(m["files"])

    rewrite_manifest(v1, escape, rehash=True)
    code, text = verify(capsys, root)
    assert code == 1 and "no '..'" in text


def test_extra_and_missing_files_fail(capsys, versions) -> None:
    root, v1, _ = versions
    writable(v1)
    (v1 / ".hidden").write_text("x")
    code, text = verify(capsys, root)
    assert code == 1 and "added after export" in text
    (v1 / ".hidden").unlink()
    (v1 / "maps" / "default.json").unlink()
    code, text = verify(capsys, root)
    assert code == 1 and "missing" in text


def test_rehashed_forgery_with_invalid_tables_fails(capsys, versions) -> None:
    root, v1, _ = versions
    writable(v1)
    ann = read_table(v1 / "annotations.parquet", "annotations")
    ghost = pa.array(["ghost"] * ann.num_rows)
    forged = ann.set_column(ann.schema.get_field_index("instruction_id"), "instruction_id", ghost)
    write_table(forged, v1 / "annotations.parquet", "annotations")

    def rehash(m):
        files = {rel: {"sha256": file_sha256(v1 / rel), "bytes": (v1 / rel).stat().st_size} for rel in data_files(v1)}
        inst = read_table(v1 / "instructions.parquet", "instructions")
        m.update(files=files, files_hash=files_hash(files))
        m["content_hash"] = table_hash(inst, read_annotations(v1), folder_maps(v1))

    rewrite_manifest(v1, rehash, rehash=True)
    r = verify_version("d@v1", root)
    assert not r.changed and not r.missing and not r.added and not r.manifest_problems
    assert r.content_problems  # only the dataset validator can tell
    assert verify(capsys, root)[0] == 1


def test_no_command_writes_into_a_version(capsys, tmp_path, versions) -> None:
    root, v1, _ = versions
    writable(v1)  # even with write permission back: refused because it is a version
    before = {p: p.read_bytes() for p in v1.rglob("*") if p.is_file()}
    src = tmp_path / "in.conll"
    src.write_text("# id = new1\n# start = J5@0\nturn\nleft\n")
    for argv in (
        ["corpus", "import", str(src), "--into", str(v1)],
        ["dataset", "adjudicate", str(v1)],
        ["dataset", "convert", str(v1), "--to", "jsonl", "--out", str(v1 / "a.jsonl")],
    ):
        code = main(argv)
        err = capsys.readouterr().err
        assert code != 0 and "Traceback" not in err and err.startswith("wayframe: error: ")
    assert {p: p.read_bytes() for p in v1.rglob("*") if p.is_file()} == before
