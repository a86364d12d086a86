"""Kill the annotation app mid-session (SIGKILL, a subprocess running it headless): the journal
holds every change made before the kill, and reopening resumes at the same instruction and state."""

from __future__ import annotations

import asyncio
import os
import signal
import subprocess
import sys
import textwrap
from datetime import date
from pathlib import Path

from tests.helpers.workspace import StandInModel, make_tiny_workspace, settle
from wayframe.annotate.app import AnnotateApp
from wayframe.corpus.annotation.workspace import Workspace, compact, read_journal
from wayframe.corpus.store import read_table

ROOT = Path(__file__).resolve().parents[2]

CHILD = textwrap.dedent(
    """
    import asyncio, sys
    from wayframe.corpus.annotation.workspace import Workspace
    from wayframe.annotate.app import AnnotateApp
    from tests.helpers.workspace import settle, stand_in_loader

    async def main():
        ws = Workspace.open(sys.argv[1], "ana")
        app = AnnotateApp(ws, model_loader=stand_in_loader)
        async with app.run_test(size=(120, 36)) as pilot:
            await settle(pilot)
            await pilot.press("enter")            # accept t1's suggestion
            await settle(pilot)
            await pilot.press("X", *["right"] * 5, *["shift+right"] * 6, "m", "e", "d", "r", "1")
            await pilot.pause()
            print("READY", app.session.current.id, flush=True)
            await asyncio.sleep(600)              # killed here, mid-session

    asyncio.run(main())
    """
)


def test_sigkill_mid_session_loses_nothing_and_reopening_resumes(tmp_path: Path) -> None:
    folder = make_tiny_workspace(tmp_path / "ws")
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(folder)],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = child.stdout.readline()
        assert line.split() == ["READY", "t2"], line + child.stderr.read()
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=30)
    finally:
        if child.poll() is None:
            child.kill()
    assert child.returncode == -signal.SIGKILL

    entries = read_journal(folder / "journals" / "ana.jsonl")
    done = [e for e in entries if e.kind == "annotation"]
    assert [(e.instruction, e.data["segments"], e.data["source"]) for e in done] == [
        ("t1", [[0, 7, "EDL2"]], "suggestion")
    ]
    last_draft = [e for e in entries if e.kind == "draft"][-1]
    assert last_draft.instruction == "t2" and last_draft.data["spans"] == [[5, 12, "EDR1"]]
    # nothing was compacted before the kill: the journal is the only record, and it is enough
    assert read_table(folder / "annotations.parquet", "annotations").num_rows == 0

    ws = Workspace.open(folder, "ana")  # the dead process's lock is gone with it
    app = AnnotateApp(ws, model_loader=lambda say: (StandInModel(), "stand-in"), today=lambda: date(2026, 1, 5))

    async def reopen() -> None:
        async with app.run_test(size=(120, 36)) as pilot:
            await settle(pilot)
            assert app.session.current.id == "t2"
            assert [(s.start, s.end, str(s.frame)) for s in app.session.editor.spans] == [(5, 12, "EDR1")]
            assert not app.session.editor.suggested  # the late suggestion did not replace the restored draft
            assert ws.status("t1") == "done" and ws.status("t2") == "in progress"

    asyncio.run(reopen())
    ws.close(compact_now=False)
    assert compact(folder).from_journals == 1
