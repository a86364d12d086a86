"""fs-backend decoding on instructions it has not seen, caches cleared, and warm, against CRFsuite
tagging with feature extraction, measured in the same run on one core (CPU time).

Instructions: the real-language dev set (corpus/data/dev-real: 200 R2R instructions on the default
floor), which the models never trained on. Models: fs-backend (default epochs) and CRFsuite (100
L-BFGS iterations) trained on the bundled corpus here.

- cold: before each instruction the text caches are emptied (the model's Vocabulary id caches and
  the token feature caches of `model.features.tokens`): fs-backend `predict` (features, map search,
  decoding) against `token_features` + `Tagger.tag` with the same token caches cleared. A second
  fs-backend row also starts from a fresh Simulator (the start pose's table computed too).
- warm: the same instructions again and again (best of --repeat passes), caches kept.

Target (issue 13): fs-backend >= 1.0x CRFsuite, cold. Run: `.venv/bin/python bench/bench_decode_cold.py`
"""

from __future__ import annotations

import os

for _var in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import subprocess  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

DEV_REAL = Path(__file__).resolve().parent.parent / "corpus" / "data" / "dev-real"


def _pin_one_core() -> str:
    try:
        cpus = sorted(os.sched_getaffinity(0))
        os.sched_setaffinity(0, {cpus[-1]})
        return f"pinned to CPU {cpus[-1]}"
    except (AttributeError, OSError):
        return "not pinned"


SHORT = ("go", "left")


def _clear_caches(vocabulary) -> None:
    """Empty the token feature caches (module level) and a Vocabulary's id caches."""
    from wayframe.model.features import tokens

    for name in dir(tokens):
        fn = getattr(tokens, name)
        if callable(fn) and hasattr(fn, "cache_clear"):
            fn.cache_clear()
    if vocabulary is not None:
        vocabulary.clear_caches()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3, help="warm passes; the best counts (default 3)")
    args = parser.parse_args(argv)
    pinned = _pin_one_core()

    import pycrfsuite

    from wayframe.corpus.datasets.dataset import load_dataset
    from wayframe.corpus.world.simulator import Simulator
    from wayframe.model.features.tokens import token_features
    from wayframe.model.systems.crf import crf_sequences, train_crfsuite
    from wayframe.model.systems.registry import model_from_arrays, train_system

    bundled = load_dataset(None, verify=False)
    dev = load_dataset(DEV_REAL, verify=False)
    train = bundled.examples()
    tests = [ex.instruction for ex in dev.examples()]
    seen = {t.text for ex in train for t in ex.instruction.tokens}
    unseen = sum(1 for inst in tests for w in inst.words if w not in seen)
    n_tokens = sum(len(inst.words) for inst in tests)

    model = train_system("fs-backend", train, bundled.maps, seed=0)
    arrays, meta = model.to_arrays()
    with tempfile.TemporaryDirectory() as tmp:
        path = train_crfsuite(crf_sequences(train), Path(tmp) / "m.crfsuite")
        tagger = pycrfsuite.Tagger()
        tagger.open(str(path))

        # warm up: compile/load every kernel once, outside the timings
        warm_model = model_from_arrays("fs-backend", arrays, meta)
        warm_sim = {m: Simulator(g) for m, g in dev.maps.items()}
        for inst in tests:
            warm_model.predict(inst.words, inst.start, warm_sim[inst.map_id], k=1)
            tagger.tag(token_features(list(inst.words)))

        fs_cold = fs_cold_map = crf_cold = 0.0
        cold_model = model_from_arrays("fs-backend", arrays, meta)  # a fresh Vocabulary, caches empty
        cold_model.predict(SHORT, tests[0].start, warm_sim[tests[0].map_id], k=1)  # averages the weights once
        for inst in tests:
            _clear_caches(cold_model.token_vocab)
            t0 = time.process_time()
            cold_model.predict(inst.words, inst.start, warm_sim[inst.map_id], k=1)
            fs_cold += time.process_time() - t0
            _clear_caches(cold_model.token_vocab)
            sim = Simulator(dev.maps[inst.map_id])  # no pose table yet either
            t0 = time.process_time()
            cold_model.predict(inst.words, inst.start, sim, k=1)
            fs_cold_map += time.process_time() - t0
            _clear_caches(None)
            t0 = time.process_time()
            tagger.tag(token_features(list(inst.words)))
            crf_cold += time.process_time() - t0

        fs_warm = crf_warm = float("inf")
        for _ in range(args.repeat):
            t0 = time.process_time()
            for inst in tests:
                warm_model.predict(inst.words, inst.start, warm_sim[inst.map_id], k=1)
            fs_warm = min(fs_warm, time.process_time() - t0)
            t0 = time.process_time()
            for inst in tests:
                tagger.tag(token_features(list(inst.words)))
            crf_warm = min(crf_warm, time.process_time() - t0)
        tagger.close()

    n = len(tests)
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    print(f"bench_decode_cold: {n} dev-real instructions ({n_tokens} tokens, {unseen} not in the training text)")
    print(f"commit {commit}, {pinned}, load average {os.getloadavg()[0]:.2f} (CPU seconds, this process)")
    print(f"{'':28} {'instr/s':>9} {'ms/instr':>9}")
    for label, secs in (
        ("fs-backend cold", fs_cold),
        ("fs-backend cold + pose table", fs_cold_map),
        ("CRFsuite tag+features cold", crf_cold),
        ("fs-backend warm", fs_warm),
        ("CRFsuite tag+features warm", crf_warm),
    ):
        print(f"{label:28} {n / secs:9.0f} {1000 * secs / n:9.3f}")
    print(f"fs-backend / CRFsuite, cold: {crf_cold / fs_cold:.2f}x (target >= 1.0x)")
    print(f"fs-backend / CRFsuite, warm: {crf_warm / fs_warm:.2f}x")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
