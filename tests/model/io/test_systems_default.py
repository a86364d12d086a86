"""The default model: trained once on the bundled corpus, then loaded from the cache."""

from __future__ import annotations

import pytest

import wayframe.model.systems.registry as registry
from wayframe.cli import main
from wayframe.model.io.default_model import cache_dir, cache_path, default_model, load_training_data
from wayframe.model.io.modelfile import read_model, wayframe_version


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("WAYFRAME_CACHE", str(tmp_path))
    return tmp_path


def test_cache_location_follows_the_environment(cache, monkeypatch) -> None:
    assert cache_dir() == cache / "models"
    monkeypatch.delenv("WAYFRAME_CACHE")
    assert str(cache_dir()).endswith(".cache/wayframe/models")


def test_trains_once_then_loads_from_the_cache(cache, monkeypatch) -> None:
    messages: list[str] = []
    first = default_model("heuristic", on_train=messages.append)
    data = load_training_data()  # the bundled corpus and real-train
    digest = data.content_hash()
    path = cache_path("heuristic", digest)
    assert path.exists() and path.parent == cache / "models"
    assert path.name == f"heuristic-{digest[:16]}-{wayframe_version()}.npz"
    assert len(messages) == 1 and "training the default heuristic model" in messages[0]
    meta = read_model(path).meta
    assert meta["training"]["dataset_hash"] == digest and meta["training"]["size"] == len(data.examples()) > 840

    def no_training(*a, **k):
        raise AssertionError("must not train: the cache holds the model")

    monkeypatch.setattr(registry, "train_system", no_training)
    again = default_model("heuristic", on_train=messages.append)
    assert again is not first and again.system == "heuristic" and len(messages) == 1


def test_a_damaged_cache_file_is_retrained_and_replaced(cache) -> None:
    default_model("heuristic")
    path = cache_path("heuristic", load_training_data().content_hash())
    path.write_bytes(b"garbage")
    messages: list[str] = []
    assert default_model("heuristic", on_train=messages.append).system == "heuristic"
    assert messages and read_model(path).model.system == "heuristic"


def test_follow_without_model_uses_the_cached_default(cache, capsys) -> None:
    code = main(["follow", "turn left then take the second door on the right", "--system", "heuristic", "--no-map"])
    out = capsys.readouterr()
    assert code == 0, out
    assert "GHL1" in out.out and "EDR2" in out.out and "destination: room" in out.out
    assert "training the default heuristic model" in out.err
    main(["follow", "turn left", "--system", "heuristic", "--no-map"])
    assert "training" not in capsys.readouterr().err
