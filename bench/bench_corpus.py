"""Speed of `corpus.stats` and `corpus.synthesize`, each against a reference measured in the same run.

- stats: the bundled corpus tiled to about 100,000 instructions (ids made unique), statistics from
  the Arrow tables (`table_stats`, vectorized) against a plain Python loop over the same rows that
  computes the same figures (counts, mean lengths, periods inside, routes, memorize baseline).
- synthesize: the default 840-instruction corpus, against loading and verifying the bundled corpus
  (`load_dataset`, which reads, checks rows and follows every gold annotation).

Run: `.venv/bin/python bench/bench_corpus.py [--copies 120]`
"""

from __future__ import annotations

import argparse
import time
from collections import Counter, defaultdict

import pyarrow as pa
import pyarrow.compute as pc


def _best(fn, repeat: int) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def _tile(table: pa.Table, column: str, copies: int) -> pa.Table:
    parts = []
    for k in range(copies):
        ids = pc.binary_join_element_wise(table.column(column), pa.scalar(f"~{k}"), "")
        parts.append(table.set_column(table.schema.get_field_index(column), column, ids))
    return pa.concat_tables(parts)


def _loop_stats(instructions: pa.Table, annotations: pa.Table) -> tuple:
    rows = {r["id"]: r for r in instructions.to_pylist()}
    counts: Counter[str] = Counter()
    lengths: defaultdict[str, int] = defaultdict(int)
    inside = 0
    for a in annotations.to_pylist():
        if not a["gold"]:
            continue
        words = rows[a["instruction_id"]]["tokens"]
        for s in a["segments"]:
            counts[s["frame"]] += 1
            lengths[s["frame"]] += s["end"] - s["start"]
            inside += any(w in (".", "!", "?") for w in words[s["start"] : s["end"] - 1])
    goals: defaultdict[tuple, Counter] = defaultdict(Counter)
    for r in rows.values():
        goals[(r["map_id"], r["start_node"], r["start_heading"])][r["goal"]] += 1
    memorize = sum(max(c.values()) for c in goals.values()) / len(rows)
    return counts, {f: lengths[f] / counts[f] for f in counts}, inside, memorize


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--copies", type=int, default=120, help="copies of the bundled corpus (default 120)")
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()

    from wayframe.corpus.datasets.dataset import load_dataset
    from wayframe.corpus.datasets.stats import table_stats
    from wayframe.corpus.synth.synthesize import synthesize

    t_load, ds = _best(lambda: load_dataset(), 1)
    inst = _tile(ds.instructions_table(), "id", args.copies)
    ann = _tile(ds.annotations_table(), "instruction_id", args.copies)
    n = inst.num_rows
    t_vec, st = _best(lambda: table_stats(inst, ann), args.repeat)
    t_loop, ref = _best(lambda: _loop_stats(inst, ann), 1)
    counts = {r["frame"]: r["count"] for r in st.frames.to_pylist() if r["count"]}
    assert counts == dict(ref[0]) and st.period_inside == ref[2] and abs(st.memorize - ref[3]) < 1e-12
    print(f"stats on {n:,} instructions ({st.segments:,} segments):")
    print(f"  table_stats (vectorized)   {t_vec:8.3f} s")
    print(f"  plain Python loop          {t_loop:8.3f} s")
    print(f"  ratio loop / vectorized    {t_loop / t_vec:8.1f} x")

    t_syn, syn = _best(lambda: synthesize(), args.repeat)
    t_load, _ = _best(lambda: load_dataset(), args.repeat)
    print(f"synthesize the default corpus ({len(syn.dataset.instructions)} instructions):")
    print(
        f"  synthesize                 {t_syn:8.3f} s  ({1000 * t_syn / len(syn.dataset.instructions):.2f} ms/instruction)"
    )
    print(f"  load_dataset (reference)   {t_load:8.3f} s")
    print(f"  ratio synthesize / load    {t_syn / t_load:8.1f} x")


if __name__ == "__main__":
    main()
