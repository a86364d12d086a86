"""The segment decoders in detail, on one fold of the bundled corpus (CPU seconds, one core).

Trains `fs-backend` on three folds of a seeded four-fold split and decodes the fourth:
- the exact map search with its pruning floor against the plain exhaustive DP over
  (position, class, pose) (the same answers, checked), k = 1 and k = 5;
- the map-free decoder (`fs`'s search) on the same scores, for the cost of the pose in the state;
- how often the map-free best is already feasible (where the map changes nothing);
- the pieces of one prediction: token features, encoding, item scores, search.
`bench/bench_models.py` has the comparison with CRFsuite (the issue's targets).

Run: `.venv/bin/python bench/bench_segment_models.py [--dataset PATH] [--repeat N]`
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402


def _per_item_us(fn, items, repeat: int) -> float:
    """CPU microseconds per item, best of `repeat` passes (the machine is shared)."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        for it in items:
            fn(it)
        best = min(best, time.process_time() - t0)
    return 1e6 * best / len(items)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dataset", default=None, help="dataset folder (default: the bundled corpus)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    try:
        cpus = sorted(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpus[-1]})
    except (AttributeError, OSError):
        pass

    from bench_models import one_fold

    from wayframe.model.decode.segments import decode
    from wayframe.model.features.tokens import token_features
    from wayframe.model.systems.frame_segment import FrameSegmentModel

    print(
        "command: .venv/bin/python bench/bench_segment_models.py "
        + " ".join(argv if argv is not None else sys.argv[1:])
    )
    print(f"load average at start {os.getloadavg()[0]:.1f} (2-core machine, shared)")
    dataset, train, test, sims = one_fold(args.dataset, args.seed)

    t0 = time.process_time()
    model = FrameSegmentModel.train(train, dataset.maps, seed=0, backend=True)
    print(
        f"fs-backend trained on {len(train)} instructions in {time.process_time() - t0:.2f} s CPU; "
        f"segment length cap {model.max_len} tokens"
    )
    w = model.averaged()
    feats = [token_features(list(e.words)) for e in test]
    xs = [model.encode_features(f) for f in feats]
    pgs = [sims[e.instruction.map_id].pose_graph(e.instruction.start) for e in test]
    scores = [model._scores(w, x) for x in xs]
    items = list(zip(scores, [pg.succ for pg in pgs]))
    lengths = [x.n for x in xs]
    print(
        f"decoding {len(test)} instructions: {np.mean(lengths):.1f} tokens on average (max {max(lengths)}), "
        f"{np.mean([len(pg.poses) for pg in pgs]):.0f} reachable poses on average\n"
    )

    # the same answers, pruned or not
    for k in (1, 5):
        for (seg, cls, trans), succ in items:
            a = decode(seg, cls, trans, succ, k)
            b = decode(seg, cls, trans, succ, k, prune=False)
            assert np.allclose([s for s, _ in a], [s for s, _ in b]), "pruned and exhaustive map search disagree"
    print("pruned and exhaustive map search: same k-best scores on every instruction (k = 1 and 5)")

    greedy = 0
    for (seg, cls, trans), succ in items:
        best = decode(seg, cls, trans, succ, 1)[0][0]
        free = decode(seg, cls, trans, None, 1)[0][0]
        greedy += abs(best - free) < 1e-9 * (1 + abs(best))
    print(f"map-free best already feasible: {100 * greedy / len(items):.1f}% of instructions\n")

    rows = []
    for k in (1, 5):
        rows.append(
            (f"map search, pruned, k={k}", _per_item_us(lambda it, k=k: decode(*it[0], it[1], k), items, args.repeat))
        )
        rows.append(
            (
                f"map search, exhaustive, k={k}",
                _per_item_us(lambda it, k=k: decode(*it[0], it[1], k, prune=False), items, args.repeat),
            )
        )
        rows.append(
            (f"map-free search (fs), k={k}", _per_item_us(lambda it, k=k: decode(*it[0], None, k), items, args.repeat))
        )
    pairs = list(zip(test, feats, xs))
    rows += [
        (
            "token features (shared with CRF)",
            _per_item_us(lambda p: token_features(list(p[0].words)), pairs, args.repeat),
        ),
        (
            "encode (feature ids, segment inputs)",
            _per_item_us(lambda p: model.encode_features(p[1]), pairs, args.repeat),
        ),
        ("item scores (prefix sums)", _per_item_us(lambda p: model._scores(w, p[2]), pairs, args.repeat)),
        (
            "predict from tokens, k=1 (all of it)",
            _per_item_us(
                lambda p: model.predict(p[0].words, p[0].instruction.start, sims[p[0].instruction.map_id], 1),
                pairs,
                args.repeat,
            ),
        ),
    ]
    print(f"{'CPU per instruction':40s} {'us':>9s} {'per s':>9s}")
    for name, us in rows:
        print(f"{name:40s} {us:9.1f} {1e6 / us:9.0f}")
    print(f"load average at end {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
