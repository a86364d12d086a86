"""The fault suite's figures for the README: runs tests/faults with a tally file and prints cases
tried, clean one-line errors, accepted inputs (valid after all, or repaired), tracebacks, files
overwritten and records lost.

    .venv/bin/python bench/bench_faults.py
"""

from __future__ import annotations

import collections
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        tally = Path(tmp) / "tally.jsonl"
        env = {**os.environ, "WAYFRAME_FAULT_TALLY": str(tally)}
        t0 = time.perf_counter()
        done = subprocess.run(
            [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "tests/faults"],
            cwd=ROOT,
            env=env,
            capture_output=True,
            text=True,
        )
        seconds = time.perf_counter() - t0
        rows = [json.loads(line) for line in tally.read_text().splitlines()] if tally.exists() else []
    summary = done.stdout.strip().splitlines()[-1] if done.stdout.strip() else "(no output)"
    results = collections.Counter(r["result"] for r in rows)
    by_suite = collections.Counter(r["suite"] for r in rows)
    print(f"fault suite: {summary} in {seconds:.0f} s")
    print(f"cases tried (tallied)     {len(rows)}")
    for suite, n in sorted(by_suite.items()):
        print(f"  {suite:<22}  {n}")
    print(f"clean one-line errors     {results['clean']}")
    print(f"accepted                  {results['accepted']}  (the input was valid after all, or --force)")
    print(f"refused, problems listed  {results['listed']}  (dataset verify: one line per problem, exit 1)")
    print(f"tracebacks                {results['traceback']}")
    known = ("clean", "accepted", "listed", "traceback")
    print(f"other outcomes            {sum(n for k, n in results.items() if k not in known)}")
    overwritten = 0 if done.returncode == 0 else "see failures"
    print(f"files overwritten         {overwritten}  (every overwrite/immutability test compares bytes before/after)")
    print(f"records lost              {sum(int(r.get('lost', 0)) for r in rows)}  (kill -9 loops and refusals)")
    if done.returncode:
        print(done.stdout[-3000:])
    return done.returncode


if __name__ == "__main__":
    sys.exit(main())
