"""The annotation workspace under faults: no workspace made from a mistyped path, a bad journal
repaired into quarantine and never blocking another annotator's compaction, staging left by
killed writers cleaned up on the next run, and kill -9 loops of import and export that lose nothing."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from tests.faults.cases import record, run_cli
from tests.helpers.datasets import make_dataset, write_dataset
from wayframe.corpus.annotation.workspace import Workspace, compact, read_journal, repair_journals
from wayframe.corpus.datasets.validate import validate_path
from wayframe.corpus.datasets.versions import verify_version
from wayframe.schema.errors import WayframeError


def test_a_mistyped_workspace_is_not_created(tmp_path: Path) -> None:
    with pytest.raises(WayframeError, match="no such workspace"):
        Workspace.open(tmp_path / "nonexistent" / "ws", "alice")
    assert not (tmp_path / "nonexistent").exists()
    ws = Workspace.open(tmp_path / "ws", "alice", create=True)
    ws.close(compact_now=False)
    assert (tmp_path / "ws" / "instructions.parquet").is_file()


def two_annotators(tmp_path: Path) -> tuple[Path, str]:
    folder = write_dataset(tmp_path / "ws", make_dataset(4, ("seed",)))
    iid = pq.read_table(folder / "instructions.parquet", columns=["id"]).column("id")[0].as_py()
    for who in ("alice", "bob"):
        ws = Workspace.open(folder, who)
        ws.save_annotation(iid, (), status="skipped")
        ws.close(compact_now=False)
    return folder, iid


def test_a_bad_journal_never_blocks_another_and_repair_quarantines_it(tmp_path: Path) -> None:
    folder, _ = two_annotators(tmp_path)
    bob = folder / "journals" / "bob.jsonl"
    good_lines = bob.read_bytes()
    with open(bob, "ab") as f:
        f.write(b"garbage that is no journal entry\n\xff\xfe\n")
    result = compact(folder)  # alice's journal is compacted; bob's left out with its reason
    assert "bob" in result.skipped and "alice" in result.annotators
    o = run_cli("annotate", str(folder), "--compact", suite="workspace")
    assert o.code == 0 and "bob's journal left out" in o.err
    repaired = {r.annotator: r for r in repair_journals(folder)}
    assert [n for n, _ in repaired["bob"].moved] == [len(good_lines.splitlines()) + 1, len(good_lines.splitlines()) + 2]
    assert bob.read_bytes() == good_lines and repaired["bob"].quarantine.read_bytes().startswith(b"garbage")
    read_journal(bob)  # reads again
    assert compact(folder).skipped == {}
    o = run_cli("annotate", str(folder), "--repair", suite="workspace")
    assert o.code == 0 and "every journal line is good" in o.out


def test_stale_staging_is_cleaned_on_the_next_run(tmp_path: Path) -> None:
    folder = write_dataset(tmp_path / "ws", make_dataset(3, ("seed",)))
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    pid = int(dead.stdout)  # a process that has exited
    stale = [folder / f".import.{pid}.abcd1234", folder / f".annotations.parquet.{pid}.xyz12345.tmp"]
    stale[0].mkdir()
    stale[1].write_bytes(b"half")
    live = folder / f".annotations.parquet.{os.getpid()}.mine1234.tmp"
    live.write_bytes(b"in progress")
    src = tmp_path / "one.jsonl"
    src.write_text(json.dumps({"id": "new1", "text": "go left", "start": "J5@0"}) + "\n")
    assert run_cli("corpus", "import", str(src), "--into", str(folder), suite="workspace").code == 0
    assert not any(p.exists() for p in stale) and live.exists()


KILLER = """
import sys
from wayframe.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("command", ["import", "export"])
def test_kill_9_loop_loses_nothing(tmp_path: Path, command: str) -> None:
    """Kill -9 the command at spread-out moments, 12 times; after each kill (and a next run) the
    workspace validates, a version present verifies, and no staging file is left behind."""
    folder = write_dataset(tmp_path / "ws", make_dataset(30, ("seed",)))
    lines = [json.dumps({"id": f"k{i:04d}", "text": "go left then right", "start": "J5@0"}) for i in range(3000)]
    src = tmp_path / "big.jsonl"
    src.write_text("\n".join(lines) + "\n")
    root = tmp_path / "exports"
    before = pq.read_metadata(folder / "instructions.parquet").num_rows
    for k in range(12):
        argv = (
            ["corpus", "import", str(src), "--into", str(folder)]
            if command == "import"
            else ["dataset", "export", str(folder), "--name", "d", "--exports", str(root), "-m", f"run {k}"]
        )
        proc = subprocess.Popen(
            [sys.executable, "-c", KILLER, *argv], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE
        )
        time.sleep(0.3 + 0.15 * k)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        assert validate_path(folder) == []
        rows = pq.read_metadata(folder / "instructions.parquet").num_rows
        assert rows in (before, before + 3000)  # all of the import or none of it
        if command == "import" and rows == before + 3000:
            write_dataset(folder, make_dataset(30, ("seed",)))  # start over for the next kill
        for v in sorted((root / "d").glob("v*")) if (root / "d").exists() else []:
            assert verify_version(f"d@{v.name}", root).ok
        record("kill-9", f"{command} #{k}", "clean", lost=0)
    # the next run cleans what the kills left
    run_cli("corpus", "import", str(tmp_path / "none.jsonl"), "--into", str(folder), suite="kill-9")
    Workspace.open(folder, "alice").close(compact_now=False)
    leftovers = [p.name for p in folder.iterdir() if p.name.startswith(".") and p.name != ".compact.lock"]
    assert leftovers == []
    if (root / "d").exists():
        from wayframe.corpus.store import clean_stale_staging

        clean_stale_staging(root / "d")
        assert [p.name for p in (root / "d").iterdir() if p.name.startswith(".")] == []
