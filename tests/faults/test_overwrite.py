"""Nothing the user has is overwritten: every user-named output is created exclusively
(`corpus.destinations`), refused when it exists unless --force, and never one of a workspace's or
version's own files, nor the command's input, whatever --force says."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import pytest

from tests.faults.cases import run_cli
from tests.helpers.datasets import make_dataset, write_dataset
from wayframe.corpus.annotation.release import export_version
from wayframe.corpus.destinations import check_output, exclusive_write_bytes
from wayframe.schema.errors import WayframeError

BAD_CONLL = "# id = good1\n# start = J5@0\nturn\nleft\n\n# id = bad1\n# start = NOWHERE@0\ngo\n"


def run(capsys: pytest.CaptureFixture[str], *argv: str) -> tuple[int, str, str]:
    o = run_cli(*argv, suite="overwrite")
    return o.code, o.out, o.err


def digest(folder: Path) -> dict[str, str]:
    """Every file under `folder` (hidden ones too) -> SHA-256, to show nothing changed."""
    return {
        str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name != ".compact.lock"
    }


@pytest.fixture
def ws(tmp_path: Path) -> Path:
    return write_dataset(tmp_path / "ws", make_dataset(3, ("alice",)))


def one_error_line(code: int, err: str) -> str:
    assert code != 0 and "Traceback" not in err
    lines = err.strip().splitlines()
    assert lines[-1].startswith("wayframe: error: "), err
    return lines[-1]


@pytest.mark.parametrize("force", [False, True])
@pytest.mark.parametrize(
    "target", ["instructions.parquet", "annotations.parquet", "maps/default.json", "journals/x.jsonl"]
)
def test_rejects_never_lands_in_a_workspace(capsys, tmp_path, ws, target, force) -> None:
    src = tmp_path / "in.conll"
    src.write_text(BAD_CONLL)
    other = write_dataset(tmp_path / "other", make_dataset(2, ("bob",)))
    before, before_other = digest(ws), digest(other)
    argv = ["corpus", "import", str(src), "--into", str(ws), "--skip-bad", "--rejects", str(other / target)]
    code, _, err = run(capsys, *argv, *(["--force"] if force else []))
    line = one_error_line(code, err)
    assert "is a file of the workspace" in line
    assert digest(ws) == before and digest(other) == before_other


@pytest.mark.parametrize("force", [False, True])
def test_rejects_never_overwrite_the_input(capsys, tmp_path, ws, force) -> None:
    src = tmp_path / "in.conll"
    src.write_text(BAD_CONLL)
    link = tmp_path / "alias.conll"
    link.symlink_to(src)
    for target in (src, link):
        argv = ["corpus", "import", str(src), "--into", str(ws), "--skip-bad", "--rejects", str(target)]
        code, _, err = run(capsys, *argv, *(["--force"] if force else []))
        one_error_line(code, err)
        assert src.read_text() == BAD_CONLL


def test_rejects_refuses_an_existing_file_and_a_device(capsys, tmp_path, ws) -> None:
    src = tmp_path / "in.conll"
    src.write_text(BAD_CONLL)
    keep = tmp_path / "keep.conll"
    keep.write_text("mine")
    before = digest(ws)
    for target in (keep, Path("/dev/null")):
        code, _, err = run(
            capsys, "corpus", "import", str(src), "--into", str(ws), "--skip-bad", "--rejects", str(target)
        )
        one_error_line(code, err)
    assert keep.read_text() == "mine" and digest(ws) == before
    code, _, err = run(
        capsys, "corpus", "import", str(src), "--into", str(ws), "--skip-bad", "--rejects", str(keep), "--force"
    )
    assert code == 0, err
    assert "bad1" in keep.read_text()


@pytest.mark.parametrize("to", ["conll", "jsonl", "raw"])
def test_convert_out_is_exclusive(capsys, tmp_path, ws, to) -> None:
    mine = tmp_path / "mine.txt"
    mine.write_text("mine")
    before = digest(ws)
    for target in (ws / "instructions.parquet", ws / "annotations.parquet", mine, tmp_path, ws / "maps" / "x.json"):
        code, _, err = run(capsys, "dataset", "convert", str(ws), "--to", to, "--out", str(target))
        one_error_line(code, err)
    link = tmp_path / "link.parquet"
    link.symlink_to(ws / "instructions.parquet")
    for target in (ws / "instructions.parquet", link):
        code, _, err = run(capsys, "dataset", "convert", str(ws), "--to", to, "--out", str(target), "--force")
        assert "not even with --force" in one_error_line(code, err)
    assert mine.read_text() == "mine" and digest(ws) == before
    code, _, err = run(capsys, "dataset", "convert", str(ws), "--to", to, "--out", str(mine), "--force")
    assert code == 0, err
    assert mine.read_text() != "mine"


def test_convert_a_file_never_over_its_source(capsys, tmp_path, ws) -> None:
    out = tmp_path / "a.jsonl"
    assert run(capsys, "dataset", "convert", str(ws), "--to", "jsonl", "--out", str(out))[0] == 0
    text = out.read_text()
    code, _, err = run(capsys, "dataset", "convert", str(out), "--to", "jsonl", "--out", str(out), "--force")
    one_error_line(code, err)
    assert out.read_text() == text


def test_train_out_is_exclusive(capsys, tmp_path, ws) -> None:
    model = tmp_path / "m.npz"
    model.write_bytes(b"mine")
    before = digest(ws)
    for target, force in ((model, False), (ws / "annotations.parquet", True), (tmp_path, False)):
        argv = ["train", "--system", "heuristic", "--dataset", str(ws), "--out", str(target)]
        code, _, err = run(capsys, *argv, *(["--force"] if force else []))
        one_error_line(code, err)
    assert model.read_bytes() == b"mine" and digest(ws) == before


def test_no_output_into_a_version(capsys, tmp_path, ws) -> None:
    r = export_version(ws, name="d", root=tmp_path / "exports")
    before = digest(r.path)
    src = tmp_path / "in.conll"
    src.write_text("# id = new1\n# start = J5@0\nturn\nleft\n")
    attempts = [
        ["corpus", "import", str(src), "--into", str(r.path)],
        ["corpus", "import", str(src), "--into", str(r.path / "maps")],
        ["dataset", "convert", str(ws), "--to", "jsonl", "--out", str(r.path / "x.jsonl"), "--force"],
        ["dataset", "convert", str(ws), "--to", "parquet", "--out", str(r.path / "sub")],
        ["train", "--system", "heuristic", "--dataset", str(ws), "--out", str(r.path / "m.npz"), "--force"],
    ]
    for argv in attempts:
        code, _, err = run(capsys, *argv)
        one_error_line(code, err)
    assert digest(r.path) == before and sorted(os.listdir(r.path)) == sorted(before_names(before))


def before_names(d: dict[str, str]) -> set[str]:
    return {k.split("/")[0] for k in d}


def test_exclusive_write_never_replaces_a_file_that_appears(tmp_path, monkeypatch) -> None:
    import wayframe.corpus.destinations as dest

    target = tmp_path / "out.txt"
    real_link = os.link

    def racing_link(src, dst):  # another process creates the file between the check and the publish
        Path(dst).write_text("theirs")
        return real_link(src, dst)

    monkeypatch.setattr(dest.os, "link", racing_link)
    with pytest.raises(WayframeError, match="appeared while it was being written"):
        exclusive_write_bytes(target, b"ours")
    assert target.read_text() == "theirs"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]  # no staging file left


def test_disk_full_writes_nothing(tmp_path, monkeypatch) -> None:
    import errno

    import wayframe.corpus.destinations as dest

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(dest.os, "fsync", full)
    with pytest.raises(WayframeError, match="no space left"):
        exclusive_write_bytes(tmp_path / "out.txt", b"x" * 100)
    assert list(tmp_path.iterdir()) == []


def test_check_output_names_the_reason(tmp_path) -> None:
    with pytest.raises(WayframeError, match="does not exist"):
        check_output(tmp_path / "no" / "x.txt")
    with pytest.raises(WayframeError, match="not a regular file"):
        check_output("/dev/null", force=True)
    assert check_output(tmp_path / "x.txt") == tmp_path / "x.txt"
