"""How the systems carry over: to a building they never saw (issue 14) and to real wording (issue 10).

Prints two markdown tables (follow-through and frame-sequence accuracy, %), for every system:

1. Across buildings: trained on building 1 (`corpus/data/default`) and tested on building 2
   (`corpus/data/building2`, its own map), beside the system's mixed cross-validation within building 1.
2. Real wording: mixed cross-validation beside the figure on `corpus/data/dev-real` (held out, never
   trained on), trained on the bundled corpus only and, when `corpus/data/real-train` exists, on the
   bundled corpus plus real-train (their union, `--dataset A --dataset B` in the CLI).

Every figure comes from the evaluation code the CLI runs (`wayframe.cross_validate`,
`wayframe.evaluate_held_out`), so `wayframe evaluate --test ...` reproduces any cell. Figures
are deterministic; only the seconds depend on the machine's load.

Run: `.venv/bin/python bench/bench_transfer.py [--jobs 2] [--systems all|a,b,...]`
"""

from __future__ import annotations

import argparse
import os
import subprocess
import time
from pathlib import Path

import wayframe
from wayframe.corpus.datasets.dataset import DEFAULT_FOLDER, load_dataset
from wayframe.model.systems.registry import SYSTEMS

DATA = DEFAULT_FOLDER.parent


def _pct(x: float) -> str:
    return f"{100 * x:.1f}"


def _commit() -> str:
    """The checkout measured (short hash, '+ changes' when the tree differs from it)."""
    root = Path(__file__).resolve().parents[1]
    try:
        rev = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
        dirty = subprocess.run(
            ["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"], capture_output=True, text=True
        )
    except OSError:
        return "unknown"
    return rev.stdout.strip() + (" + uncommitted changes" if dirty.stdout.strip() else "")


def _figures(run, system: str, partition: str | None = None) -> tuple[float, float, int]:
    s = run.scores(system) if partition is None else run.scores(system, partition)
    return s.follow_through, s.frame_sequence_accuracy, s.instructions


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2, help="models trained in parallel (default 2)")
    parser.add_argument("--systems", default="all", help="all, or a comma-separated list")
    args = parser.parse_args()
    systems = list(SYSTEMS) if args.systems == "all" else [s.strip() for s in args.systems.split(",")]
    t0 = time.perf_counter()
    print(f"measured on commit {_commit()}; load average {os.getloadavg()[0]:.2f} at the start; --jobs {args.jobs}")

    bundled = load_dataset(DATA / "default")
    building2 = load_dataset(DATA / "building2")
    dev_real = load_dataset(DATA / "dev-real")
    has_real_train = (DATA / "real-train" / "instructions.parquet").exists()

    cv = wayframe.cross_validate(systems, bundled, partitions=["mixed"], jobs=args.jobs, source="corpus/data/default")
    to_b2 = wayframe.evaluate_held_out(systems, bundled, building2, jobs=args.jobs, test_source="building2")
    to_real = wayframe.evaluate_held_out(systems, bundled, dev_real, jobs=args.jobs, test_source="dev-real")
    print(
        f"\nAcross buildings: trained on building 1 ({len(bundled.examples())} instructions), tested on "
        f"building 2 ({len(building2.examples())}); follow-through / frame-sequence accuracy, %\n"
    )
    print("| system | building 1, mixed CV | building 1 → building 2 | difference (follow-through) |")
    print("| --- | --- | --- | --- |")
    for s in systems:
        f1, q1, _ = _figures(cv, s, "mixed")
        f2, q2, _ = _figures(to_b2, s)
        print(f"| {s} | {_pct(f1)} / {_pct(q1)} | {_pct(f2)} / {_pct(q2)} | {100 * (f2 - f1):+.1f} |")

    both = None
    if has_real_train:
        real_train = load_dataset(DATA / "real-train")
        union = [bundled, real_train]
        names = "corpus/data/default + corpus/data/real-train"
        cv_both = wayframe.cross_validate(systems, union, partitions=["mixed"], jobs=args.jobs, source=names)
        real_both = wayframe.evaluate_held_out(systems, union, dev_real, jobs=args.jobs, source=names)
        both = (cv_both, real_both, len(real_train.examples()))
    extra = f" and on bundled + real-train ({both[2]} more)" if both else " (no corpus/data/real-train)"
    print(
        f"\nReal wording: mixed CV on the training data beside dev-real ({len(dev_real.examples())} real "
        f"instructions, never trained on), trained on the bundled corpus{extra}; "
        "follow-through / frame-sequence accuracy, %\n"
    )
    head = "| system | bundled: mixed CV | bundled: dev-real |"
    rule = "| --- | --- | --- |"
    if both:
        head += " bundled + real-train: mixed CV | bundled + real-train: dev-real |"
        rule += " --- | --- |"
    print(head)
    print(rule)
    for s in systems:
        f1, q1, _ = _figures(cv, s, "mixed")
        f2, q2, _ = _figures(to_real, s)
        line = f"| {s} | {_pct(f1)} / {_pct(q1)} | {_pct(f2)} / {_pct(q2)} |"
        if both:
            f3, q3, _ = _figures(both[0], s, "mixed")
            f4, q4, _ = _figures(both[1], s)
            line += f" {_pct(f3)} / {_pct(q3)} | {_pct(f4)} / {_pct(q4)} |"
        print(line)
    print(f"\n{time.perf_counter() - t0:.0f} s wall; load average {os.getloadavg()[0]:.2f} at the end")


if __name__ == "__main__":
    main()
