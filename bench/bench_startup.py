"""What a user waits for at the prompt: `wayframe follow` as its own process, with a fresh
`$WAYFRAME_CACHE` (first run after install: nothing compiled or cached) and then warm, against a
reference process that loads CRFsuite's Tagger and tags one instruction (features extracted).

Each row is one child process, measured with `os.wait4` (its own wall time, CPU time and peak
RSS). Instructions: a short one and a 58-token one (interpreted kernels: `follow` decodes up to 80
tokens without numba) and a very long one (over 80 tokens: compiled kernels, cached on the first run).
The default model is the shipped fs-backend file when it is current for the default training data;
otherwise (a checkout whose corpus or features changed) a model file trained here is passed with
--model and the output says so.

Targets (issue 13): first `follow` <= 3 s wall, later ones <= 0.5 s CPU.
Run: `.venv/bin/python bench/bench_startup.py`
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

SHORT = "take the second door on the left"
LONG = (
    "walk out of the room and turn left, go straight down the long hall past the first two doors on "
    "your right and the kitchen, then at the end of the corridor turn right and take the third door on "
    "your left; if you reach the stairs you have gone too far, so turn around and walk back."
)
WAYFRAME = [sys.executable, "-m", "wayframe.cli"]

REFERENCE = """
import sys
import pycrfsuite
from wayframe.model.features.tokens import token_features
tagger = pycrfsuite.Tagger()
tagger.open(sys.argv[1])
print(tagger.tag(token_features(sys.argv[2].split())))
"""


def measure(argv: list[str], env: dict[str, str]) -> tuple[float, float, float, int]:
    """(wall s, CPU s, peak RSS MiB, exit status) of one child process."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    proc.returncode = os.waitstatus_to_exitcode(status)
    err = proc.stderr.read().decode() if proc.stderr else ""
    if proc.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(argv)} failed:\n{err}")
    return wall, usage.ru_utime + usage.ru_stime, usage.ru_maxrss / 1024, proc.returncode


def _shipped_current() -> bool:
    done = subprocess.run(
        [sys.executable, "-m", "wayframe.model.io.default_model", "--check"], capture_output=True, text=True
    )
    return done.returncode == 0


def main() -> int:
    tmp = Path(tempfile.mkdtemp(prefix="wayframe-bench-startup-"))
    base = dict(os.environ)
    model_args: list[str] = []
    note = "the shipped default model (current for the default training data)"
    if not _shipped_current():
        path = tmp / "fs-backend.npz"
        subprocess.run(
            [*WAYFRAME, "train", "--system", "fs-backend", "--out", str(path)],
            check=True,
            capture_output=True,
            env={**base, "WAYFRAME_CACHE": str(tmp / "train-cache")},
        )
        model_args = ["--model", str(path)]
        note = "a model file trained here (the shipped one is not current for this checkout)"
    crf_model = tmp / "ref.crfsuite"
    subprocess.run(
        [
            sys.executable,
            "-c",
            "import sys\n"
            "from wayframe.corpus.datasets.dataset import load_dataset\n"
            "from wayframe.model.systems.crf import crf_sequences, train_crfsuite\n"
            "train_crfsuite(crf_sequences(load_dataset(None, verify=False).examples()), sys.argv[1])\n",
            str(crf_model),
        ],
        check=True,
    )
    rows = []
    for label, text in (
        ("short (7 tokens)", SHORT),
        (f"long ({len(LONG.split())}+ tokens)", LONG),
        (f"very long ({2 * len(LONG.split())}+ tokens)", f"{LONG} {LONG}"),
    ):
        env = {**base, "WAYFRAME_CACHE": str(tmp / f"cache-{len(rows)}")}
        argv = [*WAYFRAME, "follow", text, "--no-map", *model_args]
        rows.append((f"follow {label}, fresh cache", measure(argv, env)))
        for i in range(3):
            rows.append((f"follow {label}, warm #{i + 1}", measure(argv, env)))
    ref = [sys.executable, "-c", REFERENCE, str(crf_model), SHORT]
    for i in range(3):
        rows.append((f"reference: CRFsuite Tagger process #{i + 1}", measure(ref, base)))
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    print(f"bench_startup: commit {commit}, load average {os.getloadavg()[0]:.2f}, model: {note}")
    print(f"{'':52} {'wall s':>7} {'CPU s':>7} {'peak MiB':>9}")
    for label, (wall, cpu, rss, _) in rows:
        print(f"{label:52} {wall:7.2f} {cpu:7.2f} {rss:9.0f}")
    ref_cpu = min(r[1][1] for r in rows if r[0].startswith("reference"))
    warm_short = min(r[1][1] for r in rows if r[0].startswith("follow short") and "warm" in r[0])
    first_short = next(r[1][0] for r in rows if r[0].startswith("follow short") and "fresh" in r[0])
    print(f"first follow (short): {first_short:.2f} s wall (target <= 3 s)")
    print(f"later follow (short): {warm_short:.2f} s CPU (target <= 0.5 s), {warm_short / ref_cpu:.1f}x the reference")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
