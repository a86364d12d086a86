"""Model speed on the bundled corpus, against CRFsuite measured in the same run (one core).

Prints, for one fold of a seeded four-fold split (train on three folds, decode the fourth):
training time per system, decoding throughput per system (instructions/s, `predict` from tokens:
features, decoding and map search included), CRFsuite's own tagger throughput on the same token
features (features precomputed, and with feature extraction), CRFsuite's 100-iteration L-BFGS
training time on the same three folds, and the target ratios of issue 3:
  fs-backend decoding >= 0.5 x CRFsuite tagging, fs-backend training <= 2 x CRFsuite training.
The decode ratio is given both ways: decoder only (features precomputed on both sides) and end to
end (token features extracted on both sides).

Run: `.venv/bin/python bench/bench_models.py [--dataset PATH] [--systems a,b,...] [--repeat N]`
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402


def _pin_one_core() -> str:
    try:
        cpus = sorted(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpus[-1]})
        return f"pinned to CPU {cpus[-1]}"
    except (AttributeError, OSError):
        return "not pinned (no sched_setaffinity)"


def _rate(fn, items, repeat: int) -> float:
    """Items per CPU second of this process: the best of `repeat` passes over `items`.

    CPU time (not wall time) because the machine is shared: other processes on the same core
    stretch wall time but not the time this process spends computing."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.process_time()
        for it in items:
            fn(it)
        best = min(best, time.process_time() - t0)
    return len(items) / best


def _timed(fn):
    """(result, CPU seconds, wall seconds) of one call."""
    c0, w0 = time.process_time(), time.perf_counter()
    out = fn()
    return out, time.process_time() - c0, time.perf_counter() - w0


