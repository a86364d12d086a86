"""Dataset IO speed: save / load / validate / hash of N instructions (default 100,000).

Prints wall and CPU seconds per step and each step's CPU ratio to a reference measured in the same
run: reading the same two Parquet files with plain `pyarrow.parquet.read_table(...).to_pylist()`.
Run: `.venv/bin/python bench/bench_dataset_io.py [N]`.
"""

from __future__ import annotations

import sys
import tempfile
import time
from datetime import UTC, datetime
from pathlib import Path

import pyarrow.parquet as pq

from wayframe.corpus.datasets.dataset import Annotation, Dataset, Instruction, load_dataset, save_dataset
from wayframe.corpus.world.floor import default_map
from wayframe.corpus.world.simulator import Simulator
from wayframe.schema.pose import Pose
from wayframe.schema.segments import Segment

TEXTS = [
    "Go down the hall.Take the 2nd door on the left, you can't miss it!",
    "walk all the way down the right-hand hallway and then enter the last door on your right",
    "Hi! turn left at the T, then go past two doors and take the next one (room 214)",
]


def build(n: int) -> Dataset:
    graph = default_map()
    sim = Simulator(graph)
    start = Pose(graph.graph["start_nodes"][0], 0)
    plans = []
    for heading in (0, 90, 180, 270):
        pose = Pose(start.node, heading)
        for frame, nxt in sim.successors(pose).items():
            if frame.action == "E":
                plans.append((pose, frame, nxt.node))
    created = datetime(2026, 1, 1, tzinfo=UTC)
    instructions, annotations = [], []
    for k in range(n):
        pose, frame, goal = plans[k % len(plans)]
        inst = Instruction.from_text(
            f"i{k:06d}",
            TEXTS[k % 3],
            giver=f"g{k % 40}",
            route=f"r{k % 45}",
            map_id="default",
            start=pose,
            goal=goal,
            area="A",
        )
        instructions.append(inst)
        annotations.append(Annotation(inst.id, "synth", (Segment(0, len(inst.tokens), frame),), created, True))
        if k % 4 == 0:
            annotations.append(Annotation(inst.id, "ann2", (Segment(0, 2, frame),), created, False, "flagged"))
    return Dataset(tuple(instructions), tuple(annotations), {"default": graph})


def timed(label: str, fn, reference: float | None = None):  # type: ignore[no-untyped-def]
    """Run `fn`; print wall and CPU seconds (CPU is steadier on a shared machine) and the CPU ratio."""
    wall, cpu = time.perf_counter(), time.process_time()
    out = fn()
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    ratio = f"  cpu x{cpu / reference:5.1f} reference" if reference else ""
    print(f"{label:<36} wall {wall:6.2f} s  cpu {cpu:6.2f} s{ratio}")
    return out, cpu


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 100_000
    ds, _ = timed(f"build {n} instructions (tokenize)", lambda: build(n))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp) / "ds"
        timed("save_dataset (checks + follow)", lambda: save_dataset(ds, folder))
        _, ref = timed(
            "reference: pq.read_table+to_pylist",
            lambda: [
                pq.read_table(folder / name).to_pylist() for name in ("instructions.parquet", "annotations.parquet")
            ],
        )
        timed("load_dataset(verify=False)", lambda: load_dataset(folder, verify=False), ref)
        loaded, _ = timed("load_dataset (verify gold follow)", lambda: load_dataset(folder), ref)
        timed("content_hash", loaded.content_hash, ref)
        timed("examples()", loaded.examples, ref)


if __name__ == "__main__":
    main()
