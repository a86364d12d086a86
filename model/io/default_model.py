"""The model `wayframe follow` (and the annotation UI's warm start) uses without `--model`.

The default training data is the bundled synthetic corpus (`corpus/data/default`) together with
the real-wording training set (`corpus/data/real-train`, issue 10), as one union
(`corpus.datasets.union`). The default system (`fs-backend`) is shipped trained on it (seed 0,
default epochs) as `model/data/fs-backend.npz`, so a fresh install needs no training. The shipped
file is used only while its recorded training-data hash equals the union's content hash and its
wayframe and format versions are this installation's; otherwise (and for the other systems) the
model is trained on the default training data the first time it is asked for, then cached as a
model file under `$WAYFRAME_CACHE` (default `~/.cache/wayframe/models/`), keyed by system, the
data's content hash and the wayframe version. A cached file that fails to load is retrained and
replaced.

Checking the shipped file must not cost more than using it (`wayframe follow`): `--write` also
records, next to it (`fs-backend.corpus.json`), each part's name, a digest of its files and its
content hash, and the union's content hash. While every part's files still have their digest (a
read of a few hundred kB, no table parsing), the recorded hash stands in for loading and hashing
the data; when they do not, the data are loaded and hashed as before.

Regenerate the shipped file after changing the corpus, the features or a model:
`python -m model.default_model --write` (`--check` says whether it is current).
"""

from __future__ import annotations

import hashlib
import json
import os
import sys
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from wayframe.model.io.modelfile import (
    FORMAT_VERSION,
    TrainingInfo,
    load_model,
    read_model,
    save_model,
    wayframe_version,
)
from wayframe.model.systems.registry import system_spec
from wayframe.schema.errors import WayframeError

DEFAULT_SYSTEM = "fs-backend"
TRAINING_PARTS = ("default", "real-train")
"""The bundled datasets (folders of `corpus/data/`) the default models train on, in union order."""
TRAINING_SOURCE = " + ".join(f"corpus/data/{name}" for name in TRAINING_PARTS)
SHIPPED_DIR = Path(__file__).resolve().parent.parent / "data"
SHIPPED_SYSTEMS = (DEFAULT_SYSTEM,)
_LOCK = threading.Lock()


def shipped_path(system: str = DEFAULT_SYSTEM) -> Path:
    """Where the model trained on the bundled corpus is shipped (only `SHIPPED_SYSTEMS` are)."""
    return SHIPPED_DIR / f"{system}.npz"


def corpus_record_path(system: str = DEFAULT_SYSTEM) -> Path:
    """The record of the bundled corpus a shipped file was trained on (files digest, content hash)."""
    return SHIPPED_DIR / f"{system}.corpus.json"


def bundled_folder() -> Path:
    """The bundled corpus folder, found without importing the dataset modules (pandas, pyarrow)."""
    import importlib.util

    spec = importlib.util.find_spec("wayframe.corpus")
    assert spec is not None and spec.submodule_search_locations
    return Path(next(iter(spec.submodule_search_locations))) / "data" / "default"


def training_folders() -> tuple[Path, ...]:
    """The folders of `TRAINING_PARTS`, next to the bundled corpus."""
    data = bundled_folder().parent
    return tuple(data / name for name in TRAINING_PARTS)


def load_training_data() -> Any:
    """The default training data: the union of `TRAINING_PARTS` (loads pandas, pyarrow)."""
    from wayframe.corpus.datasets.dataset import load_dataset
    from wayframe.corpus.datasets.union import union

    parts = [load_dataset(folder, verify=False) for folder in training_folders()]
    return union(parts, [f"corpus/data/{name}" for name in TRAINING_PARTS])


def files_digest(folder: Path) -> str:
    """SHA-256 over the relative paths and bytes of every file under `folder`."""
    digest = hashlib.sha256()
    for path in sorted(p for p in folder.rglob("*") if p.is_file()):
        digest.update(path.relative_to(folder).as_posix().encode() + b"\0")
        digest.update(hashlib.sha256(path.read_bytes()).digest())
    return digest.hexdigest()


