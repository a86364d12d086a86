"""`wayframe train` end to end on a small dataset folder."""

from __future__ import annotations

import pytest

from wayframe.cli import main
from wayframe.corpus.datasets.dataset import load_dataset
from wayframe.model.io.modelfile import read_model


@pytest.mark.parametrize("system", ["heuristic", "crf-backend", "perceptron", "fs-backend"])
def test_train_writes_a_model_and_reports(system, toy_dataset_folder, tmp_path, capsys) -> None:
    out = tmp_path / f"{system}.npz"
    epochs = {"heuristic": [], "crf-backend": ["--max-iterations", "50"]}.get(system, ["--epochs", "4"])
    assert main(["train", "--system", system, "--dataset", str(toy_dataset_folder), "--out", str(out), *epochs]) == 0
    text = capsys.readouterr().out
    assert f"training {system} on 60 instructions" in text
    assert "trained in" in text and f"wrote {out}" in text
    line = next(s for s in text.splitlines() if s.startswith("training-set follow-through"))
    reached = int(line.split(":")[1].split("/")[0])
    assert 0 <= reached <= 60
    if system != "heuristic":
        assert reached >= 50
    loaded = read_model(out)
    assert loaded.model.system == system
    assert loaded.training.size == 60
    assert loaded.training.dataset_hash == load_dataset(toy_dataset_folder).content_hash()


def test_same_seed_same_file_content(toy_dataset_folder, tmp_path, capsys) -> None:
    for name in ("a", "b"):
        main(
            [
                "train",
                "--system",
                "perceptron-backend",
                "--dataset",
                str(toy_dataset_folder),
                "--out",
                str(tmp_path / f"{name}.npz"),
                "--seed",
                "5",
                "--epochs",
                "3",
            ]
        )
    a, b = read_model(tmp_path / "a.npz"), read_model(tmp_path / "b.npz")
    assert (a.model.state.w == b.model.state.w).all() and a.meta["arrays"] == b.meta["arrays"]


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--system", "svm"], "unknown; choose one of heuristic, crf"),
        (["--system", "crf", "--epochs", "0"], "--epochs 0"),
        (["--system", "perceptron", "--epochs", "0"], "--epochs 0: must be at least 1"),
        (
            ["--system", "crf", "--epochs", "5"],
            "--epochs: does not apply to crf (settings: --c1, --c2, --max-iterations)",
        ),
        (["--system", "fs", "--c1", "0.5"], "--c1: does not apply to fs (settings: --epochs)"),
        (["--system", "heuristic", "--max-iterations", "5"], "--max-iterations: does not apply to heuristic"),
        (["--system", "crf", "--c2", "-1"], "--c2 -1.0: must not be negative"),
        (["--system", "crf-backend", "--max-iterations", "0"], "--max-iterations 0: must be at least 1"),
        (["--system", "crf", "--out", "/nonexistent/dir/m.npz"], "does not exist"),
        (["--system", "crf", "--dataset", "/nonexistent/ds"], "no such dataset folder"),
        (["--system", "perceptron", "--seed", "-1"], "--seed -1"),
    ],
)
def test_user_errors_are_one_line_and_write_nothing(argv, words, toy_dataset_folder, tmp_path, capsys) -> None:
    full = ["train", "--dataset", str(toy_dataset_folder), "--out", str(tmp_path / "m.npz")]
    assert main(full + argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("wayframe: error:") and words in err and "\n" not in err
    assert not (tmp_path / "m.npz").exists()
