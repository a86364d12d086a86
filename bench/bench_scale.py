"""How evaluation grows with the data: `wayframe evaluate` wall time and peak memory at 840, 8,400
and 84,000 synthesized instructions (`wayframe corpus synthesize --instructions N`), run locally
(`--jobs 2`) and on a local Dask cluster (`--backend dask`: a LocalCluster of 2 worker processes).

Kept to what fits a shared 2-core machine: two systems (crf and fs-backend), one partition (mixed,
four folds), and short training (`--epochs 1 --max-iterations 10` by default: one perceptron pass,
ten L-BFGS iterations), the same at every size, so that the growth is what is measured. Peak memory
is the largest total RSS of the evaluation's process tree (the CLI, its joblib or Dask processes),
sampled every 0.2 s. Synthesis time is not counted. Rows are printed as they finish.

Run: `.venv/bin/python bench/bench_scale.py [--sizes 840,8400,84000] [--epochs 1] [--max-iterations 10]`
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil

CLI = [sys.executable, "-m", "wayframe.cli"]


def run_tree(argv: list[str]) -> tuple[float, float]:
    """(wall s, peak MiB of the process tree's summed RSS) of one command."""
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    root = psutil.Process(proc.pid)
    peak = 0
    while proc.poll() is None:
        try:
            total = root.memory_info().rss + sum(c.memory_info().rss for c in root.children(recursive=True))
            peak = max(peak, total)
        except psutil.Error:
            pass
        time.sleep(0.2)
    wall = time.perf_counter() - t0
    out = proc.stdout.read().decode() if proc.stdout else ""
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(argv)} failed:\n{out}")
    return wall, peak / 2**20


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default="840,8400,84000", help="instruction counts (default 840,8400,84000)")
    parser.add_argument("--epochs", type=int, default=1, help="fs-backend perceptron epochs (default 1)")
    parser.add_argument("--max-iterations", type=int, default=10, help="crf L-BFGS iterations (default 10)")
    parser.add_argument("--engines", default="local,dask", help="local and/or dask (default both)")
    parser.add_argument(
        "--corpus-dir", default=None, help="keep the synthesized corpora here (corpus-N), reusing any already there"
    )
    args = parser.parse_args(argv)
    sizes = [int(s) for s in args.sizes.split(",")]
    engines = [e.strip() for e in args.engines.split(",")]
    tmp = Path(tempfile.mkdtemp(prefix="wayframe-bench-scale-"))
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    print(
        f"bench_scale: commit {commit}, {os.cpu_count()} CPUs, load average {os.getloadavg()[0]:.2f}; "
        f"crf + fs-backend, mixed partition, 4 folds, --epochs {args.epochs} --max-iterations {args.max_iterations}",
        flush=True,
    )
    print(f"{'instructions':>12} {'engine':>22} {'wall s':>8} {'peak MiB':>9} {'synth s':>8} {'load':>5}", flush=True)
    seen: dict[str, list[tuple[int, float, float]]] = {}
    for n in sizes:
        data = (Path(args.corpus_dir) if args.corpus_dir else tmp) / f"corpus-{n}"
        t0 = time.perf_counter()
        if not (data / "instructions.parquet").exists():
            subprocess.run(
                [*CLI, "corpus", "synthesize", "--instructions", str(n), "--out", str(data)],
                check=True,
                capture_output=True,
            )
        synth = time.perf_counter() - t0
        for engine in engines:
            extra = ["--jobs", "2"] if engine == "local" else ["--backend", "dask"]
            wall, peak = run_tree(
                [
                    *CLI,
                    "evaluate",
                    "--dataset",
                    str(data),
                    "--systems",
                    "crf,fs-backend",
                    "--partitions",
                    "mixed",
                    "--epochs",
                    str(args.epochs),
                    "--max-iterations",
                    str(args.max_iterations),
                    *extra,
                    "--out",
                    str(tmp / f"out-{n}-{engine}"),
                ]
            )
            label = "local (--jobs 2)" if engine == "local" else "dask LocalCluster x2"
            print(f"{n:12,} {label:>22} {wall:8.1f} {peak:9.0f} {synth:8.1f} {os.getloadavg()[0]:5.1f}", flush=True)
            seen.setdefault(label, []).append((n, wall, peak))
    for label, points in seen.items():
        for (n0, w0, m0), (n1, w1, m1) in zip(points, points[1:]):
            k = math.log(n1 / n0)
            print(
                f"{label}: {n0:,} -> {n1:,}: wall x{w1 / w0:.1f} (exponent {math.log(w1 / w0) / k:.2f}), "
                f"memory x{m1 / m0:.1f} (exponent {math.log(m1 / m0) / k:.2f})"
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