def recorded_corpus_hash(system: str) -> str | None:
    """The training data's content hash as recorded with the shipped file, if the files of every
    part are unchanged (and the record names exactly `TRAINING_PARTS`)."""
    try:
        record = json.loads(corpus_record_path(system).read_text(encoding="utf-8"))
        parts = record["parts"]
        if [p["name"] for p in parts] != list(TRAINING_PARTS):
            return None
        for part, folder in zip(parts, training_folders()):
            if part["files_sha256"] != files_digest(folder):
                return None
        return str(record["dataset_hash"])
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return None


def write_corpus_record(system: str, dataset_hash: str, part_hashes: tuple[str, ...] | None = None) -> Path:
    """Record the parts' names, file digests and content hashes (`part_hashes`, in `TRAINING_PARTS`
    order; computed when not given) and the union's hash `dataset_hash`."""
    from wayframe.corpus.store import atomic_write_bytes

    if part_hashes is None:
        from wayframe.corpus.datasets.dataset import load_dataset

        part_hashes = tuple(load_dataset(f, verify=False).content_hash() for f in training_folders())
    parts = [
        {"name": name, "files_sha256": files_digest(folder), "dataset_hash": digest}
        for name, folder, digest in zip(TRAINING_PARTS, training_folders(), part_hashes)
    ]
    record = {"parts": parts, "dataset_hash": dataset_hash}
    path = corpus_record_path(system)
    atomic_write_bytes(path, (json.dumps(record, indent=2, sort_keys=True) + "\n").encode())
    return path


def shipped_problem(meta: Any, system: str, dataset_hash: str) -> str:
    """Why a shipped file's metadata do not fit this installation and corpus ("" when they do)."""
    training = meta.get("training") or {}
    if meta.get("system") != system:
        return f"it holds a {meta.get('system')} model, not {system}"
    if training.get("dataset_hash") != dataset_hash:
        return (
            f"it was trained on data with hash {str(training.get('dataset_hash'))[:16]}, the default "
            f"training data ({TRAINING_SOURCE}) hash to {dataset_hash[:16]}"
        )
    if meta.get("wayframe_version") != wayframe_version():
        return f"it was written by wayframe {meta.get('wayframe_version')}, this is {wayframe_version()}"
    if meta.get("format_version") != FORMAT_VERSION:
        return f"model file format {meta.get('format_version')}, this wayframe writes {FORMAT_VERSION}"
    return ""


def shipped_model(system: str, dataset_hash: str) -> Any | None:
    """The shipped model of `system` when it is current for the default training data (bundled corpus + real-train), else None."""
    path = shipped_path(system)
    if system not in SHIPPED_SYSTEMS or not path.is_file():
        return None
    try:
        loaded = read_model(path)
    except WayframeError:
        return None
    return None if shipped_problem(loaded.meta, system, dataset_hash) else loaded.model


def cache_dir() -> Path:
    """`$WAYFRAME_CACHE/models` when set (the variable names the cache root), else `~/.cache/wayframe/models`."""
    root = os.environ.get("WAYFRAME_CACHE")
    base = Path(root).expanduser() if root else Path.home() / ".cache" / "wayframe"
    return base / "models"


def cache_path(system: str, dataset_hash: str) -> Path:
    return cache_dir() / f"{system}-{dataset_hash[:16]}-{wayframe_version()}.npz"


def default_model(system: str = DEFAULT_SYSTEM, *, on_train: Callable[[str], None] | None = None) -> Any:
    """The `system` model trained (seed 0, default epochs) on the default training data, from the
    cache when possible. `on_train(message)` is called before training, so a caller can say why it waits."""
    system_spec(system)
    if system in SHIPPED_SYSTEMS:
        recorded = recorded_corpus_hash(system)
        if recorded is not None:
            shipped = shipped_model(system, recorded)
            if shipped is not None:
                return shipped
    dataset = load_training_data()  # pandas, pyarrow: only when needed
    digest = dataset.content_hash()
    with _LOCK:  # one training per process even when the UI and a worker ask at once
        shipped = shipped_model(system, digest)
        if shipped is not None:
            return shipped
        path = cache_path(system, digest)
        if path.exists():
            try:
                return load_model(path)  # a fresh object each call: callers may `learn` on it
            except WayframeError:
                pass  # stale or damaged cache: retrain and replace it
        return _train_and_cache(system, dataset, digest, path, on_train)


