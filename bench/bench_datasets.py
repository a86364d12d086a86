"""Dataset management at scale: export, verify, diff, agreement, adjudicate, convert, import and
`corpus stats` on about 100,000 instructions annotated by two annotators.

The corpus is the bundled one tiled (ids made unique) to about 100,000 instructions; `alice`
holds the gold annotations, `bob` the same ones with about 15% changed (last segment shortened
or given another frame). Each step prints wall and CPU seconds and its CPU ratio to a reference
measured in the same run: reading the workspace's two Parquet files with
`pyarrow.parquet.read_table(...).to_pylist()` (what any row-by-row code would start with).

Run: `.venv/bin/python bench/bench_datasets.py [--copies 120]`
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
import pyarrow.parquet as pq
from bench_corpus import _tile as tile  # the bundled corpus tiled, ids made unique


def timed(label: str, fn: Any, reference: float | None = None) -> Any:
    """Run `fn`; print wall and CPU seconds and the CPU ratio to the reference."""
    wall, cpu = time.perf_counter(), time.process_time()
    out = fn()
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    ratio = f"   cpu x{cpu / reference:6.1f} reference" if reference else ""
    print(f"  {label:<34} wall {wall:7.2f} s   cpu {cpu:7.2f} s{ratio}", flush=True)
    return out, cpu


def second_annotator(gold: pa.Table, rate: float, seed: int, name: str = "bob") -> pa.Table:
    """`gold`'s rows as another annotator's, a `rate` share of them with the last segment changed."""
    rng = np.random.default_rng(seed)
    rows = gold.to_pylist()
    frames = ["EDL1", "EDR1", "GHR1", "GHL1"]
    for row in rows:
        row["annotator"], row["gold"] = name, False
        if rng.random() < rate and row["segments"]:
            last = dict(row["segments"][-1])
            if last["end"] - last["start"] > 1 and rng.random() < 0.5:
                last["end"] -= 1
            else:
                last["frame"] = next(f for f in frames if f != last["frame"])
            row["segments"] = row["segments"][:-1] + [last]
    return pa.Table.from_pylist(rows, schema=gold.schema)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--copies", type=int, default=120, help="copies of the bundled corpus (default 120: ~100,000)")
    args = parser.parse_args()

    from wayframe.corpus.annotation.adjudicate import adjudicate_workspace
    from wayframe.corpus.annotation.agreement import agreement
    from wayframe.corpus.annotation.release import export_version
    from wayframe.corpus.datasets.dataset import DEFAULT_FOLDER
    from wayframe.corpus.datasets.folder import folder_maps
    from wayframe.corpus.datasets.stats import table_stats
    from wayframe.corpus.datasets.versions import diff_datasets, verify_version
    from wayframe.corpus.store import read_table, write_table

    inst = tile(read_table(DEFAULT_FOLDER / "instructions.parquet", "instructions"), "id", args.copies)
    gold = read_table(DEFAULT_FOLDER / "annotations.parquet", "annotations")
    gold = tile(gold.filter(gold.column("gold")), "instruction_id", args.copies)
    ann = pa.concat_tables([gold, second_annotator(gold, 0.15, seed=0)])
    n = inst.num_rows
    with tempfile.TemporaryDirectory() as tmp:
        ws, root = Path(tmp) / "ws", Path(tmp) / "exports"
        (ws / "maps").mkdir(parents=True)
        for m in (DEFAULT_FOLDER / "maps").glob("*.json"):
            (ws / "maps" / m.name).write_bytes(m.read_bytes())
        write_table(inst, ws / "instructions.parquet", "instructions")
        write_table(ann, ws / "annotations.parquet", "annotations")
        size = sum(p.stat().st_size for p in ws.rglob("*") if p.is_file())
        print(f"{n:,} instructions, {ann.num_rows:,} annotations (2 annotators), {size / 1e6:.1f} MB on disk")

        _, ref = timed(
            "reference: read + to_pylist",
            lambda: (
                pq.read_table(ws / "instructions.parquet").to_pylist(),
                pq.read_table(ws / "annotations.parquet").to_pylist(),
            ),
        )
        r1, _ = timed("dataset export (v1)", lambda: export_version(ws, root=root), ref)
        assert r1.created
        r, _ = timed("dataset export (unchanged)", lambda: export_version(ws, root=root), ref)
        assert not r.created
        v, _ = timed("dataset verify", lambda: verify_version(r1.spec, root), ref)
        assert v.ok

        # re-annotate 1% of bob's annotations, export v2, diff
        bob_changed = second_annotator(gold, 1.0, seed=1).slice(0, n // 100)
        rest = ann.filter(
            pc.invert(
                pc.and_(
                    pc.equal(ann.column("annotator"), "bob"),
                    pc.is_in(ann.column("instruction_id"), value_set=bob_changed.column("instruction_id")),
                )
            )
        )
        write_table(pa.concat_tables([rest, bob_changed]), ws / "annotations.parquet", "annotations")
        r2, _ = timed("dataset export (v2, 1% changed)", lambda: export_version(ws, root=root), ref)
        d, _ = timed("dataset diff v1 v2", lambda: diff_datasets(r1.spec, r2.spec, root), ref)
        print(f"    -> {len(d.reannotated):,} annotation change(s) listed")

        def agree() -> Any:
            i = read_table(r2.path / "instructions.parquet", "instructions")
            a = read_table(r2.path / "annotations.parquet", "annotations")
            return agreement(i, a, folder_maps(r2.path))

        rep, _ = timed("dataset agreement", agree, ref)
        print(
            f"    -> {rep.multi_annotated:,} instructions, exact F1 {rep.overall.exact_f1:.3f}, "
            f"kappa {rep.overall.kappa:.3f}, same destination {rep.overall.destination_agreement:.3f}"
        )
        (adj, _), _ = timed(
            "dataset adjudicate --rule majority", lambda: adjudicate_workspace(ws, rule="majority"), ref
        )
        print(f"    -> {len(adj.decisions):,} decided, {len(adj.disagreements):,} queued")
        from wayframe.corpus.formats.exporting import convert
        from wayframe.corpus.formats.importing import import_file

        conll = Path(tmp) / "all.conll"
        c, _ = timed("dataset convert v2 --to conll", lambda: convert(r2.spec, conll, "conll", root=root), ref)
        print(f"    -> {c.instructions:,} instructions, {conll.stat().st_size / 1e6:.1f} MB")
        imp, _ = timed("corpus import all.conll (new ws)", lambda: import_file(conll, Path(tmp) / "back"), ref)
        print(f"    -> {imp.instructions:,} instructions, {imp.annotations:,} annotations")
        timed(
            "corpus stats (table_stats)",
            lambda: table_stats(
                read_table(r2.path / "instructions.parquet", "instructions"),
                read_table(r2.path / "annotations.parquet", "annotations"),
            ),
            ref,
        )
        from wayframe.corpus.datasets.dataset import load_dataset
        from wayframe.corpus.datasets.stats import corpus_stats

        timed("corpus stats via load_dataset (old)", lambda: corpus_stats(load_dataset(r2.path)), ref)
        env = {**os.environ, "WAYFRAME_EXPORTS": str(root)}
        for spec in (r2.spec, str(ws)):
            # the CLI path (`run_stats`: resolve the spec, read and check both tables, table_stats, print)
            cli = [sys.executable, "-m", "wayframe.cli", "corpus", "stats", spec]
            wall, before = time.perf_counter(), os.times()
            subprocess.run(cli, check=True, env=env, stdout=subprocess.DEVNULL)
            after = os.times()
            cpu = (after.children_user - before.children_user) + (after.children_system - before.children_system)
            label = "wayframe corpus stats " + ("NAME@v2" if spec == r2.spec else "WORKSPACE")
            print(
                f"  {label:<34} wall {time.perf_counter() - wall:7.2f} s   cpu {cpu:7.2f} s"
                f"   cpu x{cpu / ref:6.1f} reference   (whole command, new process)"
            )


if __name__ == "__main__":
    main()
