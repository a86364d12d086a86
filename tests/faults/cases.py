"""The fault suite's shared pieces: run one CLI invocation in-process and classify the outcome
(clean one-line error, accepted, or traceback), and the running tallies the figures come from."""

from __future__ import annotations

import contextlib
import io
import json
import os
import traceback
from dataclasses import dataclass, field
from pathlib import Path

from wayframe.cli import main

TALLY_FILE = os.environ.get("WAYFRAME_FAULT_TALLY", "")
"""When set, each classified case is appended to this JSON Lines file (bench/bench_faults.py reads it)."""


@dataclass
class Outcome:
    code: int
    out: str
    err: str
    traceback: str = ""
    lines: list[str] = field(default_factory=list)

    @property
    def clean_error(self) -> bool:
        """Non-zero exit, no traceback, and the last line of stderr is `wayframe: error: <place>: <problem>`."""
        last = self.err.strip().splitlines()[-1] if self.err.strip() else ""
        return (
            self.code != 0
            and not self.traceback
            and "Traceback" not in self.err
            and last.startswith("wayframe: error: ")
            and ": " in last[len("wayframe: error: ") :]
            and "\x1b" not in self.err
        )


def run_cli(*argv: str, suite: str = "cli") -> Outcome:
    """`wayframe ARGV` in this process; an exception escaping main() is a traceback (recorded)."""
    out, err = io.StringIO(), io.StringIO()
    tb = ""
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(argv))
        except SystemExit as exit_:  # argparse's usage errors: exit 2 with a usage line
            code = int(exit_.code or 0)
        except BaseException:  # noqa: BLE001 - what the suite exists to find
            code, tb = 99, traceback.format_exc()
    outcome = Outcome(code, out.getvalue(), err.getvalue(), tb)
    result = (
        "traceback"
        if tb
        else "clean"
        if outcome.clean_error
        else "accepted"
        if code == 0
        else "listed"  # refused with every problem listed, one per line (dataset verify)
        if "Traceback" not in outcome.err
        else "other"
    )
    record(suite, " ".join(argv)[:200], result)
    return outcome


def record(suite: str, case: str, result: str, **extra: object) -> None:
    if TALLY_FILE:
        with open(TALLY_FILE, "a", encoding="utf-8") as f:
            f.write(json.dumps({"suite": suite, "case": case, "result": result, **extra}) + "\n")


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under `folder` and its bytes: to show nothing was overwritten or lost."""
    return {
        str(p.relative_to(folder)): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name != ".compact.lock"
    }
