"""`wayframe evaluate --test` (held-out), `--model FILE --test`, `--dataset` given twice, the building
partition from the command line, and a JSONL import used as a test set."""

from __future__ import annotations

from pathlib import Path

import pyarrow.compute as pc
import pytest

from tests.helpers.datasets import write_dataset
from tests.helpers.toydata import toy_dataset, two_building_dataset
from wayframe.cli import main
from wayframe.corpus.datasets.dataset import Dataset
from wayframe.model.evaluation.runs import read_results

REAL = Path(__file__).resolve().parents[2] / "corpus" / "data"
TIMES = ("decode_seconds", "train_seconds")


@pytest.fixture(scope="module")
def test_folder(tmp_path_factory) -> Path:
    return write_dataset(tmp_path_factory.mktemp("ds") / "toytest", toy_dataset(30, seed=7))


@pytest.fixture(scope="module")
def buildings(tmp_path_factory) -> tuple[Path, Path]:
    both = two_building_dataset(24)
    root = tmp_path_factory.mktemp("buildings")
    out = []
    for map_id in ("toy", "toy2"):
        keep = {i.id for i in both.instructions if i.map_id == map_id}
        part = Dataset(
            tuple(i for i in both.instructions if i.id in keep),
            tuple(a for a in both.annotations if a.instruction_id in keep),
            {map_id: both.maps[map_id]},
        )
        out.append(write_dataset(root / map_id, part))
    return out[0], out[1]


def _one_line_error(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert err.startswith("wayframe: error: ") and "\n" not in err
    return err


def test_held_out_run_writes_results_and_the_held_out_table(toy_dataset_folder, test_folder, tmp_path, capsys) -> None:
    out = tmp_path / "run"
    argv = ["evaluate", "--dataset", str(toy_dataset_folder), "--test", str(test_folder)]
    assert main([*argv, "--systems", "heuristic,perceptron", "--epochs", "1", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "Held-out test set" in printed and "frames" in printed and "Mixed partition" not in printed
    loaded = read_results(out)
    assert set(loaded.table["partition"].to_pylist()) == {"held-out"}
    assert loaded.table.num_rows == 2 * 30 and set(loaded.table["n_train"].to_pylist()) == {60}
    assert loaded.info.test_dataset == str(test_folder) and loaded.info.dataset == str(toy_dataset_folder)
    assert f"--test {test_folder}" in loaded.info.command
    md = (out / "report.md").read_text()
    assert "## Overall results — Held-out test set" in md and "| frame sequence |" in md
    assert "Held-out beside cross-validation" not in md  # no CV in this run
    assert "held-out" in (out / "report.html").read_text()


def test_cv_and_held_out_in_one_report_side_by_side(toy_dataset_folder, test_folder, tmp_path, capsys) -> None:
    out = tmp_path / "run"
    argv = ["evaluate", "--dataset", str(toy_dataset_folder), "--test", str(test_folder), "--systems", "heuristic"]
    assert main([*argv, "--partitions", "mixed", "--folds", "2", "--out", str(out)]) == 0
    capsys.readouterr()
    table = read_results(out).table
    assert set(table["partition"].to_pylist()) == {"mixed", "held-out"}
    md = (out / "report.md").read_text()
    section = md.split("## Held-out beside cross-validation", 1)[1].split("\n## ", 1)[0]
    assert "| system | mixed CV follow-through | mixed CV frame sequence | held-out follow-through |" in section
    held = table.filter(pc.equal(table["partition"], "held-out"))
    rate = sum(held["success"].to_pylist()) / held.num_rows
    assert "| heuristic | " in section and f"| {100 * rate:.1f} |" in section


def test_dataset_twice_with_an_id_clash_is_refused_in_one_line(toy_dataset_folder, test_folder, tmp_path, capsys):
    out = tmp_path / "run"
    ds = str(toy_dataset_folder)
    argv = ["evaluate", "--dataset", ds, "--dataset", ds, "--test", str(test_folder), "--systems", "heuristic"]
    assert main([*argv, "--out", str(out)]) == 2
    assert "instruction id 'toy000' and 59 more also in" in _one_line_error(capsys)
    assert not out.exists() or not any(out.iterdir())


def test_a_saved_model_on_a_test_set(toy_dataset_folder, test_folder, tmp_path, capsys) -> None:
    model = tmp_path / "m.npz"
    assert (
        main(
            [
                "train",
                "--system",
                "perceptron",
                "--epochs",
                "1",
                "--dataset",
                str(toy_dataset_folder),
                "--out",
                str(model),
            ]
        )
        == 0
    )
    out = tmp_path / "run"
    assert main(["evaluate", "--model", str(model), "--test", str(test_folder), "--out", str(out)]) == 0
    capsys.readouterr()
    loaded = read_results(out)
    assert loaded.info.model_file == str(model) and loaded.info.systems == ("perceptron",)
    assert set(loaded.table["system"].to_pylist()) == {"perceptron"} and loaded.table.num_rows == 30
    trained_here = tmp_path / "run2"
    argv = ["evaluate", "--dataset", str(toy_dataset_folder), "--test", str(test_folder), "--systems", "perceptron"]
    assert main([*argv, "--epochs", "1", "--out", str(trained_here)]) == 0
    capsys.readouterr()
    same = read_results(trained_here).table
    assert same.drop_columns(TIMES).equals(loaded.table.drop_columns(TIMES))
    assert main(["evaluate", "--model", str(model), "--out", str(tmp_path / "x")]) == 2
    assert "--model: give --test DATASET" in _one_line_error(capsys)
    assert main(["evaluate", "--model", str(model), "--test", str(test_folder), "--partitions", "mixed"]) == 2
    assert "scored as it is" in _one_line_error(capsys)


def test_building_partition_on_two_datasets_one_fold_per_map(buildings, tmp_path, capsys) -> None:
    out = tmp_path / "run"
    first, second = (str(p) for p in buildings)
    argv = ["evaluate", "--dataset", first, "--dataset", second, "--systems", "heuristic", "--partitions", "building"]
    assert main([*argv, "--out", str(out)]) == 0
    assert "Building partition" in capsys.readouterr().out
    loaded = read_results(out)
    assert loaded.info.folds == 2 and loaded.info.dataset == f"{first} + {second}"
    assert [p["spec"] for p in loaded.info.dataset_parts] == [first, second]
    assert {(r["map_id"], r["fold"]) for r in loaded.table.to_pylist()} == {("toy", 0), ("toy2", 1)}
    assert main([*argv, "--folds", "4", "--out", str(tmp_path / "r4")]) == 2
    assert "use --folds 2" in _one_line_error(capsys)


def test_a_jsonl_import_works_as_a_test_set(tmp_path, capsys) -> None:
    """dev-real exported as JSONL with character offsets, imported into a workspace, scores exactly as the folder."""
    ws = tmp_path / "ws"
    assert main(["corpus", "import", str(REAL / "real" / "dev-real.jsonl"), "--into", str(ws)]) == 0
    runs = {}
    for name, test in (("ws", ws), ("folder", REAL / "dev-real")):
        out = tmp_path / f"run-{name}"
        assert main(["evaluate", "--test", str(test), "--systems", "heuristic", "--out", str(out)]) == 0
        runs[name] = read_results(out)
    capsys.readouterr()
    assert runs["ws"].info.test_dataset_hash == runs["folder"].info.test_dataset_hash
    assert runs["ws"].table.num_rows == 200
    assert runs["ws"].table.drop_columns(TIMES).equals(runs["folder"].table.drop_columns(TIMES))
