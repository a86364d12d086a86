"""`wayframe evaluate` setting options: each applies to the chosen systems that take it."""

from __future__ import annotations

import pytest

from tests.api.helpers import subset
from wayframe.cli import main
from wayframe.corpus.datasets.dataset import save_dataset
from wayframe.model.evaluation.runs import read_results


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return save_dataset(subset(48), tmp_path_factory.mktemp("ds") / "small")


def test_settings_reach_the_systems_that_take_them(folder, tmp_path, capsys) -> None:
    out = tmp_path / "run"
    argv = ["evaluate", "--dataset", str(folder), "--systems", "crf,perceptron", "--partitions", "mixed"]
    assert main([*argv, "--epochs", "1", "--max-iterations", "3", "--c1", "0.5", "--out", str(out)]) == 0
    info = read_results(out).info
    assert info.settings == {"crf": {"c1": 0.5, "c2": 1.0, "max_iterations": 3}, "perceptron": {"epochs": 1}}
    assert info.epochs == 1 and "--epochs 1 --max-iterations 3 --c1 0.5" in info.command
    capsys.readouterr()


@pytest.mark.parametrize(
    "systems, option, words",
    [
        ("perceptron,fs", ["--c1", "0.1"], "--c1: does not apply to perceptron, fs (settings: --epochs)"),
        ("heuristic", ["--epochs", "2"], "--epochs: does not apply to heuristic (it takes no settings)"),
        ("crf", ["--max-iterations", "0"], "--max-iterations 0: must be at least 1"),
    ],
)
def test_an_option_no_chosen_system_takes_is_one_line(folder, tmp_path, capsys, systems, option, words) -> None:
    out = tmp_path / "run"
    assert main(["evaluate", "--dataset", str(folder), "--systems", systems, *option, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("wayframe: error:") and words in err and "\n" not in err
    assert not out.exists()
