"""How many perceptron epochs: mixed cross-validation on the bundled corpus at several epoch counts.

Prints one markdown table, follow-through % (frame-sequence accuracy after the slash) of every
perceptron-trained system at each count, and the wall seconds of each cross-validation. This is how
`DEFAULT_EPOCHS` (model/systems/settings.py) was chosen: on the training corpus by cross-validation,
never on `corpus/data/dev-real`. Figures are deterministic; only the seconds depend on the load.

Run: `.venv/bin/python bench/bench_epochs.py [--epochs 10,20,30,40] [--systems a,b,...] [--jobs 2]`
"""

from __future__ import annotations

import argparse
import os
import time

import wayframe
from wayframe.corpus.datasets.dataset import DEFAULT_FOLDER, load_dataset

PERCEPTRON_SYSTEMS = ("perceptron", "perceptron-backend", "semimarkov", "fs", "fs-backend")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--epochs", default="10,20,30,40", help="comma-separated epoch counts")
    parser.add_argument("--systems", default=",".join(PERCEPTRON_SYSTEMS), help="comma-separated systems")
    parser.add_argument("--jobs", type=int, default=2, help="models trained in parallel (default 2)")
    args = parser.parse_args()
    counts = [int(e) for e in args.epochs.split(",")]
    systems = [s.strip() for s in args.systems.split(",")]
    bundled = load_dataset(DEFAULT_FOLDER)
    print(f"load average {os.getloadavg()[0]:.2f} at the start; --jobs {args.jobs}; mixed partition, 4 folds, seed 0")
    cells: dict[tuple[str, int], str] = {}
    seconds: dict[int, float] = {}
    for e in counts:
        t0 = time.perf_counter()
        run = wayframe.cross_validate(systems, bundled, partitions=["mixed"], jobs=args.jobs, epochs=e)
        seconds[e] = time.perf_counter() - t0
        for s in systems:
            sc = run.scores(s, "mixed")
            cells[s, e] = f"{100 * sc.follow_through:.1f} / {100 * sc.frame_sequence_accuracy:.1f}"
    print("\n| system | " + " | ".join(f"{e} epochs" for e in counts) + " |")
    print("| --- |" + " --- |" * len(counts))
    for s in systems:
        print(f"| {s} | " + " | ".join(cells[s, e] for e in counts) + " |")
    print("| wall s (all systems) | " + " | ".join(f"{seconds[e]:.0f}" for e in counts) + " |")


if __name__ == "__main__":
    main()
