"""Numba kernels: cached per user under $WAYFRAME_CACHE (never next to the sources), one compiled
specialisation each; the interpreted kernels `wayframe follow` runs for short instructions decode
exactly as the compiled ones; `follow` imports neither numba nor pandas/scipy/scikit-learn."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.helpers.toydata import START, toy_examples, toy_map
from wayframe.corpus.world.simulator import Simulator
from wayframe.model.io.modelfile import TrainingInfo, save_model
from wayframe.model.systems.registry import train_system

SYSTEMS = ("crf-backend", "perceptron", "perceptron-backend", "semimarkov", "fs", "fs-backend")
HEAVY = ("numba", "pandas", "scipy", "sklearn")


def _python(code: str, **env: str) -> str:
    done = subprocess.run(
        [sys.executable, "-c", code], env={**os.environ, **env}, capture_output=True, text=True, timeout=600
    )
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_kernels_are_cached_under_wayframe_cache_not_next_to_the_sources(tmp_path) -> None:
    started = time.time()
    code = (
        "import numpy as np, numba\n"
        "from wayframe.model.features.segments import csr_rows_sum\n"
        "from wayframe.model.jit import numba_cache_dir\n"
        "csr_rows_sum(np.array([0, 1], np.int64), np.array([0], np.int64), np.ones((1, 2)))\n"
        "print(numba_cache_dir(), numba.config.CACHE_DIR)\n"
    )
    ours, numbas = _python(code, WAYFRAME_CACHE=str(tmp_path)).split()
    assert ours == numbas
    folder = Path(ours)
    assert folder.parent == tmp_path / "numba"
    assert list(folder.rglob("segments.csr_rows_sum-*.nbi")) and list(folder.rglob("segments.csr_rows_sum-*.nbc"))
    import wayframe.model.features.segments as segments

    beside = Path(segments.__file__).parent / "__pycache__"
    assert not [p for p in beside.glob("segments.csr_rows_sum-*") if p.stat().st_mtime >= started]


_WORKLOAD = """
import json, sys
from numba.core.registry import CPUDispatcher
from tests.helpers.toydata import START, toy_examples, toy_map
from wayframe.corpus.world.simulator import Simulator
from wayframe.model.systems.registry import SYSTEMS, train_system
examples = toy_examples(40)
sim = Simulator(toy_map())
for name in SYSTEMS:
    spec = SYSTEMS[name]
    model = train_system(name, examples, {"toy": toy_map()}, **({"epochs": 2} if "epochs" in spec.settings else {}))
    for ex in examples[:8]:
        for k in (1, 3):
            model.predict(ex.instruction.words, ex.instruction.start, sim, k=k)
counts = {}
for modname, mod in list(sys.modules.items()):
    for key, value in vars(mod).items() if modname.startswith("wayframe.model") else ():
        if isinstance(value, CPUDispatcher) and value.__module__ == modname:
            counts[f"{modname}.{key}"] = len(value.signatures)
print(json.dumps(counts))
"""


def test_every_kernel_is_compiled_once_across_all_systems(tmp_path) -> None:
    """Training and decoding with all eight systems (k = 1 and 3, map or not) compiles each kernel
    for one signature only: fixed dtypes and layouts at the call sites, no literal arguments. With
    an empty cache, so that every kernel a kernel calls is compiled here too (a cached caller
    brings its callees' code along, and their duplicates would go unseen)."""
    counts = json.loads(_python(_WORKLOAD, WAYFRAME_CACHE=str(tmp_path)).strip().splitlines()[-1])
    assert len(counts) >= 15  # the kernels of decode/, features/ and the segment systems were found
    assert {name: n for name, n in counts.items() if n > 1} == {}
    assert any(n == 1 for n in counts.values())


@pytest.fixture(scope="module")
def model_files(tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("models")
    examples = toy_examples(60)
    out = {}
    for name in SYSTEMS:
        model = train_system(name, examples, {"toy": toy_map()}, seed=0)
        out[name] = save_model(model, folder / f"{name}.npz", TrainingInfo.of(examples, "toy"))
    return out


_PREDICT = """
import json, sys
from wayframe.model.jit import interpret_kernels, interpreting
assert interpret_kernels() and interpreting()
from tests.helpers.toydata import START, toy_examples, toy_map
from wayframe.corpus.world.simulator import Simulator
from wayframe.model.io.modelfile import load_model
sim = Simulator(toy_map())
out = {}
for name, path in json.loads(sys.argv[1]).items():
    model = load_model(path)
    out[name] = [[(a.score, [str(s) for s in a.segments]) for a in model.predict(ex.instruction.words, START, sim, k=3)]
                 for ex in toy_examples(30, seed=5)]
assert "numba" not in sys.modules
print(json.dumps(out))
"""


def test_interpreted_kernels_decode_exactly_as_the_compiled_ones(model_files) -> None:
    from wayframe.model.io.modelfile import load_model

    sim = Simulator(toy_map())
    compiled = {}
    for name, path in model_files.items():
        model = load_model(path)
        compiled[name] = [
            [[a.score, [str(s) for s in a.segments]] for a in model.predict(ex.instruction.words, START, sim, k=3)]
            for ex in toy_examples(30, seed=5)
        ]
    done = subprocess.run(
        [sys.executable, "-c", _PREDICT, json.dumps({k: str(v) for k, v in model_files.items()})],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    interpreted = json.loads(done.stdout)
    assert interpreted == compiled  # scores bit for bit (JSON keeps every digit of a float), segments


_FOLLOW = """
import sys
from wayframe.cli import main
status = main(["follow", sys.argv[1], "--model", sys.argv[2], "--pose", "S@0", "--map", sys.argv[3], "--no-map"])
print(status, sorted(m for m in {heavy!r} if m in sys.modules))
"""


def test_follow_imports_no_numba_pandas_scipy_or_sklearn(model_files, tmp_path) -> None:
    from wayframe.corpus.world.floor import save_map

    map_file = save_map(toy_map(), tmp_path / "toy.json")
    text = " ".join(toy_examples(5, seed=3)[0].instruction.words)
    out = subprocess.run(
        [sys.executable, "-c", _FOLLOW.format(heavy=HEAVY), text, str(model_files["fs-backend"]), str(map_file)],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "WAYFRAME_CACHE": str(tmp_path / "cache")},
    ).stdout
    assert out.strip().splitlines()[-1].endswith("[]"), out
    assert "route: S" in out