def one_fold(spec: str | None, seed: int):
    """The bundled (or given) dataset split seeded into four folds: train on three, test on the first."""
    from wayframe.corpus.datasets.dataset import load_dataset
    from wayframe.corpus.world.simulator import Simulator

    dataset = load_dataset(spec, verify=False)
    examples = list(dataset.examples())
    folds = np.array_split(np.random.default_rng(seed).permutation(len(examples)), 4)
    test = [examples[i] for i in folds[0]]
    train = [examples[i] for f in folds[1:] for i in f]
    return dataset, train, test, {mid: Simulator(g) for mid, g in dataset.maps.items()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dataset", default=None, help="dataset folder (default: the bundled corpus)")
    ap.add_argument("--systems", default=None, help="comma-separated systems (default: all eight)")
    ap.add_argument("--repeat", type=int, default=3, help="decoding passes; the best is reported")
    ap.add_argument("--seed", type=int, default=0, help="seed of the fold split")
    args = ap.parse_args(argv)

    pin = _pin_one_core()
    import pycrfsuite

    from wayframe.model.features.tokens import token_features
    from wayframe.model.systems.crf import crf_sequences, train_crfsuite
    from wayframe.model.systems.registry import SYSTEMS, train_system

    systems = args.systems.split(",") if args.systems else list(SYSTEMS)
    print("command: .venv/bin/python bench/bench_models.py " + " ".join(argv if argv is not None else sys.argv[1:]))
    print(f"one core: {pin}; load average at start {os.getloadavg()[0]:.1f} (2-core machine, shared)")
    dataset, train, test, sims = one_fold(args.dataset, args.seed)
    n_tokens = np.mean([len(e.words) for e in test])
    print(
        f"data: {args.dataset or 'bundled corpus'}, {len(train) + len(test)} instructions; train on 3 folds "
        f"({len(train)}), decode fold 1 ({len(test)}, {n_tokens:.1f} tokens on average)\n"
    )

    # ---- the CRFsuite reference ----
    train_seqs, test_seqs = crf_sequences(train), crf_sequences(test)
    tmp_dir = tempfile.TemporaryDirectory(prefix="bench-models-")
    ref_path = Path(tmp_dir.name) / "ref.crfsuite"

    def crfsuite_training() -> tuple[float, float]:
        _, cpu, wall = _timed(lambda: train_crfsuite(train_seqs, ref_path, max_iterations=100))
        return cpu, wall

    crf_train, crf_train_wall = crfsuite_training()
    tagger = pycrfsuite.Tagger()
    tagger.open(str(ref_path))
    xs = [x for x, _ in test_seqs]
    crf_tag = _rate(tagger.tag, xs, args.repeat)
    crf_tag_e2e = _rate(lambda e: tagger.tag(token_features(e.words)), test, args.repeat)
    tagger.close()
    print("CRFsuite reference (same token features)")
    print(
        f"  L-BFGS training, 100 iterations, {len(train)} instructions: {crf_train:8.2f} s CPU "
        f"({crf_train_wall:.2f} s wall)"
    )
    print(f"  tagging, features precomputed:  {crf_tag:10.0f} instructions/s")
    print(f"  tagging, with feature extraction: {crf_tag_e2e:8.0f} instructions/s\n")

    print("all figures in CPU seconds of this process (wall time is inflated by other load)")
    print(
        f"{'system':20s} {'train s':>9s} {'x CRFsuite':>10s} {'decode/s':>10s} {'x CRFsuite':>10s} "
        f"{'follow-through':>15s}"
    )
    results: dict[str, tuple[float, float, float]] = {}
    models = {}
    for name in systems:
        model, t_train, _ = _timed(lambda name=name: train_system(name, train, dataset.maps, seed=0))
        models[name] = model

        def predict(e, model=model):
            return model.predict(e.words, e.instruction.start, sims[e.instruction.map_id], k=1)

        predict(test[0])  # load compiled decoders before timing
        rate = _rate(predict, test, args.repeat)
        reached = sum(
            sims[e.instruction.map_id].follow(e.instruction.start, predict(e)[0].frames).reaches(e.instruction.goal)
            for e in test
        )
        results[name] = (t_train, rate, reached / len(test))
        print(
            f"{name:20s} {t_train:9.2f} {t_train / crf_train:10.2f} {rate:10.0f} {rate / crf_tag_e2e:10.2f} "
            f"{100 * reached / len(test):14.1f}%",
            flush=True,
        )
    print("(decode x CRFsuite: end to end, against CRFsuite tagging with feature extraction)\n")

    if "fs-backend" in models:
        fs = models["fs-backend"]
        w = fs.averaged()
        prepared = [(fs.encode(e.words), sims[e.instruction.map_id].pose_graph(e.instruction.start).succ) for e in test]
        fs_decode = _rate(lambda item: fs.decode_items(w, item[0], item[1], 1), prepared, args.repeat)
        t_train = results["fs-backend"][0]
        again, again_wall = crfsuite_training()  # the reference once more, under today's load
        print(f"CRFsuite 100-iteration training measured again: {again:.2f} s CPU ({again_wall:.2f} s wall)")
        crf_train = (crf_train + again) / 2
        print("targets (issue 3)")
        print(
            f"  fs-backend decoding, decoder + map search only: {fs_decode:8.0f} /s = "
            f"{fs_decode / crf_tag:.2f} x CRFsuite tagging (precomputed features)   target >= 0.5: "
            f"{'met' if fs_decode / crf_tag >= 0.5 else 'NOT met'}"
        )
        e2e = results["fs-backend"][1] / crf_tag_e2e
        print(
            f"  fs-backend decoding, end to end:                {results['fs-backend'][1]:8.0f} /s = "
            f"{e2e:.2f} x CRFsuite tagging with features          target >= 0.5: "
            f"{'met' if e2e >= 0.5 else 'NOT met'}"
        )
        print(
            f"  fs-backend training on 3 folds: {t_train:.2f} s = {t_train / crf_train:.2f} x CRFsuite "
            f"100-iteration L-BFGS (mean of both runs)   target <= 2: "
            f"{'met' if t_train / crf_train <= 2 else 'NOT met'}"
        )
    print(f"load average at end {os.getloadavg()[0]:.1f}")
    tmp_dir.cleanup()
    return 0


if __name__ == "__main__":
    sys.exit(main())
