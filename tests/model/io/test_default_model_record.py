"""The shipped model's corpus record: while the bundled corpus's files are unchanged, the default
model is checked and used without loading (or validating, or hashing) the dataset."""

from __future__ import annotations

import json

import pytest

import wayframe.corpus.datasets.dataset as dataset_module
from wayframe.corpus.datasets.dataset import load_dataset
from wayframe.model.io import default_model as dm
from wayframe.model.io.modelfile import TrainingInfo, save_model
from wayframe.model.systems.registry import train_system

SHIPPED = dm.shipped_path()


@pytest.fixture()
def shipped_heuristic(tmp_path, monkeypatch) -> str:
    """A shipped heuristic model (cheap to train) trained on the default training data, with its record."""
    digest = dm.load_training_data().content_hash()
    monkeypatch.setenv("WAYFRAME_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(dm, "SHIPPED_DIR", tmp_path / "shipped")
    monkeypatch.setattr(dm, "SHIPPED_SYSTEMS", ("heuristic",))
    (tmp_path / "shipped").mkdir()
    model = train_system("heuristic", [], {})
    save_model(model, dm.shipped_path("heuristic"), TrainingInfo("x", 0, "bundled corpus", digest))
    dm.write_corpus_record("heuristic", digest)
    return digest


def _no_loading(*args, **kwargs):
    raise AssertionError("must not load the dataset: the record vouches for the bundled corpus")


def test_the_record_holds_each_parts_files_digest_and_content_hash(shipped_heuristic) -> None:
    record = json.loads(dm.corpus_record_path("heuristic").read_text())
    folders = dm.training_folders()
    assert record == {
        "dataset_hash": shipped_heuristic,
        "parts": [
            {
                "name": f.name,
                "files_sha256": dm.files_digest(f),
                "dataset_hash": load_dataset(f, verify=False).content_hash(),
            }
            for f in folders
        ],
    }
    assert [f.name for f in folders] == ["default", "real-train"]
    assert dm.bundled_folder().resolve() == dataset_module.DEFAULT_FOLDER.resolve() == folders[0].resolve()
    assert dm.recorded_corpus_hash("heuristic") == shipped_heuristic


def test_check_names_a_part_whose_files_changed(tmp_path, monkeypatch, capsys) -> None:
    """`--check` verifies every part: a record whose real-train digest is stale is reported by name."""
    record = json.loads(dm.corpus_record_path().read_text())
    record["parts"][1]["files_sha256"] = "0" * 64
    monkeypatch.setattr(dm, "SHIPPED_DIR", tmp_path)
    (tmp_path / "fs-backend.npz").write_bytes(SHIPPED.read_bytes())
    (tmp_path / "fs-backend.corpus.json").write_text(json.dumps(record))
    assert dm.main(["--check"]) == 1
    assert "corpus/data/real-train changed" in capsys.readouterr().out


def test_a_current_record_uses_the_shipped_file_without_loading_the_dataset(shipped_heuristic, monkeypatch) -> None:
    monkeypatch.setattr(dataset_module, "load_dataset", _no_loading)
    assert dm.default_model("heuristic").system == "heuristic"


def test_a_record_of_other_files_falls_back_to_hashing_the_dataset(shipped_heuristic, monkeypatch) -> None:
    path = dm.corpus_record_path("heuristic")
    record = json.loads(path.read_text())
    record["parts"][0]["files_sha256"] = "0" * 64
    path.write_text(json.dumps(record))
    assert dm.recorded_corpus_hash("heuristic") is None
    loaded = []

    def counting(*args, **kwargs):
        loaded.append(args)
        return load_dataset(*args, **kwargs)

    monkeypatch.setattr(dataset_module, "load_dataset", counting)
    assert dm.default_model("heuristic").system == "heuristic"  # still the shipped file: the hash matches
    assert loaded


def test_a_damaged_record_is_ignored(shipped_heuristic) -> None:
    dm.corpus_record_path("heuristic").write_text("{not json")
    assert dm.recorded_corpus_hash("heuristic") is None