def _train_and_cache(system: str, dataset: Any, digest: str, path: Path, on_train: Callable[[str], None] | None) -> Any:
    from wayframe.model.systems.registry import train_system

    if on_train is not None:
        on_train(f"training the default {system} model on {TRAINING_SOURCE} (once; cached in {path.parent})")
    examples = dataset.examples()
    model = train_system(system, examples, dataset.maps, seed=0)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        save_model(model, path, TrainingInfo.of(examples, TRAINING_SOURCE, digest))
    except (OSError, WayframeError):
        pass  # a read-only cache only costs the training time next run
    return model


def train_default(system: str = DEFAULT_SYSTEM) -> tuple[Any, TrainingInfo]:
    """Train `system` exactly as the shipped file is made: default training data, seed 0, default epochs."""
    from wayframe.model.systems.registry import train_system

    dataset = load_training_data()
    examples = dataset.examples()
    model = train_system(system, examples, dataset.maps, seed=0)
    return model, TrainingInfo.of(examples, TRAINING_SOURCE, dataset.content_hash())


def write_shipped(system: str = DEFAULT_SYSTEM) -> Path:
    """Retrain `system` on the default training data and write it as the shipped file (atomically)."""
    model, training = train_default(system)
    SHIPPED_DIR.mkdir(exist_ok=True)
    path = save_model(model, shipped_path(system), training)
    write_corpus_record(system, training.dataset_hash)
    return path


_USAGE = "usage: python -m wayframe.model.io.default_model (--write | --check)"
_HELP = f"""{_USAGE}

Regenerate or check the shipped default model.

  --write  retrain and write the shipped model file
  --check  say whether the shipped file is current"""


def main(argv: list[str] | None = None) -> int:
    """`python -m wayframe.model.io.default_model --write | --check` (one flag: no parser needed)."""
    args = sys.argv[1:] if argv is None else argv
    if args in (["-h"], ["--help"]):
        print(_HELP)
        return 0
    if args not in (["--write"], ["--check"]):
        print(f"{_USAGE}\ndefault_model: error: give exactly one of --write, --check", file=sys.stderr)
        return 2
    write = args == ["--write"]
    path = shipped_path()
    if write:
        write_shipped()
        print(f"wrote {path} ({path.stat().st_size / 1e6:.2f} MB)")
        return 0
    digest = load_training_data().content_hash()
    try:
        problem = shipped_problem(read_model(path).meta, DEFAULT_SYSTEM, digest)
    except WayframeError as err:
        problem = str(err)
    if not problem:
        problem = _record_problem(digest)
    print(f"{path}: " + (f"stale: {problem}" if problem else f"current for {TRAINING_SOURCE}"))
    return 1 if problem else 0


def _record_problem(digest: str) -> str:
    """What the corpus record gets wrong about the training data ("" when it is right): every part's
    files digest and content hash, and the union's hash."""
    name = corpus_record_path().name
    try:
        record = json.loads(corpus_record_path().read_text(encoding="utf-8"))
        parts = record["parts"]
        if [p["name"] for p in parts] != list(TRAINING_PARTS):
            return f"{name} records parts {[p['name'] for p in parts]}, the default training data are {list(TRAINING_PARTS)}"
        for part, folder in zip(parts, training_folders()):
            if part["files_sha256"] != files_digest(folder):
                return f"{name}: the files of corpus/data/{part['name']} changed since the model was written"
            if part["dataset_hash"] != load_dataset_hash(folder):
                return f"{name}: corpus/data/{part['name']} hashes to other content than recorded"
        if record["dataset_hash"] != digest:
            return f"{name} records another hash of the default training data"
    except (OSError, ValueError, KeyError, TypeError) as err:
        return f"{name} is missing or unreadable ({err})"
    return ""


def load_dataset_hash(folder: Path) -> str:
    from wayframe.corpus.datasets.dataset import load_dataset

    return load_dataset(folder, verify=False).content_hash()


if __name__ == "__main__":
    raise SystemExit(main())
