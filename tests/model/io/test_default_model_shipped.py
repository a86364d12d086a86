"""The shipped default model (model/data/fs-backend.npz): current, used without training, reproducible."""

from __future__ import annotations

import numpy as np
import pytest

import wayframe.model.io.default_model as dm
import wayframe.model.systems.registry as registry
from wayframe.corpus.datasets.dataset import load_dataset
from wayframe.model.io.modelfile import TrainingInfo, read_model, save_model


@pytest.fixture(scope="module")
def corpus_hash() -> str:
    """The content hash of the default training data: the bundled corpus and real-train, as one union."""
    return dm.load_training_data().content_hash()


@pytest.fixture()
def empty_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("WAYFRAME_CACHE", str(tmp_path / "cache"))
    return tmp_path / "cache"


def _no_training(*args, **kwargs):
    raise AssertionError("must not train: the shipped model fits the bundled corpus")


def test_shipped_file_was_trained_on_the_default_training_data(corpus_hash) -> None:
    """A regenerated corpus must come with a regenerated model (python -m model.default_model --write)."""
    meta = read_model(dm.shipped_path()).meta
    assert meta["training"]["dataset_hash"] == corpus_hash
    parts = [load_dataset(f, verify=False) for f in dm.training_folders()]
    assert [f.name for f in dm.training_folders()] == ["default", "real-train"]
    assert meta["training"]["size"] == sum(len(p.examples()) for p in parts) > 1200
    assert meta["training"]["dataset"] == "corpus/data/default + corpus/data/real-train"
    assert dm.shipped_problem(meta, dm.DEFAULT_SYSTEM, corpus_hash) == ""
    assert dm.main(["--check"]) == 0


def test_default_model_loads_the_shipped_file_without_training(empty_cache, monkeypatch) -> None:
    monkeypatch.setattr(registry, "train_system", _no_training)
    messages: list[str] = []
    first = dm.default_model(on_train=messages.append)
    again = dm.default_model(on_train=messages.append)
    assert first.system == "fs-backend" and again is not first and messages == []
    # (numba may cache compiled kernels under the same root when this process first imports them)
    assert not (empty_cache / "models").exists(), "nothing is trained, so no model is cached"


def test_a_stale_shipped_file_falls_back_to_training(empty_cache, tmp_path, monkeypatch, corpus_hash) -> None:
    """Exercised with the cheap heuristic: a shipped file trained on other data is ignored."""
    monkeypatch.setattr(dm, "SHIPPED_DIR", tmp_path / "shipped")
    monkeypatch.setattr(dm, "SHIPPED_SYSTEMS", ("heuristic",))
    (tmp_path / "shipped").mkdir()
    heuristic = registry.train_system("heuristic", [], {})
    save_model(heuristic, dm.shipped_path("heuristic"), TrainingInfo("x", 1, "other", "0" * 64))
    messages: list[str] = []
    assert dm.default_model("heuristic", on_train=messages.append).system == "heuristic"
    assert len(messages) == 1 and "training the default heuristic model" in messages[0]

    save_model(heuristic, dm.shipped_path("heuristic"), TrainingInfo("x", 1, "bundled corpus", corpus_hash))
    for cached in (empty_cache / "models").iterdir():
        cached.unlink()
    monkeypatch.setattr(registry, "train_system", _no_training)
    assert dm.default_model("heuristic", on_train=messages.append).system == "heuristic"
    assert len(messages) == 1


def test_shipped_problem_names_each_mismatch(corpus_hash) -> None:
    meta = dict(read_model(dm.shipped_path()).meta)
    assert "not fs-backend" in dm.shipped_problem({**meta, "system": "crf"}, "fs-backend", corpus_hash)
    assert "default training data" in dm.shipped_problem(meta, "fs-backend", "f" * 64)
    assert "wayframe 0.0.1" in dm.shipped_problem({**meta, "wayframe_version": "0.0.1"}, "fs-backend", corpus_hash)
    assert "format 99" in dm.shipped_problem({**meta, "format_version": 99}, "fs-backend", corpus_hash)


def test_retraining_reproduces_the_shipped_arrays() -> None:
    """The shipped file is reproducible from the repository: same corpus, seed 0 -> identical arrays
    (one training of fs-backend, about 10 s)."""
    shipped = read_model(dm.shipped_path())
    model_, training = dm.train_default()
    arrays, meta = model_.to_arrays()
    want, want_meta = shipped.model.to_arrays()
    assert meta == want_meta
    assert set(arrays) == set(want)
    for name in arrays:
        np.testing.assert_array_equal(arrays[name], want[name], err_msg=name)
    assert training.content_hash == shipped.meta["training"]["content_hash"]
