"""The model `wayframe follow` (and the annotation UI's warm start) uses without `--model`.

Trained on the bundled corpus the first time it is asked for, then cached as a model file under
`$WAYFRAME_CACHE` (default `~/.cache/wayframe/models/`), keyed by system, the dataset's content
hash and the wayframe version: a changed corpus or a new release trains afresh, anything else
loads in well under a second. A cached file that fails to load is retrained and replaced.
"""
from __future__ import annotations

import os
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from model.modelfile import TrainingInfo, load_model, save_model, wayframe_version
from model.systems import system_spec
from schema.errors import WayframeError

DEFAULT_SYSTEM = "fs-backend"
_LOCK = threading.Lock()


def cache_dir() -> Path:
    """`$WAYFRAME_CACHE/models` when set (the variable names the cache root), else `~/.cache/wayframe/models`."""
    root = os.environ.get("WAYFRAME_CACHE")
    base = Path(root).expanduser() if root else Path.home() / ".cache" / "wayframe"
    return base / "models"


def cache_path(system: str, dataset_hash: str) -> Path:
    return cache_dir() / f"{system}-{dataset_hash[:16]}-{wayframe_version()}.npz"


def default_model(system: str = DEFAULT_SYSTEM, *, on_train: Callable[[str], None] | None = None) -> Any:
    """The `system` model trained (seed 0, default epochs) on the bundled corpus, from the cache when
    possible. `on_train(message)` is called before training, so a caller can say why it waits."""
    from corpus.dataset import load_dataset

    system_spec(system)
    dataset = load_dataset(None, verify=False)
    digest = dataset.content_hash()
    with _LOCK:  # one training per process even when the UI and a worker ask at once
        path = cache_path(system, digest)
        if path.exists():
            try:
                return load_model(path)  # a fresh object each call: callers may `learn` on it
            except WayframeError:
                pass  # stale or damaged cache: retrain and replace it
        return _train_and_cache(system, dataset, digest, path, on_train)


def _train_and_cache(system: str, dataset: Any, digest: str, path: Path,
                     on_train: Callable[[str], None] | None) -> Any:
    from model.systems import train_system

    if on_train is not None:
        on_train(f"training the default {system} model on the bundled corpus (once; cached in {path.parent})")
    examples = dataset.examples()
    model = train_system(system, examples, dataset.maps, seed=0)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        save_model(model, path, TrainingInfo.of(examples, "bundled corpus", digest))
    except (OSError, WayframeError):
        pass  # a read-only cache only costs the training time next run
    return model
