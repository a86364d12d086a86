"""Acceptance-review regressions for issue 3 (models, model files, `wayframe follow`)."""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

from wayframe.cli import main
from wayframe.model.io.modelfile import read_model
from wayframe.schema.errors import WayframeError


def _refusal(path) -> str:
    with pytest.raises(WayframeError) as info:
        read_model(path)
    message = str(info.value)
    assert str(path) in message and "\n" not in message
    return message


def test_a_text_file_is_not_an_archive_and_no_unsafe_advice(tmp_path) -> None:
    (tmp_path / "notes.npz").write_text("route notes\n")
    message = _refusal(tmp_path / "notes.npz")
    assert "not an .npz archive" in message and "allow_pickle" not in message and "unsafe" not in message
    (tmp_path / "empty.npz").write_bytes(b"")
    assert "empty file" in _refusal(tmp_path / "empty.npz")


def test_pickled_arrays_are_refused_without_unpickling(tmp_path) -> None:
    meta = {
        "format": "wayframe-model",
        "format_version": 1,
        "system": "heuristic",
        "wayframe_version": "0",
        "feature_version": 1,
        "training": None,
        "model": {},
        "arrays": {"x": {}},
    }
    buf = io.BytesIO()
    np.savez(
        buf,
        **{
            "array.x": np.array([{"a": 1}], dtype=object),
            "meta.json": np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8),
        },
    )
    (tmp_path / "pickled.npz").write_bytes(buf.getvalue())
    message = _refusal(tmp_path / "pickled.npz")
    assert "pickled" in message and "allow_pickle" not in message and "trust" not in message


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--width", "0"], "at least 20x8"),
        (["--height", "5000"], "at most 1000x1000"),
    ],
)
def test_follow_checks_the_map_size_before_any_work(argv, words, capsys) -> None:
    assert main(["follow", "turn left", "--system", "heuristic", *argv]) == 2
    out = capsys.readouterr()
    assert out.out == "", "nothing is printed before the error"
    assert out.err.startswith("wayframe: error:") and words in out.err and out.err.count("\n") == 1


def test_train_system_refuses_a_negative_seed() -> None:
    from tests.helpers.toydata import toy_examples, toy_map
    from wayframe.model.systems.registry import train_system

    with pytest.raises(WayframeError, match="seed -1 must be a non-negative integer"):
        train_system("perceptron", toy_examples(5, seed=0), {"toy": toy_map()}, seed=-1, epochs=1)
