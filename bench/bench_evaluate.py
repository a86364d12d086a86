"""Evaluation wall time, in one run: `wayframe evaluate` on the bundled corpus as its own process,
(a) `crf` alone on one partition (the reference: CRFsuite's training), (b) all eight systems on the
same partition, (c) the full evaluation: eight systems x three partitions x four folds + the
learning curve. Numba kernels are compiled (or loaded) once before, so compile time is not counted.

Targets (issue 13): (b) <= 2 x (a); (c) <= 60 s on the 2-core machine. `--epochs N` passes
`--epochs N` to (b) and (c) (the perceptron systems' passes; crf does not take it): the
targets were set when the systems trained 10 epochs, the default is 30 since c64e2c9.
Run: `.venv/bin/python bench/bench_evaluate.py [--jobs N] [--epochs N] [--skip-full]`
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from wayframe.model.systems.settings import DEFAULT_EPOCHS

WARM = """
from wayframe.corpus.datasets.dataset import load_dataset
from wayframe.corpus.world.simulator import Simulator
from wayframe.model.systems.registry import SYSTEMS, train_system
ds = load_dataset(None, verify=False)
examples = ds.examples()[:60]
for name, spec in SYSTEMS.items():
    model = train_system(name, examples, ds.maps, **({"epochs": 1} if "epochs" in spec.settings else {}))
    for ex in examples[:5]:
        model.predict(ex.instruction.words, ex.instruction.start, Simulator(ds.maps[ex.instruction.map_id]))
"""


def measure(argv: list[str]) -> tuple[float, float]:
    """(wall s, CPU s of the process and the children it waited for)."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    out = proc.stdout.read() if proc.stdout else b""
    _, status, usage = os.wait4(proc.pid, 0)
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{' '.join(argv)} failed:\n{out.decode()}")
    return time.perf_counter() - t0, usage.ru_utime + usage.ru_stime


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2, help="--jobs of every evaluation (default 2)")
    parser.add_argument("--skip-full", action="store_true", help="only (a) and (b)")
    parser.add_argument("--epochs", type=int, default=None, help="--epochs of (b) and (c) (default: the systems')")
    args = parser.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix="wayframe-bench-evaluate-"))
    warm_wall, _ = measure([sys.executable, "-c", WARM])
    cli = [sys.executable, "-m", "wayframe.cli", "evaluate", "--jobs", str(args.jobs)]
    epochs = [] if args.epochs is None else ["--epochs", str(args.epochs)]
    runs = [
        ("(a) crf, mixed partition", ["--systems", "crf", "--partitions", "mixed"]),
        ("(b) all 8 systems, mixed partition", ["--partitions", "mixed", *epochs]),
    ]
    if not args.skip_full:
        runs.append(("(c) all 8 x 3 partitions x 4 folds + curve", ["--learning-curve", *epochs]))
    results = {}
    for i, (label, extra) in enumerate(runs):
        results[label] = measure([*cli, *extra, "--out", str(tmp / f"run{i}")])
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    print(
        f"bench_evaluate: commit {commit}, --jobs {args.jobs}, "
        f"epochs {args.epochs or DEFAULT_EPOCHS}, {os.cpu_count()} CPUs, "
        f"load average {os.getloadavg()[0]:.2f}; kernels warmed first ({warm_wall:.1f} s)"
    )
    print(f"{'':46} {'wall s':>7} {'CPU s':>7}")
    for label, (wall, cpu) in results.items():
        print(f"{label:46} {wall:7.1f} {cpu:7.1f}")
    a = results[runs[0][0]][0]
    b = results[runs[1][0]][0]
    print(f"(b) / (a): {b / a:.2f}x (target <= 2x)")
    if not args.skip_full:
        print(f"(c): {results[runs[2][0]][0]:.0f} s (target <= 60 s)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
