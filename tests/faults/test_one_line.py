"""One line for every mistake: each case of issue 11 and the classes they stand for (encoding,
numbers, nesting, types, names, destinations, permissions, disk full) ends in
`wayframe: error: <place>: <problem>` and a non-zero exit, never a traceback, nothing written."""

from __future__ import annotations

import errno
import json
import os
from pathlib import Path

import pytest

from tests.faults.cases import run_cli, snapshot
from tests.helpers.datasets import make_dataset, write_dataset
from wayframe.corpus.annotation.release import export_version
from wayframe.model.reports.document import Section, Table, to_markdown


@pytest.fixture(scope="module")
def world(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    base = tmp_path_factory.mktemp("world")
    ws = write_dataset(base / "ws", make_dataset(4, ("alice",)))
    (ws / "journals").mkdir()
    deep = base / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    num = base / "num.json"
    num.write_text('{"nodes": [{"id": "a", "kind": "junction", "x": 1' + "0" * 400 + ', "y": 0}], "edges": []}')
    latin = base / "latin1.jsonl"
    latin.write_bytes('{"id": "a", "text": "caf\xe9", "start": "J5@0"}\n'.encode("latin-1"))
    folder = base / "a-folder"
    folder.mkdir()
    return {"base": base, "ws": ws, "deep": deep, "num": num, "latin": latin, "folder": folder}


def cases(w: dict[str, Path]) -> list[list[str]]:
    ws, base = str(w["ws"]), w["base"]
    ex = str(base / "exports")
    return [
        ["dataset", "export", ws, "--name", "bad\n", "--exports", ex],
        ["dataset", "export", ws, "--name", "x" * 300, "--exports", ex],
        ["dataset", "export", ws, "--name", "../up", "--exports", ex],
        ["dataset", "show", "nope@v1", "--exports", ex],
        ["dataset", "verify", "bad\n@v1", "--exports", ex],
        ["corpus", "synthesize", "--seed", "-1", "--out", str(base / "syn")],
        ["train", "--system", "heuristic", "--seed", "-1", "--out", str(base / "m.npz")],
        ["evaluate", "--seed", "-1", "--out", str(base / "ev")],
        ["train", "--system", "heuristic", "--out", str(w["folder"])],
        ["train", "--system", "heuristic", "--out", "/proc/self/model.npz"],
        ["train", "--system", "heuristic", "--out", "/proc/wayframe-nope/m.npz"],
        ["dataset", "convert", ws, "--to", "jsonl", "--out", str(w["folder"])],
        ["dataset", "convert", ws, "--to", "jsonl", "--out", "/proc/self/x.jsonl"],
        ["dataset", "convert", ws, "--to", "jsonl", "--out", "/dev/null"],
        ["map", "show", "/dev/zero"],
        ["map", "show", str(w["deep"])],
        ["map", "show", str(w["num"])],
        ["map", "show", str(w["folder"])],
        ["corpus", "import", str(w["latin"]), "--into", str(base / "ws-new")],
        ["corpus", "import", "/dev/zero", "--format", "jsonl", "--into", str(base / "ws-new")],
        ["corpus", "import", str(w["deep"]), "--format", "jsonl", "--into", str(base / "ws-new")],
        ["follow", "go", "--model", str(w["deep"]), "--no-map"],
        ["follow", "go", "--model", "/dev/zero", "--no-map"],
    ]


def test_every_mistake_is_one_line(world: dict[str, Path]) -> None:
    before = snapshot(world["ws"])
    bad = []
    for argv in cases(world):
        o = run_cli(*argv, suite="one-line")
        if not o.clean_error:
            bad.append((argv, o.code, o.err[-500:], o.traceback[-800:]))
    assert not bad, bad
    assert snapshot(world["ws"]) == before
    assert not (world["base"] / "ws-new").exists() and not (world["base"] / "syn").exists()


def test_disk_full_everywhere_is_one_line(world: dict[str, Path], monkeypatch: pytest.MonkeyPatch) -> None:
    """ENOSPC at fsync: export, convert, train, import each end in one line and leave nothing."""
    import wayframe.corpus.destinations as dest
    import wayframe.corpus.store as store

    def full(fd: int) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(store.os, "fsync", full)
    monkeypatch.setattr(dest.os, "fsync", full)
    base, ws = world["base"], str(world["ws"])
    src = base / "one.jsonl"
    src.write_text(json.dumps({"id": "zz1", "text": "go left", "start": "J5@0"}) + "\n")
    before = snapshot(world["ws"])
    for argv in (
        ["dataset", "export", ws, "--name", "full", "--exports", str(base / "ex-full")],
        ["dataset", "convert", ws, "--to", "conll", "--out", str(base / "full.conll")],
        ["train", "--system", "heuristic", "--dataset", ws, "--out", str(base / "full.npz")],
        ["corpus", "import", str(src), "--into", ws],
    ):
        o = run_cli(*argv, suite="disk-full")
        assert o.clean_error and "no space left" in o.err, (argv, o.err, o.traceback)
    assert snapshot(world["ws"]) == before
    assert not (base / "full.conll").exists() and not (base / "full.npz").exists()
    assert not list((base / "ex-full").glob("full/v*")) if (base / "ex-full").exists() else True


def test_messages_and_names_print_escaped(tmp_path: Path) -> None:
    ws = write_dataset(tmp_path / "ws", make_dataset(3, ("alice",)))
    root = tmp_path / "ex"
    export_version(ws, name="d", root=root, message="real\nd@v9  2001-01-01  fake line\x1b[2J")
    o = run_cli("dataset", "versions", "--exports", str(root), suite="escape")
    assert o.code == 0 and "\x1b" not in o.out and "\\x1b[2J" in o.out
    assert len(o.out.strip().splitlines()) == 2  # the header and one version: no faked line
    o = run_cli("dataset", "show", "d@v1", "--exports", str(root), suite="escape")
    assert "\x1b" not in o.out and "real\\nd@v9" in o.out


def test_markdown_reports_escape_html_links_and_headings() -> None:
    giver = "bob\n# Injected heading <script>alert(1)</script>"
    md = to_markdown(
        "Errors",
        [
            Section(f"worst giver {giver}").add(
                "see [click](javascript:alert(1)) and <img src=x onerror=alert(1)>",
                Table(("giver",), ((giver,),)),
            )
        ],
    )
    assert "<script>" not in md and "<img" not in md and "[click](" not in md
    assert "\n# Injected" not in md and "&lt;script&gt;" in md
    assert all(line.startswith("## worst giver") for line in md.splitlines() if "worst giver" in line)


def test_read_only_destination_folder(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A read-only folder (EROFS simulated: the tests may run as root) gives one line."""
    import tempfile as tf

    ws = write_dataset(tmp_path / "ws", make_dataset(3, ("alice",)))
    real = tf.mkstemp

    def read_only(*args, **kwargs):
        if str(kwargs.get("dir", "")).startswith(str(tmp_path / "ro")):
            raise OSError(errno.EROFS, "Read-only file system")
        return real(*args, **kwargs)

    monkeypatch.setattr(tf, "mkstemp", read_only)
    (tmp_path / "ro").mkdir()
    o = run_cli("dataset", "convert", str(ws), "--to", "jsonl", "--out", str(tmp_path / "ro" / "x.jsonl"), suite="ro")
    assert o.clean_error and "read-only" in o.err.lower(), (o.err, o.traceback)
    assert os.listdir(tmp_path / "ro") == []
