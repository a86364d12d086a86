"""Kill -9 the annotation app again and again (issue 11 item 8): 5 rounds on one workspace, each a
subprocess running the app headless that keeps editing and accepting, SIGKILLed at a seeded moment.
After every kill the journal reads, holds every change the child saw saved, the workspace reopens and
no annotation is lost; at the end compaction puts every accepted instruction in the table."""

from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

from tests.helpers.workspace import TEXTS, make_tiny_workspace
from wayframe.corpus.annotation.workspace import Workspace, compact, read_journal
from wayframe.corpus.store import read_table

ROOT = Path(__file__).resolve().parents[2]

# one text whose stand-in suggestion follows to its goal, so every accept goes straight through
LOOP_TEXTS = {f"i{k:02d}": TEXTS["t1"] for k in range(12)}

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
            while app.session.current is not None and ws.status(app.session.current.id) != "done":
                iid = app.session.current.id
                await pilot.press("X", *["right"] * 5, *["shift+right"] * 6, "m", "e", "d", "r", "1")
                await settle(pilot)
                print("SAVED", iid, "draft", flush=True)
                await pilot.press("1")             # back to the suggestion, then accept it
                await settle(pilot)
                await pilot.press("enter")
                await settle(pilot)
                print("SAVED", iid, "annotation", flush=True)
            print("DONE", flush=True)
            await asyncio.sleep(600)

    asyncio.run(main())
    """
)


def _run_and_kill(folder: Path, accepts: int, delay: float) -> tuple[list[tuple[str, str]], str]:
    """Start the child, wait for `accepts` saved accepts (for 0: the first saved draft), wait `delay`
    more seconds, SIGKILL it; return the (instruction, kind) changes it printed as saved."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD, str(folder)],
        cwd=ROOT,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    saved: list[tuple[str, str]] = []
    try:
        while True:
            line = child.stdout.readline()
            parts = line.split()
            if not parts or parts[0] == "DONE":
                break
            assert parts[0] == "SAVED" and len(parts) == 3, line
            saved.append((parts[1], parts[2]))
            if sum(kind == "annotation" for _, kind in saved) >= accepts:
                break
        if not saved:
            child.kill()
            child.wait(timeout=30)
            raise AssertionError("the child saved nothing:\n" + child.stderr.read())
        time.sleep(delay)
        child.send_signal(signal.SIGKILL)
        child.wait(timeout=30)
    finally:
        if child.poll() is None:
            child.kill()
            child.wait(timeout=30)
    assert child.returncode == -signal.SIGKILL
    # what it printed before it noticed the kill was saved too
    rest = child.stdout.read()
    for line in rest.splitlines():
        parts = line.split()
        if len(parts) == 3 and parts[0] == "SAVED":
            saved.append((parts[1], parts[2]))
    return saved, child.stderr.read()


def test_kill_9_loop_of_the_annotation_ui_loses_nothing(tmp_path: Path) -> None:
    folder = make_tiny_workspace(tmp_path / "ws", LOOP_TEXTS)
    rng = random.Random(0)
    journal = folder / "journals" / "ana.jsonl"
    accepted: set[str] = set()
    done_before = 0
    for round_ in range(5):
        accepts, delay = rng.randint(0, 2), rng.randint(0, 80) / 1000
        saved, err = _run_and_kill(folder, accepts, delay)
        assert saved, f"round {round_}: nothing saved\n{err}"

        entries = read_journal(journal)  # reads without error, a torn tail included
        seen = {(e.instruction, e.kind) for e in entries}
        missing = [change for change in saved if change not in seen]
        assert not missing, f"round {round_}: saved but not in the journal: {missing}"
        accepted |= {iid for iid, kind in saved if kind == "annotation"}
        done = [e for e in entries if e.kind == "annotation"]
        assert {e.instruction for e in done} >= accepted
        assert len(done) >= done_before, f"round {round_}: annotations went from {done_before} to {len(done)}"
        done_before = len(done)

        ws = Workspace.open(folder, "ana")  # the dead process's lock went with it
        assert all(ws.status(iid) == "done" for iid in accepted)
        ws.close(compact_now=False)

    assert accepted, "no round got as far as an accept"
    compact(folder)
    table = read_table(folder / "annotations.parquet", "annotations")
    assert accepted <= set(table.column("instruction_id").to_pylist())
